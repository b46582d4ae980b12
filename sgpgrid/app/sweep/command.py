"""``sgpgrid sweep SWEEP.yaml``: run or resume a sweep and say what it wrote."""

from __future__ import annotations

import math
import time

import numpy as np

from sgpgrid.app.sweep.measures import DEGENERATE, FAILED


def sweep_command(args, client) -> int:
    """The ``sweep`` command (:mod:`sgpgrid.app.cli` parses its options); exit status 0."""
    from sgpgrid.app.sweep.run import run_sweep
    from sgpgrid.app.sweep.spec import load_sweep
    from sgpgrid.store.lock import waiting

    spec = load_sweep(args.sweep, allow_output_anywhere=args.allow_output_anywhere)
    start = time.perf_counter()
    with waiting(args.wait):
        run = run_sweep(spec, workers=args.workers, client=client, progress=not args.quiet,
                        overwrite=args.overwrite, figures=not args.no_figures)  # fmt: skip
    seconds = time.perf_counter() - start
    for line in summary_lines(run, seconds):
        print(line)
    return 0


def summary_lines(run, seconds: float) -> list[str]:
    """What a person wants to know after a sweep: counts, time, the best design, files."""
    ds = run.dataset
    total = ds.status.size
    degenerate = int(np.count_nonzero(ds.status == DEGENERATE))
    failed = int(np.count_nonzero(ds.status == FAILED))
    lines = [
        f"sweep {ds.attrs.get('name', '')}: {total} designs ({run.computed} analysed now, "
        f"{run.reused} from an earlier run; {degenerate} degenerate, {failed} failed) "
        f"in {seconds:.1f} s"
    ]
    volume = np.where(ds.ok, ds.measures["volume_positive"], -math.inf).reshape(-1)
    if total and np.isfinite(volume.max()):
        best = int(np.argmax(volume))
        values = ", ".join(f"{p}={ds.values[p].reshape(-1)[best]:.6g}" for p in ds.parameters)
        lines.append(
            f"largest positive volume: {volume[best]:.6g} unit^3 at design {best} ({values})"
        )
    if run.files:
        lines.append(f"wrote {run.files[0].parent}/: " + ", ".join(
            str(f.relative_to(run.files[0].parent)) for f in run.files[:4]) + (
            f" and {len(run.files) - 4} more" if len(run.files) > 4 else ""))  # fmt: skip
    return lines

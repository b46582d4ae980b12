"""The checked read path against Zarr's own read: the whole ``state`` of the 21^6 Eq. 17 store.

Run as ``python -m benchmarks.bench_read [--runs 9] [--n 21] [--store DIR]``. Prints a
markdown table and writes ``benchmarks/results/read.md`` and ``read.csv``.

In one process, on one store (evaluated once with ``sgpgrid.evaluate`` into ``--store``,
default under the system's temporary directory, and reused while it opens as a complete
evaluation of that grid): ``ws.state.zarr[...]`` (Zarr's read of every chunk, unchecked)
against ``ws.state[...]`` (the checked read, :mod:`sgpgrid.workspace.checked`), after one
warm-up read of each, then ``--runs`` reads of each alternating (the order swapped every
round, so neither always follows the other). Both include the accessor (``ws.state``). The
table holds the medians and their ratio, the notes every run's seconds. Target (issue 16): the
checked read at most 1.05 times the raw one.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make `benchmarks` importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.common import load_note, write_table  # noqa: E402

TARGET = 1.05


def eq17_workspace(n: int, store: Path):
    """The Eq. 17 workspace at ``n`` nodes per axis, evaluated into ``store`` once."""
    import sgpgrid
    from sgpgrid import paper
    from sgpgrid.errors import StoreError
    from sgpgrid.workspace import Grid, open_workspace

    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    grid = Grid(lower, upper, n)
    try:
        ws = open_workspace(store)
        if ws.grid == grid and ws.stage_complete("evaluate"):
            return ws, 0.0
    except StoreError:
        pass  # none yet (or an older one): evaluate it
    start = time.perf_counter()
    ws = sgpgrid.evaluate(sgpgrid.Mechanism.paper(), grid, store, progress=False)
    return ws, time.perf_counter() - start


def measure(ws, runs: int) -> dict[str, list[float]]:
    """Seconds of each read, ``runs`` of each, alternating."""
    reads = {"raw": lambda: ws.state.zarr[...], "checked": lambda: ws.state[...]}
    np.testing.assert_array_equal(reads["raw"](), reads["checked"]())  # warm-up, and equal
    seconds = {name: [] for name in reads}
    for run in range(runs):
        order = ("raw", "checked") if run % 2 == 0 else ("checked", "raw")
        for name in order:
            start = time.perf_counter()
            reads[name]()
            seconds[name].append(time.perf_counter() - start)
    return seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9, help="reads of each kind (at least 7)")
    parser.add_argument("--n", type=int, default=21, help="nodes per axis of the Eq. 17 grid")
    parser.add_argument("--store", type=Path, default=None, help="where the store is kept")
    args = parser.parse_args(argv)
    if args.runs < 7:
        parser.error("--runs must be at least 7")
    store = args.store or Path(tempfile.gettempdir()) / f"sgpgrid-bench-read-eq17-{args.n}.zarr"
    ws, built = eq17_workspace(args.n, store)
    before = load_note()
    seconds = measure(ws, args.runs)
    raw, checked = (statistics.median(seconds[k]) for k in ("raw", "checked"))
    ratio = checked / raw
    state = ws.state
    rows = [
        [
            f"{args.n}^6",
            f"{state.size:,}",
            f"{len(ws.all_chunks())} of {state.chunks}",
            f"{raw * 1e3:.1f} ms",
            f"{checked * 1e3:.1f} ms",
            f"{ratio:.3f}",
            "yes" if ratio <= TARGET else "no",
        ]
    ]
    header = [
        "grid",
        "cells",
        "chunks",
        "raw Zarr read (median)",
        "checked read (median)",
        "checked / raw",
        f"within {TARGET}x",
    ]
    runs = "; ".join(
        f"{k}: " + " / ".join(f"{s * 1e3:.1f}" for s in seconds[k]) for k in ("raw", "checked")
    )
    notes = (
        f"The whole int8 `state` of the Eq. 17 store (paper.PATH_BOUNDS), read {args.runs} times "
        "each way in one process, alternating, after one warm-up read of each: "
        "`ws.state.zarr[...]` (Zarr, unchecked) and `ws.state[...]` (the checked read: "
        "occupancy record, whole-chunk decode with the checksum verified). Every run's "
        f"milliseconds: {runs}. Before: {before}; after: {load_note()}."
        + (f" The store was evaluated first ({built:.1f} s)." if built else "")
    )
    write_table("read", "Checked read of a 21^6 store's state", header, rows, notes)
    return 0


if __name__ == "__main__":
    sys.exit(main())

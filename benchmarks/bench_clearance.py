"""Clearance benchmark: the out-of-core exact EDT stage against scipy's in-memory EDT.

Run as ``python -m benchmarks.bench_clearance [--max-n 21]`` (about 7 min) or with the other
tables, ``python -m benchmarks --tables plan,clearance``. Prints a markdown table and writes
``benchmarks/results/clearance.md`` and ``clearance.csv``. Measured, each in a fresh process
(peak RSS from ``wait4``):

* the ``clearance`` stage (``sgpgrid.clearance``) on the Eq. 17 grids n = 21 and
  41, after a warm-up on a 5^6 grid in the same process (Numba cache load, reported apart);
  the stores are evaluated and labelled by another process first;
* ``scipy.ndimage.distance_transform_edt`` on the same 21^6 masks, one process per aspect
  (``np.pad(state == s, 1)``, EDT, strip the padding; the three steps are timed), and the
  check that its float64 distances cast to float32 equal the stage's array exactly at every
  cell of that aspect (and that state-0 cells are 0).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import (
    library_note,
    library_state,
    load_note,
    run_task,
    store_bytes,
    task_main,
    tasks_of,
    write_table,
)
from benchmarks.plan_tasks import build

MODULE = "benchmarks.bench_clearance"
SIZES = (21, 41)
SCIPY_N = 21
SCIPY_MIN_FREE_GB = 12.0  # scipy's EDT of one 21^6 aspect peaked at 9.1 GB here before
ASPECTS = {1: "positive", -1: "negative"}


# -- child tasks ---------------------------------------------------------------------------------
def task_clearance(store: str) -> dict:
    """The clearance stage on ``store``, after the same stage on a tiny grid (warm-up)."""
    from sgpgrid import clearance, open_workspace

    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        warm = build(str(Path(tmp) / "w.zarr"), 5)["clearance_seconds"]
    ws = open_workspace(store)
    assert not ws.stage_complete("clearance"), "the store already has its clearance"
    start = time.perf_counter()
    clearance(ws, progress=False)
    seconds = time.perf_counter() - start
    record = ws.stages["clearance"]
    return {
        "seconds": seconds,
        "warm_up_seconds": warm,
        "max": record["max"],
        "cells": ws.grid.size,
        "chunks": len(ws.all_chunks()),
        "clearance_mb": store_bytes(Path(store) / "clearance") / 1e6,
    }


def task_scipy(store: str, aspect: int) -> dict:
    """scipy's EDT of one aspect's padded mask; then compare with the stage's clearance."""
    import scipy.ndimage as ndi

    from sgpgrid import open_workspace

    ws = open_workspace(store)
    state = ws.state[...]
    start = time.perf_counter()
    distance = ndi.distance_transform_edt(np.pad(state == aspect, 1))
    inner = distance[(slice(1, -1),) * state.ndim]
    seconds = time.perf_counter() - start
    cells = state == aspect
    theirs = inner[cells].astype(np.float32)
    del distance, inner
    ours = ws.clearance[...]
    mine = ours[cells]
    differ = int(np.count_nonzero(theirs != mine))
    return {
        "seconds": seconds,
        "cells": int(cells.sum()),
        "equal": differ == 0,
        "differ": differ,
        "max_abs_difference": float(np.max(np.abs(theirs - mine), initial=0.0)),
        "max": float(theirs.max(initial=0.0)),
        "state0_zero": bool(np.all(ours[state == 0] == 0)),
    }


TASKS = tasks_of(globals())


# -- the parent --------------------------------------------------------------------------------
def available_gb() -> float:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) / 2**20
    return float("inf")


def measure(tmp: Path, sizes) -> tuple[dict, dict]:
    """Build, clearance and (n = 21) scipy, each in its own process; the load before each."""
    out, loads = {"library_start": library_state()}, {}

    def child(key, module, task, task_args):
        loads[key] = os.getloadavg()
        print(f"[bench_clearance] {key} ({load_note()})", file=sys.stderr, flush=True)
        out[key] = run_task(task, task_args, module=module)

    for n in sizes:
        store = str(tmp / f"eq17_{n}.zarr")
        build_args = {"store": store, "n": n, "with_clearance": False}
        child(f"build{n}", "benchmarks.bench_plan", "build", build_args)
        child(f"ours{n}", MODULE, "clearance", {"store": store})
        if n == SCIPY_N:
            for aspect in ASPECTS:
                free = available_gb()
                if free < SCIPY_MIN_FREE_GB:
                    out[f"scipy{aspect}"] = {"skipped": f"only {free:.1f} GB available"}
                    continue
                child(f"scipy{aspect}", MODULE, "scipy", {"store": store, "aspect": aspect})
        shutil.rmtree(store, ignore_errors=True)
    out["library_end"] = library_state()
    return out, loads


HEADER = [
    "grid", "cells", "sgpgrid clearance", "peak RSS MB", "clearance array MB", "max clearance",
    "scipy EDT positive", "scipy EDT negative", "scipy peak RSS MB (+ / -)",
    "scipy (both aspects) / sgpgrid", "equal to scipy",
]  # fmt: skip


def _fmt(seconds) -> str:
    return "-" if seconds is None else f"{seconds:.3g} s"


def row(out: dict, n: int) -> list:
    ours = out[f"ours{n}"]
    cells = [f"{n}^6", f"{ours['cells']:,}", _fmt(ours["seconds"]), ours["peak_rss_mb"],
             f"{ours['clearance_mb']:.3g}", f"{ours['max']:.4g}"]  # fmt: skip
    scipy = [out.get(f"scipy{a}") for a in ASPECTS] if n == SCIPY_N else [None, None]
    ran = [s for s in scipy if s and "seconds" in s]
    if not ran:
        why = "; ".join(s["skipped"] for s in scipy if s) or "not run"
        return [*cells, why, "-", "-", "-", "-"]
    times = [_fmt(s["seconds"]) if s and "seconds" in s else "-" for s in scipy]
    rss = " / ".join(str(s["peak_rss_mb"]) if s and "seconds" in s else "-" for s in scipy)
    both = sum(s["seconds"] for s in ran)
    ratio = f"{both / ours['seconds']:.1f}x" + ("" if len(ran) == 2 else " (one aspect)")
    equal = all(s["equal"] for s in ran) and all(s["state0_zero"] for s in ran)
    detail = (
        "yes, exactly"
        if equal
        else "NO: "
        + ", ".join(f"{s['differ']} cells differ (max {s['max_abs_difference']:.3g})" for s in ran)
    )
    return [*cells, *times, rss, ratio, detail]


def notes(out: dict, loads: dict, sizes, seconds: float) -> str:
    ours21 = out.get(f"ours{SCIPY_N}")
    lines = [
        "- Load average (1 min) before each child process: "
        + ", ".join(f"{k} {v[0]:.2f}" for k, v in loads.items())
        + f"; at the end: {load_note()}. 2 cores, shared: timings are noisy.",
        library_note(out["library_start"], out["library_end"]),
        "- sgpgrid: the `clearance` stage (both aspects, out of core, from the stored state) "
        "in a fresh process, after the same stage on a 5^6 grid in that process (warm-up: "
        + ", ".join(f"{n}^6 {out[f'ours{n}']['warm_up_seconds']:.1f} s" for n in sizes)
        + ", not counted). The stores were evaluated and labelled by another process first ("
        + ", ".join(f"{n}^6 {_fmt(out[f'build{n}']['build_seconds'])}" for n in sizes)
        + "). Peak RSS is the whole process's.",
        "- scipy: `distance_transform_edt(np.pad(state == s, 1))`, then the padding stripped, "
        "one fresh process per aspect (timed: pad, EDT, strip; the process's peak RSS also "
        "holds the state array and, after the EDT, the stage's array for the check). Equal: "
        "scipy's float64 distances cast to float32 against the stage's float32 array at every "
        "cell of the aspect, and every state-0 cell 0 in the stage's array.",
    ]
    if ours21 and f"scipy{1}" in out and "seconds" in out["scipy1"]:
        ran = [out[f"scipy{a}"] for a in ASPECTS if "seconds" in out.get(f"scipy{a}", {})]
        ratio = sum(s["seconds"] for s in ran) / ours21["seconds"]
        one = "" if len(ran) == 2 else " (scipy on one aspect only: memory)"
        lines.append(
            f"- Targets at {SCIPY_N}^6{one}: at least 10x faster than scipy ({ratio:.1f}x: "
            f"{'met' if ratio >= 10 else 'NOT met'}), under 1 GB "
            f"({ours21['peak_rss_mb']:.0f} MB: "
            f"{'met' if ours21['peak_rss_mb'] < 1024 else 'NOT met'})."
        )
    if 41 in sizes:
        lines.append(
            "- scipy was not run at 41^6: its padded float64 output alone would be "
            f"43^6 x 8 B = {43**6 * 8 / 1e9:.1f} GB."
        )
    lines.append(f"- Script run time {seconds / 60:.1f} min.")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--max-n", type=int, default=max(SIZES), help="skip larger grids")
    parser.add_argument("--task", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.task:
        return task_main(TASKS, args.task)
    started = time.perf_counter()
    sizes = [n for n in SIZES if n <= args.max_n]
    tmp = Path(tempfile.mkdtemp(prefix="sgpgrid-bench-"))
    try:
        out, loads = measure(tmp, sizes)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    write_table(
        "clearance",
        "Clearance (exact Euclidean distance transform, both aspects) against scipy",
        HEADER,
        [row(out, n) for n in sizes],
        notes(out, loads, sizes, time.perf_counter() - started),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

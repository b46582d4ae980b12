"""Certified motions in the planner (docs/model.md 14), measured in one run on the Eq. 17 grid.

Run as ``python -m benchmarks.bench_certified`` (about 10 min) or with the other tables,
``python -m benchmarks --tables certified``. Options: ``--pairs`` (100 per aspect),
``--margin-pairs`` (50), ``--ompl-pairs`` (30), ``--select-pairs`` (5), ``--keep DIR`` (keep
the store, the edges and the raw figures, ``certified_raw.json``), ``--from-raw FILE``
(tabulate those again). Writes ``benchmarks/results/certified.md`` and ``certified.csv`` (one
table per part; the CSV has each table's header and rows, its title in a first column).

On the 21^6 Eq. 17 grid (``paper.PATH_BOUNDS``, built once with label and clearance), with
start/goal pairs at the centres of uniformly drawn cells of the largest component of each
aspect (the draw and seeds of :mod:`benchmarks.bench_plan`), each heavy part in a fresh
process after a warm-up that loads every kernel (the compile time is measured apart, in a
process with an empty Numba cache):

1. The certified check on the roadmap edges the pairs' queries make (every motion the
   planner passes to ``Validity.check_edges`` in a 0.1 s query per pair: the PRM* edges and
   the start's and goal's), on one core (``NUMBA_NUM_THREADS=1``, CPU time): microseconds per
   motion by length (median, p95) of the certificate alone and of the planner's whole edge
   check (cell walk, then certificate), beside the sampled check's; boxes per motion and the
   shares certified / violation proven / undecided (``certify_motions``).
2. The first path (``time_limit=0``, a new planner per query, seed = pair index) with the
   certified check and with the sampled one (``certify=False``), alternating which goes
   first: median and p95 first-path time, solved share, the ratio.
3. OMPL's planners given the same certified checks (``sgpgrid.planning.ompl``): each
   candidate's first solution on a few pairs per aspect, then the fastest on more pairs,
   beside our first path on the same pairs in the same process.
4. ``objective="margin"`` against ``"length"`` (the same pairs, seeds and budget): the
   median of each path's smallest margin (``Plan.margin``, the certified bound, and
   ``min(Plan.margins)``) and the median length.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import certified_tasks
from benchmarks.certified_tables import edge_summary, tabulate
from benchmarks.certified_tasks import OMPL_CANDIDATES
from benchmarks.common import library_state, load_note, run_task, task_main

MODULE = "benchmarks.bench_certified"
PAIRS = 100  # per aspect: 200 random pairs
MARGIN_PAIRS = 50  # per aspect: the first ones
OMPL_PAIRS = 30  # per aspect: the first ones
SELECT_PAIRS = 5  # per aspect: the first ones, for choosing OMPL's fastest planner
SELECT_CAP = 2.0  # seconds per first solution while choosing
OMPL_CAP = 10.0  # seconds per first solution of the chosen planner
MARGIN_BUDGET = 0.5  # seconds per query of part 4
TIMED_EDGES = 5000  # per aspect: the edges timed one by one (all are certified for part 1)
REPEAT = 5  # runs of each timed motion


def measure(args, tmp: Path) -> dict:
    """Every measurement, each in its own child process; the load average before each."""
    out, loads = {"library_start": library_state()}, {}

    def child(key, task, task_args, **kw):
        loads[key] = os.getloadavg()
        print(f"[bench_certified] {key} ({load_note()})", file=sys.stderr, flush=True)
        out[key] = run_task(task, task_args, module=MODULE, **kw)
        return out[key]

    store = str(tmp / "eq17_21.zarr")
    if not (Path(store) / "zarr.json").exists():
        child("build", "build", {"store": store, "n": 21})
    cache = tempfile.mkdtemp(prefix="sgpgrid-numba-")
    child("compile", "compile", {"store": store}, env={"NUMBA_CACHE_DIR": cache})
    shutil.rmtree(cache, ignore_errors=True)
    common = {"store": store, "draw": args.pairs}
    for a in (1, -1):
        edges = str(tmp / f"edges{a}.npz")
        child(f"first{a}", "first", {**common, "aspect": a, "count": args.pairs, "edges": edges})
    for a in (1, -1):
        figures = str(tmp / f"figures{a}.npz")
        task_args = {"store": store, "aspect": a, "edges": str(tmp / f"edges{a}.npz"),
                     "figures": figures, "timed": args.timed, "repeat": args.repeat}  # fmt: skip
        child(f"edges{a}", "edges", task_args, env={"NUMBA_NUM_THREADS": "1"})
    out["part1"] = edge_summary({a: dict(np.load(tmp / f"figures{a}.npz")) for a in (1, -1)})
    for a in (1, -1):
        task_args = {**common, "aspect": a, "count": args.select_pairs, "cap": args.select_cap,
                     "planners": list(args.planners)}  # fmt: skip
        child(f"select{a}", "ompl_select", task_args)
    out["ompl_planner"] = fastest(out, args)
    for a in (1, -1):
        task_args = {**common, "aspect": a, "count": args.ompl_pairs, "cap": args.ompl_cap,
                     "planner_name": out["ompl_planner"]}  # fmt: skip
        child(f"ompl{a}", "ompl", task_args)
    for a in (1, -1):
        task_args = {**common, "aspect": a, "count": args.margin_pairs, "budget": args.budget}
        child(f"objectives{a}", "objectives", task_args)
    out["loads"] = loads
    out["load_end"] = os.getloadavg()
    out["library_end"] = library_state()
    return out


def fastest(out: dict, args) -> str:
    """The candidate with the smallest median first-solution time over both aspects'
    selection pairs, an unsolved pair counted as the cap."""

    def median(name):
        runs = [r for a in (1, -1) for r in out[f"select{a}"]["planners"][name]]
        return np.median([r["first_path_seconds"] if r["solved"] else args.select_cap
                          for r in runs])  # fmt: skip

    return min(args.planners, key=median)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=PAIRS, help="pairs per aspect")
    parser.add_argument("--margin-pairs", type=int, default=MARGIN_PAIRS,
                        help="pairs per aspect for part 4")  # fmt: skip
    parser.add_argument("--ompl-pairs", type=int, default=OMPL_PAIRS,
                        help="pairs per aspect for OMPL's chosen planner")  # fmt: skip
    parser.add_argument("--select-pairs", type=int, default=SELECT_PAIRS,
                        help="pairs per aspect for choosing OMPL's planner")  # fmt: skip
    parser.add_argument("--select-cap", type=float, default=SELECT_CAP)
    parser.add_argument("--ompl-cap", type=float, default=OMPL_CAP)
    parser.add_argument("--budget", type=float, default=MARGIN_BUDGET, help="part 4's time_limit")
    parser.add_argument("--timed", type=int, default=TIMED_EDGES, help="edges timed per aspect")
    parser.add_argument("--repeat", type=int, default=REPEAT)
    parser.add_argument("--planners", default=",".join(OMPL_CANDIDATES))
    parser.add_argument("--keep", help="keep the store, the edges and the raw JSON here")
    parser.add_argument("--from-raw", help="tabulate this certified_raw.json (from --keep) again")
    parser.add_argument("--task", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.task:
        return task_main(certified_tasks.TASKS, args.task)
    args.planners = tuple(p.strip() for p in args.planners.split(",") if p.strip())
    for name in ("margin_pairs", "ompl_pairs", "select_pairs"):
        setattr(args, name, min(getattr(args, name), args.pairs))
    if args.from_raw:
        out = json.loads(Path(args.from_raw).read_text())
        vars(args).update(out.get("args", {}))
        kept = {a: Path(args.from_raw).parent / f"figures{a}.npz" for a in (1, -1)}
        if all(path.exists() for path in kept.values()):  # the per-edge figures: again
            out["part1"] = edge_summary({a: dict(np.load(p)) for a, p in kept.items()})
        tabulate(out, args)
        return 0
    started = time.perf_counter()
    tmp = Path(args.keep or tempfile.mkdtemp(prefix="sgpgrid-bench-"))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        out = measure(args, tmp)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    out["script_seconds"] = time.perf_counter() - started
    out["command"] = " ".join(["python -m benchmarks.bench_certified", *(argv or sys.argv[1:])])
    out["args"] = {k: v for k, v in vars(args).items() if k not in ("task", "keep", "from_raw")}
    if args.keep:
        (tmp / "certified_raw.json").write_text(json.dumps(out, default=float))
    tabulate(out, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())

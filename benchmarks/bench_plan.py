"""Planning benchmark: sgpgrid's ``plan`` against the paper and OMPL's planners.

Run as ``python -m benchmarks.bench_plan`` (about 20 min) or with the other tables,
``python -m benchmarks --tables plan,clearance``. Options: ``--pairs`` (100 per aspect),
``--ompl-pairs`` (30: the first ones), ``--no-41``, ``--keep DIR`` (keep the stores and the raw
figures, ``plan_raw.json``), ``--from-raw FILE`` (tabulate those again). Prints markdown and
writes ``benchmarks/results/plan.md`` and ``plan.csv`` (one CSV section per table, each led by
its header row). Measured, each heavy part in a fresh process (peak RSS from ``wait4``), after
warm-up queries that load every planning kernel (timed apart; the compile time with an empty
Numba cache is measured in a process of its own):

1. The paper's p1 -> p2 on the Eq. 17 grid, n = 21: first path (``time_limit=0``, median of
   seeds 0-4) and one 10 s run (seed 0: when its best objective value was first reached
   within 1 %, the final value, via points), beside the paper's 0.004 s, 6.826 s, 158
   iterations, 1 via point.
2. Random start/goal pairs at the centres of uniformly drawn cells of the largest positive
   and negative components (fixed seed, only ``Validity.is_valid`` ones): success rate,
   median and 95th-percentile first-path time (a new ``Planner`` per query, seed = pair
   index) and the objective value at 0.1 s and 1 s budgets; then the first pairs through the
   OMPL adapter (PRM, PRMstar,
   RRTConnect; LazyPRMstar is not in OMPL 2.0.1's bindings) with the same validity checker,
   motion validator and objective: first solution (capped at 2 s) and the same budgets.
3. The Eq. 17 grid at n = 41: build time (evaluate + label + clearance), p1 -> p2 first path
   and with a 1 s budget, and the peak RSS of the query process.

Every path returned is re-checked here: every pose valid and every step between consecutive
poses a valid motion (``Validity.is_valid_batch`` and ``motion_valid_batch``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import plan_tasks
from benchmarks.common import fmt_short_seconds as _fmt
from benchmarks.common import (
    library_note,
    library_state,
    load_note,
    run_task,
    task_main,
    write_tables,
)
from benchmarks.plan_tasks import BUDGETS, LONG_BUDGET, OMPL_FIRST_CAP, PAIR_SEED

PAIRS = 100  # per aspect
OMPL_PAIRS = 30  # per aspect, the first ones: all 100 would push the run far past 25 min
OMPL_PLANNERS = ("PRM", "PRMstar", "RRTConnect")


# -- the parent: measure, then tabulate --------------------------------------------------
MODULE = "benchmarks.bench_plan"


def measure(args, tmp: Path) -> dict:
    """Every measurement, each in its own child process; the load average before each."""
    out, loads = {}, {}

    def child(key, task, task_args, **kw):
        loads[key] = os.getloadavg()
        print(f"[bench_plan] {key} ({load_note()})", file=sys.stderr, flush=True)
        out[key] = run_task(task, task_args, module=MODULE, **kw)
        return out[key]

    out["library_start"] = library_state()
    store = str(tmp / "eq17_21.zarr")
    child("build21", "build", {"store": store, "n": 21})
    cache = tempfile.mkdtemp(prefix="sgpgrid-numba-")
    child("compile", "compile", {"store": store}, env={"NUMBA_CACHE_DIR": cache})
    shutil.rmtree(cache, ignore_errors=True)
    child("p1p2", "p1p2", {"store": store})
    for aspect in (1, -1):
        child(f"ours{aspect}", "ours", {"store": store, "aspect": aspect, "count": args.pairs})
        for planner in OMPL_PLANNERS:
            task_args = {"store": store, "aspect": aspect, "count": args.ompl_pairs}
            child(f"{planner}{aspect}", "ompl", {**task_args, "planner": planner})
    if not args.no_41:
        store41 = str(tmp / "eq17_41.zarr")
        child("build41", "build", {"store": store41, "n": 41})
        child("query41", "query", {"store": store41, "warm_store": store})
        shutil.rmtree(store41, ignore_errors=True)
    out["loads"] = loads
    out["load_end"] = os.getloadavg()
    out["library_end"] = library_state()
    return out


def _times(x: float) -> str:
    if not math.isfinite(x):
        return "-"
    return f"{x:,.0f}x" if x >= 1000 else f"{x:.3g}x"


def p1p2_block(r: dict):
    from sgpgrid import paper

    first, long = r["first"], r["long"]
    median = float(np.median([f["first_path_seconds"] for f in first]))
    wall = float(np.median([f["wall"] for f in first]))
    at, at_samples = long["within_1pc"]
    checks = [f["problems"] for f in [*first, long] if f["problems"]]
    rows = [
        ["first path (Plan.first_path_seconds), median of seeds 0-4", _fmt(median),
         _fmt(paper.PRM_FIRST_PATH_SECONDS), _times(paper.PRM_FIRST_PATH_SECONDS / median)],
        ["first path: whole query, median (planner, pose checks, search, smoothing, re-check)",
         _fmt(wall), "-", "-"],
        ["samples to the first path (Plan.first_path_samples), seeds 0-4 (paper: iterations)",
         ", ".join(str(f["first_path_samples"]) for f in first), str(paper.PRM_ITERATIONS),
         "-"],
        ["first path: objective value; via points",
         f"{first[0]['objective_value']:.4g}; {first[0]['via_points']}", "-", "-"],
        [f"{LONG_BUDGET:.0f} s run (seed 0): best objective value first reached within 1 %",
         f"{_fmt(at)} (after {at_samples} samples)", f"{paper.PRM_CONVERGED_SECONDS} s",
         _times(paper.PRM_CONVERGED_SECONDS / at) if at > 0 else "-"],
        [f"{LONG_BUDGET:.0f} s run: final objective value (first path's)",
         f"{long['objective_value']:.4g} ({first[0]['objective_value']:.4g})", "-", "-"],
        [f"{LONG_BUDGET:.0f} s run: samples in all; best after (paper: iterations)",
         f"{long['samples']:,}; {long['best_samples']:,}",
         f"{paper.PRM_ITERATIONS}; 219 (section 5.3.2)", "-"],
        [f"{LONG_BUDGET:.0f} s run: via points (len(waypoints) - 2); smoothed",
         f"{long['via_points']}; {long['smoothed']}", "1", "-"],
        ["path re-check (6 paths)", "; ".join(checks) or "all valid", "-", "-"],
    ]  # fmt: skip
    return "p1 -> p2 on the Eq. 17 grid, n = 21", ["measurement", "sgpgrid", "paper",
                                                 "paper / ours"], rows  # fmt: skip


PAIR_HEADER = [
    "aspect", "planner", "pairs", "first path: solved", "median", "p95",
    "0.1 s: solved", "value / our first (median)", "1 s: solved", "value / our first (median)",
    "first-path query wall (median)",
]  # fmt: skip
ASPECTS = {1: "positive", -1: "negative"}


def _ok(run: dict) -> bool:
    return "error" not in run and run.get("exact", True) and run.get("objective_value") is not None


def _median_p95(values):
    if not values:
        return None, None
    return float(np.median(values)), float(np.percentile(values, 95))


def _ratio_median(runs, reference) -> str:
    ratios = [
        r["objective_value"] / c for r, c in zip(runs, reference, strict=False) if _ok(r) and c
    ]
    return f"{np.median(ratios):.3f}" if ratios else "-"


def pair_rows(out: dict, aspect: int) -> list[list]:
    """One row for sgpgrid and one per OMPL planner, on one aspect's pairs."""
    ours = out[f"ours{aspect}"]["records"]
    reference = [r["0.0"]["objective_value"] if _ok(r["0.0"]) else None for r in ours]
    rows = []
    for planner in ("sgpgrid plan", *OMPL_PLANNERS):
        records = ours if planner == "sgpgrid plan" else out[f"{planner}{aspect}"]["records"]
        key, wall_key = ("0.0", "wall") if records is ours else ("first", "seconds")
        first = [r[key] for r in records]
        solved = [f for f in first if _ok(f)]
        median, p95 = _median_p95([f["first_path_seconds"] for f in solved])
        wall = np.median([f[wall_key] for f in solved]) if solved else None
        row = [ASPECTS[aspect], planner, len(records), f"{len(solved)}/{len(first)}",
               _fmt(median), _fmt(p95)]  # fmt: skip
        for budget in BUDGETS:
            runs = [r[str(budget)] for r in records]
            row += [f"{sum(map(_ok, runs))}/{len(runs)}", _ratio_median(runs, reference)]
        rows.append([*row, _fmt(wall)])
    return rows


def ratio_rows(out: dict, aspect: int) -> list[list]:
    """Ours against each OMPL planner (first-path time; the target is PRM's) and PRM* / PRM
    (objective value at equal budget)."""
    ours = out[f"ours{aspect}"]["records"]
    rows = [_first_ratio_row(out, aspect, planner) for planner in OMPL_PLANNERS]
    rows = [row for row in rows if row]
    for planner in ("PRMstar", "PRM"):
        theirs = out[f"{planner}{aspect}"]["records"]
        for budget in BUDGETS:
            b = str(budget)
            pairs = zip(ours, theirs, strict=False)
            value = "objective_value"
            both = [(o[b][value], t[b][value]) for o, t in pairs if _ok(o[b]) and _ok(t[b])]
            if not both:
                continue
            ratios = [o / t for o, t in both]
            share = sum(o <= t * (1 + 1e-9) for o, t in both) / len(both)
            median = float(np.median(ratios))
            rows.append([
                ASPECTS[aspect],
                f"our objective value / OMPL {planner}'s at {budget:g} s: median over "
                f"{len(both)} pairs "
                f"(share with ours <= theirs {100 * share:.0f} %)",
                f"{median:.3f}", "<= 1" if planner == "PRMstar" else "-",
                ("met" if median <= 1 else "NOT met") if planner == "PRMstar" else "-",
            ])  # fmt: skip
    return rows


def _first_ratio_row(out: dict, aspect: int, planner: str):
    """OMPL's median first-solution time over ours on the same pairs, or None."""
    theirs = out[f"{planner}{aspect}"]["records"]
    n = len(theirs)
    ours = [r["0.0"] for r in out[f"ours{aspect}"]["records"][:n]]
    ours_t = [r["first_path_seconds"] for r in ours if _ok(r)]
    their_t = [r["first"]["first_path_seconds"] for r in theirs if _ok(r["first"])]
    if not their_t or not ours_t:
        return None
    ratio = np.median(their_t) / np.median(ours_t)
    lower = np.median(their_t + [OMPL_FIRST_CAP] * (n - len(their_t))) / np.median(ours_t)
    target = planner == "PRM"
    verdict = "met" if ratio >= 10 else ("met counting unsolved" if lower >= 10 else "NOT met")
    return [
        ASPECTS[aspect],
        f"OMPL {planner} median first-solution time / ours, same {n} pairs: over its solved "
        f"pairs ({len(their_t)}); with its unsolved ones counted as {OMPL_FIRST_CAP:g} s",
        f"{_times(ratio)}; {_times(lower)}", ">= 10x" if target else "-",
        verdict if target else "-",
    ]  # fmt: skip


def problems(out: dict) -> list[str]:
    """Every planning error and every path the re-check rejected, as note lines."""
    lines = []
    for key, value in out.items():
        if not isinstance(value, dict) or "records" not in value:
            continue
        for i, row in enumerate(value["records"]):
            for budget, run in row.items():
                what = run.get("error") or run.get("problems")
                if what:
                    lines.append(f"- {key} pair {i}, run {budget}: {what}")
    return lines


def grid41_block(out: dict):
    b, q = out["build41"], out["query41"]
    first, budget = q["0.0"], q["1.0"]
    planning = q["planning_peak_rss_mb"]
    rows = [
        ["build: evaluate + label (store MB; build process peak RSS MB)",
         f"{_fmt(b['build_seconds'])} ({b['store_mb']:.0f} MB; {b['peak_rss_mb']:.0f} MB)"],
        ["build: clearance stage", _fmt(b["clearance_seconds"])],
        ["cells of p1's component", f"{q['component_cells']:,}"],
        ["p1 -> p2 first path: Plan.first_path_seconds; the whole first query of the "
         "process (reads the component from the store)",
         f"{_fmt(first['first_path_seconds'])}; {_fmt(first['wall'])}"],
        ["first path: samples; objective value; via points",
         f"{first['first_path_samples']}; {first['objective_value']:.4g}; "
         f"{first['via_points']}"],
        ["1 s budget: objective value; samples; best after; via points; whole query",
         f"{budget['objective_value']:.4g}; {budget['samples']:,}; {budget['best_samples']:,}; "
         f"{budget['via_points']}; {_fmt(budget['wall'])}"],
        ["path re-check", "; ".join(x["problems"] for x in (first, budget) if x["problems"])
         or "both valid"],
        ["peak RSS of the query process through both queries (target < 2048 MB)",
         f"{planning:.0f} MB ({'met' if planning < 2048 else 'NOT met'})"],
        ["peak RSS of the whole process (adds the re-check's own copy of the component)",
         f"{q['peak_rss_mb']:.0f} MB"],
    ]  # fmt: skip
    return "The Eq. 17 grid at n = 41 (41^6 = 4.75e9 cells)", ["measurement", "sgpgrid"], rows


def notes(out: dict, args, seconds: float) -> str:
    from sgpgrid.planning import ompl as so

    loads = out["loads"]
    step = ", ".join(f"{k} {v[0]:.2f}" for k, v in loads.items())
    firsts = {a: [r["0.0"] for r in out[f"ours{a}"]["records"] if _ok(r["0.0"])] for a in ASPECTS}
    direct = {a: sum(f["via_points"] == 0 for f in firsts[a]) for a in ASPECTS}
    zero = {a: sum(f["first_path_samples"] == 0 for f in firsts[a]) for a in ASPECTS}
    start, end = out.get("library_start", "?"), out.get("library_end", "?")
    lines = [
        f"- Load average (1 min) before each child process: {step}{_load_end(out)}. 2 cores, "
        f"shared: timings are noisy.",
        library_note(start, end),
        _p1p2_note(out["p1p2"]),
        f"- Warm-up (two small queries, the lattice guide and the single-pose checks, Numba "
        f"cache warm) per process: {_warmups(out)}. With an empty Numba cache the same "
        f"warm-up (compile) took {out['compile']['compile_seconds']:.1f} s. Not counted above.",
        f"- Pairs: {args.pairs} per aspect in the largest component (seed {PAIR_SEED} + "
        f"aspect), poses at centres of uniformly drawn cells, both `Validity.is_valid`. "
        f"First path the direct motion (0 via points): {direct[1]} positive, {direct[-1]} "
        f"negative; found before any roadmap sample (the direct motion or the cell-graph "
        f"guide): {zero[1]} and {zero[-1]}. {_hard_pairs(out)}",
        _budget_note(out),
        f"- sgpgrid: `Planner(ws, validity=v, seed=i).solve(a, b, time_limit=0 | 0.1 | 1)`, "
        f"a new planner (an empty roadmap) per query on the component read once per process "
        f"({out['ours1']['component_cells']:,} and {out['ours-1']['component_cells']:,} "
        f"cells here; `sgpgrid.plan` is the same with the component read at every call); "
        f"first-path time is `Plan.first_path_seconds` (from the start of the search); the "
        f"query wall column is the whole query (the planner, pose checks, search, smoothing "
        f"and the dense re-check). Values are `Plan.objective_value` under the default "
        f'objective (`"clearance"`), OMPL\'s through the adapter under the same objective, '
        f"both divided by sgpgrid's first-path value of the same pair.",
        f"- OMPL {_ompl_version()}: {', '.join(OMPL_PLANNERS)} through "
        f"`sgpgrid.planning.ompl` on the first {args.ompl_pairs} pairs per aspect, seed = pair "
        f"index; first solution with `cost_threshold=FIRST_SOLUTION` capped at "
        f"{OMPL_FIRST_CAP:g} s; budgets with `cost_threshold=None`. PRM and PRM* plan under "
        f"OMPL's path length and the adapter re-queries their roadmap with sgpgrid's cost (a "
        f"Python objective deadlocks them in these bindings). RRTConnect does not optimise: "
        f"its budget runs return its first solution. LazyPRMstar is not in these bindings "
        f"(available: {', '.join(so.available_planners())}).",
        _ompl_share(out, args),
        f"- Script run time {seconds / 60:.1f} min.",
    ]
    found = problems(out)
    lines.append("- Problems: " + ("none (no planning error, every path re-checked valid)."
                                   if not found else f"{len(found)}:"))  # fmt: skip
    return "\n".join(lines + found)


def _load_end(out: dict) -> str:
    if "load_end" not in out:
        return ""
    one, five, fifteen = out["load_end"]
    return f"; at the end: {one:.2f}, {five:.2f}, {fifteen:.2f} (1, 5, 15 min)"


def _p1p2_note(r: dict) -> str:
    direct = sum(f["via_points"] == 0 for f in r["first"])
    long = r["long"]
    text = f"- p1 -> p2: {direct} of {len(r['first'])} first paths are the direct motion"
    if long["best_samples"] == 0:
        text += f"; no cheaper path turned up in the {LONG_BUDGET:g} s run"
    return text + " (the paper's path has 1 via point)."


def _ompl_share(out: dict, args) -> str:
    """What running OMPL on every pair would have cost, from the measured processes."""
    runs = [out[f"{p}{a}"] for p in OMPL_PLANNERS for a in ASPECTS]
    wall = sum(r["queries_seconds"] for r in runs)
    per = wall / (len(runs) * args.ompl_pairs)
    full = per * len(runs) * args.pairs / 60
    subset = (
        f"OMPL ran on the first {args.ompl_pairs} of the {args.pairs} pairs per aspect only"
        if args.ompl_pairs < args.pairs
        else "OMPL ran on every pair"
    )
    return (
        f"- {subset}: its {len(runs)} processes spent {wall / 60:.1f} min in the query loops "
        f"({per:.2f} s per pair and planner, the first-solution run and both budgets), so "
        f"all {args.pairs} pairs would take about {full:.0f} min."
    )


def _warmups(out: dict) -> str:
    parts = []
    for key, value in out.items():
        if isinstance(value, dict) and "warm_up_seconds" in value and key != "build21":
            extra = value.get("ompl_warm_up_seconds")
            parts.append(f"{key} {value['warm_up_seconds']:.1f} s" +
                         (f" (+ {extra:.2f} s OMPL)" if extra is not None else ""))  # fmt: skip
    return ", ".join(parts)


def _hard_pairs(out: dict) -> str:
    """The pairs whose first path needed roadmap samples: each (up to 5) or their spread."""
    parts = []
    for a, name in ASPECTS.items():
        runs = [(i, r["0.0"]) for i, r in enumerate(out[f"ours{a}"]["records"]) if _ok(r["0.0"])]
        hard = [(i, r) for i, r in runs if r["first_path_samples"] > 0]
        if len(hard) > 5:
            median, p95 = _median_p95([r["first_path_seconds"] for _, r in hard])
            parts.append(f"{name}: {len(hard)} pairs needed roadmap samples, first path "
                         f"median {_fmt(median)}, p95 {_fmt(p95)}")  # fmt: skip
        elif hard:
            each = ", ".join(
                f"pair {i} {_fmt(r['first_path_seconds'])} after {r['first_path_samples']:,} "
                f"samples" for i, r in hard
            )  # fmt: skip
            parts.append(f"{name}: {len(hard)} needed roadmap samples ({each})")
    return "; ".join(parts) + "." if parts else "No first path needed roadmap samples."


def _budget_note(out: dict) -> str:
    """How long the budgeted queries ran: Plan.seconds and the whole call, medians."""
    parts = []
    for a, name in ASPECTS.items():
        records = out[f"ours{a}"]["records"]
        for budget in BUDGETS:
            runs = [r[str(budget)] for r in records if _ok(r[str(budget)])]
            seconds = np.median([r["seconds"] for r in runs])
            wall = np.median([r["wall"] for r in runs])
            longest = max(r["wall"] for r in runs)
            parts.append(
                f"{name} {budget:g} s: {_fmt(seconds)}, {_fmt(wall)} (max {_fmt(longest)})"
            )
    return (
        "- sgpgrid's budgets as run, median `Plan.seconds` and median whole query: "
        + "; ".join(parts)
        + "."
    )


def _ompl_version() -> str:
    from importlib import metadata

    return metadata.version("ompl")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=PAIRS, help="pairs per aspect")
    parser.add_argument(
        "--ompl-pairs", type=int, default=OMPL_PAIRS, help="pairs per aspect for OMPL"
    )
    parser.add_argument("--no-41", action="store_true", help="skip the 41^6 grid")
    parser.add_argument(
        "--keep", help="keep the stores and the raw JSON here (complete stages are reused)"
    )
    parser.add_argument("--from-raw", help="tabulate this plan_raw.json (from --keep) again")
    parser.add_argument("--task", nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.task:
        return task_main(plan_tasks.TASKS, args.task)
    args.ompl_pairs = min(args.ompl_pairs, args.pairs)
    if args.from_raw:
        out = json.loads(Path(args.from_raw).read_text())
        vars(args).update(out.get("args", {}))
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
    out["args"] = {"pairs": args.pairs, "ompl_pairs": args.ompl_pairs}
    if args.keep:  # every raw figure, beside the stores
        (tmp / "plan_raw.json").write_text(json.dumps(out, default=float))
    tabulate(out, args)
    return 0


def tabulate(out: dict, args) -> None:
    blocks = [p1p2_block(out["p1p2"])]
    pairs = [row for a in ASPECTS for row in pair_rows(out, a)]
    blocks.append(("Random start/goal pairs on the 21^6 grid", PAIR_HEADER, pairs))
    ratios = [row for a in ASPECTS for row in ratio_rows(out, a)]
    blocks.append(("Against OMPL", ["aspect", "comparison", "value", "target", ""], ratios))
    if "query41" in out:
        blocks.append(grid41_block(out))
    write_tables("plan", "Path planning: sgpgrid against the paper and OMPL", blocks,
                 notes(out, args, out["script_seconds"]))  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())

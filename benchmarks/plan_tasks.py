"""The planning benchmark's tasks, each run in a fresh process by :mod:`benchmarks.bench_plan`.

``python -m benchmarks.bench_plan --task NAME JSON_ARGS`` runs one (``build``, ``compile``,
``p1p2``, ``ours``, ``ompl``, ``query``) and prints one JSON line. Every query task first runs
:func:`warm_up` (timed apart), and every path it returns is re-checked by
:func:`path_problems`: every pose valid and every step between consecutive poses a valid
motion (``Validity.is_valid_batch`` and ``motion_valid_batch``).
"""

from __future__ import annotations

import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

from benchmarks.common import store_bytes, tasks_of

PAIR_SEED = 20240  # + 1 for the positive aspect
BUDGETS = (0.1, 1.0)
OMPL_FIRST_CAP = 2.0  # seconds: time limit of OMPL's first-solution runs
SEEDS = range(5)
LONG_BUDGET = 10.0


# -- workspace and warm-up ------------------------------------------------------------------------
def eq17_grid(n: int):
    """The path-planning grid of paper Eq. 17 at ``n`` nodes per axis."""
    from benchmarks.workloads import grid_of

    return grid_of("eq17", n)


def build(store: str, n: int, with_clearance: bool = True) -> dict:
    """Evaluate + label (+ clearance) the Eq. 17 grid into ``store``; the stage seconds."""
    from sgpgrid import Mechanism, build_workspace, clearance

    start = time.perf_counter()
    ws = build_workspace(Mechanism.paper(), eq17_grid(n), store, progress=False)
    built = time.perf_counter()
    if with_clearance:
        clearance(ws, progress=False)
    done = time.perf_counter()
    return {"build_seconds": built - start, "clearance_seconds": done - built}


def store_mb(path) -> float:
    return store_bytes(path) / 1e6


def task_build(store: str, n: int, with_clearance: bool = True) -> dict:
    """Build a store after building a tiny one (Numba cache load, timed apart)."""
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        warm = build(str(Path(tmp) / "w.zarr"), 5, with_clearance)
    result = build(store, n, with_clearance)
    return {
        **result,
        "warm_up_seconds": warm["build_seconds"] + warm["clearance_seconds"],
        "store_mb": store_mb(store),
    }


def fresh_planner(ws, validity, seed: int):
    """A planner with a new roadmap on a component already read: each query of the benchmark
    starts from an empty roadmap, and none pays for reading the component again."""
    from sgpgrid import Planner

    return Planner(ws, validity=validity, seed=seed, progress=False)


def validity_of(ws, component: int, known: dict):
    """The component's :class:`~sgpgrid.planning.Validity`, read once per process."""
    from sgpgrid.planning import Validity

    if component not in known:
        known[component] = Validity(ws, component, progress=False)
    return known[component]


def warm_up(ws, aspect: int = 1) -> tuple[float, dict]:
    """Load every planning kernel and read p1's component and the largest of ``aspect``: a
    query in each (p1 -> p2 and a random pair), the lattice guide and the single-pose checks
    OMPL calls. Returns the seconds and the validities read, by component id, for the
    queries that follow."""
    from sgpgrid import paper
    from sgpgrid.planning.guide import guide_waypoints

    start = time.perf_counter()
    known = {}
    home = validity_of(ws, ws.component_of(paper.P1), known)
    fresh_planner(ws, home, 999).solve(paper.P1, paper.P2, time_limit=0.05)
    v = validity_of(ws, ws.largest_component(aspect), known)
    a, b = draw_pairs(v, 1, seed=999)[0]
    planner = fresh_planner(ws, v, 999)
    planner.solve(a, b, time_limit=0.05)
    guide_waypoints(planner.space, a, b)
    planner.space.cost(a, b), v.cost(a, b), v.is_valid(a), v.motion_valid(a, b)
    v.motion_valid_batch(np.array([a]), np.array([b]))
    return time.perf_counter() - start, known


def task_compile(store: str) -> dict:
    """The warm-up in a process whose Numba cache directory is empty: compile time."""
    from sgpgrid import open_workspace

    return {"compile_seconds": warm_up(open_workspace(store))[0]}


def draw_pairs(v, count: int, seed: int) -> np.ndarray:
    """``count`` (start, goal) pairs at the centres of uniformly drawn cells of ``v``'s
    component, both ``v.is_valid``, start cell != goal cell; shape (count, 2, 6)."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        positions = rng.integers(0, len(v.component), size=(4 * count, 2))
        positions = positions[positions[:, 0] != positions[:, 1]]
        poses = v.cell_poses(positions.ravel()).reshape(-1, 2, 6)
        ok = v.is_valid_batch(poses.reshape(-1, 6)).reshape(-1, 2).all(axis=1)
        found.extend(poses[ok])
    return np.array(found[:count])


def pairs_of(ws, aspect: int, count: int):
    """The largest component of ``aspect`` (its own copy, for the draws and the re-checks)
    and ``count`` pairs in it."""
    from sgpgrid.planning import Validity

    v = Validity(ws, ws.largest_component(aspect), progress=False)
    return v, draw_pairs(v, count, PAIR_SEED + (aspect > 0))


def path_problems(v, path, start, goal) -> str:
    """'' if the path starts at start, ends at goal, and every pose and step is valid."""
    from sgpgrid.planning.walk import segment_in_set

    path = np.asarray(path, float)
    if path.shape[0] < 2:
        return "fewer than 2 poses"
    problems = []
    if not (np.allclose(path[0], start) and np.allclose(path[-1], goal)):
        problems.append("end points differ from start/goal")
    bad = int((~v.is_valid_batch(path)).sum())
    if bad:
        problems.append(f"{bad} of {len(path)} poses fail is_valid")
    steps = np.flatnonzero(~v.motion_valid_batch(path[:-1], path[1:]))
    if steps.size:
        c = v.component
        walk = sum(
            not segment_in_set(v.to_index(path[k]), v.to_index(path[k + 1]), c.shape, c.cells)
            for k in steps
        )
        problems.append(
            f"{steps.size} of {len(path) - 1} steps between consecutive poses fail "
            f"motion_valid (steps {', '.join(map(str, steps[:5]))}; {walk} of them because "
            f"the cell walk crosses a cell outside the component)"
        )
    return "; ".join(problems)


# -- 1. p1 -> p2 on 21^6 ------------------------------------------------------------------------
def task_p1p2(store: str) -> dict:
    from sgpgrid import open_workspace, paper
    from sgpgrid.planning import Validity

    ws = open_workspace(store)
    warm, known = warm_up(ws)
    home = known[ws.component_of(paper.P1)]
    v = Validity(ws, home.component.id, progress=False)  # the re-check's own copy
    first = []
    for seed in SEEDS:
        began = time.perf_counter()
        p = fresh_planner(ws, home, seed).solve(paper.P1, paper.P2, time_limit=0)
        first.append(_plan_record(p, time.perf_counter() - began, v, paper.P1, paper.P2))
    began = time.perf_counter()
    p = fresh_planner(ws, home, 0).solve(paper.P1, paper.P2, time_limit=LONG_BUDGET)
    long = _plan_record(p, time.perf_counter() - began, v, paper.P1, paper.P2)
    best = min(value for _, _, value in p.history)
    long["within_1pc"] = next((s, n) for s, n, value in p.history if value <= 1.01 * best)
    long["history"] = p.history
    return {"warm_up_seconds": warm, "first": first, "long": long}


def _plan_record(p, wall: float, v, start, goal) -> dict:
    """A plan's figures (its ``Plan`` fields), the whole call's seconds and the re-check."""
    return {
        "wall": wall,
        "first_path_seconds": p.first_path_seconds,
        "seconds": p.seconds,
        "samples": p.samples,
        "first_path_samples": p.first_path_samples,
        "best_samples": p.best_samples,
        "objective_value": p.objective_value,
        "length": p.length,
        "via_points": int(p.waypoints.shape[0] - 2),
        "smoothed": p.smoothed,
        "problems": path_problems(v, p.path, start, goal),
    }


# -- 2. random pairs: sgpgrid and OMPL --------------------------------------------------
def task_ours(store: str, aspect: int, count: int) -> dict:
    """A new planner (empty roadmap) on every pair at budgets 0 (first path), 0.1 s and 1 s."""
    from sgpgrid import open_workspace
    from sgpgrid.errors import PlanningError

    ws = open_workspace(store)
    warm, known = warm_up(ws, aspect)
    home = known[ws.largest_component(aspect)]
    v, pairs = pairs_of(ws, aspect, count)
    records = []
    for i, (a, b) in enumerate(pairs):
        row = {}
        for budget in (0.0, *BUDGETS):
            began = time.perf_counter()
            try:
                p = fresh_planner(ws, home, i).solve(a, b, time_limit=budget)
                row[str(budget)] = _plan_record(p, time.perf_counter() - began, v, a, b)
            except PlanningError as error:
                row[str(budget)] = {"error": f"{type(error).__name__}: {error}"}
        records.append(row)
    return {"warm_up_seconds": warm, "component_cells": len(v.component), "records": records}


def _ompl_run(so, v, planner: str, seed: int, threshold, limit: float, a, b) -> dict:
    """One OMPL query's figures; ``exact`` False if OMPL found no exact solution in time."""
    from sgpgrid.errors import NoPathFoundError

    setup = so.setup_for(v, planner=planner, seed=seed, cost_threshold=threshold)
    try:
        r = so.solve(setup, a, b, time_limit=limit)
    except NoPathFoundError as error:
        return {"solved": False, "exact": False, "objective_value": None, "why": str(error)}
    return {
        "solved": True,
        "exact": True,
        "seconds": r.seconds,
        "first_path_seconds": r.first_path_seconds,
        "objective_value": r.objective_value,
        "problems": path_problems(v, r.path, a, b),
    }


def task_ompl(store: str, aspect: int, count: int, planner: str) -> dict:
    """The OMPL adapter on the first ``count`` pairs: first solution, then each budget."""
    from sgpgrid import open_workspace
    from sgpgrid.planning import ompl as so

    ws = open_workspace(store)
    warm, _ = warm_up(ws, aspect)
    v, pairs = pairs_of(ws, aspect, count)
    began = time.perf_counter()
    a, b = draw_pairs(v, 1, seed=999)[0]
    _ompl_run(so, v, planner, 0, None, 0.1, a, b)
    warm_ompl = time.perf_counter() - began
    records, began = [], time.perf_counter()
    for i, (a, b) in enumerate(pairs):
        row = {}
        runs = [("first", so.FIRST_SOLUTION, OMPL_FIRST_CAP)]
        runs += [(str(t), None, t) for t in BUDGETS]
        for key, threshold, limit in runs:
            try:
                row[key] = _ompl_run(so, v, planner, i, threshold, limit, a, b)
            except Exception as error:  # a failure to report, not to stop the benchmark
                row[key] = {"error": f"{type(error).__name__}: {error}", "exact": False}
                traceback.print_exc()
        records.append(row)
    return {
        "warm_up_seconds": warm,
        "ompl_warm_up_seconds": warm_ompl,
        "queries_seconds": time.perf_counter() - began,
        "records": records,
    }


# -- 3. the 41^6 grid ------------------------------------------------------------------------------
def task_query(store: str, warm_store: str) -> dict:
    """p1 -> p2 on a built store: first path (this query reads the component: the warm-up
    ran on ``warm_store``), then a 1 s budget with a new roadmap; the peak RSS before the
    re-check."""
    import resource

    from sgpgrid import Planner, open_workspace, paper
    from sgpgrid.planning import Validity

    warm, _ = warm_up(open_workspace(warm_store))
    ws = open_workspace(store)
    out, plans = {"warm_up_seconds": warm}, {}
    began = time.perf_counter()
    planner = Planner(ws, seed=0, progress=False)
    plans[0.0] = planner.solve(paper.P1, paper.P2, time_limit=0.0)
    out["wall0.0"] = time.perf_counter() - began
    began = time.perf_counter()
    plans[1.0] = fresh_planner(ws, planner.validity, 0).solve(paper.P1, paper.P2, time_limit=1.0)
    out["wall1.0"] = time.perf_counter() - began
    out["planning_peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    v = Validity(ws, ws.component_of(paper.P1), progress=False)  # the re-check's own copy
    out["component_cells"] = len(v.component)
    for budget, p in plans.items():
        out[str(budget)] = _plan_record(p, out[f"wall{budget}"], v, paper.P1, paper.P2)
    return out


TASKS = tasks_of(globals())

"""The certified-motion benchmark's tasks, each run in a fresh process by
:mod:`benchmarks.bench_certified`.

``python -m benchmarks.bench_certified --task NAME JSON_ARGS`` runs one and prints one JSON
line: ``build``, ``compile``, ``first`` (certified against sampled first paths, and the
roadmap edges of budgeted queries), ``edges`` (the certified check on those edges, one core),
``objectives`` (``"margin"`` against ``"length"``), ``ompl_select`` and ``ompl``. Every query
task loads its kernels first (:func:`warm_up`, timed apart).
"""

from __future__ import annotations

import time
import traceback

import numpy as np

from benchmarks.common import tasks_of
from benchmarks.plan_tasks import draw_pairs  # the planning table's pairs
from sgpgrid._jit import serial
from sgpgrid.planning._kernels.motion import motion_cost

PAIR_SEED = 20240  # + 1 for the positive aspect: the pairs of benchmarks.bench_plan
EDGE_BUDGET = 0.1  # seconds: the queries whose roadmaps give the edges of part 1
LENGTH_BINS = (1.0, 2.0, 4.0, 8.0, 16.0)  # edge length in cell widths (index space)
# AORRTC crashes the process (segmentation fault) in OMPL 2.0.1's bindings; InformedRRTstar
# and SORRTstar are RRTstar until the first solution (their informed sampling starts there)
OMPL_CANDIDATES = (
    "PRM", "PRMstar", "RRTConnect", "RRT", "RRTstar", "BITstar", "KPIECE1", "BKPIECE1",
    "LBKPIECE1", "FMT", "BFMT",
)  # fmt: skip
OMPL_EXCLUDED = {
    "AORRTC": "crashes the process (segmentation fault) in these bindings",
    "InformedRRTstar": "is RRTstar until the first solution",
    "SORRTstar": "is RRTstar until the first solution",
}


# -- pairs, validities, warm-up -----------------------------------------------------------------
def build(store: str, n: int) -> dict:
    """The Eq. 17 grid at ``n`` into ``store`` (label and clearance), after a tiny one."""
    import tempfile
    from pathlib import Path

    from sgpgrid import Grid, Mechanism, build_workspace, paper

    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    stages = ("label", "clearance")
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        began = time.perf_counter()
        grid = Grid(lower, upper, 5)
        build_workspace(Mechanism.paper(), grid, str(Path(tmp) / "w.zarr"), stages=stages,
                        progress=False)  # fmt: skip
        warm = time.perf_counter() - began
    began = time.perf_counter()
    ws = build_workspace(Mechanism.paper(), Grid(lower, upper, n), store, stages=stages,
                         progress=False)  # fmt: skip
    return {
        "warm_up_seconds": warm,
        "build_seconds": time.perf_counter() - began,
        "largest": {str(a): int(ws.largest_component(a)) for a in (1, -1)},
    }


def task_build(store: str, n: int) -> dict:
    return build(store, n)


def validities(store: str, aspect: int, sampled: bool = True):
    """The workspace, the certified validity of the largest component of ``aspect`` and (with
    ``sampled``) the same component with the sampled check (``certify=False``)."""
    from sgpgrid import open_workspace
    from sgpgrid.planning import Validity

    ws = open_workspace(store)
    component = ws.largest_component(aspect)
    certified = Validity(ws, component, progress=False)
    plain = Validity(ws, component, certify=False, progress=False) if sampled else None
    return ws, certified, plain


def pairs_for(v, aspect: int, draw: int, count: int) -> np.ndarray:
    """The first ``count`` of the ``draw`` pairs of ``aspect`` (the same pairs in every task)."""
    return draw_pairs(v, draw, PAIR_SEED + (aspect > 0))[:count]


def planner(ws, v, seed: int, objective: str = "margin"):
    """A planner with a new roadmap on a component already read."""
    from sgpgrid import Planner

    return Planner(ws, validity=v, seed=seed, objective=objective, progress=False)


def warm_up(ws, checks, pair) -> float:
    """Load every kernel the queries use: a query with each validity and objective, the
    batch checks and the public certificate; the seconds (the node margins of the margin
    objective are computed here too, once per validity)."""
    from sgpgrid.model.certify import certify_motions

    began = time.perf_counter()
    a, b = pair
    for v in checks:
        for objective in ("margin", "length"):
            planner(ws, v, 999, objective).solve(a, b, time_limit=0.02)
        v.motion_valid_batch(np.array([a, a]), np.array([b, b]))
        v.check_path(np.array([a, b]))
    certify_motions(ws.mechanism, np.array([a]), np.array([b]), parallel=False)
    return time.perf_counter() - began


def task_compile(store: str) -> dict:
    """Load the validities and warm up in a process whose Numba cache is empty (the parent
    sets ``NUMBA_CACHE_DIR``): the first-use cost, compile included."""
    began = time.perf_counter()
    ws, certified, plain = validities(store, -1)
    loaded = time.perf_counter() - began
    pair = pairs_for(certified, -1, 1, 1)[0]
    return {"load_seconds": loaded, "warm_up_seconds": warm_up(ws, (certified, plain), pair)}


# -- 2. first paths, certified against sampled; the roadmap edges of part 1 ----------------------
def plan_record(p, wall: float, recheck=None) -> dict:
    """A plan's figures; with ``recheck`` (a certified validity), whether every step of its
    path certifies."""
    record = {
        "wall": wall,
        "first_path_seconds": p.first_path_seconds,
        "seconds": p.seconds,
        "first_path_samples": p.first_path_samples,
        "samples": p.samples,
        "via_points": int(p.waypoints.shape[0] - 2),
        "length": p.length,
        "objective_value": p.objective_value,
        "certified": bool(p.certified),
        "margin": p.margin,
        "min_margins": float(np.min(p.margins)),
        "end_margin": float(min(p.margins[0], p.margins[-1])),
        "points": int(p.path.shape[0]),
    }
    if recheck is not None:
        costs, _ = recheck.check_path(p.path)
        record["steps_certify"] = bool(np.all(np.isfinite(costs)))
    return record


def attempt(make, *args, **kw) -> dict:
    """``make(*args, **kw)``'s record, or the planning error that stopped it."""
    from sgpgrid.errors import SgpgridError

    try:
        return make(*args, **kw)
    except SgpgridError as error:
        return {"error": f"{type(error).__name__}: {error}"}


def _first(ws, v, recheck, i, a, b) -> dict:
    began = time.perf_counter()
    p = planner(ws, v, i).solve(a, b, time_limit=0)
    return plan_record(p, time.perf_counter() - began, recheck)


class EdgeRecorder:
    """Wraps a validity's ``check_edges`` (what the roadmap calls for its edges and for the
    query poses' edges) and keeps every motion it is asked to check."""

    def __init__(self, v):
        self.starts, self.ends, self.calls = [], [], 0
        self._check = v.check_edges
        v.check_edges = self

    def __call__(self, nodes, first, second, weights=None):
        nodes = np.asarray(nodes, np.float64)
        self.starts.append(nodes[np.asarray(first, np.int64)])
        self.ends.append(nodes[np.asarray(second, np.int64)])
        self.calls += 1
        return self._check(nodes, first, second, weights)

    def arrays(self):
        if not self.starts:
            return np.zeros((0, 6)), np.zeros((0, 6))
        return np.vstack(self.starts), np.vstack(self.ends)


def task_first(store: str, aspect: int, draw: int, count: int, edges: str) -> dict:
    """Each pair's first path (``time_limit=0``, seed = pair index, a new planner each)
    with the certified and the sampled check, alternating which goes first; the sampled
    paths re-checked by the certificate. Then each pair once more, certified, with a
    ``EDGE_BUDGET`` budget, every roadmap edge recorded into ``edges`` (npz)."""
    began = time.perf_counter()
    ws, certified, plain = validities(store, aspect)
    load = time.perf_counter() - began
    pairs = pairs_for(certified, aspect, draw, count)
    warm = warm_up(ws, (certified, plain), pairs_for(certified, aspect, 1, 1)[0])
    records = []
    for i, (a, b) in enumerate(pairs):
        order = ("certified", "sampled") if i % 2 == 0 else ("sampled", "certified")
        row = {}
        for mode in order:
            v, recheck = (certified, None) if mode == "certified" else (plain, certified)
            row[mode] = attempt(_first, ws, v, recheck, i, a, b)
        records.append(row)
    recorder = EdgeRecorder(certified)
    budgeted = [
        attempt(_budgeted, ws, certified, i, "margin", a, b, EDGE_BUDGET)
        for i, (a, b) in enumerate(pairs)
    ]
    starts, ends = recorder.arrays()
    np.savez(edges, starts=starts, ends=ends)
    return {
        "load_seconds": load,
        "warm_up_seconds": warm,
        "component_cells": len(certified.component),
        "records": records,
        "budgeted": budgeted,
        "edges": int(starts.shape[0]),
        "edge_calls": recorder.calls,
    }


# -- 1. the certified check on the recorded roadmap edges, one core ------------------------------
@serial
def walk_costs(starts, ends, lower, spacing, shape, cells, weights, out):
    """The cell walk alone of each motion (its length in cell widths, inf if it leaves the
    component): the part of the planner's edge check that precedes the certificate."""

    for e in range(starts.shape[0]):
        out[e] = motion_cost(starts[e], ends[e], lower, spacing, shape, cells, weights)


def _cpu(call, *args) -> float:
    """CPU seconds of ``call(*args)``."""
    began = time.process_time()
    call(*args)
    return time.process_time() - began


def _overhead(call) -> float:
    """CPU seconds of a call that does no motion, median of 200."""
    return float(np.median([_cpu(call) for _ in range(200)]))


def per_edge_micro(starts, ends, v_cert, v_samp, repeat: int) -> dict:
    """Microseconds per motion (CPU time, ``repeat`` runs of each motion in one kernel call,
    the empty call's cost subtracted): the certificate alone, the planner's edge check
    (walk, then certificate) and the same with the sampled rule."""
    from sgpgrid.model._kernels import certify as kc
    from sgpgrid.model.certify import DEFAULT_MAX_BOXES, motion_arrays
    from sgpgrid.planning._kernels.motion import edges_serial

    geo, lim = motion_arrays(v_cert.mechanism)
    n = starts.shape[0]
    out, boxes = np.zeros((1, 6)), np.zeros(1, np.int64)
    cert_args = (geo, lim, 0.0, DEFAULT_MAX_BOXES, kc.DEFAULT_METHOD)
    scratch = kc.new_scratch(DEFAULT_MAX_BOXES)
    weights = v_cert.unit_weights
    costs, margins = np.empty(repeat), np.empty(repeat)
    none = np.zeros(0, np.int64)

    def certificate(k, r):
        kc.certify_serial(starts[k : k + 1], ends[k : k + 1], *cert_args, r, out, boxes)

    def edge(v, nodes, first):  # the motion nodes[0] -> nodes[1], len(first) times
        edges_serial(nodes, first, first + 1, v.geometry, weights, v.edge_rule, scratch,
                     costs, margins)  # fmt: skip

    zero = np.zeros(repeat, np.int64)
    pair = np.empty((2, 6))
    certificate(0, 1)
    edge(v_cert, np.vstack([starts[:1], ends[:1]]), zero)
    edge(v_samp, np.vstack([starts[:1], ends[:1]]), zero)
    over_cert = _overhead(lambda: certificate(0, 0))
    over_edge = _overhead(
        lambda: edges_serial(
            pair, none, none, v_cert.geometry, weights, v_cert.edge_rule, scratch, costs, margins
        )
    )
    micro = {"certificate": np.empty(n), "edge_certified": np.empty(n), "edge_sampled": np.empty(n)}
    for k in range(n):
        pair[0], pair[1] = starts[k], ends[k]
        micro["certificate"][k] = _cpu(certificate, k, repeat) - over_cert
        micro["edge_certified"][k] = _cpu(edge, v_cert, pair, zero) - over_edge
        micro["edge_sampled"][k] = _cpu(edge, v_samp, pair, zero) - over_edge
    return {key: np.maximum(value, 0.0) / repeat * 1e6 for key, value in micro.items()}


def _serial_batch(v, starts, ends, scratch):
    """The planner's edge check of every motion on one thread: ``(accepted, cpu seconds)``."""
    from sgpgrid.planning._kernels.motion import edges_serial

    n = starts.shape[0]
    nodes = np.vstack([starts, ends])
    first = np.arange(n, dtype=np.int64)
    costs, margins = np.empty(n), np.empty(n)
    args = (nodes, first, first + n, v.geometry, v.unit_weights, v.edge_rule, scratch)
    seconds = _cpu(lambda: edges_serial(*args, costs, margins))
    return np.isfinite(costs), seconds


def task_edges(store: str, aspect: int, edges: str, figures: str, timed: int, repeat: int) -> dict:
    """Part 1 on the recorded edges of ``aspect``, on one core (the parent sets
    ``NUMBA_NUM_THREADS=1``): outcome and boxes of every edge (``certify_motions``), the
    planner's edge check (certified and sampled) of every edge in one serial call each, and
    microseconds per motion for ``timed`` edges drawn at random; every edge's figures into
    ``figures`` (npz: length in cell widths, outcome, reason, boxes, whether the cell walk stays
    in the component and whether each check accepts it; the timed edges' indices and
    microseconds)."""
    from sgpgrid.model._kernels import certify as kc
    from sgpgrid.model.certify import DEFAULT_MAX_BOXES, certify_motions

    began = time.perf_counter()
    ws, v_cert, v_samp = validities(store, aspect)
    load = time.perf_counter() - began
    data = np.load(edges)
    starts, ends = data["starts"], data["ends"]
    warm = warm_up(ws, (v_cert, v_samp), (starts[0], ends[0]))
    n = starts.shape[0]
    lengths = np.linalg.norm(v_cert.to_index(ends) - v_cert.to_index(starts), axis=1)
    began = time.process_time()
    cert = certify_motions(ws.mechanism, starts, ends, parallel=False)
    cert_seconds = time.process_time() - began
    walk = np.empty(n)
    c = v_cert.component
    walk_costs(starts[:1], ends[:1], c.lower, c.spacing, c.shape, c.cells, v_cert.unit_weights,
               walk[:1])  # fmt: skip
    walk_seconds = _cpu(lambda: walk_costs(starts, ends, c.lower, c.spacing, c.shape, c.cells,
                                           v_cert.unit_weights, walk))  # fmt: skip
    walk = np.isfinite(walk)
    scratch = kc.new_scratch(DEFAULT_MAX_BOXES)
    accepted, batch_seconds = {}, {}
    for name, v in (("certified", v_cert), ("sampled", v_samp)):
        accepted[name], batch_seconds[name] = _serial_batch(v, starts, ends, scratch)
    rng = np.random.default_rng(PAIR_SEED)
    timed_index = np.sort(rng.choice(n, size=min(timed, n), replace=False))
    micro = per_edge_micro(starts[timed_index], ends[timed_index], v_cert, v_samp, repeat)
    np.savez(
        figures,
        lengths=lengths,
        outcome=cert.outcome,
        reason=cert.reason,
        boxes=cert.boxes,
        walk=walk,
        accepted_certified=accepted["certified"],
        accepted_sampled=accepted["sampled"],
        timed=timed_index,
        **{f"micro_{key}": value for key, value in micro.items()},
    )
    return {
        "load_seconds": load,
        "warm_up_seconds": warm,
        "edges": n,
        "timed": int(timed_index.size),
        "repeat": repeat,
        "batch_us": {
            "certify_motions": cert_seconds / n * 1e6,
            "walk": walk_seconds / n * 1e6,
            **{f"edge_{k}": s / n * 1e6 for k, s in batch_seconds.items()},
        },
    }


# -- 4. the margin objective against the length alone ------------------------------------------
def _budgeted(ws, v, seed, objective, a, b, budget) -> dict:
    began = time.perf_counter()
    p = planner(ws, v, seed, objective).solve(a, b, time_limit=budget)
    return plan_record(p, time.perf_counter() - began)


def task_objectives(store: str, aspect: int, draw: int, count: int, budget: float) -> dict:
    """Each of the first ``count`` pairs under ``"margin"`` and ``"length"`` (seed = pair index,
    ``time_limit=budget``, a new planner each, alternating which goes first)."""
    began = time.perf_counter()
    ws, v, _ = validities(store, aspect, sampled=False)
    load = time.perf_counter() - began
    pairs = pairs_for(v, aspect, draw, count)
    warm = warm_up(ws, (v,), pairs_for(v, aspect, 1, 1)[0])
    records = []
    for i, (a, b) in enumerate(pairs):
        order = ("margin", "length") if i % 2 == 0 else ("length", "margin")
        records.append({o: attempt(_budgeted, ws, v, i, o, a, b, budget) for o in order})
    return {"load_seconds": load, "warm_up_seconds": warm, "records": records}


# -- 3. OMPL's planners with the same certified checks --------------------------------------------
def _ompl_first(so, v, name: str, seed: int, cap: float, a, b) -> dict:
    """OMPL's first solution (``cost_threshold=FIRST_SOLUTION``) within ``cap`` seconds."""
    from sgpgrid.errors import NoPathFoundError

    setup = so.setup_for(v, planner=name, seed=seed, cost_threshold=so.FIRST_SOLUTION)
    began = time.perf_counter()
    try:
        p = so.solve(setup, a, b, time_limit=cap)
    except NoPathFoundError:
        return {"solved": False, "wall": time.perf_counter() - began}
    except Exception as error:  # a failure to report, not to stop the benchmark
        traceback.print_exc()
        return {"solved": False, "error": f"{type(error).__name__}: {error}"}
    return {"solved": True, **plan_record(p, time.perf_counter() - began),
            "checks": int(p.samples)}  # fmt: skip


def task_ompl_select(store, aspect, draw, count, cap, planners) -> dict:
    """Each planner's first solution on the first ``count`` pairs (seed = pair index)."""
    from sgpgrid.planning import ompl as so

    ws, v, _ = validities(store, aspect, sampled=False)
    pairs = pairs_for(v, aspect, draw, count)
    warm_pair = pairs_for(v, aspect, 1, 1)[0]
    warm = warm_up(ws, (v,), warm_pair)
    out = {"warm_up_seconds": warm, "planners": {}}
    for name in planners:
        _ompl_first(so, v, name, 999, min(cap, 0.5), *warm_pair)
        out["planners"][name] = [_ompl_first(so, v, name, i, cap, a, b)
                                 for i, (a, b) in enumerate(pairs)]  # fmt: skip
    return out


def task_ompl(store, aspect, draw, count, cap, planner_name) -> dict:
    """Ours (first path, as in part 2) then OMPL's ``planner_name`` on each of the first
    ``count`` pairs, both with the certified checks of one validity."""
    from sgpgrid.planning import ompl as so

    ws, v, _ = validities(store, aspect, sampled=False)
    pairs = pairs_for(v, aspect, draw, count)
    warm_pair = pairs_for(v, aspect, 1, 1)[0]
    warm = warm_up(ws, (v,), warm_pair)
    _ompl_first(so, v, planner_name, 999, min(cap, 0.5), *warm_pair)
    records, began = [], time.perf_counter()
    for i, (a, b) in enumerate(pairs):
        ours = attempt(_first, ws, v, None, i, a, b)
        records.append({"ours": ours, "ompl": _ompl_first(so, v, planner_name, i, cap, a, b)})
    return {"warm_up_seconds": warm, "queries_seconds": time.perf_counter() - began,
            "records": records}  # fmt: skip


TASKS = tasks_of(globals())

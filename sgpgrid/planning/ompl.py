"""OMPL adapter: plan on an sgpgrid workspace with any of OMPL's geometric planners.

The library keeps its own exact checks: OMPL samples states and asks the library's
``is_valid(q)`` for each and the library's ``motion_valid(a, b)`` for every motion (a custom
``MotionValidator``; OMPL's discrete segment sampling is never used), and a path's cost is the
library's ``motion_cost(a, b)``.

Written against OMPL 2.0.1's nanobind bindings (``pip install ompl``), whose limits shape it:

* ``solve`` holds the GIL, and PRM/PRM*'s solution thread calls the objective while holding
  the roadmap mutex, so a Python objective deadlocks them. With a library cost they plan under
  OMPL's C++ path-length objective and the adapter re-queries the roadmap with the library
  cost (``_ompl_glue.roadmap_query``), which is PRM/PRM*'s answer under that cost. Other
  planners take the cost as a Python ``OptimizationObjective``.
* Only some planners are bound (no LazyPRM/LazyPRMstar, EST, SBL, AIT*, ...):
  :func:`available_planners` lists them.

Each :func:`solve` reseeds OMPL and builds a fresh planner, so its result depends only on the
setup, the query and, for planners that stop on time rather than on a solution, the clock.
OMPL's log level is set to warnings at import; :func:`set_log_level` changes it.
"""

from __future__ import annotations

import math
import time
from importlib import metadata

import numpy as np

try:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou
except ImportError as error:  # the bindings are the optional extra `ompl`
    raise ImportError(
        "the OMPL adapter needs OMPL's Python bindings: pip install sgpgrid[ompl]"
    ) from error

from sgpgrid.planning._ompl_glue import (
    CallbackGuard,
    CallbackMotionValidator,
    CostObjective,
    OmplSetup,
    make_segment_cost,
    make_validity_fn,
    path_cost,
    roadmap_query,
)

FIRST_SOLUTION = math.inf
"""A ``cost_threshold`` every solution meets: the planner stops at its first solution."""

ROADMAP_PLANNERS = frozenset({"PRM", "PRMstar"})
"""Planners whose solution thread must not call Python (see the module docstring)."""

NON_OPTIMIZING = frozenset({"RRT", "RRTConnect", "KPIECE1", "BKPIECE1", "LBKPIECE1"})
"""Planners that stop at their first solution whatever the threshold."""

_LOG_LEVELS = {
    "debug": ou.LOG_DEBUG,
    "info": ou.LOG_INFO,
    "warn": ou.LOG_WARN,
    "error": ou.LOG_ERROR,
    "none": ou.LOG_NONE,
}


def set_log_level(level: str = "warn") -> None:
    """Set OMPL's (process-wide) log level: debug, info, warn, error or none."""
    ou.setLogLevel(_LOG_LEVELS[level])


set_log_level("warn")


def available_planners() -> list[str]:
    """Return the names of the geometric planners these OMPL bindings expose."""
    return sorted(name for name in dir(og) if _is_planner(getattr(og, name)))


def _is_planner(obj) -> bool:
    return isinstance(obj, type) and issubclass(obj, ob.Planner)


def make_setup(
    lower,
    upper,
    is_valid,
    motion_valid,
    motion_cost=None,
    state_cost=None,
    *,
    planner="PRMstar",
    seed=0,
    cost_threshold=None,
) -> OmplSetup:
    """Build an OMPL problem over the box ``[lower, upper]`` with the library's checks.

    Parameters
    ----------
    lower, upper : array_like of shape (d,)
        The bounds of the configuration space (d = 6 for the parallel robot).
    is_valid : callable
        ``is_valid(q: ndarray (d,)) -> bool``.
    motion_valid : callable
        ``motion_valid(a, b) -> bool`` for the straight motion between two valid states; it is
        OMPL's only motion check.
    motion_cost : callable, optional
        ``motion_cost(a, b) -> float``, the cost of a straight motion (symmetric for PRM).
    state_cost : callable, optional
        ``state_cost(q) -> float``; without `motion_cost` a segment costs its trapezoid
        integral. Without either cost, paths are compared by length.
    planner : str
        A class of ``ompl.geometric`` (see :func:`available_planners`).
    seed : int
        Non-negative; OMPL is seeded with ``seed + 1`` (it refuses 0).
    cost_threshold : float, optional
        Stop once a solution costs at most this; :data:`FIRST_SOLUTION` (``inf``) stops at the
        first solution; None optimises until the time limit.

    Returns
    -------
    OmplSetup

    Raises
    ------
    ValueError
        If the bounds are malformed or the planner is not bound in the installed OMPL.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.ndim != 1 or lower.shape != upper.shape or not np.all(lower < upper):
        raise ValueError(
            f"bounds must be two equal-length vectors with lower < upper, got {lower} and {upper}"
        )
    planner_class = _planner_class(planner)
    guard = CallbackGuard()
    si, keep = _space_information(lower, upper, is_valid, motion_valid, guard)
    dim = lower.size
    segment_cost = make_segment_cost(motion_cost, state_cost)
    requery = planner in ROADMAP_PLANNERS and segment_cost is not None
    if segment_cost is None or requery:
        objective = ob.PathLengthOptimizationObjective(si)
    else:
        objective = CostObjective(si, segment_cost, state_cost, dim, guard)
    ss = og.SimpleSetup(si)
    ss.setOptimizationObjective(objective)
    return OmplSetup(
        si,
        ss,
        objective,
        planner,
        planner_class(si),
        dim,
        int(seed),
        cost_threshold,
        segment_cost,
        requery,
        guard,
        keep=keep,
    )


def _space_information(lower, upper, is_valid, motion_valid, guard):
    """Return the box's ``SpaceInformation`` with the library's checks, and what to keep."""
    dim = lower.size
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for axis in range(dim):
        bounds.setLow(axis, float(lower[axis]))
        bounds.setHigh(axis, float(upper[axis]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    validity = make_validity_fn(is_valid, dim, guard)
    si.setStateValidityChecker(validity)
    validator = CallbackMotionValidator(si, motion_valid, dim, guard)
    si.setMotionValidator(validator)
    si.setup()  # draws random numbers once (random projection): do it before any reseeding
    return si, (space, bounds, validity, validator)


def _planner_class(name: str):
    cls = getattr(og, name, None)
    if not _is_planner(cls):
        raise ValueError(
            f"OMPL planner {name!r} is not in the installed bindings "
            f"(ompl {metadata.version('ompl')}); available: "
            f"{', '.join(available_planners())}"
        )
    return cls


def solve(setup: OmplSetup, start, goal, time_limit: float) -> dict:
    """Plan from `start` to `goal` within `time_limit` seconds of wall time.

    The planner first runs with every solution accepted, which times the first solution;
    optimising planners then go on with the remaining time until a solution meets
    ``setup.cost_threshold`` (None: until the time limit).

    Returns
    -------
    dict
        ``path`` (ndarray (k, d), empty without a solution; consecutive states are joined by
        motions that passed ``motion_valid``), ``solved`` (exact or approximate), ``exact``,
        ``seconds``, ``first_solution_seconds`` (both from the call; the latter None without
        an exact solution), ``cost``
        (library cost, or length without one), ``length``, ``status`` (OMPL's), ``calls``
        (callback counts).

    Raises
    ------
    ValueError
        If `start` or `goal` has the wrong shape.
    Exception
        Whatever a library callback raised during planning.
    """
    start, goal = (np.asarray(q, dtype=float) for q in (start, goal))
    if start.shape != (setup.dim,) or goal.shape != (setup.dim,):
        raise ValueError(f"start and goal must have shape ({setup.dim},)")
    began = time.perf_counter()
    _reset(setup, start, goal)
    setup.objective.setCostThreshold(ob.Cost(FIRST_SOLUTION))
    status = setup.ss.solve(ob.timedPlannerTerminationCondition(float(time_limit)))
    exact = setup.ss.haveExactSolutionPath()
    first = time.perf_counter() - began if exact else None
    if setup.roadmap_query:
        path, cost, status = _improve_roadmap(setup, began, time_limit, status)
    else:
        path, cost = _solution(setup)
        if exact and _optimizing(setup) and time.perf_counter() - began < time_limit:
            path, cost, status = _optimize(setup, began, time_limit, path, cost, status)
    result = _result(setup, status, path, cost, began, first)
    setup.guard.reraise()
    return result


def _reset(setup: OmplSetup, start: np.ndarray, goal: np.ndarray) -> None:
    """Reseed OMPL, install a fresh planner and the query, and drop old solutions."""
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # reseeding after the first draw logs an error; it still works
    ou.RNG.setSeed(setup.seed % (2**31 - 1) + 1)
    ou.setLogLevel(level)
    setup.guard.reset()
    setup.planner = _planner_class(setup.planner_name)(setup.si)
    setup.ss.setPlanner(setup.planner)
    states = []
    for q in (start, goal):
        state = setup.si.allocState()  # owned by Python (shared_ptr): never freeState it
        state[0 : setup.dim] = [float(x) for x in q]
        states.append(state)
    setup.ss.setStartAndGoalStates(*states)
    setup.ss.getProblemDefinition().clearSolutionPaths()
    setup.ss.setup()


def _optimizing(setup: OmplSetup) -> bool:
    return setup.planner_name not in NON_OPTIMIZING and setup.cost_threshold != FIRST_SOLUTION


def _target(setup: OmplSetup):
    """The threshold of the optimising phase: the user's, or one no cost meets."""
    if setup.cost_threshold is None:
        return ob.Cost(-math.inf)
    return ob.Cost(float(setup.cost_threshold))


def _improve_roadmap(setup: OmplSetup, began: float, time_limit: float, status):
    """Grow a PRM roadmap in chunks and query it with the library cost after each.

    The query runs in Python, so the next chunk is cut short by 1.5 times the last query's
    duration to end near the time limit.
    """
    query = (setup.planner, setup.si, setup.dim, setup.segment_cost, {}, setup.guard)
    tick = time.perf_counter()
    path, cost = roadmap_query(*query)
    last_query = time.perf_counter() - tick
    if path is None or not _optimizing(setup):
        return path, cost, status
    threshold = -math.inf if setup.cost_threshold is None else float(setup.cost_threshold)
    chunk = max(0.05, 0.25 * time_limit)
    setup.objective.setCostThreshold(ob.Cost(-math.inf))  # keep PRM growing for the chunk
    while cost > threshold:
        remaining = time_limit - (time.perf_counter() - began) - 1.5 * last_query
        if remaining <= 0.01:
            break
        status = setup.ss.solve(ob.timedPlannerTerminationCondition(min(chunk, remaining)))
        tick = time.perf_counter()
        path, cost = roadmap_query(*query)
        last_query = time.perf_counter() - tick
    return path, cost, status


def _optimize(setup: OmplSetup, began: float, time_limit: float, path, cost: float, status):
    """Let an optimising planner go on from its first solution until the threshold or time.

    The first solution is dropped from the problem definition first: it met the first phase's
    threshold, so OMPL would rank it above every later, cheaper solution that does not meet
    the second phase's threshold.
    """
    setup.ss.getProblemDefinition().clearSolutionPaths()
    setup.objective.setCostThreshold(_target(setup))
    remaining = time_limit - (time.perf_counter() - began)
    status = setup.ss.solve(ob.timedPlannerTerminationCondition(remaining))
    better, better_cost = _solution(setup)
    if better is not None and better_cost <= cost:
        return better, better_cost, status
    return path, cost, status


def _solution(setup: OmplSetup):
    """Return OMPL's current solution path as an array, and its cost; or None and inf."""
    if not setup.ss.haveSolutionPath():
        return None, math.inf
    states = setup.ss.getSolutionPath().getStates()  # a reference into OMPL: copy it now
    path = np.array([s[0 : setup.dim] for s in states], dtype=float)
    return path, path_cost(path, setup.segment_cost, setup.guard)


def _result(setup: OmplSetup, status, path, cost: float, began: float, first) -> dict:
    """Collect the outcome of a solve into plain Python and numpy values."""
    if path is None:
        path, cost = _solution(setup)
    exact = first is not None or setup.ss.haveExactSolutionPath()
    solved = path is not None
    if path is None:
        path = np.empty((0, setup.dim))
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) else 0.0
    return {
        "path": path,
        "solved": solved,
        "exact": bool(exact),
        "seconds": time.perf_counter() - began,
        "first_solution_seconds": first,
        "cost": float(cost),
        "length": length,
        "status": status.asString(),
        "calls": dict(setup.guard.counts),
    }


def setup_for(
    validity, *, planner: str = "PRMstar", seed: int = 0, cost: bool = True, cost_threshold=None
) -> OmplSetup:
    """An OMPL problem over a component, with sgpgrid's validity, motion validator and cost.

    Parameters
    ----------
    validity : sgpgrid.planning.Validity
        The component's checker; its ``is_valid``, ``motion_valid`` and ``cost`` become
        OMPL's state validity checker, motion validator and objective.
    planner : str
        A planner of ``ompl.geometric`` (see :func:`available_planners`).
    seed : int
        OMPL's seed.
    cost : bool
        Optimise sgpgrid's edge cost (True) or OMPL's path length (False).
    cost_threshold : float, optional
        As for :func:`make_setup` (:data:`FIRST_SOLUTION` stops at the first solution).

    Returns
    -------
    OmplSetup
        Pass it to :func:`solve` with a start, a goal and a time limit.
    """
    return make_setup(
        validity.lower - validity.component.spacing / 2,
        validity.upper + validity.component.spacing / 2,
        validity.is_valid,
        validity.motion_valid,
        validity.cost if cost else None,
        planner=planner,
        seed=seed,
        cost_threshold=cost_threshold,
    )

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

:func:`solve` takes the budget sgpgrid's planner takes (``time_limit``, ``max_samples``) and
returns the same :class:`~sgpgrid.planning.Plan`, with what OMPL cannot give filled as its
docstring says. Each call reseeds OMPL and builds a fresh planner, so its result depends only
on the setup, the query and, for planners that stop on time rather than on a solution, the
clock.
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

from sgpgrid.errors import InputError, NoPathFoundError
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
from sgpgrid.planning._ompl_result import plan_of
from sgpgrid.planning.objective import (
    DEFAULT_CLEARANCE_WEIGHT,
    DEFAULT_MARGIN_WEIGHT,
    DEFAULT_OBJECTIVE,
    as_objective,
)
from sgpgrid.planning.result import Plan
from sgpgrid.planning.search import check_budget
from sgpgrid.planning.space import PlanningSpace

FIRST_SOLUTION = math.inf
"""A ``cost_threshold`` every solution meets: the planner stops at its first solution."""

ROADMAP_PLANNERS = frozenset({"PRM", "PRMstar"})
"""Planners whose solution thread must not call Python (see the module docstring)."""

NON_OPTIMIZING = frozenset({"RRT", "RRTConnect", "KPIECE1", "BKPIECE1", "LBKPIECE1"})
"""Planners that stop at their first solution whatever the threshold."""

SLICE_SECONDS = 0.01
"""With ``max_samples``, OMPL plans in slices of at most this long, and the adapter counts
the checks between them (OMPL's Python bindings offer no sample-count termination condition,
and a Python one would deadlock PRM: its solution thread would need the GIL)."""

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
    InputError
        If the bounds are malformed or the planner is not bound in the installed OMPL.
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.ndim != 1 or lower.shape != upper.shape or not np.all(lower < upper):
        raise InputError(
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
        objective_name="length" if segment_cost is None else "custom",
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
        raise InputError(
            f"OMPL planner {name!r} is not in the installed bindings "
            f"(ompl {metadata.version('ompl')}); available: "
            f"{', '.join(available_planners())}"
        )
    return cls


def solve(setup: OmplSetup, start, goal, *, time_limit: float = 1.0, max_samples=None) -> Plan:
    """Plan from ``start`` to ``goal`` with OMPL; the result is sgpgrid's :class:`Plan`.

    The planner first runs with every solution accepted, which times the first solution;
    optimising planners then go on with the remaining time until a solution meets
    ``setup.cost_threshold`` (None: until the time limit).

    Parameters
    ----------
    setup : OmplSetup
        From :func:`setup_for` (or :func:`make_setup`).
    start, goal : array_like, shape (d,)
    time_limit : float
        Seconds of wall time for the whole call. Unlike sgpgrid's planner, OMPL's planners
        give no first path outside their time: without an exact solution by then, the call
        fails.
    max_samples : int, optional
        Stop once OMPL has asked for this many checks (of states and motions: OMPL reports
        no sample count, and its tree planners check motions, not states); OMPL then plans
        in slices of :data:`SLICE_SECONDS`, so the count may exceed it by one slice's
        checks.

    Returns
    -------
    Plan
        Filled as sgpgrid's planner fills it, except: ``path`` and ``waypoints`` are OMPL's
        solution states (consecutive states joined by motions that passed
        ``motion_valid``), not smoothed (``smoothed`` is False); ``samples`` counts the
        checks OMPL asked for, of states and of motions (OMPL reports no sample count), and
        ``first_path_samples`` and ``best_samples`` the count at the end of the phase that
        found the first and the kept path (``history`` holds those two); ``planner`` is
        ``"ompl:<name>"``. Of a :func:`make_setup` setup without sgpgrid's validity,
        ``legs``, ``det_b`` and ``clearance`` are NaN, ``component`` and ``aspect`` 0, and
        ``length`` is in the state space's own coordinates, and ``certified`` is False.
        With sgpgrid's validity, ``certified``, ``margin`` and ``margins`` are filled as
        sgpgrid's planner fills them (each step of OMPL's path certified again for its
        margin bound). OMPL's status and the callback counts stay in ``setup.status`` and
        ``setup.guard.counts``.

    Raises
    ------
    NoPathFoundError
        If OMPL found no exact solution within the budget (the message gives its status).
    InputError
        If ``start`` or ``goal`` has the wrong shape, or the budget is invalid.
    Exception
        Whatever a library callback raised during planning.
    """
    time_limit, max_samples = check_budget(time_limit, max_samples)
    start, goal = (np.asarray(q, dtype=float) for q in (start, goal))
    if start.shape != (setup.dim,) or goal.shape != (setup.dim,):
        raise InputError(f"start and goal must have shape ({setup.dim},)")
    budget = _Budget(setup, time_limit, max_samples)
    _reset(setup, start, goal)
    setup.objective.setCostThreshold(ob.Cost(FIRST_SOLUTION))
    status = _solve_until(setup, budget, setup.ss.haveExactSolutionPath)
    exact = setup.ss.haveExactSolutionPath()
    first = (budget.elapsed(), budget.samples()) if exact else None
    if setup.roadmap_query:
        path, cost, status, first_cost = _improve_roadmap(setup, budget, status)
    else:
        path, cost = _solution(setup)
        first_cost = cost
        if exact and _optimizing(setup) and not budget.spent():
            path, cost, status = _optimize(setup, budget, path, cost, status)
    setup.status = status.asString()
    setup.guard.reraise()
    if path is None or first is None:
        raise NoPathFoundError(
            f"OMPL's {setup.planner_name} found no exact path in {budget.elapsed():.3g} s "
            f"({budget.samples()} checks; status: {setup.status}): raise time_limit"
            + (" or max_samples" if max_samples is not None else "")
        )
    history = [(*first, float(first_cost))]
    if cost < first_cost:
        history.append((budget.elapsed(), budget.samples(), float(cost)))
    return plan_of(setup, path, float(cost), budget, history)


class _Budget:
    """The clock and the states checked since the solve began."""

    def __init__(self, setup: OmplSetup, time_limit: float, max_samples):
        self.began = time.perf_counter()
        self.time_limit, self.max_samples = time_limit, max_samples
        self.guard = setup.guard

    def elapsed(self) -> float:
        return time.perf_counter() - self.began

    def left(self) -> float:
        return self.time_limit - self.elapsed()

    def samples(self) -> int:
        """The checks OMPL asked for: of states and of motions."""
        return int(self.guard.counts["is_valid"] + self.guard.counts["motion_valid"])

    def spent(self) -> bool:
        over = self.max_samples is not None and self.samples() >= self.max_samples
        return over or self.left() <= 0


def _solve_until(setup: OmplSetup, budget: _Budget, done, seconds=None):
    """Run the planner for ``seconds`` (default: the time left), or in slices until
    ``done()`` or the budget is spent when ``max_samples`` is set; OMPL's status."""
    seconds = budget.left() if seconds is None else seconds
    if budget.max_samples is None:
        return setup.ss.solve(ob.timedPlannerTerminationCondition(max(seconds, 0.0)))
    end = budget.elapsed() + seconds
    while True:
        piece = min(SLICE_SECONDS, end - budget.elapsed())
        status = setup.ss.solve(ob.timedPlannerTerminationCondition(max(piece, 0.0)))
        if done() or budget.spent() or budget.elapsed() >= end:
            return status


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


def _improve_roadmap(setup: OmplSetup, budget: _Budget, status):
    """Grow a PRM roadmap in chunks and query it with the library cost after each; return
    the path, its cost, OMPL's status and the first query's cost.

    The query runs in Python, so the next chunk is cut short by 1.5 times the last query's
    duration to end near the time limit.
    """
    query = (setup.planner, setup.si, setup.dim, setup.segment_cost, {}, setup.guard)
    tick = time.perf_counter()
    path, cost = roadmap_query(*query)
    first_cost = cost
    last_query = time.perf_counter() - tick
    if path is None or not _optimizing(setup):
        return path, cost, status, first_cost
    threshold = -math.inf if setup.cost_threshold is None else float(setup.cost_threshold)
    chunk = max(0.05, 0.25 * budget.time_limit)
    setup.objective.setCostThreshold(ob.Cost(-math.inf))  # keep PRM growing for the chunk
    while cost > threshold and not budget.spent():
        remaining = budget.left() - 1.5 * last_query
        if remaining <= 0.01:
            break
        status = _solve_until(setup, budget, lambda: False, min(chunk, remaining))
        tick = time.perf_counter()
        path, cost = roadmap_query(*query)
        last_query = time.perf_counter() - tick
    return path, cost, status, first_cost


def _optimize(setup: OmplSetup, budget: _Budget, path, cost: float, status):
    """Let an optimising planner go on from its first solution until the threshold or the
    budget.

    The first solution is dropped from the problem definition first: it met the first phase's
    threshold, so OMPL would rank it above every later, cheaper solution that does not meet
    the second phase's threshold.
    """
    setup.ss.getProblemDefinition().clearSolutionPaths()
    setup.objective.setCostThreshold(_target(setup))
    target = -math.inf if setup.cost_threshold is None else float(setup.cost_threshold)
    status = _solve_until(setup, budget, lambda: _solution(setup)[1] <= target)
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


def setup_for(
    validity,
    *,
    planner: str = "PRMstar",
    seed: int = 0,
    objective=DEFAULT_OBJECTIVE,
    clearance_weight: float = DEFAULT_CLEARANCE_WEIGHT,
    margin_weight: float = DEFAULT_MARGIN_WEIGHT,
    cost_threshold=None,
) -> OmplSetup:
    """An OMPL problem over a component, with sgpgrid's validity, motion validator and cost.

    Parameters
    ----------
    validity : sgpgrid.planning.Validity
        The component's checker; its ``is_valid`` and ``motion_valid`` (certified, docs/
        model.md 14, unless the validity was made with ``certify=False``) become OMPL's
        state validity checker and motion validator.
    planner : str
        A planner of ``ompl.geometric`` (see :func:`available_planners`).
    seed : int
        OMPL's seed.
    objective : {"margin", "clearance", "length"} or Objective
        The objective OMPL optimises (as for :class:`~sgpgrid.planning.Planner`): each
        motion costs what it costs sgpgrid's planner, so ``Plan.objective_value`` compares.
    clearance_weight, margin_weight : float
        Of the ``"clearance"`` and ``"margin"`` objectives.
    cost_threshold : float, optional
        As for :func:`make_setup` (:data:`FIRST_SOLUTION` stops at the first solution).

    Returns
    -------
    OmplSetup
        Pass it to :func:`solve` with a start, a goal and a budget.
    """
    space = PlanningSpace(validity, as_objective(objective, clearance_weight, margin_weight))
    setup = make_setup(
        validity.lower - validity.component.spacing / 2,
        validity.upper + validity.component.spacing / 2,
        validity.is_valid,
        validity.motion_valid,
        space.cost,
        planner=planner,
        seed=seed,
        cost_threshold=cost_threshold,
    )
    setup.space = space
    setup.objective_name = space.objective.name
    return setup

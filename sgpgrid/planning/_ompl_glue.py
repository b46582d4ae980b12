"""Callback wrappers and the roadmap query behind :mod:`sgpgrid.planning.ompl`.

OMPL 2.x's nanobind bindings call Python from C++ without ever releasing the GIL, and a Python
exception raised inside a plain validity-checker callable aborts the process
(``std::terminate``). Everything the library hands to OMPL is therefore wrapped here: each
callback catches its own exceptions, remembers the first one in a :class:`CallbackGuard` and
returns a safe answer (invalid state, invalid motion, infinite cost); the adapter re-raises it
after ``solve``.
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob

SegmentCost = Callable[[np.ndarray, np.ndarray], float]


class CallbackGuard:
    """Counts the calls of the library callbacks and keeps the first exception they raise.

    Attributes
    ----------
    error : BaseException or None
        The first exception a callback raised since the last :meth:`reraise`.
    counts : dict of str to int
        Calls of ``is_valid``, ``motion_valid`` and ``motion_cost`` made by OMPL.
    """

    def __init__(self) -> None:
        self.error: BaseException | None = None
        self.counts = {"is_valid": 0, "motion_valid": 0, "motion_cost": 0}

    def call(self, name: str, fn: Callable, fallback, *args):
        """Return ``fn(*args)``, or `fallback` once any callback has raised."""
        self.counts[name] += 1
        if self.error is not None:
            return fallback
        try:
            return fn(*args)
        except BaseException as error:  # noqa: BLE001 - must not unwind through C++ frames
            self.error = error
            return fallback

    def reset(self) -> None:
        """Forget the counts and any stored exception."""
        self.error = None
        self.counts = dict.fromkeys(self.counts, 0)

    def reraise(self) -> None:
        """Raise the stored exception, if any, and forget it."""
        error, self.error = self.error, None
        if error is not None:
            raise error


@dataclass(eq=False)
class OmplSetup:
    """Everything one planning problem needs; keep it alive while OMPL uses its parts.

    Attributes
    ----------
    si, ss, objective
        OMPL's ``SpaceInformation``, ``SimpleSetup`` and the objective given to the planner.
    planner_name : str
        Name of the ``ompl.geometric`` planner class.
    planner : ompl.base.Planner
        The planner of the last :func:`~sgpgrid.planning.ompl.solve` (a new one per call).
    dim, seed, cost_threshold
        Dimension, seed and cost threshold given to :func:`~sgpgrid.planning.ompl.make_setup`.
    segment_cost : callable or None
        The library cost ``(a, b) -> float``; None means path length.
    roadmap_query : bool
        True when the library cost is applied by re-querying OMPL's roadmap.
    guard : CallbackGuard
        Call counts and the first exception of the callbacks (of the last solve).
    space : PlanningSpace or None
        sgpgrid's validity and objective (:func:`~sgpgrid.planning.ompl.setup_for`); None for
        a setup of plain callables (:func:`~sgpgrid.planning.ompl.make_setup`).
    objective_name : str
        The objective a :class:`~sgpgrid.planning.Plan` of this setup records.
    status : str
        OMPL's status after the last solve (``""`` before one).
    """

    si: object
    ss: object
    objective: object
    planner_name: str
    planner: object
    dim: int
    seed: int
    cost_threshold: float | None
    segment_cost: object
    roadmap_query: bool
    guard: CallbackGuard
    keep: tuple = field(default=(), repr=False)  # Python objects OMPL only holds by pointer
    space: object = None
    objective_name: str = "length"
    status: str = ""


def to_array(state, dim: int) -> np.ndarray:
    """Copy an OMPL ``RealVectorStateType`` into a new float array of length `dim`."""
    return np.array(state[0:dim], dtype=float)


def make_validity_fn(is_valid: Callable, dim: int, guard: CallbackGuard) -> Callable:
    """Wrap ``is_valid(q)`` as the callable ``SpaceInformation.setStateValidityChecker`` takes."""

    def check(state) -> bool:
        return bool(guard.call("is_valid", is_valid, False, to_array(state, dim)))

    return check


class CallbackMotionValidator(ob.MotionValidator):
    """An OMPL motion validator that asks the library's ``motion_valid(a, b)``.

    Only ``checkMotion(s1, s2)`` can be overridden from Python in OMPL 2.0.1: the binding's
    ``checkMotion(s1, s2, lastValid)`` calls it and leaves ``lastValid`` untouched, so planners
    that extend to the last valid state (the KPIECE family) only keep fully valid motions.
    """

    def __init__(self, si, motion_valid: Callable, dim: int, guard: CallbackGuard) -> None:
        super().__init__(si)
        self._motion_valid = motion_valid
        self._dim = dim
        self._guard = guard

    def checkMotion(self, s1, s2) -> bool:
        """Return whether the straight motion from `s1` to `s2` is valid."""
        a, b = to_array(s1, self._dim), to_array(s2, self._dim)
        return bool(self._guard.call("motion_valid", self._motion_valid, False, a, b))


def make_segment_cost(motion_cost: Callable | None, state_cost: Callable | None):
    """Return the cost of a segment ``(a, b) -> float`` the adapter optimises, or None.

    `motion_cost` wins; with only `state_cost` the segment costs the trapezoid rule
    ``(c(a) + c(b)) / 2 * |b - a|``; with neither, None (OMPL's path length is used).
    """
    if motion_cost is not None:
        return motion_cost
    if state_cost is None:
        return None

    def trapezoid(a: np.ndarray, b: np.ndarray) -> float:
        return 0.5 * (float(state_cost(a)) + float(state_cost(b))) * float(np.linalg.norm(b - a))

    return trapezoid


class CostObjective(ob.OptimizationObjective):
    """An OMPL objective whose motion cost is the library's segment cost.

    Never give it to PRM or PRM*: their solution thread calls the objective while holding the
    roadmap mutex, and with the GIL held by the planning thread the two deadlock.
    """

    def __init__(self, si, segment_cost: SegmentCost, state_cost, dim: int, guard) -> None:
        super().__init__(si)
        self._segment_cost = segment_cost
        self._state_cost = state_cost
        self._dim = dim
        self._guard = guard

    def stateCost(self, s) -> ob.Cost:
        """Return the library's state cost of `s`, or zero without one."""
        if self._state_cost is None:
            return ob.Cost(0.0)
        value = self._guard.call("motion_cost", self._state_cost, math.inf, to_array(s, self._dim))
        return ob.Cost(float(value))

    def motionCost(self, s1, s2) -> ob.Cost:
        """Return the library's cost of the segment from `s1` to `s2`."""
        a, b = to_array(s1, self._dim), to_array(s2, self._dim)
        return ob.Cost(float(self._guard.call("motion_cost", self._segment_cost, math.inf, a, b)))


def path_cost(path: np.ndarray, segment_cost: SegmentCost | None, guard: CallbackGuard) -> float:
    """Return the summed segment cost of a ``(k, d)`` path (its length without a cost)."""
    if len(path) < 2:
        return 0.0
    if segment_cost is None:
        return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
    pairs = itertools.pairwise(path)
    return float(sum(guard.call("motion_cost", segment_cost, math.inf, a, b) for a, b in pairs))


def roadmap_query(planner, si, dim: int, segment_cost: SegmentCost, cache: dict, guard):
    """Return the cheapest start-goal path of an OMPL PRM roadmap under `segment_cost`.

    Dijkstra over the planner's roadmap (``getPlannerData``), evaluating edge costs lazily and
    caching them in `cache` by their end points, so a later query on the grown roadmap reuses
    them. The roadmap is undirected, so `segment_cost` is taken to be symmetric, as OMPL's PRM
    takes it.

    Returns
    -------
    path : ndarray of shape (k, dim) or None
        None when no start is connected to a goal.
    cost : float
        The path's cost, ``inf`` without a path.
    """
    data = ob.PlannerData(si)
    planner.getPlannerData(data)
    if data.numStartVertices() == 0 or data.numGoalVertices() == 0:
        return None, math.inf
    points = np.array([data.getVertex(i).getState()[0:dim] for i in range(data.numVertices())])
    keys = [point.tobytes() for point in points]
    goals = {data.getGoalIndex(i) for i in range(data.numGoalVertices())}
    heap = [(0.0, data.getStartIndex(i)) for i in range(data.numStartVertices())]
    best = {vertex: 0.0 for _, vertex in heap}
    parent: dict[int, int] = {}
    settled: set[int] = set()
    while heap:
        dist, vertex = heapq.heappop(heap)
        if vertex in settled:
            continue
        if vertex in goals:
            return _backtrack(points, parent, vertex), dist
        settled.add(vertex)
        for other in data.getEdges(vertex):
            key = min(keys[vertex], keys[other]), max(keys[vertex], keys[other])
            if key not in cache:
                cost = guard.call(
                    "motion_cost", segment_cost, math.inf, points[vertex], points[other]
                )
                cache[key] = float(cost)
            total = dist + cache[key]
            if math.isfinite(total) and total < best.get(other, math.inf):
                best[other], parent[other] = total, vertex
                heapq.heappush(heap, (total, other))
    return None, math.inf


def _backtrack(points: np.ndarray, parent: dict[int, int], vertex: int) -> np.ndarray:
    """Return the points from a start to `vertex` following `parent` links."""
    chain = [vertex]
    while chain[-1] in parent:
        chain.append(parent[chain[-1]])
    return points[chain[::-1]].copy()

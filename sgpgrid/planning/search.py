"""The anytime search of one query over a planning space and its roadmap (paper Algorithm 1).

Check the direct motion start -> goal; otherwise grow the PRM* roadmap in batches
(doubling), join start and goal to their nearest nodes, and take the cheapest path by
Dijkstra. An empty roadmap is first seeded with the lattice guide's path
(:mod:`sgpgrid.planning.guide`), which gives a first path fastest. After the first path,
sampling goes on until the budget and the cheapest path is kept.

The budget is ``time_limit`` (seconds, counted from the start of the query) and
``max_samples`` (cells drawn). The search stops at the first path found once
``time_limit`` has passed, so ``time_limit=0`` returns the first path; before a first path
only ``max_samples`` (or a roadmap that holds the whole component) ends it. It consumes a
:class:`~sgpgrid.planning.space.PlanningSpace` and a
:class:`~sgpgrid.planning.roadmap.Roadmap` only: it knows nothing of the store.
"""

from __future__ import annotations

import math
import numbers
import time

import numpy as np

from sgpgrid.errors import InputError, NoPathFoundError
from sgpgrid.planning.guide import guide_waypoints

FIRST_BATCH = 32
MAX_BATCH = 4096
MIN_BATCH = 8  # near the deadline batches shrink to fit the time left, down to this
BUDGET_MARGIN = 1.5  # a sample costs more as the roadmap grows (k ~ log n, larger trees)
EXHAUSTED = 50  # samples per component cell after which the roadmap holds the component


def check_budget(time_limit, max_samples) -> tuple[float, int | None]:
    """``(time_limit, max_samples)`` as a float and an int (or None), validated.

    Raises
    ------
    InputError
        If ``time_limit`` is not a finite number >= 0, or ``max_samples`` is not None or an
        integer >= 0.
    """
    if isinstance(time_limit, bool) or not isinstance(time_limit, numbers.Real):
        raise InputError(f"time_limit must be a number of seconds, got {time_limit!r}")
    if not (math.isfinite(time_limit) and time_limit >= 0):
        raise InputError(f"time_limit must be finite and >= 0 seconds, got {time_limit!r}")
    if max_samples is not None:
        if isinstance(max_samples, bool) or not isinstance(max_samples, numbers.Integral):
            raise InputError(f"max_samples must be an integer or None, got {max_samples!r}")
        if max_samples < 0:
            raise InputError(f"max_samples must be >= 0, got {max_samples!r}")
        max_samples = int(max_samples)
    return float(time_limit), max_samples


class Search:
    """The anytime loop of one query: grow, connect, shortest path, keep the best.

    Parameters
    ----------
    space : PlanningSpace
        Validity, motion validator and objective.
    roadmap : Roadmap
        The roadmap to grow (it keeps what this query adds).
    start, goal : (6,) ndarray
        Valid poses of the space's component.
    time_limit, max_samples
        The budget (see the module docstring), validated by :func:`check_budget`.
    scratch : GuideScratch, optional
        The lattice guide's arrays for this component.

    Attributes
    ----------
    history : list of (seconds, samples, objective value)
        Every improvement of the best waypoint path.
    best_cost : float
        The objective's value of the best waypoint path.
    """

    def __init__(self, space, roadmap, start, goal, time_limit, max_samples, scratch=None):
        self.space, self.roadmap = space, roadmap
        self.start, self.goal = start, goal
        self.time_limit, self.max_samples = check_budget(time_limit, max_samples)
        self.scratch = scratch
        self.history: list[tuple[float, int, float]] = []
        self.best_cost, self.best_nodes = math.inf, None
        self.first_seconds = self.first_samples = self.best_samples = None
        self.samples_before = roadmap.samples
        self._per_sample = None  # seconds per sample of the last batch (grow + connect + path)

    @property
    def samples(self) -> int:
        """Cells drawn by this query (the roadmap keeps counting across queries)."""
        return self.roadmap.samples - self.samples_before

    def run(self) -> np.ndarray:
        """Search until the budget; return the best waypoints (start, nodes, goal).

        First paths: the direct motion, else the cell-graph guide, else roadmap batches.

        Raises
        ------
        NoPathFoundError
            If ``max_samples`` ran out (or the roadmap holds the whole component) first.
        """
        self.started = time.perf_counter()
        direct = self.space.cost(self.start, self.goal)  # paper Algorithm 1: Path(N0, N1)
        self._offer(direct, [0, 1] if np.isfinite(direct) else None, n=0)
        self._edges = ({}, {})  # the checked edges from start and from goal, by node
        self._guided = False
        if self.best_nodes is None:
            if len(self.roadmap):
                self._step(0, direct)  # a kept roadmap answers at no sample's cost
            else:
                self._guided = True  # an empty roadmap: the cell graph gives a first path fastest
                self._guide()
        batch = FIRST_BATCH
        while not self._done() and not self._exhausted():
            batch = self._fit_budget(batch)
            if batch < 0:
                break  # the next batch would overrun the budget
            self._step(batch, direct)
            batch = min(2 * batch, MAX_BATCH) if batch else FIRST_BATCH
        self.seconds = time.perf_counter() - self.started
        if self.best_nodes is None:
            raise NoPathFoundError(
                f"no path found after {self.samples} samples in {self.seconds:.3g} s "
                f"(max_samples {self.max_samples}); the component has "
                f"{len(self.space.component)} cells: raise max_samples or refine the grid"
            )
        return self.best_nodes

    def _step(self, batch: int, direct: float) -> None:
        """Grow the roadmap by ``batch`` samples, join start and goal, offer its shortest path;
        the lattice guide's path too if the roadmap has not given a first path yet."""
        began, drawn = time.perf_counter(), self.samples
        if batch:
            self.roadmap.grow(batch)
        start_edges, goal_edges = self._edges
        self.roadmap.query_edges(self.start, start_edges)
        self.roadmap.query_edges(self.goal, goal_edges)
        cost, nodes = self.roadmap.shortest(start_edges, goal_edges, direct)
        self._offer(cost, nodes, n=len(self.roadmap))
        if self.samples > drawn:
            self._per_sample = (time.perf_counter() - began) / (self.samples - drawn)
        if self.best_nodes is None and not self._guided:
            self._guided = True  # the first batch did not connect: a narrow passage, likely
            self._guide()

    def _guide(self) -> None:
        """Offer the lattice-guided path (:mod:`sgpgrid.planning.guide`); keep its nodes."""
        found = guide_waypoints(self.space, self.start, self.goal, self.scratch)
        if found is None:
            return
        waypoints, positions = found
        # a few edges: one serial check each (a parallel batch call costs a thread launch)
        steps = zip(waypoints[:-1], waypoints[1:], strict=True)
        cost = sum(self.space.cost(a, b) for a, b in steps)
        if np.isfinite(cost):
            self._offer_poses(cost, waypoints)
        self.roadmap.add_cells(positions)

    def _offer(self, cost, nodes, n: int) -> None:
        """Keep ``nodes`` (vertex ids; ``n`` and ``n + 1`` are start and goal) if cheaper."""
        if nodes is None or cost >= self.best_cost * (1 - 1e-12):
            return
        elapsed = time.perf_counter() - self.started
        # as poses now: the vertex ids of start and goal move when the roadmap grows
        ends = {n: self.start, n + 1: self.goal}
        poses = np.array([ends[j] if j in ends else self.roadmap.nodes[j] for j in nodes])
        self._record(cost, poses, elapsed)

    def _offer_poses(self, cost, poses) -> None:
        if cost < self.best_cost * (1 - 1e-12):
            self._record(cost, poses, time.perf_counter() - self.started)

    def _record(self, cost, poses, elapsed) -> None:
        if self.best_nodes is None:
            self.first_seconds, self.first_samples = elapsed, self.samples
        self.best_cost, self.best_nodes, self.best_samples = cost, poses, self.samples
        self.history.append((elapsed, self.samples, cost))

    def _fit_budget(self, batch: int) -> int:
        """``batch``, cut to the samples left and, once a path exists, to what the time left
        allows at the last batch's seconds per sample; -1 if not even a small batch fits."""
        if self.max_samples is not None:
            batch = min(batch, self.max_samples - self.samples)
        if batch == 0 or self._per_sample is None or self.best_nodes is None:
            return batch
        left = self.time_limit - (time.perf_counter() - self.started)
        fits = int(left / (BUDGET_MARGIN * self._per_sample))
        if fits < min(batch, MIN_BATCH):
            return -1
        return min(batch, fits)

    def _done(self) -> bool:
        if self.max_samples is not None and self.samples >= self.max_samples:
            return True
        if self.best_nodes is None:
            return False  # no time limit on the first path: only max_samples ends it
        return time.perf_counter() - self.started >= self.time_limit

    def _exhausted(self) -> bool:
        # every cell has been drawn many times over: the roadmap holds the whole component
        return self.roadmap.samples >= EXHAUSTED * len(self.space.component) + MAX_BATCH

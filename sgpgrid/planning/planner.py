"""``plan``: an anytime, singularity-free path between two poses of one component.

The query (paper section 4, Algorithm 1): check the direct motion start -> goal; otherwise
grow a PRM* roadmap in the start's component in batches (doubling), joining start and goal to
their nearest nodes, and take the cheapest path by Dijkstra. The first path is returned at
once with ``time_limit=0``; otherwise sampling continues until the budget and the best path
is kept. The path is then smoothed and densely re-checked (:mod:`sgpgrid.planning.smoothing`).

Roadmaps are kept per component (and seed and cost settings) in this process, so the next
query in the same component starts from the roadmap the last one left.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict

import numpy as np

from sgpgrid.errors import NoPathFoundError
from sgpgrid.planning._kernels.cellset import find_cell
from sgpgrid.planning.checks import checked_pose, component_of, same_component
from sgpgrid.planning.component import require_planning_stages
from sgpgrid.planning.guide import guide_waypoints
from sgpgrid.planning.result import Plan
from sgpgrid.planning.roadmap import Roadmap
from sgpgrid.planning.smoothing import smooth
from sgpgrid.planning.validity import DEFAULT_CLEARANCE_WEIGHT, Validity
from sgpgrid.store import Execution, writer_lock
from sgpgrid.store.codecs import RECORD_CONFIG, record_codec
from sgpgrid.workspace import Workspace

FIRST_BATCH = 32
MAX_BATCH = 4096
MIN_BATCH = 8  # near the deadline batches shrink to fit the time left, down to this
BUDGET_MARGIN = 1.5  # a sample costs more as the roadmap grows (k ~ log n, larger trees)
_ROADMAPS: OrderedDict = OrderedDict()  # (store, hash, component, seed, weight) -> Roadmap
_VALIDITY: OrderedDict = OrderedDict()  # (store, hash, component, weight) -> Validity
_CACHE_SIZE = 4
ROADMAP_GROUP = "roadmap"


def plan(
    workspace: Workspace,
    start,
    goal,
    *,
    seed: int = 0,
    time_limit: float = 1.0,
    iterations: int | None = None,
    cost: bool = True,
    clearance_weight: float = DEFAULT_CLEARANCE_WEIGHT,
    timeout: float = 60.0,
    reuse: bool = True,
    save_roadmap: bool = False,
    workers: int | None = None,
) -> Plan:
    """Plan a smooth singularity-free path from ``start`` to ``goal``.

    Parameters
    ----------
    workspace : Workspace
        A workspace with complete ``evaluate``, ``label`` and ``clearance`` stages.
    start, goal : array_like, 6 values
        Poses (x, y, z, alpha, beta, gamma; radians) inside the grid, anywhere in their cells.
    seed : int
        Seed of the roadmap sampler: the same seed gives the same path.
    time_limit : float
        Seconds to improve the path after the first one is found; 0 returns the first path.
    iterations : int, optional
        Stop after this many samples (with or without ``time_limit``).
    cost : bool
        Penalise low clearance (True) or minimise length alone (False; paths then hug
        singularities, paper Fig. 9).
    clearance_weight : float
        ``w`` of the edge cost ``integral (1 + w / clearance) ds`` when ``cost`` is True.
    timeout : float
        Seconds after which the search for a first path gives up.
    reuse : bool
        Start from the roadmap an earlier query in this component left (same seed and cost);
        the component's cells are read from the store once either way. A roadmap saved in
        the store (``save_roadmap``) is taken up too, by any process.
    save_roadmap : bool
        Keep the roadmap in the store (``roadmap/``) after the query, for later processes.
    workers : int, optional
        Threads for reading the component from the store.

    Returns
    -------
    Plan

    Raises
    ------
    InvalidPoseError
        Start or goal outside the grid, outside the leg limits, or singular.
    DisconnectedError
        Start and goal in different aspects or different components.
    StageMissingError
        The store lacks a stage planning needs (the message names the command).
    NoPathFoundError
        No path was found within ``timeout`` or ``iterations``.
    """
    require_planning_stages(workspace)
    start = checked_pose(workspace, start, "start")
    goal = checked_pose(workspace, goal, "goal")
    component = _kept_component_of(workspace, start) or component_of(workspace, start, "start")
    goal_component = _kept_component_of(workspace, goal) or component_of(workspace, goal, "goal")
    same_component(workspace, component, goal_component)
    result = plan_in_component(
        workspace,
        component,
        start,
        goal,
        seed=seed,
        time_limit=time_limit,
        iterations=iterations,
        cost=cost,
        clearance_weight=clearance_weight,
        timeout=timeout,
        reuse=reuse,
        workers=workers,
    )
    if save_roadmap:
        save_roadmap_to_store(workspace, component, seed, float(clearance_weight) if cost else 0.0)
    return result


def plan_in_component(
    workspace,
    component,
    start,
    goal,
    *,
    seed=0,
    time_limit=1.0,
    iterations=None,
    cost=True,
    clearance_weight=DEFAULT_CLEARANCE_WEIGHT,
    timeout=60.0,
    reuse=True,
    workers=None,
    last=None,
) -> Plan:
    """:func:`plan` for checked poses in ``component``; ``last`` is appended after ``goal``.

    ``last`` (a pose joined to ``goal`` by a valid straight motion) serves the assembly-mode
    change: the roadmap plans to the target's nearest node, then a line reaches the target
    (paper Eq. 27).
    """
    weight = float(clearance_weight) if cost else 0.0
    validity, roadmap = _roadmap(workspace, component, seed, weight, reuse, workers)
    search = _Search(validity, roadmap, start, goal, time_limit, iterations, timeout)
    waypoints = search.run()
    if last is not None:
        search.best_cost += validity.cost(goal, last)
        waypoints = np.vstack([waypoints, np.asarray(last, np.float64)[None]])
    path, smoothed = smooth(waypoints, validity)
    return _result(validity, search, waypoints, path, smoothed)


def component_validity(
    workspace, component, *, cost=True, clearance_weight=DEFAULT_CLEARANCE_WEIGHT, workers=None
) -> Validity:
    """The :class:`Validity` of ``component`` (read from the store once, then kept)."""
    weight = float(clearance_weight) if cost else 0.0
    key = (workspace.location, workspace.hash, component, weight)
    if key not in _VALIDITY:
        _VALIDITY[key] = Validity(
            workspace, component, clearance_weight=weight, execution=Execution(workers, False)
        )
    _VALIDITY.move_to_end(key)
    while len(_VALIDITY) > _CACHE_SIZE:
        _VALIDITY.popitem(last=False)
    return _VALIDITY[key]


def _kept_component_of(workspace, pose) -> int | None:
    """The id of a kept component holding ``pose``'s cell in the pose's aspect, else None.

    Saves reading (and decoding) a labels chunk per query (30 ms on the 21^6 grid) when
    the query lies in a component an earlier query read.
    """
    aspect = int(workspace.mechanism.state(pose))
    flat = int(np.ravel_multi_index(workspace.grid.nearest_node(pose), workspace.grid.shape))
    for (location, definition, component, _), validity in reversed(_VALIDITY.items()):
        if (location, definition) == (workspace.location, workspace.hash):
            cells = validity.component.cells
            if validity.aspect == aspect and find_cell(cells, np.int64(flat)) >= 0:
                return component
    return None


def _roadmap(workspace, component, seed, weight, reuse, workers):
    """The kept roadmap of (component, seed, cost), or a new one if ``reuse`` is False."""
    validity = component_validity(workspace, component, clearance_weight=weight, workers=workers)
    key = (workspace.location, workspace.hash, component, int(seed), weight)
    if reuse and key in _ROADMAPS:
        _ROADMAPS.move_to_end(key)
        return validity, _ROADMAPS[key]
    stored = (
        load_roadmap_from_store(workspace, validity, component, seed, weight) if reuse else None
    )
    _ROADMAPS[key] = stored or Roadmap(validity, seed=seed)
    while len(_ROADMAPS) > _CACHE_SIZE:
        _ROADMAPS.popitem(last=False)
    return validity, _ROADMAPS[key]


def _roadmap_key(component, seed, weight) -> str:
    return f"{ROADMAP_GROUP}/component{component}_seed{int(seed)}_weight{weight:g}"


def save_roadmap_to_store(workspace, component, seed, weight) -> None:
    """Write the kept roadmap of (component, seed, weight) under ``roadmap/`` in the store."""
    key = (workspace.location, workspace.hash, component, int(seed), float(weight))
    arrays, scalars = _ROADMAPS[key].state()
    with writer_lock(workspace.store):
        group = workspace.group.require_group(_roadmap_key(component, seed, weight))
        group.attrs["roadmap"] = {}  # incomplete until the arrays are in
        for field, values in arrays.items():
            group.create_array(
                field,
                data=values,
                compressors=record_codec(),
                config=RECORD_CONFIG,
                overwrite=True,
            )
        group.attrs["roadmap"] = scalars | {"hash": workspace.hash}  # last: marks it whole


def load_roadmap_from_store(workspace, validity, component, seed, weight):
    """The roadmap saved under ``roadmap/`` for (component, seed, weight), or None."""
    name = _roadmap_key(component, seed, weight)
    if name not in workspace.group:
        return None
    group = workspace.group[name]
    scalars = dict(group.attrs).get("roadmap")
    if not scalars or scalars.get("hash") != workspace.hash:
        return None  # never finished writing, or another definition's
    fields = ("positions", "tried", "first", "second", "costs")
    return Roadmap.restore(validity, {f: group[f][...] for f in fields}, scalars)


def clear_roadmaps() -> None:
    """Forget every roadmap (and component) kept for later queries."""
    _ROADMAPS.clear()
    _VALIDITY.clear()


class _Search:
    """The anytime loop of one query: grow, connect, shortest path, keep the best."""

    def __init__(self, validity, roadmap, start, goal, time_limit, iterations, timeout):
        self.validity, self.roadmap = validity, roadmap
        self.start, self.goal = start, goal
        self.time_limit, self.iterations, self.timeout = float(time_limit), iterations, timeout
        self.history: list[tuple[float, int, float]] = []
        self.best_cost, self.best_nodes = math.inf, None
        self.first_seconds = self.first_iteration = self.best_iteration = None
        self.samples_before = roadmap.samples
        self._per_sample = None  # seconds per sample of the last batch (grow + connect + path)

    @property
    def samples(self) -> int:
        return self.roadmap.samples - self.samples_before

    def run(self) -> np.ndarray:
        """Search until the budget; return the best waypoints (start, nodes, goal).

        First paths: the direct motion, else the cell-graph guide, else roadmap batches.
        """
        self.started = time.perf_counter()
        direct = self.validity.cost(self.start, self.goal)  # paper Algorithm 1: Path(N0, N1)
        self._offer(direct, [0, 1] if np.isfinite(direct) else None, n=0)
        start_edges, goal_edges = {}, {}
        guided = False
        if self.best_nodes is None and not len(self.roadmap):
            guided = True  # an empty roadmap: the cell graph gives a first path fastest
            self._guide()
        batch = 0 if len(self.roadmap) else FIRST_BATCH
        while not self._done() and not self._exhausted():
            began, drawn = time.perf_counter(), self.samples
            batch = self._fit_budget(batch)
            if batch < 0:
                break  # the next batch would overrun the budget
            if batch:
                self.roadmap.grow(batch)
            self.roadmap.query_edges(self.start, start_edges)
            self.roadmap.query_edges(self.goal, goal_edges)
            cost, nodes = self.roadmap.shortest(start_edges, goal_edges, direct)
            self._offer(cost, nodes, n=len(self.roadmap))
            if self.samples > drawn:
                self._per_sample = (time.perf_counter() - began) / (self.samples - drawn)
            if self.best_nodes is None and not guided:
                guided = True  # the first batch did not connect: a narrow passage, likely
                self._guide()
            batch = min(2 * batch, MAX_BATCH) if batch else FIRST_BATCH
        self.seconds = time.perf_counter() - self.started
        if self.best_nodes is None:
            raise NoPathFoundError(
                f"no path found after {self.samples} samples in {self.seconds:.3g} s "
                f"(timeout {self.timeout} s, iterations {self.iterations}); the component has "
                f"{len(self.validity.component)} cells: raise the budget or refine the grid"
            )
        return self.best_nodes

    def _guide(self) -> None:
        """Offer the lattice-guided path (:mod:`sgpgrid.planning.guide`); keep its nodes."""
        found = guide_waypoints(self.validity, self.start, self.goal)
        if found is None:
            return
        waypoints, positions = found
        # a few edges: one serial check each (a parallel batch call costs a thread launch)
        steps = zip(waypoints[:-1], waypoints[1:], strict=True)
        cost = sum(self.validity.cost(a, b) for a, b in steps)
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
            self.first_seconds, self.first_iteration = elapsed, self.samples
        self.best_cost, self.best_nodes, self.best_iteration = cost, poses, self.samples
        self.history.append((elapsed, self.samples, cost))

    def _fit_budget(self, batch: int) -> int:
        """``batch``, cut to the iterations left and to what the time left allows at the last
        batch's seconds per sample; -1 if not even a small batch fits in the time left."""
        if self.iterations is not None:
            batch = min(batch, self.iterations - self.samples)
        if batch == 0 or self._per_sample is None:
            return batch
        limit = self.timeout if self.best_nodes is None else self.time_limit
        left = limit - (time.perf_counter() - self.started)
        fits = int(left / (BUDGET_MARGIN * self._per_sample))
        if fits < min(batch, MIN_BATCH):
            return -1
        return min(batch, fits)

    def _done(self) -> bool:
        elapsed = time.perf_counter() - self.started
        if self.iterations is not None and self.samples >= self.iterations:
            return True
        if self.best_nodes is None:
            return elapsed >= self.timeout
        return elapsed >= self.time_limit

    def _exhausted(self) -> bool:
        # every cell has been drawn many times over: the roadmap holds the whole component
        return self.roadmap.samples >= 50 * len(self.validity.component) + MAX_BATCH


def _result(validity, search, waypoints, path, smoothed) -> Plan:
    mech = validity.mechanism
    length = float(np.sum(np.linalg.norm(np.diff(validity.to_index(path), axis=0), axis=1)))
    return Plan(
        path=path,
        legs=mech.ik(path),
        det_b=mech.det_b(path),
        clearance=validity.clearance(path),
        waypoints=waypoints,
        length=length,
        cost=float(search.best_cost),
        first_path_seconds=float(search.first_seconds),
        seconds=float(search.seconds),
        iterations=int(search.samples),
        first_path_iteration=int(search.first_iteration),
        best_iteration=int(search.best_iteration),
        smoothed=bool(smoothed),
        component=int(validity.component.id),
        aspect=int(validity.aspect),
        history=list(search.history),
    )

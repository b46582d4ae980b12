"""State validity and motion validity in one component, as plain callables.

The planner and other planners (OMPL through :mod:`sgpgrid.planning.ompl`) use the same
object: :class:`Validity` is built from a workspace once (it reads the component's cells and
clearance from the store) and then answers from memory through jitted kernels. It knows no
objective: a motion's cost is the integral of per-cell weights the caller passes
(:mod:`sgpgrid.planning.objective` makes them), computed in the same pass as the check.

Every motion it accepts is certified (docs/model.md section 14): the grid guides (the cell
walk must stay in the component), the certificate decides
(:mod:`sgpgrid.planning._kernels.motion`).
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from sgpgrid._jit import num_threads
from sgpgrid.errors import InputError, InvalidPoseError
from sgpgrid.model._kernels import certify as _certify
from sgpgrid.model.certify import DEFAULT_MAX_BOXES, motion_arrays
from sgpgrid.planning._kernels import motion as _k
from sgpgrid.planning.checks import as_workspace
from sgpgrid.planning.component import ComponentCells, load_component

DEFAULT_SAMPLES_PER_CELL = 10
MARGIN_BATCH = 1 << 16  # cell nodes per margin call: bounds the poses in memory
SERIAL_BELOW = 64  # batches of fewer rows run in the calling thread (a hand-off costs more)
BLOCKS_PER_THREAD = 4  # the rows of a batch in blocks: balances motions of unequal cost
MIN_BLOCK = 16


class Validity:
    """Validity checker and motion validator of one component of a workspace.

    A pose is valid when it lies in one of the component's cells and the certified check
    proves, at the pose, every leg strictly inside its limits, det K of the component's sign
    and a margin of at least ``min_margin``. A straight motion is valid when its cell walk
    stays in the component and the certified motion check proves the same for every point of
    it (docs/model.md sections 9 and 14); a motion the check cannot decide is invalid.

    Parameters
    ----------
    workspace : Workspace or store location
        A workspace whose ``evaluate``, ``label`` and ``clearance`` stages are complete.
    component : int
        The component id (see :attr:`~sgpgrid.workspace.workspace.Workspace.components`;
        1 is the largest).
    min_margin : float
        Accept only poses and motions whose margin (``1 / ||K_n^-1||``, docs/model.md 14.1)
        is proven at least this: a band kept clear around every singularity (0: regular
        suffices).
    certify : bool
        False replaces the certificate by the sampled check (the state rule at
        ``ceil(samples_per_cell * L) + 1`` poses of a motion ``L`` cells long): faster, but
        a sliver of the other aspect between samples goes unseen, and plans made with it
        say ``certified = False``. It takes no ``min_margin``.
    samples_per_cell : float
        Poses per cell width of the sampled check, and of the planner's returned paths (at
        least 10).
    workers, progress, client
        Threads, a progress bar, or a Dask client for reading the component from the store.

    Raises
    ------
    StageMissingError
        If a stage planning needs is missing (the message names the command).
    InputError
        If the component does not exist, ``samples_per_cell`` is below 10, ``min_margin`` is
        not finite and >= 0, or ``min_margin`` is given with ``certify=False``.

    Examples
    --------
    >>> import tempfile, sgpgrid
    >>> from sgpgrid import paper
    >>> grid = sgpgrid.Grid(*zip(*paper.PATH_BOUNDS), 7)
    >>> ws = sgpgrid.build_workspace(
    ...     sgpgrid.Mechanism.paper(), grid, tempfile.mkdtemp() + "/ws.zarr",
    ...     stages=("label", "clearance"), progress=False)
    >>> validity = sgpgrid.Validity(ws, ws.largest_component(1), progress=False)
    >>> validity.aspect, validity.certified
    (1, True)
    >>> a, b = validity.cell_poses([0, 1])  # the nodes of two cells of the component
    >>> bool(validity.is_valid(a)), bool(validity.is_valid([0.0] * 6))
    (True, False)
    >>> bool(validity.motion_valid(a, a)), float(validity.clearance(a)) >= 1
    (True, True)
    >>> bool(0 < validity.motion_margin(a, b) <= validity.margin_batch([a, b]).min())
    True
    """

    def __init__(
        self,
        workspace,
        component: int,
        *,
        min_margin: float = 0.0,
        certify: bool = True,
        samples_per_cell: float = DEFAULT_SAMPLES_PER_CELL,
        workers: int | None = None,
        progress: bool = True,
        client=None,
    ):
        workspace = as_workspace(workspace)
        if workspace.grid.ndim != 6:
            raise InvalidPoseError("planning needs a 6-axis grid (x, y, z and three angles)")
        if isinstance(samples_per_cell, bool) or not samples_per_cell >= DEFAULT_SAMPLES_PER_CELL:
            raise InputError(f"samples_per_cell must be at least 10, got {samples_per_cell!r}")
        self.min_margin = check_min_margin(min_margin)
        if not isinstance(certify, (bool, np.bool_)):
            raise InputError(f"certify must be True or False, got {certify!r}")
        if not certify and self.min_margin > 0:
            raise InputError("min_margin needs the certified check: give certify=True")
        self.component: ComponentCells = load_component(
            workspace, component, workers=workers, progress=progress, client=client
        )
        self.grid = workspace.grid
        self.mechanism = workspace.mechanism
        self.samples_per_cell = float(samples_per_cell)
        self.certified = bool(certify)
        m = self.mechanism
        c = self.component
        self._geo, self._lim = motion_arrays(m)
        kinematics = (m.base, m.platform, float(m.leg_min), float(m.leg_max))
        self._geometry = (c.lower, c.spacing, c.shape, c.cells)
        self._rule = (
            int(self.aspect), self.certified, self._geo, self._lim, self.min_margin,
            int(DEFAULT_MAX_BOXES), int(_certify.DEFAULT_METHOD), kinematics,
            self.samples_per_cell,
        )  # fmt: skip
        # check_edges wants costs, not margins: the certificate may skip bounds the decision
        # does not need (DECIDE, docs/model.md 14.5); the outcome is the same
        self._edge_rule = self._rule[:6] + (self._rule[6] | _certify.DECIDE,) + self._rule[7:]
        self._local = threading.local()  # one certificate scratch per calling thread
        self._unit_weights = None
        self._cell_margins = None
        self._weights: dict = {}  # objective key -> its cell weights
        self.lower = np.asarray(self.grid.lower)
        self.upper = np.asarray(self.grid.upper)

    @property
    def aspect(self) -> int:
        """The sign of det K throughout the component (+1 or -1)."""
        return self.component.aspect

    @property
    def unit_weights(self) -> np.ndarray:
        """Weight 1 for every cell (float32): with them a motion's cost is its length."""
        if self._unit_weights is None:
            self._unit_weights = np.ones(len(self.component), np.float32)
        return self._unit_weights

    @property
    def cell_margins(self) -> np.ndarray:
        """The margin at the node of each cell of the component (float32; computed once, in
        floats: a guide for objectives, not a proof)."""
        if self._cell_margins is None:
            n = len(self.component)
            out = np.empty(n, np.float32)
            for lo in range(0, n, MARGIN_BATCH):
                hi = min(n, lo + MARGIN_BATCH)
                out[lo:hi] = self.margin_batch(self.cell_poses(np.arange(lo, hi)))
            self._cell_margins = out
        return self._cell_margins

    def cell_weights(self, objective) -> np.ndarray:
        """``objective``'s weight of each cell of the component (float32), computed once per
        objective (by its ``key``) and kept: planners of one validity share them."""
        key = getattr(objective, "key", None)
        if key is None:
            return objective.cell_weights(self)
        if key not in self._weights:
            self._weights[key] = np.ascontiguousarray(objective.cell_weights(self), np.float32)
        return self._weights[key]

    @property
    def motion_rule(self) -> tuple:
        """The rule of the motion check for kernels: ``(aspect, certified, geo, lim,
        min_margin, max_boxes, method, kinematics, samples_per_cell)``
        (:mod:`sgpgrid.planning._kernels.motion`)."""
        return self._rule

    @property
    def edge_rule(self) -> tuple:
        """:attr:`motion_rule` as :meth:`check_edges` uses it: the same decisions, and no
        margin bound beyond the one that decides (the certificate's ``DECIDE``)."""
        return self._edge_rule

    @property
    def geometry(self) -> tuple:
        """``(lower, spacing, shape, cells)``: the grid and the component's cells, for
        kernels."""
        return self._geometry

    def motion_check_arguments(self, weights=None) -> tuple:
        """The arguments after the two poses of the motion check's kernel
        (:func:`~sgpgrid.planning._kernels.motion.edge_check`, without the scratch):
        ``(geometry, weights, rule)``.

        Without ``weights`` the clearance stands in: any finite per-cell values serve a
        check that only asks whether the cost is finite, and it allocates nothing.
        """
        weights = self.component.clearance if weights is None else weights
        return (self._geometry, weights, self._rule)

    def _scratch(self):
        """The calling thread's certificate scratch (made on its first use)."""
        scratch = getattr(self._local, "scratch", None)
        if scratch is None:
            scratch = self._local.scratch = _certify.new_scratch(self._rule[5])
        return scratch

    def _in_blocks(self, n: int, work) -> None:
        """Run ``work(lo, hi, scratch)`` over the rows ``[0, n)``: in blocks on the thread
        pool (the kernels release the GIL), each with its thread's scratch, or at once in
        the calling thread for a small batch."""
        threads = num_threads()
        if n < SERIAL_BELOW or threads < 2:
            work(0, n, self._scratch())
            return
        blocks = max(1, min(BLOCKS_PER_THREAD * threads, n // MIN_BLOCK))
        pool = _pool(threads)
        jobs = [
            pool.submit(self._block, work, b * n // blocks, (b + 1) * n // blocks)
            for b in range(blocks)
        ]
        for job in jobs:
            job.result()

    def _block(self, work, lo: int, hi: int) -> None:
        work(lo, hi, self._scratch())

    # -- states ------------------------------------------------------------------------------
    def is_valid(self, pose) -> bool:
        """Whether ``pose`` (6 values, radians) lies in the component and the check proves
        its legs inside, its aspect the component's and its margin at least ``min_margin``."""
        return bool(_k.pose_valid(_pose(pose), self._geometry, self._rule, self._scratch()))

    def is_valid_batch(self, poses) -> np.ndarray:
        """:meth:`is_valid` of each row of ``poses`` (n x 6), as a boolean array."""
        poses = _poses(poses)
        out = np.empty(poses.shape[0], np.bool_)

        def work(lo, hi, scratch):
            _k.poses_serial(poses[lo:hi], self._geometry, self._rule, scratch, out[lo:hi])

        self._in_blocks(poses.shape[0], work)
        return out

    def require_pose(self, pose, name: str) -> None:
        """Raise :class:`~sgpgrid.errors.InvalidPoseError` unless the check proves ``pose``'s
        legs inside, its aspect the component's and its margin at least ``min_margin`` (its
        cell is not looked at: the planner names a wrong cell on its own)."""
        pose = _pose(pose)
        if _k.rule_holds(pose, pose, self.component.spacing, self._rule, self._scratch())[0]:
            return
        value = self.margin(pose)
        if self.min_margin > 0:
            raise InvalidPoseError(
                f"{name}: its singularity margin {value:.4g} is not proven at least "
                f"min_margin = {self.min_margin:g}: it lies inside the band kept clear of "
                "singularities; move it away from the singularity or lower min_margin"
            )
        raise InvalidPoseError(
            f"{name} is too close to a singularity (margin {value:.3g}) for its aspect to be "
            "proven: move it away from the singularity"
        )

    def clearance(self, poses) -> np.ndarray | float:
        """Clearance (cell widths) of the cell holding each pose; NaN outside the component."""
        arr = _poses(poses)
        out = np.empty(arr.shape[0])
        _k.cell_values(arr, *self._geometry, self.component.clearance, out)
        return float(out[0]) if np.ndim(poses) == 1 else out

    def margin(self, pose) -> float:
        """The margin ``1 / ||K_n^-1||_inf`` at ``pose`` (docs/model.md 14.1; in floats, 0 at
        a singularity): unit-free, the same at any grid resolution."""
        return float(self.margin_batch(_pose(pose).reshape(1, 6))[0])

    def margin_batch(self, poses) -> np.ndarray:
        """:meth:`margin` of each row of ``poses`` (n x 6)."""
        poses = _poses(poses)
        out = np.empty((poses.shape[0], 4))

        def work(lo, hi, _):
            _certify.margin_serial(poses[lo:hi], self._geo, self._lim, out[lo:hi])

        self._in_blocks(poses.shape[0], work)
        return out[:, 0].copy()

    # -- motions -----------------------------------------------------------------------------
    def motion_valid(self, a, b) -> bool:
        """Whether the straight motion ``a -> b`` stays in the component, and the check proves
        its legs inside, its aspect the component's and its margin at least ``min_margin``
        everywhere along it."""
        return bool(np.isfinite(self.cost(a, b, self.component.clearance)))

    def motion_valid_batch(self, starts, ends) -> np.ndarray:
        """:meth:`motion_valid` of each pair of rows of ``starts`` and ``ends``."""
        starts, ends = _poses(starts), _poses(ends)
        n = starts.shape[0]
        if ends.shape[0] != n:
            raise InputError(f"{n} starts but {ends.shape[0]} ends")
        nodes = np.vstack([starts, ends])
        costs = self.check_edges(nodes, np.arange(n), np.arange(n, 2 * n), self.component.clearance)
        return np.isfinite(costs)

    def motion_margin(self, a, b) -> float:
        """The proven lower bound of the margin along the motion ``a -> b`` (0 if the motion
        is invalid; NaN with ``certify=False``, which proves nothing)."""
        arguments = self.motion_check_arguments()
        return float(_k.edge_check(_pose(a), _pose(b), *arguments, self._scratch())[1])

    def cost(self, a, b, weights=None) -> float:
        """Cost of the motion ``a -> b``: the integral of ``weights`` (one per component cell;
        default 1, so the length in cell widths) along it; inf if the motion is invalid."""
        arguments = self.motion_check_arguments(self._weights_or_unit(weights))
        return float(_k.edge_check(_pose(a), _pose(b), *arguments, self._scratch())[0])

    def check_edges(self, nodes, first, second, weights=None) -> np.ndarray:
        """:meth:`cost` of every motion ``nodes[first[e]] -> nodes[second[e]]`` (parallel)."""
        return self._edges(nodes, first, second, weights, self._edge_rule)[0]

    def check_edge_margins(self, nodes, first, second, weights=None):
        """:meth:`check_edges` and :meth:`motion_margin` of every motion: ``(costs,
        margins)``."""
        return self._edges(nodes, first, second, weights, self._rule)

    def _edges(self, nodes, first, second, weights, rule):
        nodes = _poses(nodes)
        first = np.ascontiguousarray(first, np.int64)
        second = np.ascontiguousarray(second, np.int64)
        if first.size == 0:
            return np.zeros(0), np.zeros(0)
        geometry, weights, _ = self.motion_check_arguments(self._weights_or_unit(weights))
        n = first.size
        costs, margins = np.empty(n), np.empty(n)

        def work(lo, hi, scratch):
            _k.edges_serial(nodes, first[lo:hi], second[lo:hi], geometry, weights, rule,
                            scratch, costs[lo:hi], margins[lo:hi])  # fmt: skip

        self._in_blocks(n, work)
        return costs, margins

    def check_path(self, path, weights=None):
        """The cost and the margin's proven lower bound of each step ``path[i] -> path[i +
        1]`` as a motion: ``(costs, margins)`` (inf and 0 for an invalid step)."""
        path = _poses(path)
        m = path.shape[0]
        return self.check_edge_margins(path, np.arange(m - 1), np.arange(1, m), weights)

    def _weights_or_unit(self, weights) -> np.ndarray:
        if weights is None:
            return self.unit_weights
        weights = np.ascontiguousarray(weights)
        if weights.shape != self.component.clearance.shape:
            raise InputError(
                f"weights must have one value per component cell ({len(self.component)}), "
                f"got shape {weights.shape}"
            )
        return weights

    # -- sampling and metric -----------------------------------------------------------------
    def cell_poses(self, positions) -> np.ndarray:
        """Poses at the centres (nodes) of the component cells ``cells[positions]``."""
        flat = self.component.cells[np.asarray(positions, np.int64)]
        index = np.stack(np.unravel_index(flat, tuple(self.component.shape)), axis=-1)
        return self.component.lower + index * self.component.spacing

    def to_index(self, poses) -> np.ndarray:
        """Index coordinates (cell widths from the first node) of poses."""
        return (np.asarray(poses, np.float64) - self.component.lower) / self.component.spacing

    def holds_cell_of(self, pose) -> bool:
        """Whether the cell holding ``pose`` (its nearest node) is a cell of the component."""
        node = np.floor(self.to_index(pose) + 0.5).astype(np.int64)
        if np.any(node < 0) or np.any(node >= self.component.shape):
            return False
        flat = np.ravel_multi_index(tuple(node), tuple(self.component.shape))
        cells = self.component.cells
        i = int(np.searchsorted(cells, flat))
        return i < cells.size and int(cells[i]) == int(flat)


_POOLS: dict[int, ThreadPoolExecutor] = {}
_POOLS_LOCK = threading.Lock()


def _pool(threads: int) -> ThreadPoolExecutor:
    """The process's pool of ``threads`` threads for the check's batches (made once)."""
    with _POOLS_LOCK:
        if threads not in _POOLS:
            _POOLS[threads] = ThreadPoolExecutor(threads, thread_name_prefix="sgpgrid-check")
        return _POOLS[threads]


def check_min_margin(value) -> float:
    """``min_margin`` as a float, validated (finite and >= 0).

    Raises
    ------
    InputError
        Otherwise.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"min_margin must be a number, got {value!r}")
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"min_margin must be finite and >= 0, got {value!r}")
    return float(value)


def _pose(pose) -> np.ndarray:
    arr = np.ascontiguousarray(pose, np.float64)
    if arr.shape != (6,):
        raise InvalidPoseError(
            f"a pose has 6 values (x, y, z, alpha, beta, gamma), got {arr.shape}"
        )
    return arr


def _poses(poses) -> np.ndarray:
    arr = np.asarray(poses, np.float64)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != 6:
        raise InvalidPoseError(f"poses must have shape (n, 6), got {np.shape(poses)}")
    return np.ascontiguousarray(arr)

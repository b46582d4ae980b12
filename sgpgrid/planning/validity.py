"""State validity, motion validity and edge cost in one component, as plain callables.

The planner and other planners (OMPL through :mod:`sgpgrid.planning.ompl`) use the same
object: :class:`Validity` is built from a workspace once (it reads the component's cells and
clearance from the store) and then answers from memory through jitted kernels.

The edge cost (docs/model.md section 9) is ``integral (1 + w / c(s)) ds`` along the
segment, with ``s`` the arc length in cell widths (index space, the paper's metric), ``c``
the clearance of the cell at ``s`` (at least 1 inside a component) and ``w`` the
``clearance_weight``. With ``w = 0`` it is the length alone, whose shortest paths hug the
singularities (paper Fig. 9).
"""

from __future__ import annotations

import numpy as np

from sgpgrid.errors import InvalidPoseError
from sgpgrid.planning._kernels import motion as _k
from sgpgrid.planning.component import ComponentCells, load_component
from sgpgrid.store import Execution
from sgpgrid.workspace import Workspace

DEFAULT_CLEARANCE_WEIGHT = 2.0
DEFAULT_SAMPLES_PER_CELL = 10


class Validity:
    """Validity checker, motion validator and cost of one component of a workspace.

    Parameters
    ----------
    workspace : Workspace
        A workspace whose ``label`` and ``clearance`` stages are complete.
    component : int
        The component id (see :attr:`Workspace.components`).
    clearance_weight : float
        ``w`` of the edge cost ``integral (1 + w / clearance) ds``; 0 = length alone.
    samples_per_cell : float
        Dense samples of the continuous check per cell width crossed (at least 10).
    execution : Execution, optional
        Threads (or a Dask client) for reading the component from the store.
    """

    def __init__(
        self,
        workspace: Workspace,
        component: int,
        *,
        clearance_weight: float = DEFAULT_CLEARANCE_WEIGHT,
        samples_per_cell: float = DEFAULT_SAMPLES_PER_CELL,
        execution: Execution | None = None,
    ):
        if workspace.grid.ndim != 6:
            raise InvalidPoseError("planning needs a 6-axis grid (x, y, z and three angles)")
        if not (np.isfinite(clearance_weight) and clearance_weight >= 0):
            raise ValueError(f"clearance_weight must be >= 0, got {clearance_weight!r}")
        if not samples_per_cell >= DEFAULT_SAMPLES_PER_CELL:
            raise ValueError(f"samples_per_cell must be at least 10, got {samples_per_cell!r}")
        self.component: ComponentCells = load_component(workspace, component, execution)
        self.grid = workspace.grid
        self.mechanism = workspace.mechanism
        self.clearance_weight = float(clearance_weight)
        self.samples_per_cell = float(samples_per_cell)
        m = self.mechanism
        self._kinematics = (m.base, m.platform, m.leg_min, m.leg_max)
        c = self.component
        self._geometry = (c.lower, c.spacing, c.shape, c.cells)
        # float32, like the clearance: a 41^6 component has 24 M cells
        self.weights = (1.0 + self.clearance_weight / np.maximum(c.clearance, 1.0)).astype(
            np.float32
        )
        self.lower = np.asarray(self.grid.lower)
        self.upper = np.asarray(self.grid.upper)

    @property
    def aspect(self) -> int:
        return self.component.aspect

    @property
    def state_rule(self) -> tuple:
        """``(lower, spacing, kinematics, aspect, samples_per_cell)``: the arguments of the
        continuous check for kernels (kinematics is ``(base, platform, leg_min, leg_max)``)."""
        c = self.component
        return c.lower, c.spacing, self._kinematics, self.aspect, self.samples_per_cell

    @property
    def motion_check_arguments(self) -> tuple:
        """The arguments after the two poses of :func:`motion.edge_check`, for kernels:
        ``(lower, spacing, shape, cells, weights, kinematics, aspect, samples_per_cell)``."""
        return (*self._geometry, self.weights, self._kinematics, self.aspect, self.samples_per_cell)

    # -- states ------------------------------------------------------------------------------
    def is_valid(self, pose) -> bool:
        """Whether ``pose`` (6 values, radians) lies in the component and in its aspect."""
        return bool(self.is_valid_batch(np.asarray(pose, np.float64).reshape(1, 6))[0])

    def is_valid_batch(self, poses) -> np.ndarray:
        """:meth:`is_valid` of each row of ``poses`` (n x 6), as a boolean array."""
        poses = _poses(poses)
        return _k.poses_valid(poses, *self._geometry, self._kinematics, self.aspect)

    def clearance(self, poses) -> np.ndarray | float:
        """Clearance (cell widths) of the cell holding each pose; NaN outside the component."""
        arr = _poses(poses)
        out = np.empty(arr.shape[0])
        _k.cell_values(arr, *self._geometry, self.component.clearance, out)
        return float(out[0]) if np.ndim(poses) == 1 else out

    # -- motions -----------------------------------------------------------------------------
    def motion_valid(self, a, b) -> bool:
        """Whether the straight motion ``a -> b`` stays in the component and its aspect."""
        return bool(np.isfinite(self.cost(a, b)))

    def motion_valid_batch(self, starts, ends) -> np.ndarray:
        """:meth:`motion_valid` of each pair of rows of ``starts`` and ``ends``."""
        starts, ends = _poses(starts), _poses(ends)
        n = starts.shape[0]
        costs = self.check_edges(np.vstack([starts, ends]), np.arange(n), np.arange(n, 2 * n))
        return np.isfinite(costs)

    def cost(self, a, b) -> float:
        """Edge cost of a valid motion ``a -> b`` (inf if the motion is invalid)."""
        return float(
            _k.edge_check(
                _pose(a),
                _pose(b),
                *self._geometry,
                self.weights,
                self._kinematics,
                self.aspect,
                self.samples_per_cell,
            )
        )

    def check_edges(self, nodes, first, second) -> np.ndarray:
        """Cost of every edge ``nodes[first[e]] -> nodes[second[e]]``, inf where invalid."""
        nodes = _poses(nodes)
        first = np.ascontiguousarray(first, np.int64)
        second = np.ascontiguousarray(second, np.int64)
        return _k.edges_check(
            nodes,
            first,
            second,
            *self._geometry,
            self.weights,
            self._kinematics,
            self.aspect,
            self.samples_per_cell,
        )

    # -- sampling and metric -----------------------------------------------------------------
    def cell_poses(self, positions) -> np.ndarray:
        """Poses at the centres (nodes) of the component cells ``cells[positions]``."""
        flat = self.component.cells[np.asarray(positions, np.int64)]
        index = np.stack(np.unravel_index(flat, tuple(self.component.shape)), axis=-1)
        return self.component.lower + index * self.component.spacing

    def to_index(self, poses) -> np.ndarray:
        """Index coordinates (cell widths from the first node) of poses."""
        return (np.asarray(poses, np.float64) - self.component.lower) / self.component.spacing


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

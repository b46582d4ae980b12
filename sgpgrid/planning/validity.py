"""State validity and motion validity in one component, as plain callables.

The planner and other planners (OMPL through :mod:`sgpgrid.planning.ompl`) use the same
object: :class:`Validity` is built from a workspace once (it reads the component's cells and
clearance from the store) and then answers from memory through jitted kernels. It knows no
objective: a motion's cost is the integral of per-cell weights the caller passes
(:mod:`sgpgrid.planning.objective` makes them), computed in the same pass as the check.
"""

from __future__ import annotations

import numpy as np

from sgpgrid.errors import InputError, InvalidPoseError
from sgpgrid.planning._kernels import motion as _k
from sgpgrid.planning.checks import as_workspace
from sgpgrid.planning.component import ComponentCells, load_component

DEFAULT_SAMPLES_PER_CELL = 10


class Validity:
    """Validity checker and motion validator of one component of a workspace.

    A pose is valid when it lies in one of the component's cells, every leg is strictly
    inside its limits and det K has the component's sign; a straight motion is valid when
    its cell walk stays in the component and the pose rule holds at dense samples of it
    (docs/model.md sections 4 and 9).

    Parameters
    ----------
    workspace : Workspace or store location
        A workspace whose ``evaluate``, ``label`` and ``clearance`` stages are complete.
    component : int
        The component id (see :attr:`~sgpgrid.workspace.workspace.Workspace.components`;
        1 is the largest).
    samples_per_cell : float
        Dense samples of the continuous check per cell width crossed (at least 10).
    workers, progress, client
        Threads, a progress bar, or a Dask client for reading the component from the store.

    Raises
    ------
    StageMissingError
        If a stage planning needs is missing (the message names the command).
    InputError
        If the component does not exist or ``samples_per_cell`` is below 10.

    Examples
    --------
    >>> import tempfile, sgpgrid
    >>> from sgpgrid import paper
    >>> grid = sgpgrid.Grid(*zip(*paper.PATH_BOUNDS), 7)
    >>> ws = sgpgrid.build_workspace(
    ...     sgpgrid.Mechanism.paper(), grid, tempfile.mkdtemp() + "/ws.zarr",
    ...     stages=("label", "clearance"), progress=False)
    >>> validity = sgpgrid.Validity(ws, ws.largest_component(1), progress=False)
    >>> validity.aspect
    1
    >>> a, b = validity.cell_poses([0, 1])  # the nodes of two cells of the component
    >>> bool(validity.is_valid(a)), bool(validity.is_valid([0.0] * 6))
    (True, False)
    >>> bool(validity.motion_valid(a, a)), float(validity.clearance(a)) >= 1
    (True, True)
    """

    def __init__(
        self,
        workspace,
        component: int,
        *,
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
        self.component: ComponentCells = load_component(
            workspace, component, workers=workers, progress=progress, client=client
        )
        self.grid = workspace.grid
        self.mechanism = workspace.mechanism
        self.samples_per_cell = float(samples_per_cell)
        m = self.mechanism
        self._kinematics = (m.base, m.platform, m.leg_min, m.leg_max)
        c = self.component
        self._geometry = (c.lower, c.spacing, c.shape, c.cells)
        self._unit_weights = None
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
    def state_rule(self) -> tuple:
        """``(lower, spacing, kinematics, aspect, samples_per_cell)``: the arguments of the
        continuous check for kernels (kinematics is ``(base, platform, leg_min, leg_max)``)."""
        c = self.component
        return c.lower, c.spacing, self._kinematics, self.aspect, self.samples_per_cell

    def motion_check_arguments(self, weights=None) -> tuple:
        """The arguments after the two poses of the motion check's kernel
        (:func:`~sgpgrid.planning._kernels.motion.edge_check`):
        ``(lower, spacing, shape, cells, weights, kinematics, aspect, samples_per_cell)``.

        Without ``weights`` the clearance stands in: any finite per-cell values serve a
        check that only asks whether the cost is finite, and it allocates nothing.
        """
        weights = self.component.clearance if weights is None else weights
        return (*self._geometry, weights, self._kinematics, self.aspect, self.samples_per_cell)

    # -- states ------------------------------------------------------------------------------
    def is_valid(self, pose) -> bool:
        """Whether ``pose`` (6 values, radians) lies in the component and in its aspect."""
        return bool(self.is_valid_batch(_pose(pose).reshape(1, 6))[0])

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

    def cost(self, a, b, weights=None) -> float:
        """Cost of the motion ``a -> b``: the integral of ``weights`` (one per component cell;
        default 1, so the length in cell widths) along it; inf if the motion is invalid."""
        arguments = self.motion_check_arguments(self._weights_or_unit(weights))
        return float(_k.edge_check(_pose(a), _pose(b), *arguments))

    def check_edges(self, nodes, first, second, weights=None) -> np.ndarray:
        """:meth:`cost` of every motion ``nodes[first[e]] -> nodes[second[e]]`` (parallel)."""
        nodes = _poses(nodes)
        first = np.ascontiguousarray(first, np.int64)
        second = np.ascontiguousarray(second, np.int64)
        arguments = self.motion_check_arguments(self._weights_or_unit(weights))
        return _k.edges_check(nodes, first, second, *arguments)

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

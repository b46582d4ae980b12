"""Why a start or goal pose cannot be planned from: one specific error per reason."""

from __future__ import annotations

import numpy as np

from sgpgrid.errors import DisconnectedError, InvalidPoseError
from sgpgrid.workspace import AXES, Workspace, open_workspace

_ASPECT = {1: "positive", -1: "negative"}


def as_workspace(workspace) -> Workspace:
    """``workspace`` itself, or the workspace at the store location it names."""
    return workspace if isinstance(workspace, Workspace) else open_workspace(workspace)


def checked_pose(workspace: Workspace, pose, name: str) -> np.ndarray:
    """``pose`` as a float array, or an :class:`InvalidPoseError` saying what is wrong.

    ``workspace`` is anything with the ``grid`` and ``mechanism`` of the query (a workspace,
    or a config before its store exists).

    Checks, in order: six finite numbers; inside the grid's cells (bounds plus half a cell,
    naming the coordinate and the bound); legs strictly inside their limits (naming the leg,
    its length and the limit); det K not zero to within rounding (docs/model.md section 4).
    """
    try:
        arr = np.asarray(pose, dtype=np.float64)
    except (TypeError, ValueError):  # strings, ragged sequences
        arr = np.empty(0)
    if arr.shape != (6,) or not np.all(np.isfinite(arr)):
        raise InvalidPoseError(f"{name} must be 6 finite numbers (x, y, z, alpha, beta, gamma)")
    grid = workspace.grid
    half = grid.spacing / 2
    for axis, value in enumerate(arr):
        lo, hi = grid.lower[axis] - half[axis], grid.upper[axis] + half[axis]
        if not lo <= value < hi:
            below = value < lo
            side, bound, reach = (
                ("lower", grid.lower[axis], lo) if below else ("upper", grid.upper[axis], hi)
            )
            raise InvalidPoseError(
                f"{name}: {AXES[axis]} = {_show(axis, value)} is outside the grid's {side} "
                f"bound {_show(axis, bound)} (its cells reach {_show(axis, reach)})"
            )
    mech = workspace.mechanism
    legs = mech.ik(arr)
    for i, rho in enumerate(legs):
        if not mech.leg_min < rho < mech.leg_max:
            limit = mech.leg_min if rho <= mech.leg_min else mech.leg_max
            raise InvalidPoseError(
                f"{name}: leg {i + 1} has length {rho:.6g}, outside its limit {limit:.6g} "
                f"(the legs must lie strictly in ({mech.leg_min}, {mech.leg_max}))"
            )
    if int(mech.state(arr)) == 0:
        raise InvalidPoseError(f"{name} is on a parallel singularity (det K = 0 to rounding)")
    return arr


def component_of(workspace: Workspace, pose: np.ndarray, name: str) -> int:
    """The component of ``pose``'s cell; an error if the cell is in none of its aspect."""
    aspect = int(workspace.mechanism.state(pose))
    component = workspace.component_of(pose)
    table = workspace.components
    if component == 0 or int(table.aspect[component - 1]) != aspect:
        raise InvalidPoseError(
            f"{name} is in the {_ASPECT[aspect]} aspect, but its grid cell (node "
            f"{list(workspace.grid.nearest_node(pose))}) is not: the pose lies on the "
            "workspace's boundary at this resolution; move it inside or refine the grid"
        )
    return component


def same_component(workspace: Workspace, start_component: int, goal_component: int) -> None:
    """Raise :class:`DisconnectedError` unless both lie in one component."""
    if start_component == goal_component:
        return
    table = workspace.components
    a, b = int(table.aspect[start_component - 1]), int(table.aspect[goal_component - 1])
    if a != b:
        raise DisconnectedError(
            f"the start is in the {_ASPECT[a]} aspect and the goal in the {_ASPECT[b]} one: "
            "no singularity-free path exists between the positive and the negative aspect"
        )
    raise DisconnectedError(
        f"start and goal lie in different components of the {_ASPECT[a]} aspect "
        f"(component {start_component}, {int(table.cells[start_component - 1])} cells; "
        f"component {goal_component}, {int(table.cells[goal_component - 1])} cells): "
        "no singularity-free path joins them"
    )


def _show(axis: int, value: float) -> str:
    return f"{value:.6g}" if axis < 3 else f"{np.degrees(value):.6g} degrees"

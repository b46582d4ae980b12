"""Pose and motion validity in one component, and the edge cost. Arrays and scalars only.

A pose is valid in a component when it lies in one of the component's (closed) cells, all
legs are strictly inside their limits and det K has the component's sign (the state rule of
docs/model.md section 4). Closed: a pose within ``FACE_TOL`` cell widths of a face between a
component cell and another counts as in the component, as the cell walk counts every cell a
segment touches; without it, rounding in ``(pose - lower) / spacing`` puts points that lie
exactly on a face or corner (dense samples of node-to-node diagonals do) on either side.

A straight motion is valid when its face-connected cell walk stays in the component's closed
cells (a walk cell the segment crosses for at most ``FACE_TOL`` may lie outside: a corner the
segment only touches) and the state rule holds at a dense sampling of the continuous
segment: ``ceil(per_cell * L) + 1`` samples, ``L`` its L-infinity length in cells
(docs/model.md 9).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from sgpgrid._jit import parallel, serial
from sgpgrid.model._kernels.kinematics import state_pose
from sgpgrid.planning._kernels.cellset import find_cell, segment_closed_cost

FACE_TOL = 1e-9  # cell widths: far above rounding of index coordinates, far below a sample step


@serial
def to_index(pose, lower, spacing, out):
    """Index coordinates of a pose: ``(pose - lower) / spacing``, per grid axis."""
    for i in range(lower.shape[0]):
        out[i] = (pose[i] - lower[i]) / spacing[i]


@serial
def in_grid(u, shape):
    """Whether index point ``u`` lies in the grid's closed cells (False for NaN)."""
    for i in range(u.shape[0]):
        if not (-0.5 - FACE_TOL <= u[i] < shape[i] - 0.5 + FACE_TOL):
            return False
    return True


@serial
def closed_cell_position(u, shape, cells):
    """Position in ``cells`` of a closed cell holding index point ``u`` (to ``FACE_TOL``), or -1.

    The cell ``floor(u + 0.5)`` first, then the cells sharing a face or corner that ``u`` lies
    on (within ``FACE_TOL``).
    """
    d = shape.shape[0]
    base = np.empty(d, np.int64)
    near = np.zeros(d, np.int64)  # -1 / +1: within FACE_TOL of the lower / upper face
    for i in range(d):
        base[i] = math.floor(u[i] + 0.5)
        offset = u[i] - base[i]  # in [-0.5, 0.5)
        if offset < -0.5 + FACE_TOL:
            near[i] = -1
        elif offset > 0.5 - FACE_TOL:
            near[i] = 1
    for combination in range(1 << d):  # the cell itself first, then its face/corner mates
        flat = 0
        skip = False
        for i in range(d):
            k = base[i]
            if combination >> i & 1:
                if near[i] == 0:
                    skip = True
                    break
                k += near[i]
            if not (0 <= k < shape[i]):
                skip = True
                break
            flat = flat * shape[i] + k
        if not skip:
            position = find_cell(cells, flat)
            if position >= 0:
                return position
    return -1


@serial
def pose_valid(pose, lower, spacing, shape, cells, base, platform, leg_min, leg_max, aspect):
    """True if ``pose`` is in the component's closed cells and in its aspect (state rule)."""
    u = np.empty(lower.shape[0])
    to_index(pose, lower, spacing, u)
    if not in_grid(u, shape) or closed_cell_position(u, shape, cells) < 0:
        return False
    return state_pose(pose, base, platform, leg_min, leg_max) == aspect


@serial
def samples_valid(a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect):
    """The state rule at ``ceil(per_cell * L) + 1`` evenly spaced poses of ``a -> b``."""
    longest = 0.0
    for i in range(a.shape[0]):
        longest = max(longest, abs(b[i] - a[i]) / spacing[i])
    n = max(int(math.ceil(per_cell * longest)) + 1, 2)
    pose = np.empty(a.shape[0])
    for j in range(n):
        t = j / (n - 1)
        for i in range(a.shape[0]):
            pose[i] = a[i] + t * (b[i] - a[i])
        if state_pose(pose, base, platform, leg_min, leg_max) != aspect:
            return False
    return True


@serial
def motion_cost(a, b, lower, spacing, shape, cells, weights):
    """Integral of the per-cell weight along ``a -> b``, lengths in cell widths (inf: leaves)."""
    ua = np.empty(lower.shape[0])
    ub = np.empty(lower.shape[0])
    to_index(a, lower, spacing, ua)
    to_index(b, lower, spacing, ub)
    return segment_closed_cost(ua, ub, shape, cells, weights, FACE_TOL)


@serial
def edge_check(a, b, lower, spacing, shape, cells, weights, kinematics, aspect, per_cell):
    """Cost of the motion ``a -> b`` if valid, else inf (one edge; no thread launch)."""
    base, platform, leg_min, leg_max = kinematics
    cost = motion_cost(a, b, lower, spacing, shape, cells, weights)
    if cost < np.inf and not samples_valid(
        a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect
    ):
        return np.inf
    return cost


@parallel
def edges_check(
    nodes, first, second, lower, spacing, shape, cells, weights, kinematics, aspect, per_cell
):
    """Validity and cost of edges ``nodes[first[e]] -> nodes[second[e]]`` (inf if invalid).

    ``kinematics`` is ``(base, platform, leg_min, leg_max)``. Each edge is computed alone,
    so the result does not depend on the number of threads.
    """
    base, platform, leg_min, leg_max = kinematics
    out = np.empty(first.shape[0])
    for e in prange(first.shape[0]):
        a = nodes[first[e]]
        b = nodes[second[e]]
        cost = motion_cost(a, b, lower, spacing, shape, cells, weights)
        if cost < np.inf and not samples_valid(
            a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect
        ):
            cost = np.inf
        out[e] = cost
    return out


@parallel
def poses_valid(poses, lower, spacing, shape, cells, kinematics, aspect):
    """:func:`pose_valid` for each row of ``poses``."""
    base, platform, leg_min, leg_max = kinematics
    out = np.empty(poses.shape[0], np.bool_)
    for p in prange(poses.shape[0]):
        out[p] = pose_valid(
            poses[p], lower, spacing, shape, cells, base, platform, leg_min, leg_max, aspect
        )
    return out


@serial
def cell_values(poses, lower, spacing, shape, cells, values, out):
    """``values`` of the (closed) component cell holding each pose (NaN if none)."""
    u = np.empty(lower.shape[0])
    for p in range(poses.shape[0]):
        to_index(poses[p], lower, spacing, u)
        pos = closed_cell_position(u, shape, cells) if in_grid(u, shape) else -1
        out[p] = values[pos] if pos >= 0 else np.nan

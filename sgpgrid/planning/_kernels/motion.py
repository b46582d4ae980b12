"""Pose and motion validity in one component, and the edge cost. Arrays and scalars only.

Two parts decide a motion, and both must hold:

* **the cell walk** (the grid is the guide): the straight segment's face-connected cell walk
  stays in the component's closed cells (a walk cell the segment crosses for at most
  ``FACE_TOL`` may lie outside: a corner the segment only touches). Its per-cell weights are
  integrated in the same pass (the motion's cost under an objective).
* **the rule** (the proof): with ``certified`` (the default), the certified motion check of
  docs/model.md section 14 (:func:`sgpgrid.model._kernels.certify.certify_segment`) must
  return CERTIFIED with the component's sign: for every point of the segment each leg is
  strictly inside its limits, det K is nonzero with that sign and the margin is at least
  ``min_margin``; an undecided motion is invalid. Without it (``certify=False``), the old
  sampled check: the state rule at ``ceil(per_cell * L) + 1`` evenly spaced poses, ``L`` the
  segment's L-infinity length in cells (docs/model.md 9).

A pose is valid when it lies in one of the component's (closed) cells and the rule holds for
the zero-length motion at it (certified: legs strictly inside, det K of the component's sign
and the margin at least ``min_margin``, proven). Closed: a pose within ``FACE_TOL`` cell
widths of a face between a component cell and another counts as in the component, as the
cell walk counts every cell a segment touches; without it, rounding in ``(pose - lower) /
spacing`` puts points that lie exactly on a face or corner (dense samples of node-to-node
diagonals do) on either side.

Arguments shared by the kernels: ``geometry = (lower, spacing, shape, cells)`` (the grid and
the component's sorted flat cells) and ``rule = (aspect, certified, geo, lim, min_margin,
max_boxes, method, kinematics, per_cell)`` (:meth:`sgpgrid.planning.Validity.motion_rule`;
``geo, lim`` from :func:`~sgpgrid.model._kernels.certify.motion_data`, ``kinematics`` is
``(base, platform, leg_min, leg_max)``). A ``scratch`` is one thread's
:func:`~sgpgrid.model._kernels.certify.new_scratch`, so no motion allocates. Every kernel
here is serial, cached and releases the GIL: batches are cut into blocks that the caller
runs on a pool of threads, one scratch per thread (:class:`sgpgrid.planning.Validity`). A
``prange`` kernel would be compiled afresh in every process (parallel kernels are not
cached, docs/design.md), with the whole certificate linked in: seconds per process.
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import borrowed, serial
from sgpgrid.model._kernels.certify import CERTIFIED, certify_segment
from sgpgrid.model._kernels.certify_search import borrowed_scratch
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
def samples_valid(a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect):
    """The state rule at ``ceil(per_cell * L) + 1`` evenly spaced poses of ``a -> b`` (the
    sampled check of ``certify=False``)."""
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
def rule_holds(a, b, spacing, rule, scratch):
    """The rule along ``a -> b`` (no cell walk): ``(valid, margin)``, ``margin`` the proven
    lower bound of the margin over the motion (certified only; NaN for the sampled check,
    0 for an invalid motion)."""
    aspect, certified, geo, lim, min_margin, max_boxes, method, kinematics, per_cell = rule
    if certified:
        outcome, sign, _, _, margin, _, _ = certify_segment(
            a, b, geo, lim, min_margin, max_boxes, method, scratch
        )
        if outcome == CERTIFIED and sign == aspect:
            return True, margin
        return False, 0.0
    base, platform, leg_min, leg_max = kinematics
    if samples_valid(a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect):
        return True, np.nan
    return False, 0.0


@serial
def motion_cost(a, b, lower, spacing, shape, cells, weights):
    """Integral of the per-cell weight along ``a -> b``, lengths in cell widths (inf: leaves)."""
    ua = np.empty(lower.shape[0])
    ub = np.empty(lower.shape[0])
    to_index(a, lower, spacing, ua)
    to_index(b, lower, spacing, ub)
    return segment_closed_cost(ua, ub, shape, cells, weights, FACE_TOL)


@serial
def borrowed_arguments(geometry, weights, rule, scratch):
    """``(geometry, weights, rule, scratch)`` with every array borrowed
    (:func:`sgpgrid._jit.borrowed`): kernels that check many motions pass them on to the
    walk and the certificate without counting references."""
    lower, spacing, shape, cells = geometry
    aspect, certified, geo, lim, min_margin, max_boxes, method, kinematics, per_cell = rule
    base, platform, leg_min, leg_max = kinematics
    kinematics = (borrowed(base), borrowed(platform), leg_min, leg_max)
    return (
        (borrowed(lower), borrowed(spacing), borrowed(shape), borrowed(cells)),
        borrowed(weights),
        (aspect, certified, borrowed(geo), borrowed(lim), min_margin, max_boxes, method,
         kinematics, per_cell),
        borrowed_scratch(scratch),
    )  # fmt: skip


@serial
def edge_check(a, b, geometry, weights, rule, scratch):
    """``(cost, margin)`` of the motion ``a -> b``: its cost if valid (the walk in the
    component and the rule along it), else inf; the margin as :func:`rule_holds` gives it
    (0 if invalid)."""
    a, b = borrowed(a), borrowed(b)
    geometry, weights, rule, scratch = borrowed_arguments(geometry, weights, rule, scratch)
    lower, spacing, shape, cells = geometry
    cost = motion_cost(a, b, lower, spacing, shape, cells, weights)
    if not cost < np.inf:
        return np.inf, 0.0
    valid, margin = rule_holds(a, b, spacing, rule, scratch)
    if not valid:
        return np.inf, 0.0
    return cost, margin


@serial
def edges_serial(nodes, first, second, geometry, weights, rule, scratch, costs, margins):
    """:func:`edge_check` of the motions ``nodes[first[e]] -> nodes[second[e]]`` into
    ``costs`` and ``margins``, on one thread with its ``scratch``. Each edge is computed
    alone, so a batch cut into blocks over threads gives the same result."""
    nodes = borrowed(nodes)
    geometry, weights, rule, scratch = borrowed_arguments(geometry, weights, rule, scratch)
    for e in range(first.shape[0]):
        costs[e], margins[e] = edge_check(
            nodes[first[e]], nodes[second[e]], geometry, weights, rule, scratch
        )


@serial
def pose_valid(pose, geometry, rule, scratch):
    """True if ``pose`` is in the component's closed cells and the rule holds at it."""
    lower, spacing, shape, cells = geometry
    u = np.empty(lower.shape[0])
    to_index(pose, lower, spacing, u)
    if not in_grid(u, shape) or closed_cell_position(u, shape, cells) < 0:
        return False
    return rule_holds(pose, pose, spacing, rule, scratch)[0]


@serial
def poses_serial(poses, geometry, rule, scratch, out):
    """:func:`pose_valid` for each row of ``poses`` into ``out``, on one thread."""
    for p in range(poses.shape[0]):
        out[p] = pose_valid(poses[p], geometry, rule, scratch)


@serial
def cell_values(poses, lower, spacing, shape, cells, values, out):
    """``values`` of the (closed) component cell holding each pose (NaN if none)."""
    u = np.empty(lower.shape[0])
    for p in range(poses.shape[0]):
        to_index(poses[p], lower, spacing, u)
        pos = closed_cell_position(u, shape, cells) if in_grid(u, shape) else -1
        out[p] = values[pos] if pos >= 0 else np.nan

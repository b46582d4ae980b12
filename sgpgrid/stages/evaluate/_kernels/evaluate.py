"""Chunk evaluation kernel: the int8 cell state of every node of a 6-D box (docs/model.md 4).

The box is given by its node coordinates per axis. Orientation loops are outermost so the
rotation is computed once per orientation; positions are pruned with exact-preserving tests:
a partial sum of squares only grows, so once ``(x + c_x)^2`` (or ``+ (y + c_y)^2``) exceeds
``leg_max^2`` by a margin, that leg is out for every node below it and the node is skipped
without changing any result.

Output-sensitive along z: at each ``(x, y)`` the nodes where all six legs can lie in their
limits are the intersection of six spherical shells cut by the line, i.e. the outer window
where every leg can be shorter than ``leg_max`` minus, per leg, the *hole* where it is
certainly shorter than ``leg_min``. Both are computed exactly per row and shrunk inwards by a
margin and one node, so that no node that passes the exact test
:func:`~sgpgrid.model._kernels.kinematics.legs_inside` is ever skipped: the states are
bit-identical to the plain kernel's (``tests/reference_evaluate.py``), only the nodes tested
change. On Table 2's grid most tested nodes of the plain kernel fell in holes.
The kernel also counts the positive and negative states it writes, so the caller need not
scan the chunk again.
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.kinematics import (
    SINGULAR_RTOL,
    anchor_offsets,
    det6,
    rotated_anchors,
    rotation,
    state_from_det,
    twist_bound,
    twist_rows,
)
from sgpgrid.model._kernels.octahedral import det_k_octahedral_scalar

# Relative margin on leg_max^2 for pruning: far above rounding, far below a cell width.
_PRUNE_MARGIN = 1e-9


@serial
def evaluate_block(
    nodes, z_step, base, platform, leg_min, leg_max, tri_vertex, tri_legs, octa_scale, out, counts
):
    """Write the state of every node of a box into ``out``; return the nodes evaluated.

    Parameters
    ----------
    nodes : tuple of 6 float64 arrays
        Node coordinates of the box along x, y, z, alpha, beta, gamma (radians).
    z_step : float
        The grid's z spacing (0 if the box has one z node), for the z window.
    base, platform : float64 (6, 3)
        Anchors in leg order.
    leg_min, leg_max : float
        The open interval of leg lengths (paper Eq. 16).
    tri_vertex, tri_legs, octa_scale
        The 3-3 closed form's data (:class:`sgpgrid.model.octahedral.Octahedral`);
        ``octa_scale == 0`` selects the general 6 x 6 determinant.
    out : int8 array, shape of the six node arrays
        Zeroed by the caller; receives +1 / -1 / 0.
    counts : int64 array (2,)
        Zeroed by the caller; receives the numbers of +1 and -1 states written.

    Returns
    -------
    int
        Nodes whose six legs were inside the limits (the det K evaluations made).
    """
    xs, ys, zs, alphas, betas, gammas = nodes
    rot = np.empty((3, 3))
    rm = np.empty((6, 3))
    c = np.empty((6, 3))
    bound_cap = _hadamard_cap(platform, leg_max)
    y_step = ys[1] - ys[0] if ys.shape[0] > 1 else 0.0
    evaluated = 0
    for ia in range(alphas.shape[0]):
        for ib in range(betas.shape[0]):
            for ig in range(gammas.shape[0]):
                rotation(alphas[ia], betas[ib], gammas[ig], rot)
                rotated_anchors(rot, platform, rm)
                anchor_offsets(rm, base, c)
                found = _positions(
                    xs,
                    ys,
                    y_step,
                    zs,
                    z_step,
                    bound_cap,
                    rm,
                    c,
                    base,
                    leg_min,
                    leg_max,
                    tri_vertex,
                    tri_legs,
                    octa_scale,
                    out[:, :, :, ia, ib, ig],
                )
                evaluated += found[0]
                counts[0] += found[1]
                counts[1] += found[2]
    return evaluated


@serial
def _positions(
    xs,
    ys,
    y_step,
    zs,
    z_step,
    bound_cap,
    rm,
    c,
    base,
    leg_min,
    leg_max,
    tri_vertex,
    tri_legs,
    octa_scale,
    out,
):
    """States of the position nodes at one orientation (anchors ``rm``, offsets ``c``):
    returns the nodes evaluated and the +1 and -1 states written."""
    k = np.empty((6, 6))
    dx2 = np.empty(6)
    dxy2 = np.empty(6)  # (x + c_x)^2 + (y + c_y)^2 per leg, as legs_inside sums them
    holes = np.empty((6, 2), np.int64)
    hole2 = leg_min * leg_min * (1.0 - _PRUNE_MARGIN)
    prune2 = leg_max * leg_max * (1.0 + _PRUNE_MARGIN)
    evaluated = positive = negative = 0
    for ix in range(xs.shape[0]):
        x = xs[ix]
        out_x = False
        for i in range(6):
            ux = x + c[i, 0]
            dx2[i] = ux * ux
            if dx2[i] > prune2:
                out_x = True
                break
        if out_x:
            continue
        y_first, y_last = _y_range(c, dx2, prune2, ys, y_step)
        for iy in range(y_first, y_last + 1):
            z_first, z_last = _z_window(ys[iy], c, dx2, prune2, zs, z_step, dxy2)
            if z_first > z_last:
                continue
            y = ys[iy]
            n_holes = _z_holes(c, dxy2, hole2, zs, z_step, holes)
            iz, h = z_first, 0
            while iz <= z_last:
                while h < n_holes and holes[h, 1] < iz:
                    h += 1
                if h < n_holes and holes[h, 0] <= iz:
                    iz = holes[h, 1] + 1  # every node up to there has a leg below leg_min
                    continue
                z = zs[iz]
                iz += 1
                inside = True
                for i in range(6):  # legs_inside, with the row's x and y terms summed once
                    uz = z + c[i, 2]
                    rho = math.sqrt(dxy2[i] + uz * uz)
                    if not (leg_min < rho < leg_max):
                        inside = False
                        break
                if not inside:
                    continue
                evaluated += 1
                if octa_scale != 0.0:
                    det = octa_scale * det_k_octahedral_scalar(
                        x, y, z, rm, base, tri_vertex, tri_legs
                    )
                    if abs(det) > SINGULAR_RTOL * bound_cap:
                        # beyond the singular band of any bound at this pose: the sign
                        # alone decides, as state_from_det would with the true bound
                        state = 1 if det > 0.0 else -1
                    else:
                        state = state_from_det(det, twist_bound(x, y, z, rm, c))
                else:
                    bound = twist_rows(x, y, z, rm, c, k)  # fills K: before det6 reads it
                    state = state_from_det(det6(k), bound)
                out[ix, iy, iz - 1] = state
                if state == 1:
                    positive += 1
                elif state == -1:
                    negative += 1
    return evaluated, positive, negative


@serial
def _hadamard_cap(platform, leg_max):
    """An upper bound of Hadamard's bound of K (:func:`twist_bound`) at any pose whose legs
    are all shorter than ``leg_max``: row i of K is ``(u, u x R m_i)`` with ``|u| < leg_max``,
    so its norm is below ``leg_max sqrt(1 + |m_i|^2)``. Padded far beyond rounding."""
    cap = 1.0
    for i in range(6):
        m2 = platform[i, 0] ** 2 + platform[i, 1] ** 2 + platform[i, 2] ** 2
        cap *= leg_max * math.sqrt(1.0 + m2)
    return cap * (1.0 + 1e-6)


@serial
def _y_range(c, dx2, prune2, ys, y_step):
    """The y nodes (padded by one) where all six legs can still be short enough at this x:
    ``(y + c_y)^2 <= prune2 - (x + c_x)^2`` for every leg; an empty range if none."""
    ny = ys.shape[0]
    if y_step <= 0.0:
        return 0, ny - 1
    y_lo = -np.inf
    y_hi = np.inf
    for i in range(6):
        radius = math.sqrt(max(prune2 - dx2[i], 0.0))
        y_lo = max(y_lo, -c[i, 1] - radius)
        y_hi = min(y_hi, -c[i, 1] + radius)
    if y_lo > y_hi:
        return 0, -1
    first = max(0, int(math.floor((y_lo - ys[0]) / y_step)) - 1)
    last = min(ny - 1, int(math.ceil((y_hi - ys[0]) / y_step)) + 1)
    return first, last


@serial
def _z_holes(c, dxy2, hole2, zs, z_step, holes):
    """Node ranges ``holes[:k]`` (inclusive, sorted by start) where some leg is certainly
    shorter than ``leg_min``; returns ``k``.

    Leg ``i`` is shorter than ``leg_min`` for ``|z + c_z| < r`` with ``r^2 = hole2 - dxy2``
    (``hole2`` is ``leg_min^2`` shrunk by the margin); the node range is shrunk by one node
    at each end, so rounding in the node positions can never drop a node that is inside.
    """
    if z_step <= 0.0:
        return 0
    k = 0
    for i in range(6):
        rest = hole2 - dxy2[i]
        if rest <= 0.0:
            continue
        r = math.sqrt(rest)
        first = int(math.ceil((-c[i, 2] - r - zs[0]) / z_step)) + 1
        last = int(math.floor((-c[i, 2] + r - zs[0]) / z_step)) - 1
        if first > last:
            continue
        j = k  # insertion by start: at most six ranges
        while j > 0 and holes[j - 1, 0] > first:
            holes[j, 0], holes[j, 1] = holes[j - 1, 0], holes[j - 1, 1]
            j -= 1
        holes[j, 0], holes[j, 1] = first, last
        k += 1
    return k


@serial
def _z_window(y, c, dx2, prune2, zs, z_step, dxy2):
    """The z nodes ``(first, last)`` (padded by one) where all six legs can still be short
    enough at ``y``; ``first > last`` when there is none. Fills ``dxy2`` on the way.

    A partial sum of squares only grows: once ``dx2 + (y + c_y)^2`` exceeds ``leg_max^2`` by
    the margin, the leg is out for every z.
    """
    z_lo = -np.inf
    z_hi = np.inf
    for i in range(6):
        uy = y + c[i, 1]
        dxy2[i] = dx2[i] + uy * uy
        if dxy2[i] > prune2:
            return 0, -1
        radius = math.sqrt(max(prune2 - dxy2[i], 0.0))
        z_lo = max(z_lo, -c[i, 2] - radius)
        z_hi = min(z_hi, -c[i, 2] + radius)
    if z_lo > z_hi:
        return 0, -1
    nz = zs.shape[0]
    if z_step <= 0.0:
        return 0, nz - 1
    first = max(0, int(math.floor((z_lo - zs[0]) / z_step)) - 1)
    last = min(nz - 1, int(math.ceil((z_hi - zs[0]) / z_step)) + 1)
    return first, last

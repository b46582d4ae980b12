"""The plain evaluation kernel: sgpgrid 0.2's, kept as the reference of the output-sensitive
kernel in :mod:`evaluate` (tests compare the two bit for bit; benchmarks time both).

The int8 cell state of every node of a 6-D box (docs/model.md 4).

The box is given by its node coordinates per axis. Orientation loops are outermost so the
rotation is computed once per orientation; positions are pruned with exact-preserving tests:
a partial sum of squares only grows, so once ``(x + c_x)^2`` (or ``+ (y + c_y)^2``) exceeds
``leg_max^2`` by a margin, that leg is out for every node below it and the node is skipped
without changing any result. Along z, the nodes outside the interval where all six legs can
still be shorter than ``leg_max`` (padded by one node) are skipped the same way.
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.kinematics import (
    anchor_offsets,
    det6,
    legs_inside,
    rotated_anchors,
    rotation,
    state_from_det,
    twist_rows,
)
from sgpgrid.model._kernels.octahedral import det_k_octahedral

# Relative margin on leg_max^2 for pruning: far above rounding, far below a cell width.
_PRUNE_MARGIN = 1e-9


@serial
def evaluate_block_plain(
    nodes, z_step, base, platform, leg_min, leg_max, tri_vertex, tri_legs, octa_scale, out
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

    Returns
    -------
    int
        Nodes whose six legs were inside the limits (the det K evaluations made).
    """
    xs, ys, zs, alphas, betas, gammas = nodes
    rot = np.empty((3, 3))
    rm = np.empty((6, 3))
    c = np.empty((6, 3))
    evaluated = 0
    for ia in range(alphas.shape[0]):
        for ib in range(betas.shape[0]):
            for ig in range(gammas.shape[0]):
                rotation(alphas[ia], betas[ib], gammas[ig], rot)
                rotated_anchors(rot, platform, rm)
                anchor_offsets(rm, base, c)
                evaluated += _positions(
                    xs,
                    ys,
                    zs,
                    z_step,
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
    return evaluated


@serial
def _positions(
    xs, ys, zs, z_step, rm, c, base, leg_min, leg_max, tri_vertex, tri_legs, octa_scale, out
):
    """States of the position nodes at one orientation (anchors ``rm``, offsets ``c``)."""
    k = np.empty((6, 6))
    m4 = np.empty((4, 4))
    dx2 = np.empty(6)
    window = np.empty(2, np.int64)
    prune2 = leg_max * leg_max * (1.0 + _PRUNE_MARGIN)
    evaluated = 0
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
        for iy in range(ys.shape[0]):
            if not _z_window(ys[iy], c, dx2, prune2, zs, z_step, window):
                continue
            for iz in range(window[0], window[1] + 1):
                y, z = ys[iy], zs[iz]
                if not legs_inside(x, y, z, c, leg_min, leg_max):
                    continue
                evaluated += 1
                bound = twist_rows(x, y, z, rm, c, k)
                if octa_scale != 0.0:
                    det = octa_scale * det_k_octahedral(x, y, z, rm, base, tri_vertex, tri_legs, m4)
                else:
                    det = det6(k)
                out[ix, iy, iz] = state_from_det(det, bound)
    return evaluated


@serial
def _z_window(y, c, dx2, prune2, zs, z_step, window):
    """The z nodes (padded by one) where all six legs can still be short enough at ``y``.

    A partial sum of squares only grows: once ``dx2 + (y + c_y)^2`` exceeds ``leg_max^2`` by
    the margin, the leg is out for every z. Returns False when no z node can be inside.
    """
    z_lo = -np.inf
    z_hi = np.inf
    for i in range(6):
        uy = y + c[i, 1]
        dxy2 = dx2[i] + uy * uy
        if dxy2 > prune2:
            return False
        radius = math.sqrt(max(prune2 - dxy2, 0.0))
        z_lo = max(z_lo, -c[i, 2] - radius)
        z_hi = min(z_hi, -c[i, 2] + radius)
    if z_lo > z_hi:
        return False
    nz = zs.shape[0]
    if z_step > 0.0:
        window[0] = max(0, int(math.floor((z_lo - zs[0]) / z_step)) - 1)
        window[1] = min(nz - 1, int(math.ceil((z_hi - zs[0]) / z_step)) + 1)
    else:
        window[0], window[1] = 0, nz - 1
    return True

"""Chunk evaluation kernel: the int8 cell state (SPEC 3) of every node of a 6-D box.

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
from sgpgrid._kernels.kinematics import (
    anchor_offsets,
    det6,
    legs_inside,
    rotated_anchors,
    rotation,
    state_from_det,
    twist_rows,
)

# Relative margin on leg_max^2 for pruning: far above rounding, far below a cell width.
_PRUNE_MARGIN = 1e-9


@serial
def det4(m):
    """Determinant of a 4 x 4 matrix by 2 x 2 minors (Laplace expansion on two rows)."""
    s0 = m[0, 0] * m[1, 1] - m[1, 0] * m[0, 1]
    s1 = m[0, 0] * m[1, 2] - m[1, 0] * m[0, 2]
    s2 = m[0, 0] * m[1, 3] - m[1, 0] * m[0, 3]
    s3 = m[0, 1] * m[1, 2] - m[1, 1] * m[0, 2]
    s4 = m[0, 1] * m[1, 3] - m[1, 1] * m[0, 3]
    s5 = m[0, 2] * m[1, 3] - m[1, 2] * m[0, 3]
    c5 = m[2, 2] * m[3, 3] - m[3, 2] * m[2, 3]
    c4 = m[2, 1] * m[3, 3] - m[3, 1] * m[2, 3]
    c3 = m[2, 1] * m[3, 2] - m[3, 1] * m[2, 2]
    c2 = m[2, 0] * m[3, 3] - m[3, 0] * m[2, 3]
    c1 = m[2, 0] * m[3, 2] - m[3, 0] * m[2, 2]
    c0 = m[2, 0] * m[3, 1] - m[3, 0] * m[2, 1]
    return s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0


@serial
def _cross_into(ax, ay, az, bx, by, bz, out, row):
    out[row, 0] = ay * bz - az * by
    out[row, 1] = az * bx - ax * bz
    out[row, 2] = ax * by - ay * bx


@serial
def det_k_octahedral(px, py, pz, rm, base, tri_vertex, tri_legs, m4):
    """det K / scale for a 3-3 (octahedral) mechanism by the 4 x 4 closed form (SPEC 2).

    ``tri_vertex[j]`` is a leg whose platform anchor is vertex j; ``tri_legs[j]`` are the two
    legs meeting at vertex j (their base anchors span the vertex's leg-pair plane).
    """
    v = np.empty((3, 3))
    for j in range(3):
        leg = tri_vertex[j]
        v[j, 0] = px + rm[leg, 0]
        v[j, 1] = py + rm[leg, 1]
        v[j, 2] = pz + rm[leg, 2]
    _cross_into(
        v[1, 0] - v[0, 0],
        v[1, 1] - v[0, 1],
        v[1, 2] - v[0, 2],
        v[2, 0] - v[0, 0],
        v[2, 1] - v[0, 1],
        v[2, 2] - v[0, 2],
        m4,
        0,
    )
    m4[0, 3] = -(m4[0, 0] * v[0, 0] + m4[0, 1] * v[0, 1] + m4[0, 2] * v[0, 2])
    for j in range(3):
        a = tri_legs[j, 0]
        b = tri_legs[j, 1]
        _cross_into(
            base[a, 0] - v[j, 0],
            base[a, 1] - v[j, 1],
            base[a, 2] - v[j, 2],
            base[b, 0] - v[j, 0],
            base[b, 1] - v[j, 1],
            base[b, 2] - v[j, 2],
            m4,
            j + 1,
        )
        m4[j + 1, 3] = -(m4[j + 1, 0] * v[j, 0] + m4[j + 1, 1] * v[j, 1] + m4[j + 1, 2] * v[j, 2])
    return det4(m4)


@serial
def evaluate_block(
    xs,
    ys,
    zs,
    alphas,
    betas,
    gammas,
    z_step,
    base,
    platform,
    leg_min,
    leg_max,
    octahedral,
    tri_vertex,
    tri_legs,
    octa_scale,
    out,
):
    """Write the state of every node of the box into ``out`` (shape of the six node arrays).

    ``out`` must be zeroed by the caller. ``z_step`` is the grid's z spacing (0 if one node).
    Returns the number of nodes whose legs were all inside the limits (work done).
    """
    rot = np.empty((3, 3))
    rm = np.empty((6, 3))
    c = np.empty((6, 3))
    k = np.empty((6, 6))
    m4 = np.empty((4, 4))
    dx2 = np.empty(6)
    dxy2 = np.empty(6)
    prune2 = leg_max * leg_max * (1.0 + _PRUNE_MARGIN)
    nz = zs.shape[0]
    evaluated = 0
    for ia in range(alphas.shape[0]):
        for ib in range(betas.shape[0]):
            for ig in range(gammas.shape[0]):
                rotation(alphas[ia], betas[ib], gammas[ig], rot)
                rotated_anchors(rot, platform, rm)
                anchor_offsets(rm, base, c)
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
                        y = ys[iy]
                        out_y = False
                        z_lo = -np.inf
                        z_hi = np.inf
                        for i in range(6):
                            uy = y + c[i, 1]
                            dxy2[i] = dx2[i] + uy * uy
                            if dxy2[i] > prune2:
                                out_y = True
                                break
                            radius = math.sqrt(max(prune2 - dxy2[i], 0.0))
                            z_lo = max(z_lo, -c[i, 2] - radius)
                            z_hi = min(z_hi, -c[i, 2] + radius)
                        if out_y or z_lo > z_hi:
                            continue
                        if z_step > 0.0:
                            k0 = max(0, int(math.floor((z_lo - zs[0]) / z_step)) - 1)
                            k1 = min(nz - 1, int(math.ceil((z_hi - zs[0]) / z_step)) + 1)
                        else:
                            k0, k1 = 0, nz - 1
                        for iz in range(k0, k1 + 1):
                            z = zs[iz]
                            if not legs_inside(x, y, z, c, leg_min, leg_max):
                                continue
                            evaluated += 1
                            bound = twist_rows(x, y, z, rm, c, k)
                            if octahedral:
                                det = octa_scale * det_k_octahedral(
                                    x, y, z, rm, base, tri_vertex, tri_legs, m4
                                )
                            else:
                                det = det6(k)
                            out[ix, iy, iz, ia, ib, ig] = state_from_det(det, bound)
    return evaluated

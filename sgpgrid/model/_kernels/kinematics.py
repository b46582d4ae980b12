"""Pose-level kinematics kernels (docs/model.md sections 1-4). Arrays and scalars only.

Conventions: a pose is ``(x, y, z, alpha, beta, gamma)``, ``R = Rz(alpha) Ry(beta) Rx(gamma)``;
``base`` and ``platform`` are ``(6, 3)`` anchor arrays in leg order, so leg ``i`` runs from
``base[i]`` to ``p + R platform[i]``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from sgpgrid._jit import parallel, serial

# det K within this fraction of Hadamard's bound is "singular to within rounding" (docs/model.md 4).
SINGULAR_RTOL = 1e-9


@serial
def rotation(alpha, beta, gamma, out):
    """Fill ``out`` (3 x 3) with Rz(alpha) @ Ry(beta) @ Rx(gamma) (paper Eq. 2, Z-Y-X)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    cg, sg = math.cos(gamma), math.sin(gamma)
    out[0, 0] = ca * cb
    out[0, 1] = ca * sb * sg - sa * cg
    out[0, 2] = ca * sb * cg + sa * sg
    out[1, 0] = sa * cb
    out[1, 1] = sa * sb * sg + ca * cg
    out[1, 2] = sa * sb * cg - ca * sg
    out[2, 0] = -sb
    out[2, 1] = cb * sg
    out[2, 2] = cb * cg


@serial
def rotated_anchors(rot, platform, out):
    """``out[i] = R @ platform[i]`` for the six platform anchors."""
    for i in range(6):
        for r in range(3):
            out[i, r] = (
                rot[r, 0] * platform[i, 0] + rot[r, 1] * platform[i, 1] + rot[r, 2] * platform[i, 2]
            )


@serial
def det6(matrix):
    """Determinant of a 6 x 6 matrix by Gaussian elimination with partial pivoting.

    Works on a copy; a local routine avoids a LAPACK call (and its allocation) per pose.
    """
    a = matrix.copy()
    det = 1.0
    for col in range(6):
        pivot = col
        best = abs(a[col, col])
        for row in range(col + 1, 6):
            if abs(a[row, col]) > best:
                best = abs(a[row, col])
                pivot = row
        if best == 0.0:
            return 0.0
        if pivot != col:
            for k in range(6):
                a[col, k], a[pivot, k] = a[pivot, k], a[col, k]
            det = -det
        det *= a[col, col]
        for row in range(col + 1, 6):
            # a quotient, not a reciprocal: 1 / pivot overflows for a subnormal pivot (and
            # 0 * inf is NaN), while |a[row, col]| <= |pivot| keeps the quotient in [-1, 1]
            f = a[row, col] / a[col, col]
            if f != 0.0:
                for k in range(col, 6):
                    a[row, k] -= f * a[col, k]
    return det


@serial
def anchor_offsets(rm, base, out):
    """``out[i] = R m_i - b_i``: leg ``i`` is ``p + out[i]`` at position ``p``."""
    for i in range(6):
        for r in range(3):
            out[i, r] = rm[i, r] - base[i, r]


@serial
def _twist_row(x, y, z, rm, offsets, i):
    """Row ``i`` of K at ``(x, y, z)``: ``u_i`` and ``u_i x R m_i``, and the row's norm."""
    ux = x + offsets[i, 0]
    uy = y + offsets[i, 1]
    uz = z + offsets[i, 2]
    mx = uy * rm[i, 2] - uz * rm[i, 1]
    my = uz * rm[i, 0] - ux * rm[i, 2]
    mz = ux * rm[i, 1] - uy * rm[i, 0]
    norm = math.sqrt(ux * ux + uy * uy + uz * uz + mx * mx + my * my + mz * mz)
    return ux, uy, uz, mx, my, mz, norm


@serial
def twist_rows(x, y, z, rm, offsets, out):
    """Fill ``out`` with K at position ``(x, y, z)``: rows ``[u_i, u_i x R m_i]`` (model.md 3).

    ``rm`` are the rotated platform anchors and ``offsets`` their :func:`anchor_offsets`.
    Returns Hadamard's bound ``prod_i |K_i|``, which makes the singularity test scale-free.
    """
    bound = 1.0
    for i in range(6):
        ux, uy, uz, mx, my, mz, norm = _twist_row(x, y, z, rm, offsets, i)
        out[i, 0], out[i, 1], out[i, 2] = ux, uy, uz
        out[i, 3], out[i, 4], out[i, 5] = mx, my, mz
        bound *= norm
    return bound


@serial
def twist_bound(x, y, z, rm, offsets):
    """Hadamard's bound of K at ``(x, y, z)``, as :func:`twist_rows` returns it (the same
    arithmetic, so the same bits), without filling K: for the 3-3 closed form."""
    bound = 1.0
    for i in range(6):
        bound *= _twist_row(x, y, z, rm, offsets, i)[6]
    return bound


@serial
def state_from_det(det, bound):
    """The aspect (docs/model.md 4): 0 if det K is zero to within rounding, else its sign."""
    if abs(det) <= SINGULAR_RTOL * bound:
        return 0
    return 1 if det > 0.0 else -1


@serial
def legs_inside(x, y, z, offsets, leg_min, leg_max):
    """Whether all six legs at position ``(x, y, z)`` lie in the open interval of limits."""
    for i in range(6):
        ux = x + offsets[i, 0]
        uy = y + offsets[i, 1]
        uz = z + offsets[i, 2]
        rho = math.sqrt(ux * ux + uy * uy + uz * uz)
        if not (leg_min < rho < leg_max):
            return False
    return True


@serial
def position_state(x, y, z, rm, offsets, leg_min, leg_max, k):
    """Cell state at position ``(x, y, z)`` of the orientation of ``rm``; ``k`` is scratch."""
    if not legs_inside(x, y, z, offsets, leg_min, leg_max):
        return 0
    bound = twist_rows(x, y, z, rm, offsets, k)
    return state_from_det(det6(k), bound)


@serial
def pose_anchors(pose, base, platform, rm, offsets):
    """Fill the rotated anchors ``rm`` and their :func:`anchor_offsets` for ``pose``."""
    rot = np.empty((3, 3))
    rotation(pose[3], pose[4], pose[5], rot)
    rotated_anchors(rot, platform, rm)
    anchor_offsets(rm, base, offsets)


@serial
def twist_jacobian(pose, base, platform, out):
    """Fill ``out`` with K at ``pose``; returns Hadamard's bound (see :func:`twist_rows`)."""
    rm = np.empty((6, 3))
    offsets = np.empty((6, 3))
    pose_anchors(pose, base, platform, rm, offsets)
    return twist_rows(pose[0], pose[1], pose[2], rm, offsets, out)


@serial
def det_k_pose(pose, base, platform):
    """(det K, Hadamard bound of K) at one pose."""
    k = np.empty((6, 6))
    bound = twist_jacobian(pose, base, platform, k)
    return det6(k), bound


@serial
def det_b_pose(pose, base, platform):
    """det B with B = dF/dx, F_i = |u_i|^2 - rho_i^2 (paper Eq. 11, Appendix B).

    Derivatives with respect to the Euler angles themselves, from the analytic partial
    derivatives of R = Rz Ry Rx (no finite differences).
    """
    ca, sa = math.cos(pose[3]), math.sin(pose[3])
    cb, sb = math.cos(pose[4]), math.sin(pose[4])
    cg, sg = math.cos(pose[5]), math.sin(pose[5])
    rz = np.array([[ca, -sa, 0.0], [sa, ca, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cg, -sg], [0.0, sg, cg]])
    drz = np.array([[-sa, -ca, 0.0], [ca, -sa, 0.0], [0.0, 0.0, 0.0]])
    dry = np.array([[-sb, 0.0, cb], [0.0, 0.0, 0.0], [-cb, 0.0, -sb]])
    drx = np.array([[0.0, 0.0, 0.0], [0.0, -sg, -cg], [0.0, cg, -sg]])
    rot = rz @ ry @ rx
    partials = (drz @ ry @ rx, rz @ dry @ rx, rz @ ry @ drx)
    b = np.empty((6, 6))
    for i in range(6):
        m = platform[i]
        u = pose[:3] + rot @ m - base[i]
        for c in range(3):
            b[i, c] = 2.0 * u[c]
        for k in range(3):
            b[i, 3 + k] = 2.0 * np.dot(u, partials[k] @ m)
    return det6(b)


@serial
def state_pose(pose, base, platform, leg_min, leg_max):
    """Cell state at one pose: +1 / -1 = legs inside limits and sign det K; 0 otherwise."""
    rm = np.empty((6, 3))
    offsets = np.empty((6, 3))
    k = np.empty((6, 6))
    pose_anchors(pose, base, platform, rm, offsets)
    return position_state(pose[0], pose[1], pose[2], rm, offsets, leg_min, leg_max, k)


def _ik(poses, base, platform, out):
    """Leg lengths (paper Eqs. 3-8, docs/model.md 1 pairing) for a batch of poses ``(N, 6)``."""
    for n in prange(poses.shape[0]):
        rm = np.empty((6, 3))
        offsets = np.empty((6, 3))
        pose_anchors(poses[n], base, platform, rm, offsets)
        for i in range(6):
            ux = poses[n, 0] + offsets[i, 0]
            uy = poses[n, 1] + offsets[i, 1]
            uz = poses[n, 2] + offsets[i, 2]
            out[n, i] = math.sqrt(ux * ux + uy * uy + uz * uz)


def _det_b(poses, base, platform, out):
    for n in prange(poses.shape[0]):
        out[n] = det_b_pose(poses[n], base, platform)


def _det_k(poses, base, platform, out_det, out_bound):
    for n in prange(poses.shape[0]):
        det, bound = det_k_pose(poses[n], base, platform)
        out_det[n] = det
        out_bound[n] = bound


def _state(poses, base, platform, leg_min, leg_max, out):
    for n in prange(poses.shape[0]):
        out[n] = state_pose(poses[n], base, platform, leg_min, leg_max)


# Each batch kernel twice: over the threads (prange) for large batches, and on the calling
# thread for small ones, where starting the thread pool costs more than the work (a single
# pose took milliseconds through the parallel kernel on a loaded machine).
ik_batch, ik_serial = parallel(_ik), serial(_ik)
det_b_batch, det_b_serial = parallel(_det_b), serial(_det_b)
det_k_batch, det_k_serial = parallel(_det_k), serial(_det_k)
state_batch, state_serial = parallel(_state), serial(_state)

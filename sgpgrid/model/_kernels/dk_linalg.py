"""Jitted helpers of the direct kinematics (DK): polynomial products, rigid-body frames, Newton.

docs/model.md, section 10.1: the elimination of Nanua, Waldron & Murthy (1990) and Innocenti &
Parenti-Castelli (1990) in :mod:`sgpgrid.model._kernels.dk` needs the polynomial products
here, and every root it finds is polished by the Newton iteration here.

Newton works on the six leg equations ``|p + R m_i - b_i| = l_i`` of any 6-6 geometry. The
unknown is the rigid motion (R, p), updated as ``p += dp``, ``R = exp([w]) R``: the 6 x 6
Jacobian in (dp, w) is the usual one of the mechanism (rows ``(n_i, (R m_i) x n_i)``), so it
is singular only at the mechanism's singularities, not at the Euler angles' gimbal lock.
Poses in and out are ``(x, y, z, alpha, beta, gamma)`` with R = Rz(alpha) Ry(beta) Rx(gamma).
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial


@serial
def conv(a, b):
    """Product of two polynomials given by ascending coefficients."""
    out = np.zeros(a.shape[0] + b.shape[0] - 1)
    for i in range(a.shape[0]):
        for k in range(b.shape[0]):
            out[i + k] += a[i] * b[k]
    return out


@serial
def conv2(a, b):
    """Product of two bivariate polynomials ``a[i, k] s1^i s3^k``."""
    out = np.zeros((a.shape[0] + b.shape[0] - 1, a.shape[1] + b.shape[1] - 1))
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            for m in range(b.shape[0]):
                for n in range(b.shape[1]):
                    out[i + m, k + n] += a[i, k] * b[m, n]
    return out


@serial
def cross3(a, b, out):
    """out = a x b (scalar code: numpy's generic versions cost compile and run time)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@serial
def mul_abt(a, b, out):
    """out = a @ b.T for 3 x 3 matrices."""
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[j, 0] + a[i, 1] * b[j, 1] + a[i, 2] * b[j, 2]


@serial
def rotation_zyx(alpha, beta, gamma):
    """Rz(alpha) @ Ry(beta) @ Rx(gamma)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    cb, sb = math.cos(beta), math.sin(beta)
    cg, sg = math.cos(gamma), math.sin(gamma)
    r = np.empty((3, 3))
    r[0, 0], r[0, 1], r[0, 2] = ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg
    r[1, 0], r[1, 1], r[1, 2] = sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg
    r[2, 0], r[2, 1], r[2, 2] = -sb, cb * sg, cb * cg
    return r


@serial
def wrap(a):
    """Angle in (-pi, pi]."""
    return a + 2.0 * math.pi if a <= -math.pi else a


@serial
def pose_from_rotation(rot, p, out):
    """Pose (x, y, z, alpha, beta, gamma), beta in [-pi/2, pi/2], from (R, p)."""
    out[0], out[1], out[2] = p[0], p[1], p[2]
    out[3] = wrap(math.atan2(rot[1, 0], rot[0, 0]))
    out[4] = math.atan2(-rot[2, 0], math.hypot(rot[0, 0], rot[1, 0]))
    out[5] = wrap(math.atan2(rot[2, 1], rot[2, 2]))


@serial
def residual(base, platform, legs, rot, p, res, jac):
    """Leg residuals ``rho_i - l_i`` into ``res``, Jacobian in (dp, w) into ``jac``; max |res|.

    Scalar code on purpose: small temporary arrays would dominate the DK's run time.
    """
    worst = 0.0
    for i in range(6):
        m0, m1, m2 = platform[i, 0], platform[i, 1], platform[i, 2]
        q0 = rot[0, 0] * m0 + rot[0, 1] * m1 + rot[0, 2] * m2
        q1 = rot[1, 0] * m0 + rot[1, 1] * m1 + rot[1, 2] * m2
        q2 = rot[2, 0] * m0 + rot[2, 1] * m1 + rot[2, 2] * m2
        v0, v1, v2 = p[0] + q0 - base[i, 0], p[1] + q1 - base[i, 1], p[2] + q2 - base[i, 2]
        rho = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        res[i] = rho - legs[i]
        worst = max(worst, abs(res[i]))
        u0, u1, u2 = v0 / rho, v1 / rho, v2 / rho
        jac[i, 0], jac[i, 1], jac[i, 2] = u0, u1, u2
        jac[i, 3], jac[i, 4], jac[i, 5] = q1 * u2 - q2 * u1, q2 * u0 - q0 * u2, q0 * u1 - q1 * u0
    return worst


@serial
def solve6(a, b, x, lu):
    """Solve a x = b (6 x 6, partial pivoting; ``lu`` 6 x 7 scratch); False if singular."""
    scale = 0.0
    for i in range(6):
        for k in range(6):
            lu[i, k] = a[i, k]
            scale = max(scale, abs(a[i, k]))
        lu[i, 6] = b[i]
    for col in range(6):
        piv = col
        for row in range(col + 1, 6):
            if abs(lu[row, col]) > abs(lu[piv, col]):
                piv = row
        if not abs(lu[piv, col]) > 1e-14 * scale:
            return False
        if piv != col:
            for k in range(col, 7):
                lu[col, k], lu[piv, k] = lu[piv, k], lu[col, k]
        for row in range(col + 1, 6):
            f = lu[row, col] / lu[col, col]
            for k in range(col + 1, 7):
                lu[row, k] -= f * lu[col, k]
    for row in range(5, -1, -1):
        acc = lu[row, 6]
        for k in range(row + 1, 6):
            acc -= lu[row, k] * x[k]
        x[row] = acc / lu[row, row]
    return True


@serial
def rotate(rot, w, step, out):
    """``out = exp([step w]) rot`` (Rodrigues), scalar code."""
    wx, wy, wz = step * w[0], step * w[1], step * w[2]
    th2 = wx * wx + wy * wy + wz * wz
    th = math.sqrt(th2)
    if th < 1e-8:  # series: sin th / th ~ 1, (1 - cos th) / th^2 ~ 1/2
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    # exp = I + a K + b K^2 with K = [w]x, K^2 = w w^T - th^2 I
    e00, e11, e22 = 1.0 + b * (wx * wx - th2), 1.0 + b * (wy * wy - th2), 1.0 + b * (wz * wz - th2)
    e01, e10 = b * wx * wy - a * wz, b * wx * wy + a * wz
    e02, e20 = b * wx * wz + a * wy, b * wx * wz - a * wy
    e12, e21 = b * wy * wz - a * wx, b * wy * wz + a * wx
    for k in range(3):
        r0, r1, r2 = rot[0, k], rot[1, k], rot[2, k]
        out[0, k] = e00 * r0 + e01 * r1 + e02 * r2
        out[1, k] = e10 * r0 + e11 * r1 + e12 * r2
        out[2, k] = e20 * r0 + e21 * r1 + e22 * r2


@serial
def sumsq(v):
    """Sum of squares (no temporary array)."""
    acc = 0.0
    for x in v:
        acc += x * x
    return acc


@serial
def newton(base, platform, legs, rot, p, max_iter, tol, accept, damped):
    """Newton on the leg equations from (rot, p), updated in place.

    Stops when max |res| <= ``tol``; returns True if the best residual reached is <= ``accept``
    (near a double root the convergence is only linear, so ``accept`` > ``tol``). ``damped``
    halves the step until ||res|| decreases (dk_near); undamped is the polishing mode.
    """
    # separate C-contiguous arrays: views of one buffer would compile extra specialisations
    res, jac, rest, jact = np.empty(6), np.empty((6, 6)), np.empty(6), np.empty((6, 6))
    dx, w, lu, rt, pt = np.empty(6), np.empty(3), np.empty((6, 7)), np.empty((3, 3)), np.empty(3)
    worst = residual(base, platform, legs, rot, p, res, jac)
    for it in range(max_iter):
        if worst <= tol or not math.isfinite(worst):
            break
        for i in range(6):
            rest[i] = -res[i]
        if not solve6(jac, rest, dx, lu):
            break
        norm0, step = sumsq(res), 1.0
        while True:
            for k in range(3):
                pt[k], w[k] = p[k] + step * dx[k], dx[3 + k]
            rotate(rot, w, step, rt)
            wt = residual(base, platform, legs, rt, pt, rest, jact)
            if not damped or sumsq(rest) < norm0 or step < 1e-3:
                break
            step *= 0.5
        if not math.isfinite(wt) or (damped and sumsq(rest) >= norm0):
            break  # diverged, or no descent along the Newton direction
        if not damped and wt >= worst and worst <= accept:
            break  # stagnating at rounding level: keep the better iterate
        if not damped and (wt > 10.0 * worst + legs[0] or (it >= 20 and wt > 1e6 * accept)):
            break  # a false start (complex root's real part): give up early
        rot[:, :], p[:] = rt, pt
        res[:], jac[:, :], worst = rest, jact, wt
    return worst <= accept


@serial
def triangle_frame(v0, v1, v2, f):
    """Right-handed orthonormal frame (columns of ``f``) of a non-degenerate triangle."""
    u, a, w = np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):
        u[k], a[k] = v1[k] - v0[k], v2[k] - v0[k]
    cross3(u, a, w)
    nu = math.sqrt(u[0] ** 2 + u[1] ** 2 + u[2] ** 2)
    nw = math.sqrt(w[0] ** 2 + w[1] ** 2 + w[2] ** 2)
    for k in range(3):
        u[k], w[k] = u[k] / nu, w[k] / nw
    cross3(w, u, a)
    for k in range(3):
        f[k, 0], f[k, 1], f[k, 2] = u[k], a[k], w[k]


@serial
def rigid_from_vertices(v, mv_frame, mv0, frame, scale, rot, p):
    """(R, p) into ``rot``, ``p``: platform vertices (frame ``mv_frame``, first ``mv0``) on ``v``.

    ``v`` is in the local, scaled base-plane frame; R and p are in the world.
    """
    w, fw = np.empty((3, 3)), np.empty((3, 3))
    for j in range(3):  # back to the world frame
        for k in range(3):
            w[j, k] = frame[3, k] + scale * (
                v[j, 0] * frame[0, k] + v[j, 1] * frame[1, k] + v[j, 2] * frame[2, k]
            )
    triangle_frame(w[0], w[1], w[2], fw)
    mul_abt(fw, mv_frame, rot)
    for k in range(3):
        p[k] = w[0, k] - (rot[k, 0] * mv0[0] + rot[k, 1] * mv0[1] + rot[k, 2] * mv0[2])

"""Jitted kernels of the direct kinematics (DK) of the octahedral (3-3) Stewart-Gough platform.

docs/model.md, section 10.1. Method: Nanua, Waldron & Murthy, "Direct kinematic solution of a
Stewart platform", IEEE Trans. Robot. Autom. 6(4), 1990; Innocenti & Parenti-Castelli, "Direct
position analysis of the Stewart platform mechanism", Mech. Mach. Theory 25(6), 1990.

Each platform vertex V_j is joined to two base points, so it lies on a circle about their axis:
``V_j = c_j + r_j (cos th_j e_j + sin th_j n)``, with ``e_j`` in the base plane and ``n`` its
normal. The three side lengths give three equations; with ``t_j = tan(th_j / 2)`` and
``s_j = t_j**2`` each is ``a + b s_i + c s_j + d s_i s_j + e t_i t_j = 0`` (no other odd
terms, because the axes lie in the base plane). Eliminating ``t_2`` (resultant of two
quadratics), then ``t_1 t_3`` (substituted from the third equation, whose square is
``s_1 s_3``) and ``s_3`` (resultant of two quadratics) leaves one polynomial of degree 16 in
``t_1`` that is even: degree 8 in ``s_1``. Its roots are the eigenvalues of the companion
matrix; each real ``s_1 >= 0`` gives the mirror pair ``th_1 = +-2 atan(sqrt(s_1))``. ``th_2``
and ``th_3`` are the common roots of the other two equations (circle-sphere intersections,
then the candidate pair that satisfies the third side), and every solution is polished by
Newton on the six leg equations.

Hard cases. Near-double real roots (two assembly modes about to merge) and multiple roots (several
solutions sharing th_1) come out of the eigenvalue solver as complex pairs with small imaginary
parts: roots with |Im| <= IMAG_TOL |root| are kept (real part), every (th_2, th_3) pair that
nearly closes the third side is tried, Newton decides, and converged poses are deduplicated
(also a double solution, which Newton pins down only to ~sqrt(eps), see ``is_new``). A vanishing
leading coefficient (a root th_1 = pi) is handled without any random rotation: the variable is
s_1 or 1 / s_1, whichever makes the larger end coefficient the leading one, so a vanishing end is
a zero eigenvalue (th_1 = pi or 0); if both ends vanish the degree is dropped and th_1 at infinity
is tried explicitly. No circle (|b_a - b_b| > l_a + l_b, ...) or no real root: no solution.
The companion eigenvalues come from a real Francis QR (``dk_eig.hqr``): numba's
``np.linalg.eigvals`` needs complex input for complex eigenvalues (a LAPACK zgeev per leg vector).

Kernels take arrays and scalars only. Geometry in the kernels is in the base-plane frame
(``frame`` rows: x axis, y axis, normal, origin) scaled by ``scale``; poses are in the world.
The typed public layer is :mod:`sgpgrid.model.direct_kinematics`.
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.dk_eig import companion_roots
from sgpgrid.model._kernels.dk_linalg import (
    conv,
    conv2,
    mul_abt,
    newton,
    pose_from_rotation,
    residual,
    rigid_from_vertices,
    rotate,
    rotation_zyx,
    triangle_frame,
)

MAX_SOL = 16  # the octahedral DK has at most 16 complex (hence real) solutions
IMAG_TOL = 5e-2  # near-multiple real roots come out as complex pairs with small imaginary parts
LEAD_TOL = 1e-13  # a coefficient below this (relative) counts as zero: a root at infinity
TANGENT_TOL = 1e-4  # circle-sphere: accept |cos| up to 1 + this (inexact roots near tangency)
PAIR_TOL = 0.05  # a (th_2, th_3) pair is a candidate if it closes the third side within 5 %
DEDUPE_TOL = 1e-8  # two polished poses closer than this (relative) are one solution
MERGE_TOL = 1e-5  # ... and closer than this if the midpoint is a solution too (see is_new)
POLISH_ITER = 40
# a polished pose is a solution if max |rho - l| <= ACCEPT * 1e-14 (1 + max l); looser would
# accept the real near-solutions (residual ~1e-10) of legs just beyond a double-root boundary
ACCEPT = 100.0


@serial
def circle(a, b, la, lb, c, e):
    """Circle of the vertex joined by legs ``la``, ``lb`` to base points ``a``, ``b`` (z = 0).

    Fills centre ``c`` and in-plane unit vector ``e`` (normal to the axis); returns the
    radius, or -1 when the two spheres do not meet in a circle (no assembly at all).
    """
    dx, dy = b[0] - a[0], b[1] - a[1]
    dd = math.sqrt(dx * dx + dy * dy)
    ux, uy = dx / dd, dy / dd
    s = (la * la - lb * lb + dd * dd) / (2.0 * dd)
    r2 = la * la - s * s
    c[0], c[1], c[2] = a[0] + s * ux, a[1] + s * uy, 0.0
    e[0], e[1], e[2] = -uy, ux, 0.0
    return math.sqrt(r2) if r2 > 0.0 else -1.0


@serial
def side_equation(ci, ei, ri, cj, ej, rj, d, out):
    """Coefficients of ``|V_i - V_j|^2 = d^2`` as (1, s_i, s_j, s_i s_j, t_i t_j) in ``out``."""
    dx, dy = ci[0] - cj[0], ci[1] - cj[1]
    a0 = dx * dx + dy * dy + ri * ri + rj * rj - d * d
    b0 = 2.0 * ri * (dx * ei[0] + dy * ei[1])  # cos th_i
    d0 = -2.0 * rj * (dx * ej[0] + dy * ej[1])  # cos th_j
    f0 = -2.0 * ri * rj * (ei[0] * ej[0] + ei[1] * ej[1])  # cos th_i cos th_j
    # sin th_i sin th_j has coefficient -2 ri rj (n.n = 1); cross terms vanish (e.n = 0)
    out[0] = a0 + b0 + d0 + f0
    out[1] = a0 - b0 + d0 - f0
    out[2] = a0 + b0 - d0 - f0
    out[3] = a0 - b0 - d0 + f0
    out[4] = -8.0 * ri * rj


@serial
def quadratic_resultant(h, k):
    """Resultant in s3 of ``sum_k h[:, k] s3^k`` and ``sum_k k[:, k] s3^k`` (Sylvester 4x4)."""
    a = conv(h[:, 2], k[:, 0]) - conv(h[:, 0], k[:, 2])
    b = conv(h[:, 2], k[:, 1]) - conv(h[:, 1], k[:, 2])
    c = conv(h[:, 1], k[:, 0]) - conv(h[:, 0], k[:, 1])
    return conv(a, a) - conv(b, c)


@serial
def dk_polynomial(f12, f23, f31):
    """Degree-8 polynomial in s1 = t1^2 (ascending) from the three side equations.

    ``f12`` is in (s1, s2), ``f23`` in (s2, s3), ``f31`` in (s3, s1), as ``side_equation``.
    """
    p2 = np.array([f12[2], f12[3]])  # F12 = p2(s1) t2^2 + e12 t1 t2 + p0(s1)
    p0 = np.array([f12[0], f12[1]])
    q2 = np.array([f23[1], f23[3]])  # F23 = q2(s3) t2^2 + e23 t3 t2 + q0(s3)
    q0 = np.array([f23[0], f23[2]])
    e12, e23, e31 = f12[4], f23[4], f31[4]
    x, o = np.empty((2, 2)), np.empty((2, 2))
    for i in range(2):
        for k in range(2):
            x[i, k] = p2[i] * q0[k] - p0[i] * q2[k]
            o[i, k] = -e12 * e23 * (p2[i] * q0[k] + p0[i] * q2[k])
    # Res_t2(F12, F23) = E(s1, s3) + t1 t3 O(s1, s3)
    e = conv2(x, x)
    e[:, 1] += e23 * e23 * conv(p0, p2)
    e[1, :] += e12 * e12 * conv(q0, q2)
    g = np.array([[f31[0], f31[1]], [f31[2], f31[3]]])  # F31 = G(s1, s3) + e31 t1 t3
    # t1 t3 = -G / e31 turns Res into H = 0; squaring it gives K = G^2 - e31^2 s1 s3 = 0
    h = e31 * e - conv2(g, o)
    k = conv2(g, g)
    k[1, 1] -= e31 * e31
    return quadratic_resultant(h, k)


@serial
def half_angles(q, out):
    """Real roots of ``q`` (ascending, degree <= 8 in s1) as angles th_1 = +-2 atan(sqrt s1).

    The variable is s1 or, when ``|q[0]| > |q[8]|``, u = 1 / s1 (so the leading coefficient is
    the larger end and a vanishing one is a root at zero, not at infinity). If both ends
    vanish, the degree is dropped and the root at infinity is added explicitly. Fills ``out``
    and returns the count, or -1 if the eigenvalue iteration failed.
    """
    rev = abs(q[0]) > abs(q[8])
    c = q[::-1].copy() if rev else q.copy()
    big = 0.0
    for v in c:
        big = max(big, abs(v))
    c /= big
    deg = 8
    while deg > 0 and abs(c[deg]) <= LEAD_TOL:
        deg -= 1
    n = 0
    if deg < 8:  # the chosen variable has a root at infinity: th_1 = 0 (rev) or pi
        out[n] = 0.0 if rev else math.pi
        n += 1
    wr, wi = np.zeros(deg + 1), np.zeros(deg + 1)
    if deg > 0 and not companion_roots(c, deg, wr, wi):
        return -1
    for i in range(1, deg + 1):
        size = max(1.0, math.hypot(wr[i], wi[i]))
        if abs(wi[i]) > IMAG_TOL * size or wr[i] < -IMAG_TOL * size:
            continue
        v = math.sqrt(max(wr[i], 0.0))
        th = 2.0 * math.atan2(1.0, v) if rev else 2.0 * math.atan(v)
        out[n] = th
        n += 1
        if 0.0 < th < math.pi:  # the mirror image; 0 and pi are their own
            out[n] = -th
            n += 1
    return n


@serial
def on_circle(c, e, r, th, out):
    """``out = c + r (cos th e + sin th n)`` with n = (0, 0, 1)."""
    ct, st = math.cos(th), math.sin(th)
    out[0] = c[0] + r * ct * e[0]
    out[1] = c[1] + r * ct * e[1]
    out[2] = r * st


@serial
def circle_sphere(c, e, r, p, d, out):
    """Angles of the points of circle (c, e, r) at distance d from p; returns their count."""
    w0, w1, w2 = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    a = w0 * e[0] + w1 * e[1]
    b = w2
    rho = math.hypot(a, b)
    if rho == 0.0:
        return 0
    kappa = (w0 * w0 + w1 * w1 + w2 * w2 + r * r - d * d) / (2.0 * r * rho)
    if abs(kappa) > 1.0 + TANGENT_TOL:
        return 0
    phi = math.atan2(b, a)
    delta = math.acos(min(1.0, max(-1.0, kappa)))
    out[0] = phi + delta
    out[1] = phi - delta
    return 1 if delta == 0.0 else 2


@serial
def candidate_pairs(cc, ee, rr, dd, th1, out):
    """Vertex triples for one th_1: ``out[k]`` (3 x 3, local frame); returns their count.

    th_2, th_3 are the common roots of the two equations in th_1 (circle 2, resp. 3, meets the
    sphere about V_1); every pair (of up to 4) that nearly closes the third side is kept, since
    several solutions can share th_1 (a multiple root, whose eigenvalues are inexact).
    """
    on_circle(cc[0], ee[0], rr[0], th1, out[0, 0])
    t2, t3 = np.empty(2), np.empty(2)
    n2 = circle_sphere(cc[1], ee[1], rr[1], out[0, 0], dd[0], t2)
    n3 = circle_sphere(cc[2], ee[2], rr[2], out[0, 0], dd[2], t3)
    n = 0
    for i in range(n2):
        for k in range(n3):
            out[n, 0] = out[0, 0]
            on_circle(cc[1], ee[1], rr[1], t2[i], out[n, 1])
            on_circle(cc[2], ee[2], rr[2], t3[k], out[n, 2])
            dist = math.sqrt(
                (out[n, 1, 0] - out[n, 2, 0]) ** 2
                + (out[n, 1, 1] - out[n, 2, 1]) ** 2
                + (out[n, 1, 2] - out[n, 2, 2]) ** 2
            )
            if abs(dist - dd[1]) < PAIR_TOL * dd[1]:
                n += 1
    return n


@serial
def vertex_circles(legs, bloc, vleg, vbase, scale, cc, ee, rr):
    """Fill the three vertex circles (local frame, scaled); False if one does not exist."""
    for j in range(3):
        la, lb = legs[vleg[j, 0]] / scale, legs[vleg[j, 1]] / scale
        rr[j] = circle(bloc[vbase[j, 0]], bloc[vbase[j, 1]], la, lb, cc[j], ee[j])
        if rr[j] <= 0.0:
            return False
    return True


@serial
def is_new(rot, p, sols_r, sols_p, n, base, platform, legs, tol, scale):
    """True if (rot, p) differs from the ``n`` solutions kept so far.

    Equal within DEDUPE_TOL, or close (MERGE_TOL) with the midpoint still a solution (to
    ACCEPT * tol): a double (singular) solution, which Newton pins down only to ~sqrt(eps).
    """
    res, jac, mid_r, mid_p = np.empty(6), np.empty((6, 6)), np.empty((3, 3)), np.empty(3)
    a, w = np.empty((3, 3)), np.empty(3)
    for k in range(n):
        dist = 0.0
        for i in range(3):
            dist = max(dist, abs(sols_p[k, i] - p[i]) / scale)
            for j in range(3):
                dist = max(dist, abs(sols_r[k, i, j] - rot[i, j]))
        if dist < DEDUPE_TOL:
            return False
        if dist < MERGE_TOL:
            mul_abt(rot, sols_r[k], a)  # small rotation from solution k: axis-angle ~ vee(a)
            w[0], w[1], w[2] = a[2, 1] - a[1, 2], a[0, 2] - a[2, 0], a[1, 0] - a[0, 1]
            rotate(sols_r[k], w, 0.25, mid_r)  # half of the rotation (vee(a) = 2 w)
            for i in range(3):
                mid_p[i] = 0.5 * (p[i] + sols_p[k, i])
            if residual(base, platform, legs, mid_r, mid_p, res, jac) <= ACCEPT * tol:
                return False
    return True


@serial
def sort_rows(x, lo, hi):
    """Insertion-sort rows lo..hi-1 of ``x`` by (z, x, y, alpha, beta, gamma)."""
    keys = (2, 0, 1, 3, 4, 5)
    for i in range(lo + 1, hi):
        row = x[i].copy()
        j = i - 1
        while j >= lo:
            k = 0
            while k < 5 and x[j, keys[k]] == row[keys[k]]:
                k += 1
            if x[j, keys[k]] <= row[keys[k]]:
                break
            x[j + 1] = x[j]
            j -= 1
        x[j + 1] = row


@serial
def polynomial_of_legs(legs, bloc, vleg, vbase, mv, scale, cc, ee, rr, dd):
    """Circles, sides and the degree-8 polynomial of one leg vector (empty: no circle)."""
    if not vertex_circles(legs, bloc, vleg, vbase, scale, cc, ee, rr):
        return np.zeros(0)
    for j in range(3):  # sides V0V1, V1V2, V2V0
        a, b = mv[j], mv[(j + 1) % 3]
        dd[j] = math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2) / scale
    f = np.empty((3, 5))
    for j in range(3):
        i, k = j, (j + 1) % 3
        side_equation(cc[i], ee[i], rr[i], cc[k], ee[k], rr[k], dd[j], f[j])
    return dk_polynomial(f[0], f[1], f[2])


@serial
def order_solutions(poses, side, n, out):
    """Copy the ``n`` poses to ``out``, upper ones first, each group sorted; returns n_upper."""
    n_up = 0
    for k in range(n):
        if side[k]:
            out[n_up] = poses[k]
            n_up += 1
    m = n_up
    for k in range(n):
        if not side[k]:
            out[m] = poses[k]
            m += 1
    sort_rows(out, 0, n_up)
    sort_rows(out, n_up, n)
    return n_up


@serial
def dk_solve(legs, base, platform, bloc, vleg, vbase, mv, frame, scale, out):
    """All real DK solutions of one leg vector of an octahedral mechanism.

    Fills ``out`` (MAX_SOL x 6 poses): first the upper solutions (platform origin on the
    positive side of the base plane), then the others, each group sorted by z, x, y, ...
    Returns (n_upper, n_lower); (0, 0) when the legs admit no assembly, (-1, 0) if the
    eigenvalue iteration failed.
    """
    cc, ee, rr, dd = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3)
    q = polynomial_of_legs(legs, bloc, vleg, vbase, mv, scale, cc, ee, rr, dd)
    if q.shape[0] == 0 or not (np.isfinite(np.sum(q)) and np.sum(np.abs(q)) > 0.0):
        return 0, 0
    ths = np.empty(2 * 8 + 1)
    nth = half_angles(q, ths)
    if nth < 0:
        return -1, 0
    mv_frame, rot, p = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    triangle_frame(mv[0], mv[1], mv[2], mv_frame)
    cand = np.empty((4, 3, 3))
    sols_r, sols_p = np.empty((MAX_SOL, 3, 3)), np.empty((MAX_SOL, 3))
    side, poses = np.empty(MAX_SOL, dtype=np.bool_), np.empty((MAX_SOL, 6))
    tol = 1e-14 * (1.0 + max(legs[0], legs[1], legs[2], legs[3], legs[4], legs[5]))
    n = 0
    for it in range(nth):
        for m in range(candidate_pairs(cc, ee, rr, dd, ths[it], cand)):
            rigid_from_vertices(cand[m], mv_frame, mv[0], frame, scale, rot, p)
            if not newton(base, platform, legs, rot, p, POLISH_ITER, tol, ACCEPT * tol, False):
                continue
            if n < MAX_SOL and is_new(rot, p, sols_r, sols_p, n, base, platform, legs, tol, scale):
                sols_r[n], sols_p[n] = rot, p
                pose_from_rotation(rot, p, poses[n])
                h = 0.0  # height of the platform origin above the base plane
                for k in range(3):
                    h += (p[k] - frame[3, k]) * frame[2, k]
                side[n] = h > 0.0
                n += 1
    n_up = order_solutions(poses, side, n, out)
    return n_up, n - n_up


@serial
def dk_batch(legs, base, platform, bloc, vleg, vbase, mv, frame, scale, out, count):
    """``dk_solve`` for each row of ``legs`` (m x 6): poses ``out[i]``, counts ``count[i]``."""
    for i in range(legs.shape[0]):
        nu, nl = dk_solve(legs[i], base, platform, bloc, vleg, vbase, mv, frame, scale, out[i])
        count[i, 0], count[i, 1] = nu, nl


@serial
def dk_near_kernel(legs, base, platform, guess, tol, max_iter, out):
    """Damped Newton from ``guess`` for any 6-6 geometry; pose in ``out``; True if converged."""
    rot = rotation_zyx(guess[3], guess[4], guess[5])
    p = guess[:3].copy()
    ok = newton(base, platform, legs, rot, p, max_iter, tol, tol, True)
    pose_from_rotation(rot, p, out)
    return ok

"""Enclosures for the certified motion check (docs/model.md 14.2): the pose, R and dR/dt,
the rows of J and dJ/dt and |u_i|^2 over a parameter interval, and the leg tests on them.

A motion is the straight segment ``p(t) = a + t (b - a)``, ``t`` in [0, 1], in pose coordinates;
``geo`` and ``lim`` come from :func:`sgpgrid.model._kernels.certify.motion_data`. Intervals are
``(lo, hi)`` tuples (sgpgrid.model._kernels.intervals).
"""

from __future__ import annotations

import math

from sgpgrid._jit import inlined, serial
from sgpgrid.model._kernels import intervals as iv
from sgpgrid.model._kernels.certify_layout import GBOX, GPT, SC
from sgpgrid.model._kernels.intervals import add, down, mul, scale, sub, up

# what :func:`enclose` computes
POINT, BOX, SLOPES = 0, 1, 2


# -- enclosures --------------------------------------------------------------------------------
@serial
def _pose(a, b, t0, t1, j):
    """Pose coordinate ``j`` over ``t`` in ``[t0, t1]`` and its t-derivative ``b_j - a_j``."""
    d = (down(b[j] - a[j]), up(b[j] - a[j]))  # within half an ulp of the exact difference
    return add(mul((t0, t1), d), iv.point(a[j])), d


@serial
def _dmul(a, da, b, db):
    """A product and its derivative (product rule)."""
    return mul(a, b), add(mul(da, b), mul(a, db))


@serial
def rotation(a, b, t0, t1, deriv):
    """R = Rz(alpha) Ry(beta) Rx(gamma) (docs/model.md 1.4) over the box, as 9 intervals in row
    order, and dR/dt (zeros unless ``deriv``). sin and cos of an angle linear in t have
    derivatives ``cos * d`` and ``-sin * d``."""
    qa, da = _pose(a, b, t0, t1, 3)
    qb, db = _pose(a, b, t0, t1, 4)
    qg, dg = _pose(a, b, t0, t1, 5)
    sa, ca = iv.sincos(qa)
    sb, cb = iv.sincos(qb)
    sg, cg = iv.sincos(qg)
    z = (0.0, 0.0)
    dsa = dca = dsb = dcb = dsg = dcg = z
    if deriv:
        dsa, dca = mul(ca, da), iv.neg(mul(sa, da))
        dsb, dcb = mul(cb, db), iv.neg(mul(sb, db))
        dsg, dcg = mul(cg, dg), iv.neg(mul(sg, dg))
    casb, dcasb = _dmul(ca, dca, sb, dsb)
    sasb, dsasb = _dmul(sa, dsa, sb, dsb)
    r00, d00 = _dmul(ca, dca, cb, dcb)
    p, dp = _dmul(casb, dcasb, sg, dsg)
    q, dq = _dmul(sa, dsa, cg, dcg)
    r01, d01 = iv.clamp1(sub(p, q)), sub(dp, dq)
    p, dp = _dmul(casb, dcasb, cg, dcg)
    q, dq = _dmul(sa, dsa, sg, dsg)
    r02, d02 = iv.clamp1(add(p, q)), add(dp, dq)
    r10, d10 = _dmul(sa, dsa, cb, dcb)
    p, dp = _dmul(sasb, dsasb, sg, dsg)
    q, dq = _dmul(ca, dca, cg, dcg)
    r11, d11 = iv.clamp1(add(p, q)), add(dp, dq)
    p, dp = _dmul(sasb, dsasb, cg, dcg)
    q, dq = _dmul(ca, dca, sg, dsg)
    r12, d12 = iv.clamp1(sub(p, q)), sub(dp, dq)
    r21, d21 = _dmul(cb, dcb, sg, dsg)
    r22, d22 = _dmul(cb, dcb, cg, dcg)
    rot = (r00, r01, r02, r10, r11, r12, iv.neg(sb), r21, r22)
    drot = (d00, d01, d02, d10, d11, d12, iv.neg(dsb), d21, d22)
    return rot, drot


@inlined
def _coordinate(rot, drot, r, geo, i, p, dp, deriv):
    """Coordinate ``r`` of u_i = p + R m_i - b_i and of the arm R (m_i - c), with their
    t-derivatives (``deriv`` only)."""
    u, arm, du, darm = p, (0.0, 0.0), dp, (0.0, 0.0)
    for k in range(3):
        mc = (geo[i, 6 + k], geo[i, 9 + k])
        u = add(u, scale(rot[3 * r + k], geo[i, 3 + k]))
        arm = add(arm, mul(rot[3 * r + k], mc))
        if deriv:
            du = add(du, scale(drot[3 * r + k], geo[i, 3 + k]))
            darm = add(darm, mul(drot[3 * r + k], mc))
    return add(u, iv.point(-geo[i, r])), arm, du, darm


@inlined
def _coordinate_point(rot, r, geo, i, p, rc):
    """:func:`_coordinate` at a point: the arm as ``R m_i - R c`` (``rc``), which shares
    ``R m_i`` with u_i (a thin enclosure loses nothing by the dependency)."""
    rm = scale(rot[3 * r], geo[i, 3])
    rm = add(rm, scale(rot[3 * r + 1], geo[i, 4]))
    rm = add(rm, scale(rot[3 * r + 2], geo[i, 5]))
    return add(add(p, rm), iv.point(-geo[i, r])), sub(rm, rc)


@serial
def _moment(u1, u2, a1, a2, w, si):
    """Coordinate of ``(u x arm) w s_i`` from the two other coordinates in cyclic order."""
    return scale(scale(sub(mul(u1, a2), mul(u2, a1)), w), si)


@serial
def _dmoment(u1, u2, a1, a2, du1, du2, da1, da2, w, si):
    """The t-derivative of :func:`_moment` (product rule)."""
    d = sub(add(mul(du1, a2), mul(u1, da2)), add(mul(du2, a1), mul(u2, da1)))
    return scale(scale(d, w), si)


@serial
def _rc(rot, r, c):
    """Coordinate ``r`` of ``R c`` for the float centre ``c`` (an exact vector)."""
    v = add(scale(rot[3 * r], c[0]), scale(rot[3 * r + 1], c[1]))
    return add(v, scale(rot[3 * r + 2], c[2]))


@serial
def enclose(a, b, t0, t1, geo, lim, mode, k, kd, g, s):
    """Enclosures over ``t`` in ``[t0, t1]`` of the segment ``a -> b`` (docs/model.md 14.2).

    The rows of ``J = diag(s) [u_i, (u_i x R (m_i - c)) w]`` go to ``k`` (lo, hi: 2 x 6 x 6),
    its t-derivative to ``kd``, |u_i|^2 and its derivative to ``g`` (4 x 6). ``J`` is K_n with
    row i scaled by ``s_i |u_i| > 0``. ``mode`` POINT (``t0 == t1``: the exact point) fills
    ``k`` and ``g[:2]`` and sets ``s_i`` to the float ``1 / |u_i|`` there; BOX fills all with
    the given ``s``; SLOPES all but ``k``.
    """
    deriv = mode != POINT
    w = lim[0]
    rot, drot = rotation(a, b, t0, t1, deriv)
    px, dx = _pose(a, b, t0, t1, 0)
    py, dy = _pose(a, b, t0, t1, 1)
    pz, dz = _pose(a, b, t0, t1, 2)
    rcx = rcy = rcz = (0.0, 0.0)
    if not deriv:
        rcx, rcy, rcz = _rc(rot, 0, lim[5:8]), _rc(rot, 1, lim[5:8]), _rc(rot, 2, lim[5:8])
    for i in range(6):
        if deriv:
            ux, ax, dux, dax = _coordinate(rot, drot, 0, geo, i, px, dx, deriv)
            uy, ay, duy, day = _coordinate(rot, drot, 1, geo, i, py, dy, deriv)
            uz, az, duz, daz = _coordinate(rot, drot, 2, geo, i, pz, dz, deriv)
        else:
            ux, ax = _coordinate_point(rot, 0, geo, i, px, rcx)
            uy, ay = _coordinate_point(rot, 1, geo, i, py, rcy)
            uz, az = _coordinate_point(rot, 2, geo, i, pz, rcz)
            dux = dax = duy = day = duz = daz = (0.0, 0.0)
        gg = add(add(iv.sqr(ux), iv.sqr(uy)), iv.sqr(uz))
        g[0, i], g[1, i] = gg
        if mode == POINT:
            s[i] = 1.0 / math.sqrt(0.5 * gg[0] + 0.5 * gg[1]) if gg[1] > 0.0 else 1.0
        si = s[i]
        if mode != SLOPES:
            k[0, i, 0], k[1, i, 0] = scale(ux, si)
            k[0, i, 1], k[1, i, 1] = scale(uy, si)
            k[0, i, 2], k[1, i, 2] = scale(uz, si)
            k[0, i, 3], k[1, i, 3] = _moment(uy, uz, ay, az, w, si)
            k[0, i, 4], k[1, i, 4] = _moment(uz, ux, az, ax, w, si)
            k[0, i, 5], k[1, i, 5] = _moment(ux, uy, ax, ay, w, si)
        if deriv:
            g[2, i], g[3, i] = iv.twice(add(add(mul(ux, dux), mul(uy, duy)), mul(uz, duz)))
            kd[0, i, 0], kd[1, i, 0] = scale(dux, si)
            kd[0, i, 1], kd[1, i, 1] = scale(duy, si)
            kd[0, i, 2], kd[1, i, 2] = scale(duz, si)
            kd[0, i, 3], kd[1, i, 3] = _dmoment(uy, uz, ay, az, duy, duz, day, daz, w, si)
            kd[0, i, 4], kd[1, i, 4] = _dmoment(uz, ux, az, ax, duz, dux, daz, dax, w, si)
            kd[0, i, 5], kd[1, i, 5] = _dmoment(ux, uy, ax, ay, dux, duy, dax, day, w, si)


# -- the legs (docs/model.md 14.5) ----------------------------------------------------------
@serial
def point_legs(vecs, lim):
    """+1 if every |u_i|^2 at the point is proven inside (leg_min^2, leg_max^2), -1 if one is
    proven outside (at or beyond a limit), else 0."""
    inside = 1
    for i in range(6):
        glo, ghi = vecs[GPT, i], vecs[GPT + 1, i]
        if glo >= lim[4] or ghi <= lim[1]:
            return -1
        if not (ghi < lim[3] and glo > lim[2]):
            inside = 0
    return inside


@serial
def box_legs(vecs, lim, r):
    """Over the box ``t_m +- r``: the smallest proven slack ``min(|u|^2 - leg_min^2, leg_max^2 -
    |u|^2)`` (> 0: every leg inside), from the naive enclosure intersected with the
    mean-value form ``g(t_m) + g'([t]) [-r, r]``; the largest slope term; and the largest
    ``s_i |u_i|`` (to turn bounds of J into bounds of K_n)."""
    worst = math.inf
    slope = 0.0
    factor = 0.0
    for i in range(6):
        spread = up(r * iv.mag((vecs[GBOX + 2, i], vecs[GBOX + 3, i])))
        lo = max(vecs[GBOX, i], down(vecs[GPT, i] - spread))
        hi = min(vecs[GBOX + 1, i], up(vecs[GPT + 1, i] + spread))
        slack = min(down(lo - lim[2]), down(lim[3] - hi))
        worst = min(worst, slack if slack > -math.inf else -math.inf)  # NaN: not inside
        slope = max(slope, spread)
        factor = max(factor, up(vecs[SC, i] * iv.sqrt((hi, hi))[1]))
    return worst, slope, factor


@serial
def _point_slack(vecs, lim):
    worst = math.inf
    for i in range(6):
        worst = min(worst, vecs[GPT, i] - lim[2], lim[3] - vecs[GPT + 1, i])
    return worst

"""The regularity test of the normalised Jacobian K_n and the margin's bounds for the certified
motion check (docs/model.md 14.3, 14.4): the point test, the box tests through the point's LU
and the lower bounds of the margin over a box.

The matrices and vectors live in the scratch arrays (sgpgrid.model._kernels.certify_layout);
:func:`point_test` leaves there what :func:`box_margin` reuses.
"""

from __future__ import annotations

import math

from sgpgrid._jit import serial
from sgpgrid.model._kernels import intervals as iv
from sgpgrid.model._kernels.certify_layout import (
    BHI,
    BLO,
    BMID,
    BRAD,
    CD,
    CM,
    DHI,
    DI,
    DLO,
    DMID,
    DRAD,
    GM,
    GPT,
    KHI,
    KLO,
    KMID,
    KRAD,
    LU,
    MV,
    NRM,
    PA,
    PE,
    PV,
    SC,
    TMP,
    VY,
    WT,
    WT2,
    XM,
    YM,
    ZB,
    ZM,
)
from sgpgrid.model._kernels.intervals import down, up

# box bounds of the margin (docs/model.md 14.4), bits of ``method``: a box is certified when
# the best of the chosen bounds is; DEFAULT_METHOD is the combination measured best (14.6)
TAYLOR, NAIVE, MEAN_VALUE, INTERSECTED, LIPSCHITZ, SLOPE, PERRON = 1, 2, 4, 8, 16, 32, 64
ALL_METHODS = 127
DEFAULT_METHOD = PERRON | SLOPE
# not a bound: with min_margin 0, run SLOPE only where the others do not certify the box (the
# planner's roadmap edges need the decision, not the best margin bound: docs/model.md 14.5)
DECIDE = 128
PERRON_STEPS = 2  # power steps for the scaling vector of PERRON


# -- the regularity test and the margin (docs/model.md 14.3, 14.4) -----------------------------
@serial
def _mid_rad(lo, hi, mid, rad):
    for i in range(6):
        for j in range(6):
            mid[i, j], rad[i, j] = iv.mid_rad((lo[i, j], hi[i, j]))


@serial
def point_test(mats, vecs, perm):
    """The regularity test of the point enclosure ``mats[KLO], mats[KHI]`` of J.

    Returns ``(sign, margin_lo, margin_hi, hat_delta, slack)``: the proven sign of det K (0 if
    not proven); proven bounds of the margin of J at the point (0 and inf when not proven);
    the delta of the float midpoint J^ itself; the underflow slack of the deltas. Leaves X,
    Y, perm, Z = X P^T J^ Y, C = Y X, |Y| 1 and the norms of C, X, Y for :func:`box_margin`.
    """
    _mid_rad(mats[KLO], mats[KHI], mats[KMID], mats[KRAD])
    x, y = mats[XM], mats[YM]
    det_p = iv.lu_inverses(mats[KMID], mats[LU], perm, x, y, vecs[DI])
    if det_p == 0:
        return 0, 0.0, math.inf, math.inf, 0.0
    sign = det_p
    for i in range(6):
        if y[i, i] < 0.0:
            sign = -sign
    iv.tri_product(x, mats[KMID], perm, y, mats[TMP], mats[ZM])
    iv.yx_product(y, x, mats[CM])
    iv.abs_row_sums(y, vecs[VY])
    vecs[NRM, 0], vecs[NRM, 1], vecs[NRM, 2] = iv.norm_inf(mats[CM]), iv.norm_inf(x), vecs[VY].max()
    n_iz, e_iz = iv.shifted_norm(mats[ZM], mats[ZM], 0.0)
    for i in range(6):
        s_hat = 0.0
        s_rad = 0.0
        for j in range(6):
            s_hat += iv.PRODUCT_ERROR * abs(mats[KMID, i, j]) * vecs[VY, j]
            s_rad += mats[KRAD, i, j] * vecs[VY, j]
        vecs[WT, i] = s_hat
        vecs[WT2, i] = s_rad
    n_hat = iv.abs_chain_norm(x, perm, vecs[WT])
    n_rad = iv.abs_chain_norm(x, perm, vecs[WT2])
    slack = iv.UNDERFLOW * (1.0 + vecs[NRM, 1]) * (1.0 + vecs[NRM, 2])
    hat = iv.INFLATE * (n_iz + e_iz + n_hat) + slack
    delta = iv.INFLATE * (n_iz + e_iz + n_hat + n_rad) + slack
    if not delta < 1.0:
        sign = 0
    lo, hi = _margins(vecs, delta, vecs[NRM, 1], vecs[NRM, 2])
    return sign, lo, hi, hat, slack


@serial
def _margins(vecs, delta, norm_x, norm_y):
    """Proven ``(lo, hi)`` of the margin 1 / ||A^-1||_inf over the matrices A of a test with
    this ``delta``, through the norms of X and Y it used (``(0, inf)`` unless delta < 1)."""
    if not delta < 1.0:
        return 0.0, math.inf
    ilo, ihi = iv.inverse_norm_bounds(vecs[NRM, 0], norm_x, norm_y, delta)
    lo = max(0.0, down(1.0 / ihi))
    hi = up(1.0 / ilo) if ilo > 0.0 else math.inf
    return lo, hi


@serial
def _chain(mats, vecs, perm, c_hat, c_slope, c_rad, c_drad, r, which):
    """``|| |X| P^T M |Y| ||_inf`` for ``M = c_hat |A^| + c_slope r |D^| + c_rad Rad +
    c_drad r Drad`` with ``A^, Rad`` the point (``which == 0``) or naive box (1) mid and
    radius, ``D^, Drad`` those of dJ/dt. Non-negative terms only."""
    a = mats[KMID] if which == 0 else mats[BMID]
    ar = mats[KRAD] if which == 0 else mats[BRAD]
    for i in range(6):
        s = 0.0
        for j in range(6):
            m = c_hat * abs(a[i, j]) + c_rad * ar[i, j]
            m += r * (c_slope * abs(mats[DMID, i, j]) + c_drad * mats[DRAD, i, j])
            s += m * vecs[VY, j]
        vecs[WT, i] = s
    return iv.abs_chain_norm(mats[XM], perm, vecs[WT])


@serial
def _naive_delta(mats, vecs, perm, slack, r, intersect):
    """The test of the naive enclosure of J over the box (``mats[BLO], [BHI]``), intersected
    with the mean-value enclosure if ``intersect``, through the point's X and Y."""
    for i in range(6):
        for j in range(6):
            lo, hi = mats[BLO, i, j], mats[BHI, i, j]
            if intersect:
                spread = iv.INFLATE * (
                    mats[KRAD, i, j] + r * (abs(mats[DMID, i, j]) + mats[DRAD, i, j])
                )
                lo = max(lo, down(mats[KMID, i, j] - spread))
                hi = min(hi, up(mats[KMID, i, j] + spread))
            mats[BMID, i, j], mats[BRAD, i, j] = iv.mid_rad((lo, hi))
    iv.tri_product(mats[XM], mats[BMID], perm, mats[YM], mats[TMP], mats[ZB])
    n_s, e_s = iv.shifted_norm(mats[ZB], mats[ZB], 0.0)
    n_n = _chain(mats, vecs, perm, iv.PRODUCT_ERROR, 0.0, 1.0, 0.0, 0.0, 1)
    return iv.INFLATE * (n_s + e_s + n_n) + slack


@serial
def _perron(mats, vecs, perm, r, slack):
    """The Taylor form's test in a diagonally scaled norm (docs/model.md 14.4).

    ``|I - Z(s)| <= M = |I - Z^| + r |G| + |X| P^T E |Y|`` entrywise over the box, with
    ``|E| <= PRODUCT_ERROR (|J^| + r |D^|) + Rad + r Drad``. For any positive v,
    ``theta = max_i (M v)_i / v_i`` bounds ``||D^-1 (I - Z) D||_inf`` for ``D = diag(v)``
    (and rho(M): Collatz-Wielandt); v comes from power steps. Returns ``(theta, ||Y D||,
    ||D^-1 X||)`` for the best v tried (``v = 1`` first: the plain norm).
    """
    x, y, a, e = mats[XM], mats[YM], mats[PA], mats[PE]
    pe = iv.PRODUCT_ERROR
    for i in range(6):
        for j in range(6):
            a[i, j] = abs((1.0 if i == j else 0.0) - mats[ZM, i, j]) + r * abs(mats[GM, i, j])
            e[i, j] = pe * (abs(mats[KMID, i, j]) + r * abs(mats[DMID, i, j]))
            e[i, j] += mats[KRAD, i, j] + r * mats[DRAD, i, j]
    v, mv, tmp = vecs[PV], vecs[MV], vecs[WT]
    v[:] = 1.0
    best, best_yd, best_dx = math.inf, math.inf, math.inf
    for _ in range(PERRON_STEPS):
        for k in range(6):  # tmp = E (|Y| v)
            s = 0.0
            for j in range(k, 6):
                s += abs(y[k, j]) * v[j]
            vecs[WT2, k] = s
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += e[i, j] * vecs[WT2, j]
            tmp[i] = s
        theta, vmax, vmin = 0.0, 0.0, math.inf
        for i in range(6):  # mv = A v + |X| P^T tmp
            s = tmp[perm[i]]
            for k in range(i):
                s += abs(x[i, k]) * tmp[perm[k]]
            for j in range(6):
                s += a[i, j] * v[j]
            mv[i] = s
            theta = max(theta, s / v[i])
            vmax, vmin = max(vmax, v[i]), min(vmin, v[i])
        theta = iv.INFLATE * theta + slack * vmax / vmin
        if theta < best:
            best = theta
            best_yd, best_dx = _scaled_norms(x, y, v)
        top = mv.max()
        if not top > 0.0:
            break
        for i in range(6):
            v[i] = max(mv[i] / top, 1e-6)  # any positive v is valid
    return best, best_yd, best_dx


@serial
def _scaled_norms(x, y, v):
    """``(||Y D||_inf, ||D^-1 X||_inf)`` for ``D = diag(v)``, rounded up (INFLATE)."""
    yd, dx = 0.0, 0.0
    for i in range(6):
        sy, sx = 0.0, 0.0
        for j in range(6):
            sy += abs(y[i, j]) * v[j]
            sx += abs(x[i, j])
        yd, dx = max(yd, sy), max(dx, sx / v[i])
    return iv.INFLATE * yd, iv.INFLATE * dx


@serial
def _slope_margin(mats, vecs, perm, r, hat_delta):
    """The margin of J over the box from J(t) = J^ + s D^ + E (docs/model.md 14.4): at least
    ``m(J^) (1 - r beta) - ||E||`` with ``beta >= ||J^^-1 D^||`` and ``|E| <= Rad + r Drad``;
    ``hat_delta`` is the point test's delta of the float matrix J^."""
    if not hat_delta < 1.0:
        return 0.0
    hat_lo = _margins(vecs, hat_delta, vecs[NRM, 1], vecs[NRM, 2])[0]
    c, d, out = mats[CM], mats[DMID], mats[CD]
    for i in range(6):
        for j in range(6):
            s = 0.0
            for k in range(6):
                s += c[i, k] * d[perm[k], j]
            out[i, j] = s
    norm_d = iv.norm_inf(d)
    # ||J^^-1 - C P^T|| <= ||Y|| ||X|| (GAMMA6 + delta / (1 - delta)), as in _margins
    q = iv.GAMMA6 + up(hat_delta / down(1.0 - hat_delta))
    spread = vecs[NRM, 2] * vecs[NRM, 1] * q
    beta = iv.INFLATE * (iv.norm_inf(out) + iv.GAMMA6 * vecs[NRM, 0] * norm_d + spread * norm_d)
    err = 0.0
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += mats[KRAD, i, j] + r * mats[DRAD, i, j]
        err = max(err, s)
    shrink = down(1.0 - up(r * beta))
    if not shrink > 0.0:
        return 0.0
    return down(down(hat_lo * shrink) - up(iv.INFLATE * err))


@serial
def box_margin(mats, vecs, perm, r, method, slack, point_lo, hat_delta):
    """A proven lower bound of the margin of J over the box ``t_m +- r`` (0 if none; > 0
    proves every J(t) regular), by the bounds whose bits are set in ``method``; and the
    smallest delta of a regularity test (inf if none ran), for the forecast of the box's
    radius (docs/model.md 14.4, 14.5). Every chosen bound runs, even when one already
    certifies the box: the motion's margin bound is the best of them (SLOPE's is the
    tightest on short boxes); only the search's DECIDE leaves SLOPE out where the others
    certify the box (:func:`~sgpgrid.model._kernels.certify_search._box_stage`)."""
    _mid_rad(mats[DLO], mats[DHI], mats[DMID], mats[DRAD])
    x, y, pe = mats[XM], mats[YM], iv.PRODUCT_ERROR
    delta = math.inf
    best = 0.0
    if method & (TAYLOR | PERRON):
        iv.tri_product(x, mats[DMID], perm, y, mats[TMP], mats[GM])
    if method & TAYLOR:
        n_s, e_s = iv.shifted_norm(mats[ZM], mats[GM], r)
        n_n = _chain(mats, vecs, perm, pe, pe, 1.0, 1.0, r, 0)
        delta = iv.INFLATE * (n_s + e_s + n_n) + slack
    if method & MEAN_VALUE:
        n_s, e_s = iv.shifted_norm(mats[ZM], mats[ZM], 0.0)
        n_n = _chain(mats, vecs, perm, pe, 1.0, 1.0, 1.0, r, 0)
        delta = min(delta, iv.INFLATE * (n_s + e_s + n_n) + slack)
    if method & NAIVE:
        delta = min(delta, _naive_delta(mats, vecs, perm, slack, r, False))
    if method & INTERSECTED:
        delta = min(delta, _naive_delta(mats, vecs, perm, slack, r, True))
    best = _margins(vecs, delta, vecs[NRM, 1], vecs[NRM, 2])[0]
    if method & PERRON:
        theta, norm_yd, norm_dx = _perron(mats, vecs, perm, r, slack)
        best = max(best, _margins(vecs, theta, norm_dx, norm_yd)[0])
        delta = min(delta, theta)
    if method & LIPSCHITZ:
        # Gastinel-Kahan: the margin is 1-Lipschitz in ||.||_inf of the matrix
        norm_d = 0.0
        for i in range(6):
            s = 0.0
            for j in range(6):
                s += abs(mats[DMID, i, j]) + mats[DRAD, i, j]
            norm_d = max(norm_d, s)
        best = max(best, down(point_lo - up(r * iv.INFLATE * norm_d)))
    if method & SLOPE:
        best = max(best, _slope_margin(mats, vecs, perm, r, hat_delta))
    return best, delta


# -- from J to K_n (docs/model.md 14.2) --------------------------------------------------------
@serial
def _point_margins(vecs, lo, hi):
    """Bounds of the margin of K_n from those of J at the point: ``K_n = diag(1 / (s_i
    |u_i|)) J``, so ``||K_n^-1||`` lies between ``||J^-1||`` times the smallest and the
    largest ``s_i |u_i|`` (docs/model.md 14.2)."""
    f_hi, f_lo = 0.0, math.inf
    for i in range(6):
        si = vecs[SC, i]
        f_hi = max(f_hi, up(si * iv.sqrt((vecs[GPT + 1, i], vecs[GPT + 1, i]))[1]))
        f_lo = min(f_lo, down(si * iv.sqrt((vecs[GPT, i], vecs[GPT, i]))[0]))
    low = max(0.0, down(lo / f_hi))
    high = up(hi / f_lo) if f_lo > 0.0 else math.inf
    return low, high

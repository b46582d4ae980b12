"""Certified motions (docs/model.md 14): the motion's data, the scratch arrays, the bisection
over the parameter and the batch kernels. Arrays and scalars.

A motion is the straight segment ``p(t) = a + t (b - a)``, ``t`` in [0, 1], in pose coordinates.
``geo`` and ``lim`` come from :func:`motion_data`, the scratch arrays from :func:`new_scratch`
(one set per thread: nothing is allocated per motion or per box; their layout is in
sgpgrid.model._kernels.certify_layout). Intervals are ``(lo, hi)`` tuples
(sgpgrid.model._kernels.intervals). The enclosures are in
sgpgrid.model._kernels.certify_enclose, the regularity test and the margin's bounds in
sgpgrid.model._kernels.certify_regularity, whose ``method`` bits (TAYLOR ... DEFAULT_METHOD)
this module re-exports.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from sgpgrid._jit import parallel, serial
from sgpgrid.model._kernels import intervals as iv
from sgpgrid.model._kernels.certify_enclose import (
    BOX,
    POINT,
    SLOPES,
    _point_slack,
    box_legs,
    enclose,
    point_legs,
)
from sgpgrid.model._kernels.certify_layout import (
    BHI,
    BLO,
    CM,
    DHI,
    DI,
    DLO,
    GBOX,
    GPT,
    KHI,
    KLO,
    KMID,
    LU,
    N_MATS,
    N_VECS,
    SC,
    XM,
    YM,
)
from sgpgrid.model._kernels.certify_regularity import ALL_METHODS as ALL_METHODS
from sgpgrid.model._kernels.certify_regularity import DEFAULT_METHOD as DEFAULT_METHOD
from sgpgrid.model._kernels.certify_regularity import (
    INTERSECTED,
    NAIVE,
    _point_margins,
    box_margin,
    point_test,
)
from sgpgrid.model._kernels.certify_regularity import LIPSCHITZ as LIPSCHITZ
from sgpgrid.model._kernels.certify_regularity import MEAN_VALUE as MEAN_VALUE
from sgpgrid.model._kernels.certify_regularity import PERRON as PERRON
from sgpgrid.model._kernels.certify_regularity import SLOPE as SLOPE
from sgpgrid.model._kernels.certify_regularity import TAYLOR as TAYLOR
from sgpgrid.model._kernels.intervals import down, mul, up

# outcomes
CERTIFIED, VIOLATION, UNDECIDED = 1, -1, 0
# reasons: why a motion is not certified (NONE for certified ones)
NONE, LEG, ASPECT, MARGIN, BOX_LIMIT, SINGULAR_START, RESOLUTION = 0, 1, 2, 3, 4, 5, 6
PENDING = 32  # failed boxes remembered before the start's sign is known
MAX_PIECES = 8  # a failed box is cut into at most this many pieces (14.5)


@serial
def platform_centre(platform):
    """The platform centre ``c`` (the float centroid of the anchors) and ``w = 1 / L`` (the
    float reciprocal of their mean distance from ``c``): docs/model.md 14.1."""
    c = np.zeros(3)
    for i in range(6):
        for k in range(3):
            c[k] += platform[i, k]
    c /= 6.0
    mean = 0.0
    for i in range(6):
        d2 = 0.0
        for k in range(3):
            d2 += (platform[i, k] - c[k]) ** 2
        mean += math.sqrt(d2)
    return c, 6.0 / mean


@serial
def motion_data(base, platform, leg_min, leg_max):
    """``geo`` (6, 12): base, platform, and an enclosure (lo, hi) of ``m_i - c``; ``lim`` (8,):
    ``w = 1 / L``, enclosures (lo, hi) of ``leg_min**2`` and ``leg_max**2``, and ``c``."""
    c, w = platform_centre(platform)
    geo = np.empty((6, 12))
    for i in range(6):
        for k in range(3):
            geo[i, k] = base[i, k]
            geo[i, 3 + k] = platform[i, k]
            diff = platform[i, k] - c[k]  # within half an ulp of the exact difference
            geo[i, 6 + k] = down(diff)
            geo[i, 9 + k] = up(diff)
    lim = np.empty(8)
    lim[0] = w
    lim[1], lim[2] = iv.sqr(iv.point(leg_min))
    lim[3], lim[4] = iv.sqr(iv.point(leg_max))
    lim[5:8] = c
    return geo, lim


@serial
def new_scratch(max_boxes):
    """Scratch arrays for one thread: ``(mats, vecs, perm, stack, rec_mats, rec_vecs,
    pending)``: the stack holds ``(t0, t1, record)`` per box; a record holds a split box's
    enclosures of dJ/dt (2 x 6 x 6) and of |u|^2, its derivative and the row scales (5 x 6),
    which its pieces inherit; ``pending`` the points of failed boxes before the start's
    sign is known (docs/model.md 14.5)."""
    return (
        np.zeros((N_MATS, 6, 6)),
        np.zeros((N_VECS, 6)),
        np.zeros(6, dtype=np.int64),
        np.zeros((MAX_PIECES * max_boxes + 2, 3)),
        np.zeros((max_boxes + 1, 2, 6, 6)),
        np.zeros((max_boxes + 1, 5, 6)),
        np.zeros((PENDING, 2)),
    )


# -- the bisection (docs/model.md 14.5) --------------------------------------------------------
@serial
def _point(a, b, t, geo, lim, mats, vecs):
    enclose(a, b, t, t, geo, lim, POINT, mats[KLO:KHI + 1], mats[DLO:DHI + 1],
            vecs[GPT:GPT + 2], vecs[SC])  # fmt: skip


@serial
def _pieces(leg_slack, leg_point, leg_spread, delta, bound, point_lo, target):
    """How many pieces to cut a failed box into: the first-order forecast of the width at
    which each failed test would pass (with a 0.8 safety factor), at least 2, at most
    MAX_PIECES. ``leg_point`` is the smallest slack of the legs at the point."""
    k = 2.0
    if not leg_slack > 0.0:
        if leg_point > 0.0:
            k = max(k, leg_spread / (0.8 * leg_point))
        return min(MAX_PIECES, int(math.ceil(k)))
    det_k = math.inf
    if delta < math.inf:
        det_k = delta / 0.8
    if point_lo > target:
        det_k = min(det_k, (point_lo - bound) / (0.8 * (point_lo - target)))
    if det_k < math.inf:
        k = max(k, det_k)
    return min(MAX_PIECES, int(math.ceil(k)))


@serial
def _point_stage(a, b, tm, geo, lim, mats, vecs, perm):
    """The point tests at ``tm``: ``(legs, sign, high, low_j, hat, slack)``: :func:`point_legs`,
    the proven sign of det K, a proven upper bound of the margin of K_n, and the point test's
    margin lower bound of J, delta of J^ and slack (for :func:`box_margin`)."""
    _point(a, b, tm, geo, lim, mats, vecs)
    legs = point_legs(vecs, lim)
    sign, lo_j, hi_j, hat, slack = point_test(mats, vecs, perm)
    return legs, sign, _point_margins(vecs, lo_j, hi_j)[1], lo_j, hat, slack


@serial
def _box_stage(lim, r, min_margin, method, mats, vecs, perm, low_j, hat, slack):
    """The box tests with the enclosures in ``mats`` and ``vecs``: ``(bound, pieces)``: the
    proven margin lower bound of K_n over the box and 0 if the box is certified (every leg
    inside, every K_n(t) regular, so with the sign at t_m, and margin >= min_margin), else
    0 and the number of pieces to cut the box into."""
    leg_slack, spread, factor = box_legs(vecs, lim, r)
    bound_j, delta = 0.0, math.inf
    if leg_slack > 0.0:
        bound_j, delta = box_margin(mats, vecs, perm, r, method, slack, low_j, hat)
        bound = max(0.0, down(bound_j / factor))
        if bound > 0.0 and bound >= min_margin:
            return bound, 0
    target = max(min_margin, 0.0) * factor
    return 0.0, _pieces(leg_slack, _point_slack(vecs, lim), spread, delta, bound_j, low_j, target)


@serial
def _load_record(rec_mats, rec_vecs, idx, mats, vecs):
    """The enclosures of dJ/dt and |u|^2 of a split box, for one of its pieces: dJ/dt rescaled
    to the piece's row scales (``J = diag(s) K~``, so ``J'_piece = diag(s / s_box) J'_box``)."""
    for i in range(6):
        ratio = vecs[SC, i] / rec_vecs[idx, 4, i]
        q = (down(ratio), up(ratio))
        for j in range(6):
            mats[DLO, i, j], mats[DHI, i, j] = mul(
                (rec_mats[idx, 0, i, j], rec_mats[idx, 1, i, j]), q
            )
        for row in range(4):
            vecs[GBOX + row, i] = rec_vecs[idx, row, i]


@serial
def _save_record(rec_mats, rec_vecs, idx, mats, vecs):
    for i in range(6):
        for j in range(6):
            rec_mats[idx, 0, i, j], rec_mats[idx, 1, i, j] = mats[DLO, i, j], mats[DHI, i, j]
        for row in range(4):
            rec_vecs[idx, row, i] = vecs[GBOX + row, i]
        rec_vecs[idx, 4, i] = vecs[SC, i]


@serial
def _start_verdict(a, b, geo, lim, min_margin, scratch, waiting, sign, tm):
    """The start tested as a point, once the first boxes at t = 0 failed: ``(reason, s0,
    witness, witness_margin)``, reason NONE if nothing is wrong (then s0 is its sign)."""
    mats, vecs, perm, pending = scratch[0], scratch[1], scratch[2], scratch[6]
    legs, s0, high, _, _, _ = _point_stage(a, b, 0.0, geo, lim, mats, vecs, perm)
    if legs < 0:
        return LEG, s0, 0.0, high if s0 != 0 else math.nan
    if s0 == 0:
        return SINGULAR_START, 0, math.nan, math.nan
    if high < min_margin:
        return MARGIN, s0, 0.0, high
    j = _against_start(pending, waiting, s0)
    if j >= 0 or sign == -s0:
        return ASPECT, s0, pending[j, 0] if j >= 0 else tm, math.nan
    return NONE, s0, math.nan, math.nan


@serial
def _against_start(pending, count, s0):
    """The first remembered point whose proven sign is not the start's, or -1."""
    for j in range(count):
        if pending[j, 1] == -s0:
            return j
    return -1


@serial
def _test_box(a, b, t0, t1, r, parent, geo, lim, min_margin, method, scratch, point):
    """The box tests, with the inherited enclosures first (if any) and then the box's own:
    ``(bound, pieces, own)`` as in :func:`_box_stage`, and whether its own were computed."""
    mats, vecs, perm, rec_mats, rec_vecs = (
        scratch[0],
        scratch[1],
        scratch[2],
        scratch[4],
        scratch[5],
    )
    low_j, hat, slack = point
    bound, k = 0.0, 2
    if parent >= 0:
        _load_record(rec_mats, rec_vecs, parent, mats, vecs)
        bound, k = _box_stage(lim, r, min_margin, method, mats, vecs, perm, low_j, hat, slack)
        if k == 0:
            return bound, 0, False
    mode = BOX if method & (NAIVE | INTERSECTED) else SLOPES
    enclose(a, b, t0, t1, geo, lim, mode, mats[BLO : BHI + 1], mats[DLO : DHI + 1],
            vecs[GBOX : GBOX + 4], vecs[SC])  # fmt: skip
    bound, k = _box_stage(lim, r, min_margin, method, mats, vecs, perm, low_j, hat, slack)
    return bound, k, True


@serial
def certify_segment(a, b, geo, lim, min_margin, max_boxes, method, scratch):
    """Certify the segment ``a -> b`` (docs/model.md 14.5).

    Returns ``(outcome, sign, reason, witness, margin, witness_margin, boxes)``: CERTIFIED,
    VIOLATION or UNDECIDED; the proven sign of det K(a) (0 if not proven); why it is not
    certified (NONE, LEG, ASPECT, MARGIN, BOX_LIMIT, SINGULAR_START, RESOLUTION); the witness
    t of a violation (NaN if none); the proven lower bound of the margin over the motion
    (CERTIFIED only, else 0); a proven upper bound of the margin at the witness (NaN if
    none); the boxes examined.

    Depth first, left to right, on an explicit stack, so the first certified box contains
    t = 0 and gives the start's sign; the start is tested on its own only if a box at t = 0
    other than [0, 1] fails. Pieces inherit their box's enclosures of dJ/dt and |u|^2.
    """
    mats, vecs, perm, stack, rec_mats, rec_vecs, pending = scratch
    nan = math.nan
    s0, waiting, records = 0, 0, 0
    stack[0, 0], stack[0, 1], stack[0, 2] = 0.0, 1.0, -1.0
    top, boxes, lowest = 1, 0, math.inf
    while top > 0:
        if boxes >= max_boxes:
            return UNDECIDED, s0, BOX_LIMIT, nan, 0.0, nan, boxes
        top -= 1
        t0, t1, parent = stack[top, 0], stack[top, 1], int(stack[top, 2])
        tm = 0.5 * t0 + 0.5 * t1
        boxes += 1
        if not (t0 < tm < t1):
            return UNDECIDED, s0, RESOLUTION, nan, 0.0, nan, boxes
        legs, sign, high, low_j, hat, slack = _point_stage(a, b, tm, geo, lim, mats, vecs, perm)
        if legs < 0 or (sign != 0 and high < min_margin) or (s0 != 0 and sign == -s0):
            reason = LEG if legs < 0 else (MARGIN if high < min_margin else ASPECT)
            return VIOLATION, s0, reason, tm, 0.0, high if sign != 0 else nan, boxes
        bound, k, own = 0.0, 2, False
        if sign != 0:
            r = up(max(tm - t0, t1 - tm))
            point = (low_j, hat, slack)
            bound, k, own = _test_box(a, b, t0, t1, r, parent, geo, lim, min_margin, method,
                                      scratch, point)  # fmt: skip
        if k == 0 and s0 == 0:  # the first certified box: it contains t = 0
            s0 = sign
            j = _against_start(pending, waiting, s0)
            if j >= 0:
                return VIOLATION, s0, ASPECT, pending[j, 0], 0.0, nan, boxes
        if k == 0:
            lowest = min(lowest, bound)
            continue
        if s0 == 0 and ((t0 == 0.0 and boxes > 1) or waiting == PENDING):
            reason, s0, witness, wm = _start_verdict(a, b, geo, lim, min_margin, scratch,
                                                     waiting, sign, tm)  # fmt: skip
            if reason != NONE:
                outcome = UNDECIDED if reason == SINGULAR_START else VIOLATION
                return outcome, s0, reason, witness, 0.0, wm, boxes
        if s0 == 0 and sign != 0:
            pending[waiting, 0], pending[waiting, 1] = tm, sign
            waiting += 1
        if own:
            _save_record(rec_mats, rec_vecs, records, mats, vecs)
            parent, records = records, records + 1
        top = _push(stack, top, t0, t1, k, parent)
    return CERTIFIED, s0, NONE, nan, lowest, nan, boxes


@serial
def _push(stack, top, t0, t1, k, record):
    """Push ``[t0, t1]`` cut into ``k`` pieces, rightmost first (into 2 at its midpoint if
    the cuts would not be strictly increasing floats), each with the box's ``record``; the
    pieces cover ``[t0, t1]``."""
    width = t1 - t0
    for j in range(1, k):
        if not (t0 + width * (j - 1) / k < t0 + width * j / k < t1):
            k = 2
            break
    hi = t1
    for j in range(k - 1, -1, -1):
        lo = t0 + width * j / k if j > 0 else t0
        if k == 2 and j == 1:
            lo = 0.5 * t0 + 0.5 * t1
        stack[top, 0], stack[top, 1], stack[top, 2] = lo, hi, record
        hi = lo
        top += 1
    return top


@serial
def certify_serial(starts, ends, geo, lim, min_margin, max_boxes, method, repeat, out, boxes):
    """:func:`certify_segment` for each row on one thread, ``repeat`` times each (for timing);
    ``out`` (n, 6): outcome, sign, reason, witness, margin, witness_margin; ``boxes`` (n,)."""
    scratch = new_scratch(max_boxes)
    for n in range(starts.shape[0]):
        for _ in range(repeat):
            outcome, sign, reason, witness, margin, wmargin, count = certify_segment(
                starts[n], ends[n], geo, lim, min_margin, max_boxes, method, scratch
            )
        out[n, 0], out[n, 1], out[n, 2] = outcome, sign, reason
        out[n, 3], out[n, 4], out[n, 5] = witness, margin, wmargin
        boxes[n] = count


@parallel
def certify_batch(starts, ends, geo, lim, min_margin, max_boxes, method, out, boxes):
    """:func:`certify_serial` over the threads: one scratch per block of rows."""
    n = starts.shape[0]
    blocks = min(n, 8 * numba.get_num_threads())
    for blk in prange(blocks):
        lo = blk * n // blocks
        hi = (blk + 1) * n // blocks
        certify_serial(starts[lo:hi], ends[lo:hi], geo, lim, min_margin, max_boxes, method, 1,
                       out[lo:hi], boxes[lo:hi])  # fmt: skip


# -- the margin at poses (docs/model.md 14.1) ------------------------------------------------
@serial
def margin_serial(poses, geo, lim, out):
    """The margin at each pose: ``out[n] = (value, lo, hi, sign)``: the float value
    ``1 / ||Y X||_inf`` (0 where the LU breaks down), proven bounds (0, inf if not proven)
    and the proven sign of det K (0 if not proven)."""
    mats, vecs, perm = new_scratch(0)[:3]
    for n in range(poses.shape[0]):
        _point(poses[n], poses[n], 0.0, geo, lim, mats, vecs)
        sign, lo_j, hi_j, _, _ = point_test(mats, vecs, perm)
        lo, hi = _point_margins(vecs, lo_j, hi_j)
        value = 0.0
        if iv.lu_inverses(mats[KMID], mats[LU], perm, mats[XM], mats[YM], vecs[DI]) != 0:
            # at the point, J is K_n with rows scaled by s_i |u_i| = 1 to rounding
            iv.yx_product(mats[YM], mats[XM], mats[CM])
            value = 1.0 / iv.norm_inf(mats[CM])
        out[n, 0], out[n, 1], out[n, 2], out[n, 3] = value, lo, hi, sign


@parallel
def margin_batch(poses, geo, lim, out):
    n = poses.shape[0]
    blocks = min(n, 8 * numba.get_num_threads())
    for blk in prange(blocks):
        lo = blk * n // blocks
        hi = (blk + 1) * n // blocks
        margin_serial(poses[lo:hi], geo, lim, out[lo:hi])

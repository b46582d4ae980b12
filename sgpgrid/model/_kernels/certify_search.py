"""The search over the motion's parameter for the certified motion check (docs/model.md 14.5):
the point and box stages and the covering of [0, 1] by certified boxes. Arrays and scalars.

A motion is the straight segment ``p(t) = a + t (b - a)``, ``t`` in [0, 1], in pose coordinates;
``geo`` and ``lim`` come from :func:`sgpgrid.model._kernels.certify.motion_data` and the scratch
arrays from :func:`sgpgrid.model._kernels.certify.new_scratch` (layout in
sgpgrid.model._kernels.certify_layout).
"""

from __future__ import annotations

import math

from sgpgrid._jit import borrowed, serial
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
    DHI,
    DLO,
    GBOX,
    GPT,
    KHI,
    KLO,
    SC,
)
from sgpgrid.model._kernels.certify_regularity import (
    DECIDE,
    INTERSECTED,
    NAIVE,
    SLOPE,
    _point_margins,
    _slope_margin,
    box_margin,
    point_test,
)
from sgpgrid.model._kernels.intervals import down, mul, up

# outcomes
CERTIFIED, VIOLATION, UNDECIDED = 1, -1, 0
# reasons: why a motion is not certified (NONE for certified ones)
NONE, LEG, ASPECT, MARGIN, BOX_LIMIT, SINGULAR_START, RESOLUTION = 0, 1, 2, 3, 4, 5, 6
PENDING = 32  # proven signs remembered before the start's sign is known
# the forecast of a box's radius (docs/model.md 14.5): aim at this share of the limit a failed
# or passed test predicts, grow by at most GROWTH per box, and give up on a box's core below
# CORE_SHARE of its radius (cut the box in two instead)
AIM, GROWTH, CORE_SHARE = 0.8, 2.0, 1.0 / 16.0
WHOLE = 0.75  # a forecast box over this share of its stretch takes the whole stretch
WINDOW = 2.0  # a box inherits a window's enclosures only if it is at least 1 / WINDOW of it
# the first box's radius: [0, 1/2], as few roadmap edges pass in one box that a failed first
# box spanning [0, 1] would cost three (its core and two ends) where two halves pass; a motion
# of zero length (a pose) takes the whole of [0, 1]
FIRST = 0.25


@serial
def _point(a, b, t, geo, lim, mats, vecs):
    enclose(a, b, t, t, geo, lim, POINT, mats[KLO:KHI + 1], mats[DLO:DHI + 1],
            vecs[GPT:GPT + 2], vecs[SC])  # fmt: skip


@serial
def point_stage(a, b, tm, geo, lim, mats, vecs, perm):
    """The point tests at ``tm``: ``(legs, sign, high, low_j, hat, slack)``: :func:`point_legs`,
    the proven sign of det K, a proven upper bound of the margin of K_n, and the point test's
    margin lower bound of J, delta of J^ and slack (for :func:`box_margin`)."""
    _point(a, b, tm, geo, lim, mats, vecs)
    legs = point_legs(vecs, lim)
    sign, lo_j, hi_j, hat, slack = point_test(mats, vecs, perm)
    return legs, sign, _point_margins(vecs, lo_j, hi_j)[1], lo_j, hat, slack


@serial
def _box_stage(lim, r, min_margin, method, mats, vecs, perm, point):
    """The box tests over ``t_m +- r`` with the enclosures in ``mats`` and ``vecs``:
    ``(bound, share)``: the proven margin lower bound of K_n over the box if it is certified
    (every leg inside, every K_n(t) regular, so with the sign at t_m, and margin >=
    min_margin), else 0; and the forecast of the radius that would just pass, as a share of
    ``r`` (first order in r, docs/model.md 14.5). With DECIDE in ``method`` and no
    min_margin, SLOPE runs only if the other bounds do not certify the box: the same
    decision and forecast, perhaps a lower bound (docs/model.md 14.4)."""
    low_j, hat, slack = point
    leg_slack, spread, factor = box_legs(vecs, lim, r)
    if not leg_slack > 0.0:
        point_slack = _point_slack(vecs, lim)
        return 0.0, point_slack / spread if point_slack > 0.0 and spread > 0.0 else 0.0
    share = point_slack_share(_point_slack(vecs, lim), leg_slack)
    target = max(min_margin, 0.0) * factor
    lazy = (method & DECIDE) != 0 and (method & SLOPE) != 0 and not target > 0.0
    bound_j, delta = box_margin(mats, vecs, perm, r, method & ~SLOPE if lazy else method, slack,
                                low_j, hat)  # fmt: skip
    if lazy and not down(bound_j / factor) > 0.0:  # the decision SLOPE could change
        bound_j = max(bound_j, _slope_margin(mats, vecs, perm, r, hat))
    if delta > 0.0:
        share = min(share, 1.0 / delta)  # the test's delta grows about linearly in r
    if target > 0.0 and bound_j > 0.0 and low_j > target and bound_j < low_j:  # regular
        share = min(share, (low_j - target) / (low_j - bound_j))
    bound = max(0.0, down(bound_j / factor))
    if bound > 0.0 and bound >= min_margin:
        return bound, share
    return 0.0, share


@serial
def point_slack_share(point_slack, box_slack):
    """The radius share at which the legs' slack, linear in r, would reach zero."""
    used = point_slack - box_slack
    return point_slack / used if used > 0.0 else math.inf


@serial
def _load_record(rec_mats, rec_vecs, idx, mats, vecs):
    """The enclosures of dJ/dt and |u|^2 over a window, for a box inside it: dJ/dt rescaled to
    the box's row scales (``J = diag(s) K~``, so ``J'_box = diag(s / s_window) J'_window``)."""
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
def _test_box(a, b, lo, hi, t, r, parent, geo, lim, min_margin, method, scratch, point):
    """The box ``t +- r`` (inside ``[lo, hi]``) tested with the window's enclosures first (if
    any) and then with its own over ``[lo, hi]``: ``(bound, share, own)`` as in
    :func:`_box_stage`, and whether its own were computed (then they are in the scratch)."""
    mats, vecs, perm, rec_mats, rec_vecs = (
        scratch[0],
        scratch[1],
        scratch[2],
        scratch[4],
        scratch[5],
    )
    if parent >= 0:
        _load_record(rec_mats, rec_vecs, parent, mats, vecs)
        bound, share = _box_stage(lim, r, min_margin, method, mats, vecs, perm, point)
        if bound > 0.0:
            return bound, share, False
    mode = BOX if method & (NAIVE | INTERSECTED) else SLOPES
    enclose(a, b, lo, hi, geo, lim, mode, mats[BLO : BHI + 1], mats[DLO : DHI + 1],
            vecs[GBOX : GBOX + 4], vecs[SC])  # fmt: skip
    bound, share = _box_stage(lim, r, min_margin, method, mats, vecs, perm, point)
    return bound, share, True


@serial
def _start_verdict(a, b, geo, lim, min_margin, scratch, waiting, sign, tm):
    """The start tested as a point, once a box at t = 0 failed: ``(reason, s0, witness,
    witness_margin)``, reason NONE if nothing is wrong (then s0 is its sign)."""
    mats, vecs, perm, pending = scratch[0], scratch[1], scratch[2], scratch[6]
    legs, s0, high, _, _, _ = point_stage(a, b, 0.0, geo, lim, mats, vecs, perm)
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
def _place(lo, hi, rho):
    """The point and radius of the next box of ``[lo, hi]``: the whole interval if the
    forecast radius ``rho`` reaches across WHOLE of it (so that no sliver is left), else
    ``[lo, lo + 2 rho]``. The radius is rounded up, so the box ``t +- r`` contains ``[lo,
    min(hi, t + r)]``."""
    if 2.0 * rho >= WHOLE * (hi - lo):
        t = 0.5 * lo + 0.5 * hi
        return t, up(max(t - lo, hi - t))
    t = lo + rho
    return t, up(t - lo)


@serial
def borrowed_scratch(scratch):
    """The scratch arrays, borrowed (:func:`sgpgrid._jit.borrowed`): the many stages of one
    motion pass them and their views without counting references."""
    mats, vecs, perm, stack, rec_mats, rec_vecs, pending = scratch
    return (borrowed(mats), borrowed(vecs), borrowed(perm), borrowed(stack),
            borrowed(rec_mats), borrowed(rec_vecs), borrowed(pending))  # fmt: skip


@serial
def _first_radius(a, b):
    """The first box's forecast radius: FIRST, or 1/2 (all of [0, 1]) if ``a == b``."""
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return FIRST
    return 0.5


@serial
def _push(stack, top, lo, hi, record, width):
    """Push the stretch ``[lo, hi]`` with the record of a window of that ``width``."""
    stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = lo, hi, record, width
    return top + 1


@serial
def certify_segment(a, b, geo, lim, min_margin, max_boxes, method, scratch):
    """Certify the segment ``a -> b`` (docs/model.md 14.5).

    Returns ``(outcome, sign, reason, witness, margin, witness_margin, boxes)``: CERTIFIED,
    VIOLATION or UNDECIDED; the proven sign of det K(a) (0 if not proven); why it is not
    certified (NONE, LEG, ASPECT, MARGIN, BOX_LIMIT, SINGULAR_START, RESOLUTION); the witness
    t of a violation (NaN if none); the proven lower bound of the margin over the motion
    (CERTIFIED only, else 0); a proven upper bound of the margin at the witness (NaN if
    none); the points examined (one per box).

    The stack holds the stretches of [0, 1] not yet covered by certified boxes, with the
    window whose enclosures of dJ/dt and |u|^2 they may use; the leftmost is taken first.
    A box starts at its stretch's left end with the forecast radius; a box that fails
    certifies its core (the radius its test forecasts) if that is at least CORE_SHARE of it,
    and is cut in two at its point otherwise.
    """
    scratch = borrowed_scratch(scratch)  # no reference counting below (sgpgrid._jit.borrowed)
    mats, vecs, perm, stack, rec_mats, rec_vecs, pending = scratch
    a, b, geo, lim = borrowed(a), borrowed(b), borrowed(geo), borrowed(lim)
    nan = math.nan
    s0, waiting, records = 0, 0, 0
    top = _push(stack, 0, 0.0, 1.0, -1.0, math.inf)
    boxes, lowest, rho = 0, math.inf, _first_radius(a, b)
    while top > 0:
        if boxes >= max_boxes:
            return UNDECIDED, s0, BOX_LIMIT, nan, 0.0, nan, boxes
        top -= 1
        lo, hi, parent, width = stack[top, 0], stack[top, 1], int(stack[top, 2]), stack[top, 3]
        t, r = _place(lo, hi, rho)
        boxes += 1
        if not (lo < t < hi):
            return UNDECIDED, s0, RESOLUTION, nan, 0.0, nan, boxes
        legs, sign, high, low_j, hat, slack = point_stage(a, b, t, geo, lim, mats, vecs, perm)
        if legs < 0 or (sign != 0 and high < min_margin) or (s0 != 0 and sign == -s0):
            reason = LEG if legs < 0 else (MARGIN if high < min_margin else ASPECT)
            return VIOLATION, s0, reason, t, 0.0, high if sign != 0 else nan, boxes
        bound, share, own, core = 0.0, 0.0, False, 0.0
        if sign != 0:
            right = min(hi, t + r)
            inherit = parent if width <= WINDOW * (right - lo) else -1
            bound, share, own = _test_box(a, b, lo, right, t, r, inherit, geo, lim, min_margin,
                                          method, scratch, (low_j, hat, slack))  # fmt: skip
            if bound > 0.0:
                core = r
            elif share * AIM >= CORE_SHARE:  # the core the failed test forecasts
                core = up(r * min(share * AIM, 0.5))
                bound, share = _box_stage(lim, core, min_margin, method, mats, vecs, perm,
                                          (low_j, hat, slack))  # fmt: skip
                if not bound > 0.0:
                    core = 0.0
        if own:
            _save_record(rec_mats, rec_vecs, records, mats, vecs)
            records += 1
        if core > 0.0 and s0 == 0 and lo == 0.0 and t - core <= 0.0:  # it contains t = 0
            s0 = sign
            j = _against_start(pending, waiting, s0)
            if j >= 0:
                return VIOLATION, s0, ASPECT, pending[j, 0], 0.0, nan, boxes
        if s0 == 0 and ((core == 0.0 and lo == 0.0 and boxes > 1) or waiting == PENDING):
            reason, s0, witness, wm = _start_verdict(a, b, geo, lim, min_margin, scratch,
                                                     waiting, sign, t)  # fmt: skip
            if reason != NONE:
                outcome = UNDECIDED if reason == SINGULAR_START else VIOLATION
                return outcome, s0, reason, witness, 0.0, wm, boxes
        if s0 == 0 and sign != 0:
            pending[waiting, 0], pending[waiting, 1] = t, sign
            waiting += 1
        window, inner = (records - 1, right - lo) if own else (parent, width)
        if core > 0.0:
            lowest = min(lowest, bound)
            rho = core * max(min(share * AIM, GROWTH), 1.0)
            if t + core < hi:
                top = _push(stack, top, t + core, hi, parent, width)
            if lo < t - core:
                top = _push(stack, top, lo, t - core, window, inner)
        else:
            rho = 0.5 * r
            top = _push(stack, top, t, hi, parent, width)
            top = _push(stack, top, lo, t, window, inner)
    return CERTIFIED, s0, NONE, nan, lowest, nan, boxes

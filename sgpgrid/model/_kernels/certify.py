"""Certified motions (docs/model.md 14): the motion's data, the scratch arrays and the batch
kernels. Arrays and scalars.

A motion is the straight segment ``p(t) = a + t (b - a)``, ``t`` in [0, 1], in pose coordinates.
``geo`` and ``lim`` come from :func:`motion_data`, the scratch arrays from :func:`new_scratch`
(one set per thread: nothing is allocated per motion or per box; their layout is in
sgpgrid.model._kernels.certify_layout). Intervals are ``(lo, hi)`` tuples
(sgpgrid.model._kernels.intervals). The enclosures are in
sgpgrid.model._kernels.certify_enclose, the regularity test and the margin's bounds in
sgpgrid.model._kernels.certify_regularity, whose ``method`` bits (TAYLOR ... DEFAULT_METHOD)
this module re-exports, and the search over t (``certify_segment``, the outcomes and
reasons, also re-exported here) in sgpgrid.model._kernels.certify_search.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from sgpgrid._jit import parallel, serial
from sgpgrid.model._kernels import intervals as iv
from sgpgrid.model._kernels.certify_layout import CM, DI, KMID, LU, N_MATS, N_VECS, XM, YM
from sgpgrid.model._kernels.certify_regularity import ALL_METHODS as ALL_METHODS
from sgpgrid.model._kernels.certify_regularity import DECIDE as DECIDE
from sgpgrid.model._kernels.certify_regularity import DEFAULT_METHOD as DEFAULT_METHOD
from sgpgrid.model._kernels.certify_regularity import INTERSECTED as INTERSECTED
from sgpgrid.model._kernels.certify_regularity import LIPSCHITZ as LIPSCHITZ
from sgpgrid.model._kernels.certify_regularity import MEAN_VALUE as MEAN_VALUE
from sgpgrid.model._kernels.certify_regularity import NAIVE as NAIVE
from sgpgrid.model._kernels.certify_regularity import PERRON as PERRON
from sgpgrid.model._kernels.certify_regularity import SLOPE as SLOPE
from sgpgrid.model._kernels.certify_regularity import TAYLOR as TAYLOR
from sgpgrid.model._kernels.certify_regularity import _point_margins, point_test
from sgpgrid.model._kernels.certify_search import (  # noqa: F401  (re-exported)
    ASPECT,
    BOX_LIMIT,
    CERTIFIED,
    LEG,
    MARGIN,
    NONE,
    PENDING,
    RESOLUTION,
    SINGULAR_START,
    UNDECIDED,
    VIOLATION,
    _point,
    certify_segment,
)
from sgpgrid.model._kernels.intervals import down, up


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
    pending)``: the stack holds ``(lo, hi, window, width)`` per stretch not yet covered; a window's
    record holds a box's enclosures of dJ/dt (2 x 6 x 6) and of |u|^2, its derivative and the
    row scales (5 x 6), which the stretches inside it inherit; ``pending`` the points of proven
    sign before the start's sign is known (docs/model.md 14.5)."""
    return (
        np.zeros((N_MATS, 6, 6)),
        np.zeros((N_VECS, 6)),
        np.zeros(6, dtype=np.int64),
        np.zeros((2 * max_boxes + 2, 4)),
        np.zeros((max_boxes + 1, 2, 6, 6)),
        np.zeros((max_boxes + 1, 5, 6)),
        np.zeros((PENDING, 2)),
    )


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

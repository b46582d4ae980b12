"""Interval arithmetic with outward rounding (docs/model.md 14.2). Scalars only.

An interval is a pair ``(lo, hi)`` of floats with ``lo <= x <= hi`` for the real number ``x``
it encloses. Numba cannot change the FPU rounding mode, so every ``+``, ``-``, ``*``, ``/``
and ``sqrt`` is computed in round-to-nearest (IEEE 754: correctly rounded, error at most half
an ulp) and its lower bound is then moved down with :func:`down`, its upper bound up with
:func:`up`. Those move by at least one ulp, as ``np.nextafter`` would, without its function
call (measured 15 times slower per bound; docs/benchmarks.md).

``sin`` and ``cos`` come from libm, which is not correctly rounded: their values are widened
by :data:`TRIG_ERROR`, an absolute margin of 4 ulp of 1 (glibc documents at most 1 or 2 ulp).
NaN never certifies anything: every decision downstream is written as ``not (x < bound)``.
"""

from __future__ import annotations

import math

from sgpgrid._jit import inlined, serial

EPS = 2.0**-52  # ulp(1): |x| * EPS >= ulp(x) for every finite x
# An absolute widening far above the gap between subnormals (2**-1074): a subnormal operand
# costs a microcode assist of ~100 cycles on x86 (measured: 79 ns per interval product with
# 2**-1074 here, 4 ns with this), and products of two widened zeros stay normal.
ETA = 2.0**-500
U = 2.0**-53  # unit roundoff of round-to-nearest
TRIG_ERROR = 4.0 * EPS  # absolute error allowed for libm's sin and cos
HALF_PI = math.pi / 2
TWO_OVER_PI = 2.0 / math.pi
TWO_PI_BELOW = 6.283185307179586 * (1.0 - 4.0 * EPS)  # below 2 pi, for the width test


@inlined
def down(x):
    """A float ``<= nextafter(x, -inf)``: the lower bound of a rounded result ``x``.

    ``|x| * EPS + ETA >=`` the gap below ``x`` (``|x| * EPS >= ulp(x)`` for normal ``x``, and
    the gap is ``2**-1074 < ETA`` for subnormal ``x``); rounding is monotonic, so the result
    is at most the float below ``x``: two ulp below it at most, for ``|x| >> ETA / EPS``.
    """
    return x - (abs(x) * EPS + ETA)


@inlined
def up(x):
    """A float ``>= nextafter(x, +inf)``: the upper bound of a rounded result ``x``."""
    return x + (abs(x) * EPS + ETA)


@inlined
def point(x):
    """The interval of a float (an exact number)."""
    return x, x


@inlined
def add(a, b):
    return down(a[0] + b[0]), up(a[1] + b[1])


@inlined
def sub(a, b):
    return down(a[0] - b[1]), up(a[1] - b[0])


@inlined
def neg(a):
    return -a[1], -a[0]


@inlined
def twice(a):
    return 2.0 * a[0], 2.0 * a[1]  # exact (overflow aside, which gives inf: still valid)


@inlined
def mul(a, b):
    """The product of two intervals: the hull of the four end products, rounded outward."""
    p1 = a[0] * b[0]
    p2 = a[0] * b[1]
    p3 = a[1] * b[0]
    p4 = a[1] * b[1]
    return down(min(min(p1, p2), min(p3, p4))), up(max(max(p1, p2), max(p3, p4)))


@inlined
def scale(a, s):
    """A finite interval times the float ``s`` (an exact number, e.g. an anchor coordinate)."""
    if s == 0.0:
        return 0.0, 0.0  # exact: the interval is finite
    if s > 0.0:
        return down(a[0] * s), up(a[1] * s)
    return down(a[1] * s), up(a[0] * s)


@inlined
def sqr(a):
    """The range of ``x * x`` over the interval (not ``mul(a, a)``: that loses the sign)."""
    if a[0] >= 0.0:
        return max(0.0, down(a[0] * a[0])), up(a[1] * a[1])
    if a[1] <= 0.0:
        return max(0.0, down(a[1] * a[1])), up(a[0] * a[0])
    return 0.0, up(max(a[0] * a[0], a[1] * a[1]))


@inlined
def sqrt(a):
    """``sqrt`` of the non-negative part of an interval; IEEE sqrt is exact to half an ulp."""
    return max(0.0, down(math.sqrt(max(a[0], 0.0)))), up(math.sqrt(max(a[1], 0.0)))


@inlined
def recip(a):
    """``1 / x`` over a positive interval. A lower bound ``<= 0`` gives ``(0, inf)`` (valid for
    the positive part), so that a leg that may have length zero never certifies."""
    if a[0] <= 0.0:
        return 0.0, math.inf
    return down(1.0 / a[1]), up(1.0 / a[0])


@inlined
def clamp1(a):
    """Intersect with [-1, 1] (for quantities known to lie there: unit vectors, rotations)."""
    return max(a[0], -1.0), min(a[1], 1.0)


@inlined
def mag(a):
    """``max |x|`` over the interval (exact)."""
    return max(abs(a[0]), abs(a[1]))


@inlined
def mid_rad(a):
    """A float midpoint ``m`` and a radius ``r`` with the interval inside ``[m - r, m + r]``."""
    m = 0.5 * a[0] + 0.5 * a[1]  # no overflow; halving is exact away from subnormals
    return m, up(max(m - a[0], a[1] - m))


@inlined
def sincos(a):
    """Enclosures ``(sin, cos)`` over the interval ``a``.

    sin and cos are monotonic between consecutive multiples of pi/2, so each range is the
    hull of the end values (widened by :data:`TRIG_ERROR`) and of the extrema +-1 at the
    multiples ``k pi/2`` inside. The test for ``k`` is conservative: ``x * 2/pi`` is computed
    with a relative error below 3e-16, the window is widened by 1e-15 relative plus 1e-15,
    so a multiple near an end counts as inside (which only widens the result).
    """
    lo, hi = a
    if not (hi - lo < TWO_PI_BELOW and abs(lo) < 1e15 and abs(hi) < 1e15):
        return (-1.0, 1.0), (-1.0, 1.0)  # wide, or too large for an integer k (and NaN)
    s1, s2 = math.sin(lo), math.sin(hi)
    c1, c2 = math.cos(lo), math.cos(hi)
    slo = max(-1.0, min(s1, s2) - TRIG_ERROR)
    shi = min(1.0, max(s1, s2) + TRIG_ERROR)
    clo = max(-1.0, min(c1, c2) - TRIG_ERROR)
    chi = min(1.0, max(c1, c2) + TRIG_ERROR)
    rlo = lo * TWO_OVER_PI
    rhi = hi * TWO_OVER_PI
    k = math.ceil(rlo - (abs(rlo) * 1e-15 + 1e-15))
    khi = math.floor(rhi + (abs(rhi) * 1e-15 + 1e-15))
    while k <= khi:  # at most 5 multiples in a window narrower than 2 pi
        phase = int(k % 4)  # Python's modulo: 0..3 for negative k too
        if phase == 0:
            chi = 1.0
        elif phase == 1:
            shi = 1.0
        elif phase == 2:
            clo = -1.0
        else:
            slo = -1.0
        k += 1
    return (slo, shi), (clo, chi)


# -- rigorous bounds for 6 x 6 float matrix products (docs/model.md 14.3) ----------------------
# A float inner product of length n <= 6 errs by at most GAMMA6 * sum |x_k y_k| (Higham,
# Accuracy and Stability, Thm 3.5), so fl(fl(X A) Y) differs from X A Y by at most
# PRODUCT_ERROR * |X| |A| |Y| entrywise. Sums and products of non-negative floats err by a
# relative u each; INFLATE covers thousands of them, UNDERFLOW the absolute error of
# subnormal results (at most 2**-1075 each).
GAMMA6 = 6.0 * U / (1.0 - 6.0 * U)
PRODUCT_ERROR = GAMMA6 * (2.0 + GAMMA6)
INFLATE = 1.0 + 2.0**-40
DEFLATE = 1.0 - 2.0**-40
UNDERFLOW = 1e-300


@serial
def lu_inverses(a, lu, perm, x, y, dinv):
    """LU with partial pivoting of the float matrix ``a``: ``P^T a = L U``; fills ``perm``
    (row ``k`` of ``P^T a`` is row ``perm[k]`` of ``a``), ``x ~ L^-1`` (unit lower triangular,
    diagonal exactly 1) and ``y ~ U^-1`` (upper triangular); ``dinv`` is scratch (6,).

    Returns ``det P`` (+1 or -1), or 0 if a pivot is zero or ``y`` is not finite. Nothing
    rigorous depends on how good ``x`` and ``y`` are: they are just floats of that shape.
    """
    for i in range(6):
        perm[i] = i
        for j in range(6):
            lu[i, j] = a[i, j]
    sign = 1
    for col in range(6):
        pivot = col
        best = abs(lu[col, col])
        for row in range(col + 1, 6):
            if abs(lu[row, col]) > best:
                best = abs(lu[row, col])
                pivot = row
        if not (best > 0.0 and best < math.inf):
            return 0
        if pivot != col:
            for k in range(6):
                lu[col, k], lu[pivot, k] = lu[pivot, k], lu[col, k]
            perm[col], perm[pivot] = perm[pivot], perm[col]
            sign = -sign
        inv = 1.0 / lu[col, col]  # inf for a subnormal pivot: y is then not finite
        dinv[col] = inv
        for row in range(col + 1, 6):
            f = lu[row, col] * inv
            lu[row, col] = f
            for k in range(col + 1, 6):
                lu[row, k] -= f * lu[col, k]
    for i in range(6):
        for j in range(6):
            x[i, j] = 0.0
            y[i, j] = 0.0
    for j in range(6):
        x[j, j] = 1.0
        for i in range(j + 1, 6):
            s = 0.0
            for k in range(j, i):
                s -= lu[i, k] * x[k, j]
            x[i, j] = s
        for i in range(j, -1, -1):
            s = 1.0 if i == j else 0.0
            for k in range(i + 1, j + 1):
                s -= lu[i, k] * y[k, j]
            y[i, j] = s * dinv[i]
            if not abs(y[i, j]) < math.inf:
                return 0
    return sign


@serial
def tri_product(x, a, perm, y, tmp, out):
    """``out = X P^T A Y`` in floats (X unit lower, Y upper triangular; ``tmp`` is scratch).
    Every inner product has length <= 6, so the error is within PRODUCT_ERROR |X||A||Y|."""
    for i in range(6):
        row = perm[i]
        for j in range(6):
            tmp[i, j] = a[row, j]  # X_ii = 1 exactly
        for k in range(i):
            xv = x[i, k]
            src = perm[k]
            for j in range(6):
                tmp[i, j] += xv * a[src, j]
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
        for k in range(6):
            tv = tmp[i, k]
            for j in range(k, 6):
                out[i, j] += tv * y[k, j]


@serial
def abs_row_sums(y, out):
    """``out = |Y| 1``: the inf-norm of ``|X| P^T M |Y|`` is ``max (|X| P^T M (|Y| 1))``, so a
    bound of a non-negative product needs three matrix-vector products, not two products."""
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += abs(y[i, j])
        out[i] = s


@serial
def abs_chain_norm(x, perm, w):
    """``max_i sum_k |X_ik| w[perm[k]]`` in floats: with ``w = M |Y| 1`` this is
    ``|| |X| P^T M |Y| ||_inf`` (non-negative terms: relative error below 13u)."""
    best = 0.0
    for i in range(6):
        s = w[perm[i]]
        for k in range(i):
            s += abs(x[i, k]) * w[perm[k]]
        best = max(best, s)
    return best


@serial
def norm_inf(a):
    """``max_i sum_j |a_ij|`` in floats (a relative error below 7u: callers INFLATE it)."""
    best = 0.0
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += abs(a[i, j])
        best = max(best, s)
    return best


@serial
def shifted_norm(z, g, r):
    """``max over sigma = +-1 of ||I - Z - sigma r G||_inf`` in floats (``g`` is ignored for
    ``r == 0``), and a bound of that computation's rounding error: each entry takes three
    roundings, so its error is below ``2.01 u (|I - Z| + r |G|)``."""
    best = 0.0
    err = 0.0
    for sigma in (-1.0, 1.0):
        for i in range(6):
            s = 0.0
            e = 0.0
            for j in range(6):
                base = (1.0 if i == j else 0.0) - z[i, j]
                if r == 0.0:
                    s += abs(base)
                    e += abs(base)
                else:
                    s += abs(base - sigma * (r * g[i, j]))
                    e += abs(base) + r * abs(g[i, j])
            best = max(best, s)
            err = max(err, e)
        if r == 0.0:
            break
    return best, 3.0 * U * err


@serial
def yx_product(y, x, c):
    """``c = fl(Y X)`` (Y upper, X unit lower triangular): ``Y X P^T`` approximates the inverse
    of the matrix whose LU gave X and Y; the error is within ``GAMMA6 |Y| |X|``."""
    for i in range(6):
        for j in range(6):
            s = 0.0
            for k in range(max(i, j), 6):
                s += y[i, k] * x[k, j]
            c[i, j] = s


@serial
def inverse_norm_bounds(norm_c, norm_x, norm_y, delta):
    """Bounds ``(lo, hi)`` of ``||A^-1||_inf`` for every ``A`` whose ``Z = X P^T A Y`` has
    ``||I - Z||_inf <= delta < 1``, from the float norms of ``C = fl(Y X)``, X and Y.

    ``A^-1 = Y Z^-1 X P^T`` and ``Z^-1 = I + F`` with ``||F|| <= delta / (1 - delta)``, so
    ``| ||A^-1|| - ||Y X|| | <= ||Y|| ||X|| delta / (1 - delta)``, and ``||Y X - C|| <=
    GAMMA6 ||Y|| ||X||``. Returns ``(0, inf)`` unless ``0 <= delta < 1``.
    """
    den = down(1.0 - delta)
    if not (delta >= 0.0 and den > 0.0):
        return 0.0, math.inf
    spread = INFLATE * norm_y * norm_x * (GAMMA6 + up(delta / den))
    hi = INFLATE * (INFLATE * norm_c + spread) + UNDERFLOW
    lo = DEFLATE * (DEFLATE * norm_c - spread) - UNDERFLOW
    return lo, hi

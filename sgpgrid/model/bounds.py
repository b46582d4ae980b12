"""Conservative leg-length bounds over a box of poses, by interval arithmetic.

Used to skip chunks that lie wholly outside the leg limits before any kernel runs. Every
bound is padded outward, so a skipped chunk is certainly all zero (state 0, docs/model.md 4).
"""

from __future__ import annotations

import math

import numpy as np

_PAD = 1e-9


def _sin_range(lo: float, hi: float) -> tuple[float, float]:
    if hi - lo >= 2 * math.pi:
        return -1.0, 1.0
    a, b = math.sin(lo), math.sin(hi)
    low, high = min(a, b), max(a, b)
    # the extrema of sin at pi/2 + 2k pi (max) and -pi/2 + 2k pi (min) inside [lo, hi]
    if math.floor((hi - math.pi / 2) / (2 * math.pi)) >= math.ceil(
        (lo - math.pi / 2) / (2 * math.pi)
    ):
        high = 1.0
    if math.floor((hi + math.pi / 2) / (2 * math.pi)) >= math.ceil(
        (lo + math.pi / 2) / (2 * math.pi)
    ):
        low = -1.0
    return low, high


def _cos_range(lo: float, hi: float) -> tuple[float, float]:
    return _sin_range(lo + math.pi / 2, hi + math.pi / 2)


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Interval product; intervals are arrays ``[..., 2]`` of (low, high)."""
    p = np.stack(
        [
            a[..., 0] * b[..., 0],
            a[..., 0] * b[..., 1],
            a[..., 1] * b[..., 0],
            a[..., 1] * b[..., 1],
        ],
        axis=-1,
    )
    return np.stack([p.min(-1), p.max(-1)], axis=-1)


def _rotation_intervals(alpha, beta, gamma) -> np.ndarray:
    """Interval enclosure (3, 3, 2) of Rz(alpha) Ry(beta) Rx(gamma) over angle intervals."""
    ca, sa = np.array(_cos_range(*alpha)), np.array(_sin_range(*alpha))
    cb, sb = np.array(_cos_range(*beta)), np.array(_sin_range(*beta))
    cg, sg = np.array(_cos_range(*gamma)), np.array(_sin_range(*gamma))
    neg = lambda v: np.array([-v[1], -v[0]])  # noqa: E731
    add = lambda u, v: u + v  # interval sum is end-wise  # noqa: E731
    r = np.empty((3, 3, 2))
    r[0, 0] = _mul(ca, cb)
    r[0, 1] = add(_mul(_mul(ca, sb), sg), neg(_mul(sa, cg)))
    r[0, 2] = add(_mul(_mul(ca, sb), cg), _mul(sa, sg))
    r[1, 0] = _mul(sa, cb)
    r[1, 1] = add(_mul(_mul(sa, sb), sg), _mul(ca, cg))
    r[1, 2] = add(_mul(_mul(sa, sb), cg), neg(_mul(ca, sg)))
    r[2, 0] = neg(sb)
    r[2, 1] = _mul(cb, sg)
    r[2, 2] = _mul(cb, cg)
    return r


def leg_length_bounds(box_lo, box_hi, base, platform) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of each leg's length over a 6-D box of poses.

    Parameters
    ----------
    box_lo, box_hi : array_like, shape (6,)
        Corners of the box (x, y, z, alpha, beta, gamma; radians).
    base, platform : ndarray, shape (6, 3)
        The mechanism's anchors.

    Returns
    -------
    (ndarray, ndarray)
        ``(rho_min, rho_max)`` per leg, each padded outward.
    """
    lo, hi = np.asarray(box_lo, float), np.asarray(box_hi, float)
    rot = _rotation_intervals((lo[3], hi[3]), (lo[4], hi[4]), (lo[5], hi[5]))
    rho_min = np.empty(6)
    rho_max = np.empty(6)
    for i in range(6):
        m = platform[i]
        u = np.empty((3, 2))
        for r in range(3):
            acc = np.zeros(2)
            for c in range(3):
                acc = acc + _mul(rot[r, c], np.array([m[c], m[c]]))
            u[r] = acc + np.array([lo[r], hi[r]]) - base[i, r]
        # squared distance range of a box from the origin, per coordinate
        sq_hi = np.maximum(u[:, 0] ** 2, u[:, 1] ** 2)
        sq_lo = np.where(
            (u[:, 0] <= 0) & (u[:, 1] >= 0), 0.0, np.minimum(u[:, 0] ** 2, u[:, 1] ** 2)
        )
        rho_min[i] = math.sqrt(sq_lo.sum()) * (1 - _PAD) - _PAD
        rho_max[i] = math.sqrt(sq_hi.sum()) * (1 + _PAD) + _PAD
    return rho_min, rho_max


def box_outside_leg_limits(box_lo, box_hi, base, platform, leg_min, leg_max) -> bool:
    """True if some leg is outside ``(leg_min, leg_max)`` at every pose of the box."""
    rho_min, rho_max = leg_length_bounds(box_lo, box_hi, base, platform)
    return bool(np.any(rho_min >= leg_max) or np.any(rho_max <= leg_min))

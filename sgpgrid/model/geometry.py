"""Checks of a mechanism's geometry: anchors, leg limits, and geometries singular at every pose."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from sgpgrid.errors import MechanismError

# Anchors closer than this fraction of the mechanism's size count as one point (and a body
# this thin as a line): far above rounding, far below any real design's tolerances.
_COINCIDENT = 1e-9


def degeneracy(base: np.ndarray, platform: np.ndarray) -> str | None:
    """Why legs between these anchors are singular at every pose, or None (docs/model.md 1.5).

    Parameters
    ----------
    base, platform : ndarray, shape (6, 3)
        Finite anchors in leg order.

    Returns
    -------
    str or None
        A one-line reason: the anchors of one body on one line (the platform can turn about
        it), two legs with both ends equal (two equal rows of K), or four legs sharing one
        anchor (four lines through a point are linearly dependent). The 3-3 pattern, each
        anchor shared by two legs, is not degenerate.
    """
    size = max(_radius(base), _radius(platform))
    tol = _COINCIDENT * size
    for label, points in (("base", base), ("platform", platform)):
        groups = _coincident_groups(points, tol)
        spread = np.linalg.svd(points - points.mean(axis=0), compute_uv=False)
        if spread[1] <= tol:
            count = f"{len(groups)} distinct point{'s' if len(groups) > 1 else ''}"
            return (
                f"{label}: the anchors lie on one line ({count}), so the platform can turn "
                "about it at every pose; give at least 3 anchors not on one line"
            )
        shared = next((g for g in groups if len(g) > 3), None)
        if shared:
            return (
                f"{label}: legs {_legs_text(shared)} share one anchor; four leg lines through "
                "a point make every pose singular, at most 3 legs may share an anchor"
            )
    for i, j in combinations(range(6), 2):
        if _distance(base[i], base[j]) <= tol and _distance(platform[i], platform[j]) <= tol:
            return (
                f"legs {i + 1} and {j + 1} join the same base and platform anchors, so every "
                "pose is singular; each leg needs its own pair of anchors"
            )
    return None


def checked_anchors(value, label: str) -> np.ndarray:
    """A private finite float64 copy of ``(6, 3)`` anchors (a copy: callers keep theirs)."""
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iufO":
            raise TypeError
        arr = np.array(arr, dtype=np.float64, order="C")
    except (TypeError, ValueError):
        raise MechanismError(
            f"{label}: anchors must be numbers, an array of shape (6, 3), "
            f"got {type(value).__name__}"
        ) from None
    if arr.shape != (6, 3):
        raise MechanismError(f"{label}: anchors must have shape (6, 3), got {arr.shape}")
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        i, j = (int(v) for v in bad[0])
        raise MechanismError(f"{label}: anchors must be finite, got {arr[i, j]} at [{i}, {j}]")
    return arr


def checked_leg_limits(leg_min, leg_max) -> tuple[float, float]:
    try:
        low, high = float(leg_min), float(leg_max)
    except (TypeError, ValueError):
        raise MechanismError(
            f"leg_min and leg_max must be numbers, got {type(leg_min).__name__} "
            f"and {type(leg_max).__name__}"
        ) from None
    if not 0.0 < low < high < math.inf:
        raise MechanismError(
            f"leg_min and leg_max: need 0 < leg_min < leg_max, both finite, got {low} and {high}"
        )
    return low, high


def _radius(points: np.ndarray) -> float:
    return float(np.max(np.abs(points - points.mean(axis=0))))


def _distance(a: np.ndarray, b: np.ndarray) -> float:
    # the largest coordinate difference: a Euclidean norm would square subnormal differences
    # to zero and merge points that are distinct
    return float(np.max(np.abs(a - b)))


def _coincident_groups(points: np.ndarray, tol: float) -> list[list[int]]:
    """Legs grouped by shared anchor: each group's points lie within ``tol`` of its first."""
    groups: list[list[int]] = []
    for i, point in enumerate(points):
        group = next((g for g in groups if _distance(points[g[0]], point) <= tol), None)
        if group is None:
            groups.append([i])
        else:
            group.append(i)
    return groups


def _legs_text(legs: list[int]) -> str:
    names = [str(i + 1) for i in legs]
    return ", ".join(names[:-1]) + " and " + names[-1]

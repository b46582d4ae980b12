"""Path smoothing and the final check of the returned path (paper section 4.2).

A roadmap path is a chain of straight, valid motions through its waypoints. It is first
interpolated linearly with ``s`` steps per cell width (paper Eq. 13, ``s = 10``), then a
cubic spline (scipy's ``CubicSpline``, one per coordinate, over the dense path's step index
as the arbitrary time of the paper's figures) is laid through the two end points and ``vias``
evenly spaced via points (9 in the paper). The spline is sampled so that no coordinate moves
more than ``1 / samples_per_cell`` of a cell width between samples, and every step between
consecutive samples must be a valid motion: its cell walk in the component and, certified
(docs/model.md section 14), every point of it with legs inside, det K of the component's
sign and a margin of at least ``min_margin``. A step's check covers its two poses, so the
returned path is certified pose by pose and between poses.

A spline that fails is retried with twice the via points, then as a shape-preserving
piecewise-cubic (PCHIP, which does not overshoot its via points) through the same via
points; if none passes, the piecewise-linear path is returned instead, marked as not
smoothed. Its poses lie on the waypoint motions, which were certified whole, but in floats
they are only within rounding of those segments, so it is checked step by step as well; in
the (never observed) case that a step fails, the waypoint path itself, whose every motion
the search certified, is returned. A path that fails its check is never returned.

"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from sgpgrid.errors import NoPathFoundError

STEPS_PER_CELL = 10  # paper section 4.2.1
VIA_POINTS = 9  # paper section 4.2.2
ATTEMPTS = 4  # 9, 18, 36, 72 via points, then the linear path


def path_steps(space, path: np.ndarray):
    """The cost and the margin's proven lower bound of each step between consecutive poses
    of ``path``, each step as a straight motion: ``(costs, margins)``; None if a step is not
    a valid motion (or the path is a single invalid pose).

    ``space`` is a :class:`~sgpgrid.planning.space.PlanningSpace` (costs under its objective)
    or a :class:`~sgpgrid.planning.Validity` (costs are lengths in cell widths).
    """
    if path.shape[0] < 2:  # no motion: the pose alone
        ok = bool(np.all(space.is_valid_batch(path)))
        return (np.zeros(0), np.zeros(0)) if ok else None
    costs, margins = space.check_path(path)
    return (costs, margins) if np.all(np.isfinite(costs)) else None


def path_valid(space, path: np.ndarray) -> bool:
    """Every step between consecutive poses a valid motion (so every pose valid)."""
    return path_steps(space, path) is not None


def linear_path(waypoints: np.ndarray, spacing: np.ndarray, steps_per_cell: float) -> np.ndarray:
    """Waypoints joined by straight lines of ``steps_per_cell`` steps per cell width."""
    pieces = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        cells = float(np.max(np.abs(b - a) / spacing))
        steps = max(1, math.ceil(steps_per_cell * cells))
        t = np.arange(1, steps + 1)[:, None] / steps
        pieces.append(a + t * (b - a))
    return np.vstack(pieces)


def dense_samples(curve, count: int, spacing: np.ndarray, per_cell: float) -> np.ndarray:
    """Sample ``curve(t)``, t in [0, count - 1], until steps are within 1/per_cell cell."""
    samples = max(2, count)
    while True:
        t = np.linspace(0.0, count - 1, samples)
        points = curve(t)
        step = np.max(np.abs(np.diff(points, axis=0)) / spacing) if samples > 1 else 0.0
        if step <= 1.0 / per_cell or samples > 64 * count:
            return points
        samples = 2 * samples


def smooth(waypoints, space, *, vias: int = VIA_POINTS, steps_per_cell: float = STEPS_PER_CELL):
    """Smooth a valid waypoint path; return ``(path, smoothed)``.

    Parameters
    ----------
    waypoints : (k, 6) ndarray
        Start, roadmap nodes, goal: consecutive pairs are valid motions.
    space
        A :class:`~sgpgrid.planning.Validity` or a
        :class:`~sgpgrid.planning.space.PlanningSpace` (its ``check_path``, the
        component's ``spacing`` and ``samples_per_cell`` are used).
    vias : int
        Via points of the first spline (more on retries).
    steps_per_cell : float
        Linear interpolation steps per cell width.

    Returns
    -------
    path : (m, 6) ndarray
        Dense poses from start to goal (both exact), every step a valid motion.
    smoothed : bool
        False if no spline passed and ``path`` is the piecewise-linear path (or, if even
        that failed its check, the waypoints).
    """
    path, smoothed, _, _ = smoothed_path(waypoints, space, vias=vias, steps_per_cell=steps_per_cell)
    return path, smoothed


def smoothed_path(
    waypoints,
    space,
    *,
    vias: int = VIA_POINTS,
    steps_per_cell: float = STEPS_PER_CELL,
    spline: bool = True,
):
    """:func:`smooth`, with each step's cost and margin bound: ``(path, smoothed, costs,
    margins)``; ``spline=False`` goes to the linear path at once.

    Raises
    ------
    NoPathFoundError
        If even the waypoint path fails its check (a bug: its motions were checked).
    """
    waypoints = np.asarray(waypoints, np.float64)
    spacing = space.component.spacing
    per_cell = space.samples_per_cell
    dense = linear_path(waypoints, spacing, steps_per_cell)
    count = dense.shape[0]
    for kind in (CubicSpline, PchipInterpolator) if spline else ():
        for attempt in range(ATTEMPTS):
            via = vias * 2**attempt
            if via + 2 >= count:
                break  # the spline would pass through every linear point: nothing to smooth
            knots = np.unique(np.round(np.linspace(0, count - 1, via + 2)).astype(np.int64))
            curve = kind(knots, dense[knots], axis=0)
            path = dense_samples(curve, count, spacing, per_cell)
            path[0], path[-1] = dense[0], dense[-1]
            steps = path_steps(space, path)
            if steps is not None:
                return path, True, *steps
    for path in (dense, waypoints):
        steps = path_steps(space, path)
        if steps is not None:
            return path, False, *steps
    raise NoPathFoundError(
        "the waypoint path failed its final check; this is a bug in the motion validator, "
        "please report it with the query"
    )

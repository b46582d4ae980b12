"""Constructed crossing motions (issue 17): short straight motions between two valid poses of
a component whose cell walk stays in the component, while their middle dips into the other
aspect over a stretch shorter than the old sampled check's spacing.

Built as the model tests build theirs (tests/model/test_certify.py), independently of the
certificate: a point s with det K(s) = 0 found by bisection on a short segment from a
component's cell node, and a segment tangent to the singular surface at s, moved off it by
the surface's curvature so that only a stretch of 0.02-0.08 cell lies beyond it. The dip is
seen by dense float sampling of det K over Hadamard's bound.
"""

from __future__ import annotations

import numpy as np

from sgpgrid.planning._kernels.motion import motion_cost


def scaled_det(mech, poses):
    """det K over Hadamard's bound: a scale-free det K with its sign (docs/model.md 4.2)."""
    det, bound = mech.det_k(poses)
    return det / bound


def _legs_inside(mech, poses):
    legs = mech.ik(poses)
    return np.all((legs > mech.leg_min) & (legs < mech.leg_max), axis=-1)


def _singular_point(validity, rng, cell):
    """A pose with det K = 0 (to float resolution), legs inside, within a cell of a node of
    the component (so near its boundary)."""
    mech = validity.mechanism
    while True:
        p = validity.cell_poses(rng.integers(0, len(validity.component), 1))[0]
        q = p + rng.normal(size=6) * cell
        seg = p + np.linspace(0, 1, 33)[:, None] * (q - p)
        if not _legs_inside(mech, seg).all():
            continue
        f = scaled_det(mech, seg)
        flips = np.nonzero(np.sign(f[:-1]) * np.sign(f[1:]) < 0)[0]
        if len(flips) == 0:
            continue
        x0, x1 = seg[flips[0]], seg[flips[0] + 1]
        f0 = np.sign(scaled_det(mech, x0))
        for _ in range(45):  # to far below the dips' 0.02 cell
            xm = 0.5 * (x0 + x1)
            if np.sign(scaled_det(mech, xm)) == f0:
                x0 = xm
            else:
                x1 = xm
        return 0.5 * (x0 + x1)


def crossing(validity, rng):
    """``(a, b, t)``: a crossing motion ``a -> b`` of ``validity``'s component with its dip
    at ``t``, or None if this attempt did not give one."""
    mech = validity.mechanism
    cell = validity.component.spacing
    s = _singular_point(validity, rng, cell)
    h = 1e-4
    eye = np.eye(6)

    def f(xi):  # in cell units around s
        return scaled_det(mech, s + cell * xi)

    grad = np.array([(f(h * e) - f(-h * e)) / (2 * h) for e in eye])
    normal = grad / np.linalg.norm(grad)
    tau = rng.normal(size=6)
    tau -= tau.dot(normal) * normal
    tau /= np.linalg.norm(tau)
    kappa = (f(1e-2 * tau) - 2 * f(np.zeros(6)) + f(-1e-2 * tau)) / 1e-4
    if abs(kappa) < 1e-3:
        return None
    width = rng.uniform(0.03, 0.07)
    offset = -np.sign(kappa) * abs(kappa) * width**2 / (8 * np.linalg.norm(grad))
    before, after = rng.uniform(0.3, 2.0, 2)
    a = s + cell * (offset * normal - before * tau)
    b = s + cell * (offset * normal + after * tau)
    ts = np.linspace(0, 1, 4001)
    seg = a + ts[:, None] * (b - a)
    if not _legs_inside(mech, seg).all():
        return None
    sign = np.sign(scaled_det(mech, seg))
    other = np.nonzero(sign != sign[0])[0]
    if sign[0] != validity.aspect or sign[-1] != sign[0] or len(other) == 0:
        return None
    if other[-1] - other[0] + 1 != len(other):  # one dip
        return None
    stretch = (ts[other[-1]] - ts[other[0]]) * (before + after)
    if not 0.02 <= stretch <= 0.08:
        return None
    c = validity.component
    if not np.isfinite(motion_cost(a, b, c.lower, c.spacing, c.shape, c.cells, c.clearance)):
        return None  # the cell walk leaves the component: the grid alone refuses it
    if not (validity.is_valid(a) and validity.is_valid(b)):
        return None
    return a, b, float(ts[(other[0] + other[-1]) // 2])


def crossings(validities, count: int, seed: int, attempts: int = 2000):
    """``count`` crossing motions ``(validity, a, b, t)``, drawn with ``seed`` in turn from
    each validity's component."""
    rng = np.random.default_rng(seed)
    found = []
    for n in range(attempts):
        validity = validities[n % len(validities)]
        case = crossing(validity, rng)
        if case is not None:
            found.append((validity, *case))
            if len(found) == count:
                return found
    raise AssertionError(f"only {len(found)} crossing motions in {attempts} attempts")

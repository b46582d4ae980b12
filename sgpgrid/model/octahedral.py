"""Detect the 3-3 (octahedral) pattern of a mechanism and calibrate its closed form of det K.

docs/model.md, section 5: for an octahedral mechanism det K is a pose-independent multiple of
a 4 x 4 determinant of planes. The multiple is found here once per mechanism, by comparing
both determinants at a few fixed pseudo-random poses, so the grid kernels can use the
cheaper closed form and still give the states of the general 6 x 6 kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Octahedral:
    """Data of the 3-3 closed form of det K: vertex legs, leg pairs and calibrated scale."""

    vertex_leg: np.ndarray  # (3,) a leg whose platform anchor is each vertex
    vertex_legs: np.ndarray  # (3, 2) the two legs meeting at each vertex
    scale: float  # det K = scale * det4 (1.0 for the paper's ordering)


def detect_octahedral(base: np.ndarray, platform: np.ndarray) -> Octahedral | None:
    """Find the 3-3 octahedral pattern; calibrate det K = scale * det4 on random poses."""
    _, plat_ids = np.unique(platform, axis=0, return_inverse=True)
    _, base_ids = np.unique(base, axis=0, return_inverse=True)
    plat_ids, base_ids = plat_ids.ravel(), base_ids.ravel()
    if plat_ids.max() != 2 or base_ids.max() != 2:
        return None
    if np.any(np.bincount(plat_ids) != 2) or np.any(np.bincount(base_ids) != 2):
        return None
    # vertices in order of first appearance in leg order; each joins two distinct base points
    order = list(dict.fromkeys(plat_ids.tolist()))
    vertex_legs = np.array([np.flatnonzero(plat_ids == v) for v in order], dtype=np.int64)
    if any(base_ids[a] == base_ids[b] for a, b in vertex_legs):
        return None
    vertex_leg = vertex_legs[:, 0].copy()
    # imported here: the model imports no Numba until a kinematic result is asked for
    from sgpgrid.model._kernels import kinematics as _k
    from sgpgrid.model._kernels.octahedral import det_k_octahedral

    rng = np.random.default_rng(20160817)
    ratios = []
    rot, rm, m4 = np.empty((3, 3)), np.empty((6, 3)), np.empty((4, 4))
    for _ in range(8):
        pose = np.concatenate(
            [rng.uniform(-1, 1, 2), rng.uniform(0.5, 1.5, 1), rng.uniform(-1, 1, 3)]
        )
        det, bound = _k.det_k_pose(pose, base, platform)
        if abs(det) < 1e-6 * bound:
            continue
        _k.rotation(pose[3], pose[4], pose[5], rot)
        _k.rotated_anchors(rot, platform, rm)
        d4 = det_k_octahedral(pose[0], pose[1], pose[2], rm, base, vertex_leg, vertex_legs, m4)
        ratios.append(det / d4)
    if len(ratios) < 3:
        return None
    ratios = np.array(ratios)
    scale = float(np.median(ratios))
    if not np.allclose(ratios, scale, rtol=1e-8, atol=0):
        return None
    return Octahedral(vertex_leg, vertex_legs, scale)

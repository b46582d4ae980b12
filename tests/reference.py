"""Slow, independent plain-numpy references that the fast kernels are tested against."""

from __future__ import annotations

import itertools

import numpy as np


def rotation(alpha, beta, gamma):
    ca, sa, cb, sb, cg, sg = (
        np.cos(alpha),
        np.sin(alpha),
        np.cos(beta),
        np.sin(beta),
        np.cos(gamma),
        np.sin(gamma),
    )
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cg, -sg], [0, sg, cg]])
    return rz @ ry @ rx


def leg_vectors(base, platform, pose):
    rot = rotation(*pose[3:])
    return np.asarray(pose[:3]) + (platform @ rot.T - base)


def ik(base, platform, pose):
    return np.linalg.norm(leg_vectors(base, platform, pose), axis=1)


def det_k(base, platform, pose):
    """det K (rows [u_i, u_i x R m_i]) and Hadamard's bound, with LAPACK."""
    u = leg_vectors(base, platform, pose)
    rm = platform @ rotation(*pose[3:]).T
    k = np.hstack([u, np.cross(u, rm)])
    return np.linalg.det(k), np.prod(np.linalg.norm(k, axis=1))


def det_b_finite_difference(base, platform, pose, h=1e-6):
    """det of B = dF/dx by central differences of F_i = |u_i|^2 - rho_i^2."""
    pose = np.asarray(pose, dtype=float)
    b = np.empty((6, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = h
        fp = np.sum(leg_vectors(base, platform, pose + step) ** 2, axis=1)
        fm = np.sum(leg_vectors(base, platform, pose - step) ** 2, axis=1)
        b[:, j] = (fp - fm) / (2 * h)
    return np.linalg.det(b)


def state(base, platform, leg_min, leg_max, pose):
    rho = ik(base, platform, pose)
    if not np.all((rho > leg_min) & (rho < leg_max)):
        return 0
    det, bound = det_k(base, platform, pose)
    if abs(det) <= 1e-9 * bound:
        return 0
    return 1 if det > 0 else -1


def state_grid(mechanism, grid):
    """State of every node, one pose at a time."""
    out = np.zeros(grid.shape, dtype=np.int8)
    for index in itertools.product(*(range(n) for n in grid.shape)):
        pose = grid.pose(index)
        out[index] = state(
            mechanism.base, mechanism.platform, mechanism.leg_min, mechanism.leg_max, pose
        )
    return out

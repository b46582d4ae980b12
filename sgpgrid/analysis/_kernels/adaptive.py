"""Kernels of the adaptive (octree) volume of :mod:`sgpgrid.analysis.adaptive`. Arrays and
scalars only.

Cells are addressed by integer indices ``(ix, iy, iz)`` at a refinement level ``L``: cell
``i`` of an axis has width ``h / 2^L`` and centre ``lo + (2 i + 1 - 2^L) h / 2^(L+1)`` (``h``
the base grid's cell width, ``lo`` its first node); at ``L = 0`` that is the base node
``lo + i h``. The children of cell ``i`` are ``2 i`` and ``2 i + 1``.

A cell's *key* is ``base << 3L | path``: ``base`` the C-order index of its base cell and
``path`` the octants (bit ``a`` = parity on axis ``a``) from the base cell down, coarsest
first. So ``child = 8 parent + octant``: the children of a sorted key list, taken in octant
order, are sorted again, and no level ever needs a sort. Cells close in space are mostly
close in key order, which keeps the galloping search of :func:`find_from` short.

States are those of ``Mechanism.state`` at a fixed orientation: the rotated anchors ``rm``
are computed once, and the arithmetic of each leg and of K is the same, operation for
operation, so the states are identical (the tests check this against ``Mechanism.state``).
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.kinematics import position_state

LEGS_OUT = 0  # some leg is outside its limits on the whole cell: state 0 throughout
LEGS_IN = 1  # every leg is inside its limits on the whole cell
LEGS_UNSURE = 2  # a leg limit may cross the cell
OUT_OF_REGION = -128  # the state stored for a cell outside the region: no aspect, not 0
_RTOL = 1e-12  # widens the leg ranges against rounding, so both verdicts stay safe


@serial
def decode(key, level, n_y, n_z):
    """Cell indices ``(ix, iy, iz)`` of ``key`` at ``level``."""
    base = key >> (3 * level)
    kz = base % n_z
    base //= n_z
    ky = base % n_y
    kx = base // n_y
    for shift in range(level - 1, -1, -1):
        octant = (key >> (3 * shift)) & 7
        kx = 2 * kx + (octant & 1)
        ky = 2 * ky + ((octant >> 1) & 1)
        kz = 2 * kz + ((octant >> 2) & 1)
    return kx, ky, kz


@serial
def encode(ix, iy, iz, level, n_y, n_z):
    """Key of the cell ``(ix, iy, iz)`` at ``level`` (the inverse of :func:`decode`)."""
    key = ((ix >> level) * n_y + (iy >> level)) * n_z + (iz >> level)
    for shift in range(level - 1, -1, -1):
        octant = ((ix >> shift) & 1) | (((iy >> shift) & 1) << 1) | (((iz >> shift) & 1) << 2)
        key = 8 * key + octant
    return key


@serial
def find_from(keys, start, target):
    """Index of ``target`` in the sorted, unique ``keys``, or -1; searched outward from ``start``.

    Galloping (exponential, then binary search): the cost grows with the log of the distance
    from ``start``.
    """
    n = keys.shape[0]
    if keys[start] == target:
        return start
    if target > keys[start]:
        below, step = start, 1
        above = min(start + step, n - 1)
        while keys[above] < target and above < n - 1:
            below = above
            step *= 2
            above = min(start + step, n - 1)
        if keys[above] < target:
            return -1
    else:
        above, step = start, 1
        below = max(start - step, 0)
        while keys[below] > target and below > 0:
            above = below
            step *= 2
            below = max(start - step, 0)
        if keys[below] > target:
            return -1
    # now keys[below] <= target <= keys[above]
    while above - below > 1:
        middle = (below + above) // 2
        if keys[middle] <= target:
            below = middle
        else:
            above = middle
    if keys[below] == target:
        return below
    if keys[above] == target:
        return above
    return -1


@serial
def centre(i, level, lo, half_step):
    """Centre coordinate of cell ``i`` of one axis; ``half_step = h / 2^(level+1)``."""
    return lo + (2 * i + 1 - (1 << level)) * half_step


@serial
def leg_verdict(x, y, z, half, offsets, leg_min, leg_max):
    """``LEGS_*`` on the cell of centre ``(x, y, z)`` and half-widths ``half``.

    At a fixed orientation leg ``i`` is ``p + offsets[i]`` (``R m_i - b_i``), so its length
    ranges exactly over the distances from ``q_i`` to the cell (nearest point to farthest
    corner): no interval over-estimation.
    """
    verdict = LEGS_IN
    for i in range(6):
        near = 0.0
        far = 0.0
        for a in range(3):
            d = abs((x, y, z)[a] + offsets[i, a])
            gap = max(d - half[a], 0.0)
            near += gap * gap
            far += (d + half[a]) * (d + half[a])
        near = math.sqrt(near) * (1.0 - _RTOL)
        far = math.sqrt(far) * (1.0 + _RTOL)
        if near >= leg_max or far <= leg_min:
            return LEGS_OUT
        if not (leg_min < near and far < leg_max):
            verdict = LEGS_UNSURE
    return verdict


@serial
def classify_cells(
    cells,
    level,
    lo,
    h,
    rm,
    offsets,
    leg_min,
    leg_max,
    legs_test,
    region_lo,
    region_hi,
    states,
    legs,
):
    """State and leg verdict of each cell ``(K, 3)`` at ``level``; returns the evaluations.

    Outside the region: state ``OUT_OF_REGION``. Where a leg is out on the whole cell: state 0,
    not evaluated. Without ``legs_test`` every verdict is ``LEGS_UNSURE``.
    """
    half = h / 2.0 ** (level + 1)
    k = np.empty((6, 6))
    evaluations = 0
    for r in range(cells.shape[0]):
        cx, cy, cz = cells[r, 0], cells[r, 1], cells[r, 2]
        legs[r] = LEGS_UNSURE
        if not (
            region_lo[0] <= cx < region_hi[0]
            and region_lo[1] <= cy < region_hi[1]
            and region_lo[2] <= cz < region_hi[2]
        ):
            states[r] = OUT_OF_REGION
            continue
        x = centre(cx, level, lo[0], half[0])
        y = centre(cy, level, lo[1], half[1])
        z = centre(cz, level, lo[2], half[2])
        if legs_test:
            legs[r] = leg_verdict(x, y, z, half, offsets, leg_min, leg_max)
        if legs[r] == LEGS_OUT:
            states[r] = 0
        else:
            states[r] = position_state(x, y, z, rm, offsets, leg_min, leg_max, k)
            evaluations += 1
    return evaluations


@serial
def children(parents, level, n_y, n_z, out):
    """Cell indices ``(8 P, 3)`` at ``level + 1`` of the children of each parent key."""
    for p in range(parents.shape[0]):
        px, py, pz = decode(parents[p], level, n_y, n_z)
        for octant in range(8):
            out[8 * p + octant, 0] = 2 * px + (octant & 1)
            out[8 * p + octant, 1] = 2 * py + ((octant >> 1) & 1)
            out[8 * p + octant, 2] = 2 * pz + ((octant >> 2) & 1)


@serial
def outward_neighbours(
    parents, start, keys, states, aspect, level, n_y, n_z, region_lo, region_hi, member, missing
):
    """Aspect membership of each child's 3 face neighbours outside its own parent.

    ``parents = keys[start:start + P]`` (level ``level``); ``states`` is ``(len(keys), 8)``,
    the children's states. A child of octant ``o`` has, on axis ``a``, its sibling
    ``o ^ (1 << a)`` on one side and a cell of the face-adjacent parent on the other. If that
    parent is refined at this level (its key is in ``keys``) the neighbour is its child
    ``o ^ (1 << a)``, already evaluated; outside the region the neighbour counts as state 0;
    otherwise its centre must be evaluated: ``member[r, a] = -1`` and its cell indices go to
    ``missing``, in the C order of ``member``.

    Returns the number of rows of ``missing`` written.
    """
    found = np.empty(6, np.int64)
    n_missing = 0
    for p in range(parents.shape[0]):
        pc = decode(parents[p], level, n_y, n_z)
        # one look-up per face of the parent: the 4 children on a face share the neighbour
        for a in range(3):
            for side in range(2):
                step = 2 * side - 1
                across = 2 * pc[a] + side + step  # the neighbours' index on axis a
                slot = 2 * a + side
                if not (region_lo[a] <= across < region_hi[a]):
                    found[slot] = -2
                    continue
                nx = pc[0] + (step if a == 0 else 0)
                ny = pc[1] + (step if a == 1 else 0)
                nz = pc[2] + (step if a == 2 else 0)
                found[slot] = find_from(keys, start + p, encode(nx, ny, nz, level, n_y, n_z))
        for octant in range(8):
            row = 8 * p + octant
            cc = (
                2 * pc[0] + (octant & 1),
                2 * pc[1] + ((octant >> 1) & 1),
                2 * pc[2] + ((octant >> 2) & 1),
            )
            for a in range(3):
                side = (octant >> a) & 1
                j = found[2 * a + side]
                if j == -2:
                    member[row, a] = 0
                elif j >= 0:
                    member[row, a] = 1 if states[j, octant ^ (1 << a)] == aspect else 0
                else:
                    member[row, a] = -1
                    for b in range(3):
                        missing[n_missing, b] = cc[b] + ((2 * side - 1) if b == a else 0)
                    n_missing += 1
    return n_missing

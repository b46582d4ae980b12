"""The paper's constants, poses and published figures, in one place.

Au, Chung and Chen, *Path Planning and Assembly Mode-Changes of 6-DOF Stewart-Gough-type
Parallel Manipulators*. Equation and table numbers are the paper's; docs/model.md explains
where its printed equations are off (the leg pairing of Eqs. 3-8) and which of its tables this
model reproduces exactly (Table 1) or not (Table 2's negative aspect).

Examples
--------
Poses are ``(x, y, z, alpha, beta, gamma)`` with the angles in radians; the published tables
map the node count to the printed figures:

>>> import math
>>> from sgpgrid import paper
>>> [round(math.degrees(a), 1) for a in paper.P1[3:]]
[-27.0, 9.0, -9.0]
>>> paper.LEG_LIMITS
(0.917823, 2.134458)
>>> volume, cells, filtered_volume, filtered_cells, seconds = paper.TABLE1[11]
>>> cells, filtered_cells
(38, 33)
"""

from __future__ import annotations

import math

import numpy as np

# -- the mechanism (paper Eq. 15, with the leg pairing of docs/model.md section 1) -----------
R = 3**0.25
T1, T2, T3, T4 = 1 / R, R, 3 / (5 * R), 3 * R / 5
BASE_POINTS = {"OA": (-T1, T2, 0.0), "OB": (0.0, 0.0, 0.0), "OC": (T1, T2, 0.0)}
PLATFORM_POINTS = {"MA": (T3, T4, 0.0), "MB": (0.0, 0.0, 0.0), "MC": (2 * T3, 0.0, 0.0)}
# leg i joins PLATFORM_POINTS[LEGS[i][0]] to BASE_POINTS[LEGS[i][1]]; the paper's Eqs. 3-8
# print the base labels cyclically shifted, this pairing reproduces its numbers.
LEGS = (("MA", "OA"), ("MB", "OA"), ("MB", "OB"), ("MC", "OB"), ("MC", "OC"), ("MA", "OC"))
LEG_LIMITS = (0.917823, 2.134458)  # Eq. 16, an open interval


def anchors() -> tuple[np.ndarray, np.ndarray]:
    """Base and platform anchors of the paper's 3-3 platform, ``(6, 3)`` each, in leg order.

    Examples
    --------
    Each base point and each platform point carries two legs (the 3-3 pattern):

    >>> from sgpgrid import paper
    >>> base, platform = paper.anchors()
    >>> base.shape, len({tuple(p) for p in base}), len({tuple(p) for p in platform})
    ((6, 3), 3, 3)
    """
    base = np.array([BASE_POINTS[b] for _, b in LEGS], dtype=np.float64)
    platform = np.array([PLATFORM_POINTS[m] for m, _ in LEGS], dtype=np.float64)
    return base, platform


# -- grid bounds: (lower, upper) per axis, angles in radians ----------------------------------
POSITION_BOUNDS = ((-3.0, 3.0), (-3.0, 3.0), (0.0, 2.0))  # Eq. 18 (Tables 1 and 2)
TABLE2_ANGLE = math.pi / 6  # Eq. 20: every angle within +-30 degrees
PATH_ANGLE = math.pi / 2  # Eq. 17: every angle within +-90 degrees (path planning)
TABLE2_BOUNDS = POSITION_BOUNDS + ((-TABLE2_ANGLE, TABLE2_ANGLE),) * 3
PATH_BOUNDS = POSITION_BOUNDS + ((-PATH_ANGLE, PATH_ANGLE),) * 3  # Eq. 17
PATH_N = 21  # nodes per axis of the path-planning grid (sections 5.3-5.4)


def _pose(x, y, z, alpha, beta, gamma) -> tuple[float, ...]:
    return (x, y, z, *(math.radians(a) for a in (alpha, beta, gamma)))


# -- example poses (x, y, z, alpha, beta, gamma), radians --------------------------------------
P1 = _pose(-0.3, 1.2, 1.4, -27.0, 9.0, -9.0)  # section 5.3, start; positive aspect
P2 = _pose(-0.6, 0.6, 0.9, -9.0, -54.0, 0.0)  # section 5.3, goal; positive aspect
PX1 = _pose(0.30, 0.90, 0.40, -90.0, -45.0, 45.0)  # Eq. 23; negative aspect
PX2 = _pose(0.30, 0.90, 0.41, -87.6, -43.9, -47.6)  # Eq. 25 (rounded as printed); negative
PC2 = _pose(0.30, 0.90, 0.40, -90.0, -45.0, -45.0)  # Eq. 26: the grid cell nearest px2
PX1_LEGS = (2.00, 1.21, 1.03, 1.12, 1.56, 1.17)  # Eq. 24, to 2 decimal places

# -- published tables ---------------------------------------------------------------------------
# Table 1: n -> (unfiltered volume, unfiltered cells, filtered volume, filtered cells, seconds)
TABLE1 = {
    11: (2.736000, 38, 2.376000, 33, 0.18),
    21: (2.799000, 311, 2.763000, 307, 0.27),
    51: (2.707776, 4701, 2.702016, 4691, 1.97),
    101: (2.710872, 37651, 2.709864, 37637, 9.98),
    201: (2.712906, 301434, 2.712609, 301401, 69.50),
    501: (2.712505, 4709210, 2.712474, 4709156, 1079.14),
    801: (2.712406, 19288219, 2.712369, 19287955, 4479.34),
}
TABLE1_CONVERGED = 2.712  # the paper's converged fixed-orientation volume
JIANG_GOSSELIN = 2.758013  # Jiang and Gosselin (2008), the paper's comparison value
# Table 2: n -> (negative volume, cells, positive volume, cells, seconds)
TABLE2 = {
    11: (1.944000, 27, 5.544000, 77, 14),
    16: (2.816000, 132, 5.482667, 257, 2 * 60 + 12),
    21: (2.925000, 325, 5.517000, 613, 10 * 60 + 58),
    26: (2.884608, 626, 5.488128, 1191, 39 * 60 + 51),
    31: (2.874667, 1078, 5.464000, 2049, 3600 + 47 * 60),
    41: (2.919375, 2595, 5.510250, 4898, 9 * 3600 + 19 * 60),
    51: (2.926080, 5080, 5.512896, 9571, 36 * 3600),
}
# Table 3 as printed (its rows do not add up; docs/model.md section 12)
TABLE3 = {
    "positive": 85_766_121,
    "negative": 73_089_637,
    "total_usable": 85_700_522,
    "unreachable": 65_599,
    "entire": 85_766_121,
}
# Timings (Intel i7-2600K at 4.5 GHz, MATLAB), seconds
EVALUATE_21_SECONDS = 352.0  # 21^6 Eq. 17 grid: Jacobian evaluation
FLOOD_FILL_21_SECONDS = 166.0  # same grid: bwconncomp
PRM_FIRST_PATH_SECONDS = 0.004  # p1 -> p2 (section 5.3)
PRM_CONVERGED_SECONDS = 6.826
PRM_ITERATIONS = 158
ASSEMBLY_FIRST_PATH_SECONDS = 5.220  # px1 -> px2 (section 5.4)
ASSEMBLY_CONVERGED_SECONDS = 30.470

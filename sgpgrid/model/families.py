"""Mechanism families: the anchors of parametrised designs (docs/model.md, section 16).

A family turns a few numbers (sizes, radii, angles) into the ``(6, 3)`` base and platform
anchors of :class:`~sgpgrid.model.mechanism.Mechanism`, in leg order, every anchor in the
plane z = 0 of its frame. What a store records is still the anchors (a family is a way to
write them down, not part of the model), so two designs with the same anchors are the same
mechanism.

Each family has a ``*_problem`` function that says what is wrong with its parameters (or
None) as ``(parameter, message)``, so that the configuration layer can name the key, and a
``*_anchors`` function that raises :class:`~sgpgrid.errors.MechanismError` with that
message. Angles are radians here; the configuration layer takes degrees.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from sgpgrid import paper
from sgpgrid.errors import MechanismError
from sgpgrid.model.geometry import degeneracy

PAPER_BASE_SIZE = 2 * paper.T1  # 2 / 3**0.25: side of the paper's base triangle (Eq. 15)
PAPER_PLATFORM_SIZE = 2 * paper.T3  # 0.6 of the base side
PAPER_STROKE = paper.LEG_LIMITS[1] - paper.LEG_LIMITS[0]  # leg_min + stroke == leg_max exactly
MAX_HALF_ANGLE = math.pi / 3  # exclusive: at 60 degrees neighbouring anchor pairs merge

Problem = tuple[str, str] | None


def paper33_problem(base_size=None, platform_size=None) -> Problem:
    """What is wrong with parameters of :func:`paper33_anchors`, or None.

    Returns
    -------
    tuple of (str, str) or None
        The parameter to blame and a one-line message.

    Examples
    --------
    >>> from sgpgrid.model.families import paper33_problem
    >>> paper33_problem(1.5, 0.9) is None
    True
    >>> paper33_problem(1.5, -0.9)
    ('platform_size', 'must be a positive finite number (a side length), got -0.9')
    """
    for name, value in (("base_size", base_size), ("platform_size", platform_size)):
        if value is not None and (problem := _positive(value, "a side length")):
            return name, problem
    base, platform = _paper33(base_size, platform_size)
    return _blame(base, platform, "base_size", "platform_size", "base_size")


def paper33_anchors(base_size=None, platform_size=None) -> tuple[np.ndarray, np.ndarray]:
    """Base and platform anchors of the paper's 3-3 platform at other sizes (docs/model.md 16.1).

    Both triangles are equilateral, as in paper Eq. 15; each is scaled about the origin of its
    frame (the vertex OB of the base, MB of the platform, docs/model.md 1.1), so poses keep
    the paper's meaning and the leg pairing is the paper's (:data:`sgpgrid.paper.LEGS`).

    Parameters
    ----------
    base_size, platform_size : float or None
        Side lengths of the base and platform triangles; None is the paper's
        (:data:`PAPER_BASE_SIZE` = 2 / 3**0.25 and :data:`PAPER_PLATFORM_SIZE`, 0.6 of it).

    Returns
    -------
    base, platform : ndarray, shape (6, 3)
        Anchors in leg order; with both sizes None exactly :func:`sgpgrid.paper.anchors`.

    Raises
    ------
    MechanismError
        For a size that is not a positive finite number, or sizes so unequal that one
        triangle shrinks to a point (docs/model.md 1.5).

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid import paper
    >>> from sgpgrid.model.families import paper33_anchors
    >>> base, platform = paper33_anchors()
    >>> all(np.array_equal(a, b) for a, b in zip((base, platform), paper.anchors()))
    True
    >>> base, platform = paper33_anchors(base_size=3.0, platform_size=1.0)
    >>> sides = np.linalg.norm(base[0] - base[2]), np.linalg.norm(platform[0] - platform[1])
    >>> np.round(sides, 12).tolist()
    [3.0, 1.0]
    """
    problem = paper33_problem(base_size, platform_size)
    if problem:
        raise MechanismError(f"{problem[0]}: {problem[1]}")
    return _paper33(base_size, platform_size)


def semi_regular_problem(
    base_radius, platform_radius, base_half_angle, platform_half_angle
) -> Problem:
    """What is wrong with parameters of :func:`semi_regular_anchors`, or None.

    Returns
    -------
    tuple of (str, str) or None
        The parameter to blame and a one-line message.

    Examples
    --------
    >>> import math
    >>> from sgpgrid.model.families import semi_regular_problem
    >>> semi_regular_problem(1.0, 0.5, 0.2, 0.3) is None
    True
    >>> semi_regular_problem(1.0, 0.5, math.pi / 3, 0.3)[0]
    'base_half_angle'
    """
    radii = (("base_radius", base_radius), ("platform_radius", platform_radius))
    for name, value in radii:
        if problem := _positive(value, "a radius"):
            return name, problem
    angles = (("base_half_angle", base_half_angle), ("platform_half_angle", platform_half_angle))
    for name, value in angles:
        if problem := _half_angle(value):
            return name, problem
    base, platform = _semi_regular(
        base_radius, platform_radius, base_half_angle, platform_half_angle
    )
    # within the ranges above two legs coincide only when one half angle nears 60 degrees and
    # the other 0 (docs/model.md 16.2): blame the one near 60
    near_limit = (
        "base_half_angle" if base_half_angle >= platform_half_angle else "platform_half_angle"
    )
    return _blame(base, platform, "base_radius", "platform_radius", near_limit)


def semi_regular_anchors(
    base_radius, platform_radius, base_half_angle, platform_half_angle
) -> tuple[np.ndarray, np.ndarray]:
    """Anchors of the semi-regular 6-6 hexapod (docs/model.md 16.2).

    Both bodies' anchors lie on circles about the frame's origin, in three pairs: the base
    pairs centred at 0, 120 and 240 degrees, the platform pairs at 60, 180 and 300 degrees.
    For k = 0, 1, 2 (angles from the x axis, in degrees here, radians in the arguments)::

        leg 2k     base  120 k + base_half_angle        platform  120 k + 60 - platform_half_angle
        leg 2k+1   base  120 (k+1) - base_half_angle    platform  120 k + 60 + platform_half_angle

    so each platform pair is joined to the two base anchors either side of it, each platform
    anchor to the nearer one (legs in V pairs). Legs are numbered from 0 here, from 1 in
    messages.

    Parameters
    ----------
    base_radius, platform_radius : float
        Radii of the anchor circles, positive.
    base_half_angle, platform_half_angle : float
        Half the angle between the two anchors of a pair, radians, in [0, pi/3). At 0 a pair
        is one anchor shared by two legs (both 0: a 3-3 platform).

    Returns
    -------
    base, platform : ndarray, shape (6, 3)
        Anchors in leg order, z = 0.

    Raises
    ------
    MechanismError
        For a radius that is not a positive finite number, a half angle outside [0, pi/3),
        or a geometry singular at every pose (docs/model.md 1.5; within these ranges, radii so
        unequal that one body shrinks to a point, or one half angle within rounding of
        pi/3 and the other of 0, which makes two legs coincide).

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.model.families import semi_regular_anchors
    >>> base, platform = semi_regular_anchors(1.0, 0.5, np.radians(10), np.radians(20))
    >>> np.degrees(np.arctan2(base[:2, 1], base[:2, 0])).round(6)
    array([ 10., 110.])
    >>> np.degrees(np.arctan2(platform[:2, 1], platform[:2, 0])).round(6)
    array([40., 80.])
    >>> np.linalg.norm(platform, axis=1).round(12).tolist() == [0.5] * 6
    True
    """
    problem = semi_regular_problem(
        base_radius, platform_radius, base_half_angle, platform_half_angle
    )
    if problem:
        raise MechanismError(f"{problem[0]}: {problem[1]}")
    return _semi_regular(base_radius, platform_radius, base_half_angle, platform_half_angle)


def leg_limits_pair(value) -> tuple[float, float]:
    """``(leg_min, leg_max)`` of a pair; MechanismError if it is not a pair.

    The values themselves are checked by the :class:`~sgpgrid.model.mechanism.Mechanism`.
    """
    try:
        low, high = value
    except (TypeError, ValueError):
        raise MechanismError(
            f"leg_limits must be a pair (leg_min, leg_max), got {type(value).__name__}"
        ) from None
    return low, high


# -- the constructions -------------------------------------------------------------------------
def _paper33(base_size, platform_size) -> tuple[np.ndarray, np.ndarray]:
    base, platform = paper.anchors()
    # multiplied only when a size is given: the default is paper.anchors() bit for bit
    if base_size is not None:
        base = base * (float(base_size) / PAPER_BASE_SIZE)
    if platform_size is not None:
        platform = platform * (float(platform_size) / PAPER_PLATFORM_SIZE)
    return base, platform


def _semi_regular(base_radius, platform_radius, base_half_angle, platform_half_angle):
    hb, hp = float(base_half_angle), float(platform_half_angle)
    base_angles, platform_angles = [], []
    for k in range(3):
        # centre indices mod 3, so that zero half angles give exactly equal points (3-3)
        base_angles += [_centre(k) + hb, _centre((k + 1) % 3) - hb]
        platform_angles += [_centre(k) + math.pi / 3 - hp, _centre(k) + math.pi / 3 + hp]
    return _circle(base_radius, base_angles), _circle(platform_radius, platform_angles)


def _centre(k: int) -> float:
    return 2 * math.pi * k / 3


def _circle(radius, angles) -> np.ndarray:
    r = float(radius)
    return np.array([[r * math.cos(a), r * math.sin(a), 0.0] for a in angles], dtype=np.float64)


# -- checks ------------------------------------------------------------------------------------
def _as_float(value) -> float | None:
    """A real number as a float (an integer too large for one is inf), else None."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return None
    try:
        return float(value)
    except OverflowError:
        return math.inf


def _shown(value) -> str:
    number = _as_float(value)
    return type(value).__name__ if number is None else repr(number)


def _positive(value, what: str) -> str | None:
    """Negative, NaN, inf or not a number; 0 is left to the degeneracy check (one point)."""
    number = _as_float(value)
    if number is None or not 0 <= number < math.inf:
        return f"must be a positive finite number ({what}), got {_shown(value)}"
    return None


def _half_angle(value) -> str | None:
    number = _as_float(value)
    if number is None or not 0 <= number < MAX_HALF_ANGLE:
        return f"must be a number in [0, pi/3) radians ([0, 60) degrees), got {_shown(value)}"
    return None


def _blame(base, platform, base_name: str, platform_name: str, legs_name: str) -> Problem:
    """The parameter behind a degenerate geometry (docs/model.md 1.5) and its reason."""
    problem = degeneracy(base, platform)
    if problem is None:
        return None
    if problem.startswith("base:"):  # a triangle or circle never is, but shrunk to a point
        return base_name, problem
    if problem.startswith("platform:"):
        return platform_name, problem
    return legs_name, problem

"""Mechanism families (docs/model.md 16): the paper's 3-3 at any size, the semi-regular 6-6.

The references are written differently from sgpgrid/model/families.py: the paper's default
is built from paper.BASE_POINTS by label, sizes and angles are measured back (norms, atan2,
chords), and a scaled paper33 is checked through the states of scaled poses.
"""

import doctest
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from reference import state

from sgpgrid import Mechanism, paper
from sgpgrid.errors import MechanismError
from sgpgrid.model import families

DEG = math.pi / 180


# -- paper33 -----------------------------------------------------------------------------------
def _paper_by_label():
    """The paper's anchors from its labelled points and leg pairing (paper Eq. 15)."""
    base = [paper.BASE_POINTS[b] for _, b in paper.LEGS]
    platform = [paper.PLATFORM_POINTS[m] for m, _ in paper.LEGS]
    return np.array(base), np.array(platform)


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"base_size": 2 / 3**0.25, "platform_size": 0.6 * 2 / 3**0.25}, {"base_size": None}],
)
def test_paper33_at_the_papers_sizes_is_the_paper_bit_for_bit(kwargs):
    base, platform = _paper_by_label()
    mech = Mechanism.paper(**kwargs)
    assert mech.base.tobytes() == base.tobytes()
    assert mech.platform.tobytes() == platform.tobytes()
    assert (mech.leg_min, mech.leg_max, mech.name) == (0.917823, 2.134458, "paper33")
    assert mech.to_dict() == Mechanism(base, platform, 0.917823, 2.134458, "paper33").to_dict()


def test_the_papers_default_sizes_are_its_sides():
    base, platform = _paper_by_label()
    assert np.linalg.norm(base[0] - base[4]) == pytest.approx(families.PAPER_BASE_SIZE, rel=1e-15)
    assert families.PAPER_BASE_SIZE == pytest.approx(1.519671, abs=1e-6)  # docs/model.md 1.1
    assert families.PAPER_PLATFORM_SIZE == pytest.approx(0.6 * families.PAPER_BASE_SIZE)


def _sides(points):
    distinct = np.unique(points, axis=0)
    assert len(distinct) == 3
    return [np.linalg.norm(distinct[i] - distinct[j]) for i, j in ((0, 1), (1, 2), (0, 2))]


@settings(max_examples=60, deadline=None)
@given(st.floats(0.05, 20.0), st.floats(0.05, 20.0))
def test_paper33_sizes_are_side_lengths_about_the_frame_origins(base_size, platform_size):
    base, platform = families.paper33_anchors(base_size, platform_size)
    ref_base, ref_platform = _paper_by_label()
    for points, ref, size in ((base, ref_base, base_size), (platform, ref_platform, platform_size)):
        assert _sides(points) == pytest.approx([size] * 3, rel=1e-13)
        assert points[:, 2].tolist() == [0.0] * 6
        # scaled about the origin: the vertex at the origin stays, the others keep direction
        norms = np.linalg.norm(points, axis=1)
        ref_norms = np.linalg.norm(ref, axis=1)
        assert np.array_equal(norms == 0, ref_norms == 0)
        moved = norms > 0
        directions = points[moved] / norms[moved, None]
        assert directions == pytest.approx(ref[moved] / ref_norms[moved, None], abs=1e-14)
        # the same legs share an anchor (the paper's pairing)
        same = (points[:, None] == points[None]).all(axis=2)
        assert np.array_equal(same, (ref[:, None] == ref[None]).all(axis=2))


def test_a_paper33_twice_the_size_has_the_states_of_poses_twice_as_far():
    """Lengths and leg limits doubled (exact in binary floating point): each pose's state
    equals the paper's at half the position, by the plain-numpy reference too."""
    big = Mechanism.paper(
        base_size=2 * families.PAPER_BASE_SIZE,
        platform_size=2 * families.PAPER_PLATFORM_SIZE,
        leg_limits=(2 * paper.LEG_LIMITS[0], 2 * paper.LEG_LIMITS[1]),
    )
    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(-2, 2, (400, 2)), rng.uniform(0, 2, 400)])
    poses = np.column_stack([poses, rng.uniform(-0.6, 0.6, (400, 3))])
    poses = np.vstack([poses, paper.PX1 + rng.uniform(-0.05, 0.05, (100, 6))])  # negative
    doubled = poses.copy()
    doubled[:, :3] *= 2
    small_states = Mechanism.paper().state(poses)
    assert np.array_equal(big.state(doubled), small_states)
    assert {-1, 0, 1} <= set(small_states.tolist())  # the comparison sees every state
    for pose in doubled[::10]:
        assert state(big.base, big.platform, big.leg_min, big.leg_max, pose) == big.state(pose)


# -- semi_regular ------------------------------------------------------------------------------
def _expected_degrees(hb, hp):
    """Leg i: base at 120 ceil(i / 2) -+ hb, platform at 60 + 120 floor(i / 2) -+ hp."""
    base = [120 * ((i + 1) // 2) + (hb if i % 2 == 0 else -hb) for i in range(6)]
    platform = [60 + 120 * (i // 2) + (-hp if i % 2 == 0 else hp) for i in range(6)]
    return np.array(base) % 360, np.array(platform) % 360


def _degrees(points):
    return np.degrees(np.arctan2(points[:, 1], points[:, 0])) % 360


def _angle_between(a, b):
    d = abs(a - b) % 360
    return min(d, 360 - d)


radii = st.floats(0.05, 20.0)
half_angles = st.floats(0.0, 59.5)


@settings(max_examples=80, deadline=None)
@given(radii, radii, half_angles, half_angles)
def test_semi_regular_anchors_against_angles_radii_and_chords(rb, rp, hb, hp):
    assume(families.semi_regular_problem(rb, rp, hb * DEG, hp * DEG) is None)
    base, platform = families.semi_regular_anchors(rb, rp, hb * DEG, hp * DEG)
    assert np.linalg.norm(base, axis=1) == pytest.approx([rb] * 6, rel=1e-14)
    assert np.linalg.norm(platform, axis=1) == pytest.approx([rp] * 6, rel=1e-14)
    assert base[:, 2].tolist() == [0.0] * 6 and platform[:, 2].tolist() == [0.0] * 6
    want_base, want_platform = _expected_degrees(hb, hp)
    for got, want in ((_degrees(base), want_base), (_degrees(platform), want_platform)):
        assert max(_angle_between(g, w) for g, w in zip(got, want, strict=True)) < 1e-9
    # chords: a base pair (legs 2k-1, 2k) is 2 rb sin(hb) wide, a platform pair (2k, 2k+1)
    # 2 rp sin(hp)
    for k in range(3):
        chord_b = np.linalg.norm(base[(2 * k - 1) % 6] - base[2 * k])
        chord_p = np.linalg.norm(platform[2 * k] - platform[2 * k + 1])
        assert chord_b == pytest.approx(2 * rb * math.sin(hb * DEG), abs=1e-13 * rb)
        assert chord_p == pytest.approx(2 * rp * math.sin(hp * DEG), abs=1e-13 * rp)


@settings(max_examples=60, deadline=None)
@given(half_angles, half_angles)
def test_each_platform_anchor_goes_to_the_nearer_base_anchor(hb, hp):
    """The usual pairing: a platform pair's two legs go to the base anchors either side of
    it, each platform anchor to the nearer of the two (legs in V pairs)."""
    base, platform = families.semi_regular_anchors(1.0, 0.5, hb * DEG, hp * DEG)
    b, p = _degrees(base), _degrees(platform)
    for k in range(3):
        i, j = 2 * k, 2 * k + 1
        assert _angle_between(p[i], b[i]) <= _angle_between(p[i], b[j]) + 1e-9
        assert _angle_between(p[j], b[j]) <= _angle_between(p[j], b[i]) + 1e-9
        # the platform pair's centre lies midway between the two base anchors
        middle = _degrees((base[i] + base[j])[None])[0]  # the bisector, free of wrap-around
        assert _angle_between(middle, 60 + 120 * k) < 1e-9


def test_semi_regular_is_symmetric_under_a_third_of_a_turn():
    """Rotating both bodies by 120 degrees maps leg i to leg i + 2."""
    mech = Mechanism.semi_regular(1.3, 0.7, 12 * DEG, 21 * DEG, (0.9, 2.2))
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    turn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    assert np.roll(mech.base, -2, axis=0) == pytest.approx(mech.base @ turn.T, abs=1e-14)
    assert np.roll(mech.platform, -2, axis=0) == pytest.approx(mech.platform @ turn.T, abs=1e-14)
    pose = np.array([0.1, -0.2, 1.1, 0.2, -0.1, 0.15])
    assert mech.ik(pose) == pytest.approx(
        np.linalg.norm(pose[:3] + mech.platform @ _rot(pose[3:]).T - mech.base, axis=1)
    )


def _rot(angles):
    from reference import rotation

    return rotation(*angles)


@pytest.mark.parametrize(
    ("hb", "hp", "octahedral"), [(0, 0, True), (10, 0, False), (0, 10, False), (10, 20, False)]
)
def test_zero_half_angles_make_a_3_3(hb, hp, octahedral):
    mech = Mechanism.semi_regular(1.0, 0.5, hb * DEG, hp * DEG, paper.LEG_LIMITS)
    distinct = (len(np.unique(mech.base, axis=0)), len(np.unique(mech.platform, axis=0)))
    assert distinct == (3 if hb == 0 else 6, 3 if hp == 0 else 6)
    assert (mech.octahedral is not None) is octahedral
    if octahedral:  # the closed form agrees with the general determinant (docs/model.md 5)
        rng = np.random.default_rng(3)
        poses = np.column_stack([rng.uniform(-0.5, 0.5, (50, 2)), rng.uniform(0.5, 1.5, 50)])
        poses = np.column_stack([poses, rng.uniform(-0.5, 0.5, (50, 3))])
        det, _ = mech.det_k(poses)
        ref = [np.linalg.det(_k_matrix(mech, pose)) for pose in poses]
        assert det == pytest.approx(ref, rel=1e-9, abs=1e-12)


def _k_matrix(mech, pose):
    from reference import leg_vectors

    u = leg_vectors(mech.base, mech.platform, pose)
    return np.hstack([u, np.cross(u, mech.platform @ _rot(pose[3:]).T)])


def test_semi_regular_name_and_limits_are_recorded():
    mech = Mechanism.semi_regular(1.0, 0.5, 0.1, 0.2, [0.8, 1.9], name="hexa")
    record = mech.to_dict()
    assert (record["name"], record["leg_min"], record["leg_max"]) == ("hexa", 0.8, 1.9)
    assert Mechanism.from_dict(record) == mech
    assert Mechanism.semi_regular(1.0, 0.5, 0.1, 0.2, [0.8, 1.9]).name == "semi_regular"


# -- refusals ----------------------------------------------------------------------------------
NEAR_60 = math.nextafter(math.pi / 3, 0)
GOOD = {"base_radius": 1.0, "platform_radius": 0.5, "base_half_angle": 0.2}
GOOD |= {"platform_half_angle": 0.3, "leg_limits": (0.9, 2.0)}


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"base_radius": -1.0}, "base_radius: must be a positive finite number"),
        ({"platform_radius": math.nan}, "platform_radius: must be a positive finite"),
        ({"base_radius": math.inf}, "base_radius: must be a positive finite"),
        ({"base_radius": "one"}, "base_radius: must be a positive finite number .*got str"),
        ({"base_radius": 10**400}, "base_radius: must be a positive finite number .*got inf"),
        ({"base_half_angle": 10**400}, "base_half_angle: must be a number in .*got inf"),
        ({"platform_radius": True}, "platform_radius: must be a positive"),
        ({"base_radius": 0.0}, "base_radius: base: the anchors lie on one line"),
        ({"platform_radius": 1e-12}, "platform_radius: platform: the anchors lie on one line"),
        ({"base_half_angle": -0.01}, r"base_half_angle: must be a number in \[0, pi/3\)"),
        ({"platform_half_angle": math.pi / 3}, r"platform_half_angle: must be a number in"),
        ({"platform_half_angle": None}, "platform_half_angle: must be a number"),
        (
            {"base_half_angle": NEAR_60, "platform_half_angle": 0.0},
            "base_half_angle: legs 1 and 2 join the same base and platform anchors",
        ),
        (
            {"base_half_angle": 0.0, "platform_half_angle": NEAR_60},
            "platform_half_angle: legs .* join the same base and platform anchors",
        ),
        ({"leg_limits": 2.0}, r"leg_limits must be a pair \(leg_min, leg_max\)"),
        ({"leg_limits": (2.0, 1.0)}, "need 0 < leg_min < leg_max"),
        ({"name": 3}, "name must be a string"),
    ],
)
def test_bad_semi_regular_arguments_are_mechanism_errors(changes, message):
    with pytest.raises(MechanismError, match=message):
        Mechanism.semi_regular(**(GOOD | changes))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"base_size": -1.0}, "base_size: must be a positive finite number .a side length"),
        ({"platform_size": math.inf}, "platform_size: must be a positive finite"),
        ({"platform_size": "big"}, "platform_size: must be .*got str"),
        ({"base_size": 0.0}, "base_size: base: the anchors lie on one line"),
        ({"base_size": 1e-12}, "base_size: base: the anchors lie on one line"),
        ({"leg_limits": (1.0,)}, "leg_limits must be a pair"),
        ({"leg_limits": (1.0, math.nan)}, "need 0 < leg_min < leg_max"),
    ],
)
def test_bad_paper33_arguments_are_mechanism_errors(kwargs, message):
    with pytest.raises(MechanismError, match=message):
        Mechanism.paper(**kwargs)


def test_paper_takes_its_sizes_by_keyword_only():
    with pytest.raises(TypeError):
        Mechanism.paper(1.5)  # the old signature took none; a positional size is a mistake


@settings(max_examples=60, deadline=None)
@given(radii, radii, st.floats(-90, 150), st.floats(-90, 150))
def test_any_semi_regular_parameters_give_anchors_or_a_mechanism_error(rb, rp, hb, hp):
    problem = families.semi_regular_problem(rb, rp, hb * DEG, hp * DEG)
    if problem is None:
        assert 0 <= hb * DEG < math.pi / 3 and 0 <= hp * DEG < math.pi / 3
        Mechanism.semi_regular(rb, rp, hb * DEG, hp * DEG, paper.LEG_LIMITS)
    else:
        with pytest.raises(MechanismError, match=f"^{problem[0]}: "):
            families.semi_regular_anchors(rb, rp, hb * DEG, hp * DEG)


def test_the_modules_examples_pass():
    """families.py is not a top-level name, so tests/test_public_api.py does not run these."""
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    for test in doctest.DocTestFinder().find(families, "families", globs={}):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0 and result.attempted >= 15


# finite sizes beyond 1e30 are left out: the model accepts any finite anchors, whose squares
# may overflow (numpy then warns); an integer too large for a float is kept (inf, refused)
NUMBERS = st.floats(-1e30, 1e30) | st.sampled_from([math.nan, math.inf, -math.inf, 10**400])
ANYTHING = (
    NUMBERS | st.integers(-(10**30), 10**30) | st.none() | st.booleans() | st.text(max_size=5)
)


@settings(max_examples=150, deadline=None)
@given(st.tuples(ANYTHING, ANYTHING, ANYTHING, ANYTHING), st.tuples(ANYTHING, ANYTHING))
def test_any_arguments_give_a_mechanism_or_a_mechanism_error(semi, sizes):
    for make in (
        lambda: Mechanism.semi_regular(*semi, paper.LEG_LIMITS),
        lambda: Mechanism.paper(base_size=sizes[0], platform_size=sizes[1]),
    ):
        try:
            mech = make()
        except MechanismError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 400
        else:
            assert np.isfinite(mech.base).all() and np.isfinite(mech.platform).all()

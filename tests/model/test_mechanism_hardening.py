"""Degenerate mechanisms and malformed poses are refused at the typed layer (MechanismError,
InputError) instead of giving an all-singular workspace or a state of 0."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid import Mechanism, aspect
from sgpgrid import paper as pp
from sgpgrid.errors import InputError, MechanismError

BASE, PLATFORM = pp.anchors()
HEX = np.array([[np.cos(a), np.sin(a), 0.1 * np.sin(3 * a)] for a in np.arange(6) + 0.3])


def test_the_paper_and_general_6_6_mechanisms_still_construct():
    Mechanism.paper()
    Mechanism(HEX, 0.5 * HEX[::-1])
    rng = np.random.default_rng(5)
    for _ in range(100):
        Mechanism(rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3)))


def replaced(points, rows, value):
    out = np.array(points, dtype=float)
    out[rows] = value
    return out


@pytest.mark.parametrize(
    ("base", "platform", "message"),
    [
        # both ends of two legs equal: two identical rows of K
        (replaced(HEX, [5], HEX[0]), replaced(0.5 * HEX, [5], 0.5 * HEX[0]), "legs 1 and 6"),
        (replaced(BASE, [1], BASE[0]), replaced(PLATFORM, [1], PLATFORM[0]), "legs 1 and 2"),
        # every anchor of a body on one line: the platform turns about it at every pose
        (np.outer(np.arange(6), [1.0, 2.0, 0.0]), PLATFORM, "base: the anchors lie on one line"),
        (BASE, np.zeros((6, 3)), r"platform: the anchors lie on one line \(1 distinct point\)"),
        (BASE, replaced(PLATFORM, [0, 5], PLATFORM[1]), r"platform: .*one line \(2 distinct"),
        (BASE, PLATFORM * [1, 1e-12, 1], "platform: the anchors lie on one line"),
        # four leg lines through one point are linearly dependent
        (replaced(HEX, [1, 2, 3], HEX[0]), HEX, r"base: legs 1, 2, 3 and 4 share one anchor"),
        (HEX, replaced(HEX, [0, 2, 4], HEX[5]), r"platform: legs 1, 3, 5 and 6 share one"),
    ],
)
def test_degenerate_mechanisms_are_refused(base, platform, message):
    with pytest.raises(MechanismError, match=message) as info:
        Mechanism(base, platform)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


@pytest.mark.parametrize(
    ("leg_min", "leg_max", "message"),
    [
        (0.0, 2.0, "need 0 < leg_min < leg_max"),
        (-1.0, 2.0, "need 0 < leg_min < leg_max"),
        (2.0, 1.0, "need 0 < leg_min < leg_max"),
        (1.0, np.inf, "finite"),
        (np.nan, 2.0, "leg_min"),
        ("one", 2.0, "leg_min and leg_max must be numbers"),
    ],
)
def test_leg_limits_must_be_positive_finite_and_ordered(leg_min, leg_max, message):
    with pytest.raises(MechanismError, match=message):
        Mechanism(BASE, PLATFORM, leg_min, leg_max)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("part", ["base", "platform"])
def test_anchors_must_be_finite(part, bad):
    anchors = {"base": BASE.copy(), "platform": PLATFORM.copy()}
    anchors[part][3, 1] = bad
    with pytest.raises(MechanismError, match=rf"{part}: anchors must be finite.*\[3, 1\]"):
        Mechanism(**anchors)


def test_anchor_shapes_and_types_are_input_errors():
    with pytest.raises(MechanismError, match=r"base: anchors must have shape \(6, 3\)"):
        Mechanism(BASE[:5], PLATFORM)
    with pytest.raises(MechanismError, match="platform: anchors must be numbers"):
        Mechanism(BASE, [["a", "b", "c"]] * 6)
    with pytest.raises(MechanismError, match="name must be a string"):
        Mechanism(BASE, PLATFORM, name=3)


def test_a_mechanism_error_is_a_value_error():
    assert issubclass(MechanismError, InputError) and issubclass(InputError, ValueError)


# -- poses of the public methods -------------------------------------------------------------

METHODS = ["ik", "det_b", "det_k", "state", "aspect"]


def call(mech, method, poses):
    return aspect(mech, poses) if method == "aspect" else getattr(mech, method)(poses)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("shape", [(), (5,), (7,), (2, 5), (6, 0)])
def test_wrong_pose_shapes_are_input_errors(paper, method, shape):
    with pytest.raises(InputError, match=r"poses must have shape \(6,\) or \(\.\.\., 6\)"):
        call(paper, method, np.zeros(shape))


@pytest.mark.parametrize("method", METHODS)
def test_non_numeric_poses_are_input_errors(paper, method):
    with pytest.raises(InputError, match="poses must be numbers"):
        call(paper, method, ["a"] * 6)
    with pytest.raises(InputError, match="poses must be numbers"):
        call(paper, method, [1j] * 6)


@given(
    method=st.sampled_from(METHODS),
    batch=st.lists(st.integers(1, 4), max_size=2),
    data=st.data(),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
)
def test_non_finite_poses_are_input_errors(paper, method, batch, data, bad):
    poses = np.tile(np.array(pp.P1), (*batch, 1))
    where = tuple(data.draw(st.integers(0, k - 1)) for k in (*batch, 6))
    poses[where] = bad
    with pytest.raises(InputError, match=r"poses must be finite.*at index") as info:
        call(paper, method, poses)
    assert str(list(where)) in str(info.value)


def test_finite_poses_keep_working(paper):
    assert aspect(paper, pp.P1) == 1
    assert paper.state(np.zeros((0, 6))).shape == (0,)


def test_aspect_needs_a_mechanism():
    with pytest.raises(InputError, match="mechanism must be a Mechanism"):
        aspect("paper33", pp.P1)

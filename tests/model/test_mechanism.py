"""sgpgrid.model.mechanism (docs/model.md 1-4): IK, det B, det K, aspects and cell states
against references; degenerate mechanisms and malformed poses refused with MechanismError and
InputError (instead of an all-singular workspace or a state of 0)."""

import numpy as np
import pytest
from helpers import pose_deg
from hypothesis import assume, given
from hypothesis import strategies as st
from reference import det_b_finite_difference, det_k, ik, state

from sgpgrid import Mechanism
from sgpgrid import paper as pp
from sgpgrid.errors import InputError, MechanismError

# the paper's example poses (sgpgrid.paper holds them once; the degrees here check that copy)
P1, P2, PX1, PX2 = (np.array(p) for p in (pp.P1, pp.P2, pp.PX1, pp.PX2))
BASE, PLATFORM = pp.anchors()


def test_the_paper_module_holds_the_printed_poses():
    np.testing.assert_allclose(P1, pose_deg(-0.3, 1.2, 1.4, -27, 9, -9))
    np.testing.assert_allclose(PX2, pose_deg(0.30, 0.90, 0.41, -87.6, -43.9, -47.6))


def test_ik_of_px1_is_paper_eq24(paper):
    np.testing.assert_array_equal(np.round(paper.ik(PX1), 2), pp.PX1_LEGS)


def test_px2_has_the_legs_of_px1_to_a_hundredth(paper):
    np.testing.assert_allclose(paper.ik(PX2), paper.ik(PX1), atol=0.012)


@pytest.mark.parametrize(("pose", "sign"), [(P1, 1), (P2, 1), (PX1, -1), (PX2, -1)])
def test_sign_of_det_b_at_the_papers_poses(paper, pose, sign):
    assert np.sign(paper.det_b(pose)) == sign
    assert paper.aspect(pose) == sign and paper.state(pose) == sign


def test_batches_keep_their_shape(paper):
    poses = np.stack([P1, P2, PX1, PX2]).reshape(2, 2, 6)
    assert paper.ik(poses).shape == (2, 2, 6)
    assert paper.det_b(poses).shape == (2, 2)
    assert paper.aspect(poses).shape == (2, 2) and paper.state(poses).shape == (2, 2)
    assert paper.aspect(poses).dtype == np.int8 and paper.state(poses).dtype == np.int8
    np.testing.assert_array_equal(paper.state(poses), [[1, 1], [-1, -1]])
    np.testing.assert_allclose(paper.ik(poses)[1, 0], ik(paper.base, paper.platform, PX1))


def test_det_b_is_64_cos_beta_det_k(paper):
    rng = np.random.default_rng(1)
    poses = np.column_stack(
        [
            rng.uniform(-1, 1, (200, 2)),
            rng.uniform(0.3, 1.8, 200),
            rng.uniform(-np.pi, np.pi, (200, 3)),
        ]
    )
    det, _ = paper.det_k(poses)
    np.testing.assert_allclose(
        paper.det_b(poses), 64 * np.cos(poses[:, 4]) * det, rtol=1e-9, atol=1e-9
    )


finite = st.floats(-1.5, 1.5, allow_nan=False)


def mechanism_or_reject(base, platform, leg_min, leg_max):
    """Drawn geometries that are singular at every pose (collinear anchors, repeated legs)
    are refused by Mechanism now; hypothesis draws another."""
    try:
        return Mechanism(np.array(base), np.array(platform), leg_min, leg_max)
    except MechanismError:
        assume(False)


@given(
    base=st.lists(st.tuples(finite, finite, st.just(0.0)), min_size=6, max_size=6),
    platform=st.lists(st.tuples(finite, finite, finite), min_size=6, max_size=6),
    pose=st.tuples(
        finite,
        finite,
        st.floats(0.2, 2.0),
        st.floats(-3, 3),
        st.floats(-1.4, 1.4),
        st.floats(-3, 3),
    ),
)
def test_det_b_matches_finite_differences_on_6_6_geometries(base, platform, pose):
    mech = mechanism_or_reject(base, platform, 0.1, 10.0)
    analytic = mech.det_b(np.array(pose))
    numeric = det_b_finite_difference(mech.base, mech.platform, np.array(pose))
    scale = max(1.0, abs(numeric))
    assert abs(analytic - numeric) <= 1e-5 * scale


@given(
    base=st.lists(st.tuples(finite, finite, finite), min_size=6, max_size=6),
    platform=st.lists(st.tuples(finite, finite, finite), min_size=6, max_size=6),
    pose=st.tuples(finite, finite, finite, st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3)),
)
def test_det_k_and_state_match_numpy(base, platform, pose):
    mech = mechanism_or_reject(base, platform, 0.5, 2.5)
    pose = np.array(pose)
    det, bound = mech.det_k(pose)
    ref_det, ref_bound = det_k(mech.base, mech.platform, pose)
    assert abs(det - ref_det) <= 1e-9 * ref_bound
    np.testing.assert_allclose(bound, ref_bound, rtol=1e-12)
    ratio = abs(ref_det) / ref_bound if ref_bound > 0 else 0.0
    if not 1e-10 < ratio < 1e-8:  # away from the rounding threshold the states must agree
        assert mech.state(pose) == state(mech.base, mech.platform, 0.5, 2.5, pose)


def test_aspect_is_the_sign_of_det_k_and_state_applies_the_leg_limits(paper):
    """aspect ignores the leg limits (docs/model.md 4.1); state is aspect where every leg is
    strictly inside them and 0 elsewhere (4.3); both against the numpy reference."""
    rng = np.random.default_rng(11)
    poses = np.column_stack(
        [rng.uniform(-1, 1, (3000, 2)), rng.uniform(0, 2.5, 3000), rng.uniform(-1, 1, (3000, 3))]
    )
    aspects, states = paper.aspect(poses), paper.state(poses)
    legs = paper.ik(poses)
    inside = np.all((legs > paper.leg_min) & (legs < paper.leg_max), axis=1)
    np.testing.assert_array_equal(states, np.where(inside, aspects, 0))
    compared = 0
    for pose, got in zip(poses, aspects, strict=True):
        det, bound = det_k(paper.base, paper.platform, pose)
        if not 1e-10 < abs(det) / bound < 1e-8:  # away from the threshold, no rounding ties
            assert got == (0 if abs(det) <= 1e-9 * bound else np.sign(det))
            compared += 1
    assert compared > 2900
    # both kinds occur: nonzero aspects with a leg outside, and state == aspect inside
    assert np.count_nonzero(~inside & (aspects != 0)) > 100
    assert np.count_nonzero(inside & (states != 0)) > 100


def test_state_at_beta_plus_minus_90_is_the_sign_of_det_k(paper):
    """det B vanishes at gimbal lock; the state still follows det K and its neighbourhood."""
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(4000):
        pose = np.array(
            [
                *rng.uniform(-1, 1, 2),
                rng.uniform(0.3, 1.6),
                rng.uniform(-np.pi, np.pi),
                rng.choice([-np.pi / 2, np.pi / 2]),
                rng.uniform(-np.pi, np.pi),
            ]
        )
        det, bound = paper.det_k(pose)
        legs_in = np.all((paper.ik(pose) > paper.leg_min) & (paper.ik(pose) < paper.leg_max))
        if not legs_in or abs(det) < 1e-3 * bound:
            continue
        assert abs(paper.det_b(pose)) < 1e-9 * bound  # det B is gimbal-lock zero here
        s = paper.state(pose)
        assert s == np.sign(det) == paper.aspect(pose)
        near = pose.copy()
        near[4] -= np.sign(pose[4]) * 1e-6  # just inside |beta| < 90 degrees
        assert np.sign(paper.det_b(near)) == s
        checked += 1
    assert checked > 20


def test_exact_singularities_get_state_zero(paper):
    """alpha = +-90 degrees, beta = gamma = 0 (Fichter's singularity) is singular: state 0."""
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(2000):
        pose = np.array(
            [
                *rng.uniform(-1.5, 1.5, 2),
                rng.uniform(0.2, 2.0),
                rng.choice([-np.pi / 2, np.pi / 2]),
                0.0,
                0.0,
            ]
        )
        legs = paper.ik(pose)
        if np.all((legs > paper.leg_min) & (legs < paper.leg_max)):
            det, bound = paper.det_k(pose)
            assert abs(det) <= 1e-12 * bound
            assert paper.aspect(pose) == 0 and paper.state(pose) == 0
            found += 1
    assert found > 10


def test_determinants_stay_finite_with_subnormal_entries():
    """Found by hypothesis on a fresh machine: a subnormal pivot made det6 return NaN.

    The geometry is degenerate (Mechanism refuses it), so the kernels are called directly.
    """
    from sgpgrid.model._kernels.kinematics import det6, det_b_batch, det_k_batch

    tiny = 5e-324
    base = np.zeros((6, 3))
    platform = np.zeros((6, 3))
    base[1, 0] = platform[2, 1] = tiny
    with pytest.raises(MechanismError, match="one line"):
        Mechanism(base, platform, 0.1, 10.0)
    poses = np.array([[tiny, 0.0, 1.0, 0.0, tiny, 0.0]])
    det_b, det, bound = np.empty(1), np.empty(1), np.empty(1)
    det_b_batch(poses, base, platform, det_b)
    det_k_batch(poses, base, platform, det, bound)
    assert np.isfinite(det_b[0]) and np.isfinite(det[0])
    k = np.diag([tiny, 1.0, 1.0, 1.0, 1.0, 1.0])
    k[1, 0] = 0.0

    assert det6(k) == tiny


def test_paper_mechanism_is_octahedral_with_unit_scale(paper):
    octa = paper.octahedral
    assert octa is not None and octa.scale == pytest.approx(1.0, rel=1e-12)
    rng = np.random.default_rng(5)
    six_six = Mechanism(rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3)))
    assert six_six.octahedral is None


# -- degenerate mechanisms and malformed poses ----------------------------------------------

HEX = np.array([[np.cos(a), np.sin(a), 0.1 * np.sin(3 * a)] for a in np.arange(6) + 0.3])


def test_general_6_6_mechanisms_construct_and_keep_private_read_only_anchors():
    rng = np.random.default_rng(5)
    geometries = [(HEX, 0.5 * HEX[::-1])]
    geometries += [(rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3))) for _ in range(100)]
    pose = np.array([0.1, -0.2, 1.1, 0.3, -0.2, 0.4])
    for base, platform in geometries:
        given_base = base.copy()
        mech = Mechanism(base, platform, 0.5, 2.5)
        np.testing.assert_array_equal(mech.base, base)
        np.testing.assert_array_equal(mech.platform, platform)
        assert mech.base.dtype == np.float64 and not mech.base.flags.writeable
        base[0, 0] += 1.0  # the caller's array stays the caller's
        assert mech.base[0, 0] == given_base[0, 0]
        np.testing.assert_allclose(mech.ik(pose), ik(mech.base, mech.platform, pose), rtol=1e-13)
        assert Mechanism.from_dict(mech.to_dict()) == mech


def test_from_dict_refuses_a_mapping_without_the_mechanism_keys():
    data = Mechanism.paper().to_dict()
    del data["leg_max"]
    with pytest.raises(MechanismError, match="needs the keys"):
        Mechanism.from_dict(data)
    with pytest.raises(MechanismError, match="got list"):
        Mechanism.from_dict([1, 2])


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
    return getattr(mech, method)(poses)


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


@pytest.mark.parametrize("method", METHODS)
def test_an_empty_batch_gives_an_empty_result(paper, method):
    out = call(paper, method, np.zeros((0, 6)))
    shapes = [a.shape for a in out] if method == "det_k" else [out.shape]
    assert shapes == ([(0, 6)] if method == "ik" else [(0,)] * len(shapes))

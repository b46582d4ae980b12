"""Mechanism model (docs/model.md 1-4): IK, det B, det K, aspects, against references."""

import numpy as np
import pytest
from helpers import pose_deg
from hypothesis import assume, given
from hypothesis import strategies as st
from reference import det_b_finite_difference, det_k, ik, state

from sgpgrid import Mechanism, aspect
from sgpgrid import paper as pp
from sgpgrid.errors import (
    GridError,  # noqa: F401  (import check of the public errors)
    MechanismError,
)

# the paper's example poses (sgpgrid.paper holds them once; the degrees here check that copy)
P1, P2, PX1, PX2 = (np.array(p) for p in (pp.P1, pp.P2, pp.PX1, pp.PX2))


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
    assert aspect(paper, pose) == sign


def test_batches_keep_their_shape(paper):
    poses = np.stack([P1, P2, PX1, PX2]).reshape(2, 2, 6)
    assert paper.ik(poses).shape == (2, 2, 6)
    assert paper.det_b(poses).shape == (2, 2)
    assert aspect(paper, poses).shape == (2, 2)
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
        s = aspect(paper, pose)
        assert s == np.sign(det)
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
            assert aspect(paper, pose) == 0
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


def test_invalid_mechanisms_are_refused():
    good = np.zeros((6, 3))
    with pytest.raises(ValueError, match="shape"):
        Mechanism(np.zeros((5, 3)), good)
    with pytest.raises(ValueError, match="leg_min"):
        Mechanism(good, good, 2.0, 1.0)
    with pytest.raises(ValueError, match="poses"):
        Mechanism.paper().ik(np.zeros(5))


def test_paper_mechanism_is_octahedral_with_unit_scale(paper):
    octa = paper.octahedral
    assert octa is not None and octa.scale == pytest.approx(1.0, rel=1e-12)
    rng = np.random.default_rng(5)
    six_six = Mechanism(rng.uniform(-1, 1, (6, 3)), rng.uniform(-1, 1, (6, 3)))
    assert six_six.octahedral is None

"""Soundness of the interval leg-length bounds that let evaluation skip whole chunks."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from reference import ik as ik_one

from sgpgrid.model.bounds import box_outside_leg_limits, leg_length_bounds

finite = st.floats(-2.0, 2.0, allow_nan=False)
angle = st.floats(-3.2, 3.2, allow_nan=False)
width = st.floats(0.0, 1.5, allow_nan=False)


def ik(poses, base, platform):
    return np.array([ik_one(base, platform, pose) for pose in poses])


@st.composite
def boxes(draw):
    lo = np.array([draw(finite), draw(finite), draw(finite), draw(angle), draw(angle), draw(angle)])
    return lo, lo + np.array([draw(width) for _ in range(6)])


@st.composite
def geometries(draw):
    """The paper's anchors or a random 6-6 geometry."""
    if draw(st.booleans()):
        from sgpgrid import Mechanism

        m = Mechanism.paper()
        return m.base, m.platform
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, (6, 3)), rng.uniform(-0.8, 0.8, (6, 3))


@given(box=boxes(), geometry=geometries(), seed=st.integers(0, 2**31))
def test_every_pose_in_the_box_has_legs_inside_the_bounds(box, geometry, seed):
    lo, hi = box
    base, platform = geometry
    rho_min, rho_max = leg_length_bounds(lo, hi, base, platform)
    rng = np.random.default_rng(seed)
    corners = np.array([np.where(np.array(bits) == 1, hi, lo) for bits in np.ndindex(*(2,) * 6)])
    poses = np.vstack([rng.uniform(lo, hi, (200, 6)), corners])
    legs = ik(poses, base, platform)  # plain numpy, independent of the kernels
    assert np.all(legs >= rho_min), (legs.min(axis=0), rho_min)
    assert np.all(legs <= rho_max), (legs.max(axis=0), rho_max)


@given(box=boxes(), geometry=geometries(), seed=st.integers(0, 2**31))
def test_a_box_called_outside_has_no_pose_inside_the_limits(box, geometry, seed):
    lo, hi = box
    base, platform = geometry
    leg_min, leg_max = 0.9, 2.1
    if not box_outside_leg_limits(lo, hi, base, platform, leg_min, leg_max):
        return
    poses = np.random.default_rng(seed).uniform(lo, hi, (200, 6))
    legs = ik(poses, base, platform)
    inside = np.all((legs > leg_min) & (legs < leg_max), axis=1)
    assert not inside.any()


def test_bounds_are_tight_for_a_single_pose(paper):
    pose = np.array([0.1, 0.2, 1.0, 0.3, -0.2, 0.1])
    rho_min, rho_max = leg_length_bounds(pose, pose, paper.base, paper.platform)
    legs = ik(pose[None], paper.base, paper.platform)[0]
    np.testing.assert_allclose(rho_min, legs, rtol=1e-6)
    np.testing.assert_allclose(rho_max, legs, rtol=1e-6)

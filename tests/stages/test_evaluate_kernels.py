"""The output-sensitive evaluation kernel against the plain one (sgpgrid 0.2's), bit for bit.

Random grids (sizes, bounds, resolutions) of the paper's 3-3 mechanism (closed form) and of
random 6-6 geometries (general 6 x 6 determinant), with leg limits drawn so that the inner
shells (the holes the new kernel skips) cut through the grid; and the kernel's cap on
Hadamard's bound, which must hold at every pose with legs inside.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_evaluate import evaluate_block_plain

from sgpgrid import Grid, Mechanism
from sgpgrid.model._kernels import kinematics as _k
from sgpgrid.stages.evaluate._kernels.evaluate import _hadamard_cap, evaluate_block


def _both(mech: Mechanism, grid: Grid):
    nodes = tuple(grid.nodes(a) for a in range(6))
    octa = mech.octahedral
    closed = (octa.vertex_leg, octa.vertex_legs, octa.scale) if octa else (
        np.zeros(3, np.int64), np.zeros((3, 2), np.int64), 0.0
    )  # fmt: skip
    args = (nodes, float(grid.spacing[2]), mech.base, mech.platform, mech.leg_min, mech.leg_max)
    plain = np.zeros(grid.shape, np.int8)
    fast = np.zeros(grid.shape, np.int8)
    counts = np.zeros(2, np.int64)
    n_plain = evaluate_block_plain(*args, *closed, plain)
    n_fast = evaluate_block(*args, *closed, fast, counts)
    return plain, fast, counts, (n_plain, n_fast)


@settings(max_examples=40, deadline=None)
@given(
    counts=st.lists(st.integers(2, 9), min_size=6, max_size=6),
    centre=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.3, 1.6)),
    half=st.floats(0.1, 2.5),
    angle=st.floats(0.05, 1.5),
    limits=st.tuples(st.floats(0.5, 1.5), st.floats(0.05, 1.5)),
    six_six=st.booleans(),
    seed=st.integers(0, 2**31),
)
def test_the_output_sensitive_kernel_equals_the_plain_one(
    counts, centre, half, angle, limits, six_six, seed
):
    paper = Mechanism.paper()
    rng = np.random.default_rng(seed)
    leg_min, width = limits
    if six_six:
        mech = Mechanism(
            paper.base + 0.3 * rng.standard_normal((6, 3)),
            paper.platform + 0.3 * rng.standard_normal((6, 3)),
            leg_min,
            leg_min + width,
        )
    else:
        mech = Mechanism(paper.base, paper.platform, leg_min, leg_min + width)
    lo = [centre[0] - half, centre[1] - half, centre[2] - half / 2, -angle, -angle, -angle]
    hi = [centre[0] + half, centre[1] + half, centre[2] + half / 2, angle, angle, angle]
    grid = Grid(lo, hi, counts)
    plain, fast, written, evaluated = _both(mech, grid)
    np.testing.assert_array_equal(fast, plain)
    assert evaluated[0] == evaluated[1]  # the same nodes reached the determinant
    assert tuple(written) == (np.count_nonzero(plain == 1), np.count_nonzero(plain == -1))


def test_on_the_table2_grid_with_holes_through_it():
    mech = Mechanism.paper()
    h = np.radians(30)
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], [13, 13, 25, 5, 5, 5])
    plain, fast, written, _ = _both(mech, grid)
    assert np.count_nonzero(plain) > 5_000
    np.testing.assert_array_equal(fast, plain)
    assert written.sum() == np.count_nonzero(plain)


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.1, 3.0))
def test_hadamard_cap_bounds_every_pose_with_legs_inside(seed, spread):
    rng = np.random.default_rng(seed)
    base = spread * rng.normal(size=(6, 3))
    platform = spread * rng.normal(size=(6, 3))
    rm, offsets = np.empty((6, 3)), np.empty((6, 3))
    for pose in rng.uniform(-2, 2, size=(200, 6)):
        _k.pose_anchors(pose, base, platform, rm, offsets)
        longest = np.linalg.norm(pose[:3] + offsets, axis=1).max()
        # the tightest leg limit this pose satisfies: the cap must hold there too
        cap = _hadamard_cap(platform, np.nextafter(longest, np.inf))
        assert _k.twist_bound(pose[0], pose[1], pose[2], rm, offsets) <= cap

"""Assembly modes and assembly-mode changes on the paper's 21^6 grid (paper section 5.4)."""

import numpy as np
import pytest
from planning_helpers import assert_certified
from reference import ik as reference_ik
from reference import state as reference_state

from sgpgrid import paper
from sgpgrid.errors import InvalidPoseError, NoAssemblyModeError
from sgpgrid.model.certify import margin
from sgpgrid.planning import assembly_modes, plan_assembly_change

# the 21^6 grid: pointless without the JIT, so not in `make coverage`
pytestmark = pytest.mark.slow


def test_the_modes_of_px1_include_px2_nearest_first(eq17):
    modes = assembly_modes(eq17, paper.PX1)
    m = eq17.mechanism
    legs = m.ik(np.array(paper.PX1))
    for mode in modes:  # each a real solution of px1's legs
        np.testing.assert_allclose(reference_ik(m.base, m.platform, mode.pose), legs, atol=1e-9)
    assert [mode.distance for mode in modes] == sorted(mode.distance for mode in modes)
    px2 = [mode for mode in modes if np.allclose(mode.pose, paper.PX2, atol=0.02)]
    assert len(px2) == 1  # px2 as printed is rounded to 0.01 and 0.1 degree
    (px2,) = px2
    assert (px2.aspect, px2.inside, px2.reachable) == (-1, True, True)
    assert px2.component == eq17.component_of(paper.PX1)
    unreachable = [mode for mode in modes if not mode.reachable]
    assert all(mode.reason for mode in unreachable)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_px1_to_px2_keeps_the_legs_and_the_negative_aspect(eq17, seed):
    result = plan_assembly_change(eq17, paper.PX1, seed=seed, time_limit=0, progress=False)
    m = eq17.mechanism
    np.testing.assert_array_equal(result.path[0], paper.PX1)
    assert np.allclose(result.path[-1], paper.PX2, atol=0.02)
    assert np.max(np.abs(result.legs[0] - result.legs[-1])) < 1e-9  # same legs at both ends
    mids = (result.path[:-1] + result.path[1:]) / 2
    for pose in np.vstack([result.path, mids]):  # negative throughout (numpy reference)
        assert reference_state(m.base, m.platform, m.leg_min, m.leg_max, pose) == -1
    assert np.abs(np.diff(result.path, axis=0) / eq17.grid.spacing).max() <= 0.1 + 1e-9
    assert_certified(result, m)


def test_an_assembly_change_keeps_the_min_margin_and_refuses_a_pose_inside_it(eq17):
    m = eq17.mechanism
    px1 = np.array(paper.PX1)
    ends = min(float(margin(m, px1)), float(margin(m, paper.PX2)))
    band = 0.5 * ends
    result = plan_assembly_change(eq17, px1, min_margin=band, seed=0, time_limit=0, progress=False)
    assert result.min_margin == band and result.margin >= band
    assert_certified(result, m)  # every step proven at least `band` from any singularity
    with pytest.raises(InvalidPoseError, match=r"pose: its singularity margin [\d.]+ is not"):
        plan_assembly_change(eq17, px1, min_margin=1.01 * float(margin(m, px1)), progress=False)


def test_an_explicit_target_that_is_not_a_mode_is_refused(eq17):
    with pytest.raises(NoAssemblyModeError, match="legs differ"):
        plan_assembly_change(eq17, paper.PX1, target=paper.PC2)


def test_a_mode_in_another_aspect_is_named_as_unreachable(eq17):
    positive = [m for m in assembly_modes(eq17, paper.PX1) if m.aspect == 1 and m.inside]
    assert positive
    with pytest.raises(NoAssemblyModeError, match=r"not reachable: other aspect \(\+1\)"):
        plan_assembly_change(eq17, paper.PX1, target=positive[0].pose)


def test_a_pose_outside_the_leg_limits_names_the_leg(eq17):
    with pytest.raises(InvalidPoseError, match=r"pose: leg \d has length"):
        assembly_modes(eq17, [2.5, 2.5, 1.9, 0.0, 0.0, 0.0])

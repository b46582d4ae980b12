"""The planner, its pieces and the OMPL adapter on the Eq. 17 grid at n = 9 (fast, also in
``make coverage``): every path re-checked with the plain-numpy reference."""

import numpy as np
import pytest
from reference import state as reference_state

import sgpgrid
from sgpgrid import paper
from sgpgrid.planning import Roadmap, Validity, plan, smooth
from sgpgrid.planning.smoothing import path_valid
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.pipeline import build_workspace


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    grid = sgpgrid.Grid(lower, upper, 9)
    path = tmp_path_factory.mktemp("small") / "workspace.zarr"
    ws = build_workspace(
        sgpgrid.Mechanism.paper(), grid, path, execution=sgpgrid.Execution(progress=False)
    )
    clearance(ws, progress=False)
    return ws


@pytest.fixture(scope="module")
def largest(small):
    component = small.largest_component(-1)
    validity = Validity(small, component)
    poses = validity.cell_poses(np.arange(0, len(validity.component), 97))
    return validity, poses[validity.is_valid_batch(poses)]


def _reference_ok(ws, path, aspect):
    m = ws.mechanism
    poses = np.vstack([path, (path[:-1] + path[1:]) / 2])
    return all(
        reference_state(m.base, m.platform, m.leg_min, m.leg_max, p) == aspect for p in poses
    )


def test_paths_between_cells_of_the_largest_component(small, largest):
    validity, poses = largest
    assert poses.shape[0] >= 6
    for i in range(3):
        result = plan(small, poses[i], poses[-1 - i], seed=i, iterations=64, reuse=False)
        assert np.array_equal(result.path[0], poses[i]) and np.array_equal(
            result.path[-1], poses[-1 - i]
        )
        assert path_valid(validity, result.path)
        assert _reference_ok(small, result.path, validity.aspect)
        assert result.iterations <= 64 + 32 and result.cost >= result.length / 10


def test_validity_pieces_agree(small, largest):
    validity, poses = largest
    a, b = poses[0], poses[1]
    assert validity.motion_valid(a, b) == np.isfinite(validity.cost(a, b))
    batch = validity.motion_valid_batch(poses[:-1], poses[1:])
    single = [validity.motion_valid(p, q) for p, q in zip(poses[:-1], poses[1:], strict=True)]
    assert batch.tolist() == single
    assert np.all(validity.clearance(poses) >= 1)
    assert np.isnan(validity.clearance(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])))
    with pytest.raises(sgpgrid.InvalidPoseError):
        validity.is_valid_batch(np.zeros((2, 5)))


def test_the_roadmap_is_the_same_for_the_same_seed(largest):
    validity, _ = largest
    first, second = Roadmap(validity, seed=4), Roadmap(validity, seed=4)
    first.grow(40)
    second.grow(40)
    np.testing.assert_array_equal(first.nodes, second.nodes)
    np.testing.assert_array_equal(first.costs, second.costs)
    assert np.all(np.isfinite(first.costs))


def test_smoothing_returns_a_valid_path_through_the_waypoints(largest):
    validity, poses = largest
    waypoints = np.stack([poses[0], poses[0]])
    path, _ = smooth(waypoints, validity)  # a zero-length path is returned as it is
    assert path_valid(validity, path)


def test_the_ompl_adapter_plans_with_the_same_checks(largest):
    ompl = pytest.importorskip("sgpgrid.planning.ompl", reason="OMPL is the optional extra")
    validity, poses = largest
    # a pair the direct motion joins: this checks the adapter's wiring, not OMPL's sampling
    # (the component fills 0.4 % of the box OMPL samples)
    a, b = next(
        (p, q)
        for p in poses
        for q in poses[::-1]
        if validity.motion_valid(p, q)
        and np.linalg.norm(validity.to_index(p) - validity.to_index(q)) > 1
    )
    setup = ompl.setup_for(validity, planner="PRM", seed=1, cost_threshold=ompl.FIRST_SOLUTION)
    result = ompl.solve(setup, a, b, 5.0)
    assert result["solved"] and result["exact"]
    path = result["path"]
    assert all(validity.motion_valid(p, q) for p, q in zip(path[:-1], path[1:], strict=True))
    assert result["cost"] == pytest.approx(
        sum(validity.cost(p, q) for p, q in zip(path[:-1], path[1:], strict=True))
    )


def test_a_saved_roadmap_serves_the_next_process(small, largest):
    from sgpgrid.planning import clear_roadmaps

    _, poses = largest
    clear_roadmaps()
    plan(small, poses[0], poses[-1], seed=8, iterations=96, reuse=False, save_roadmap=True)
    from sgpgrid.planning.planner import _ROADMAPS

    (saved,) = [r for key, r in _ROADMAPS.items() if key[3] == 8]
    clear_roadmaps()  # as a new process would start
    again = plan(small, poses[1], poses[-2], seed=8, time_limit=0)
    (loaded,) = [r for key, r in _ROADMAPS.items() if key[3] == 8]
    np.testing.assert_array_equal(loaded.positions[: len(saved)], saved.positions)
    np.testing.assert_array_equal(loaded.costs[: saved.edges], saved.costs)
    assert again.iterations == 0 or len(loaded) >= len(saved)

"""The planner on the paper's 21^6 grid: every path re-checked with the numpy reference."""

import json
import subprocess
import sys

import numpy as np
import pytest
from planning_helpers import assert_certified
from reference import state as reference_state

import sgpgrid
from sgpgrid import paper
from sgpgrid.errors import DisconnectedError, InvalidPoseError, StageMissingError
from sgpgrid.planning import Planner, Validity, plan

# the 21^6 grid: pointless without the JIT, so not in `make coverage`
pytestmark = pytest.mark.slow


def _check_path(ws, result, start, goal):
    """The path, re-checked pose by pose and between poses with the plain-numpy reference."""
    m = ws.mechanism
    path = result.path
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    steps = np.abs(np.diff(path, axis=0)) / ws.grid.spacing
    assert steps.max() <= 0.1 + 1e-9  # at least 10 samples per cell width
    # every pose and the midpoints between poses: legs inside, det K of the component's sign
    mids = (path[:-1] + path[1:]) / 2
    for pose in np.vstack([path, mids]):
        assert reference_state(m.base, m.platform, m.leg_min, m.leg_max, pose) == result.aspect
    np.testing.assert_allclose(result.legs, m.ik(path))
    assert np.all(np.sign(result.det_b) == result.aspect)
    assert result.clearance.min() >= 1.0
    assert_certified(result, m)  # and between the poses, proven


@pytest.mark.parametrize("aspect", [1, -1])
def test_random_pairs_give_paths_the_reference_accepts(eq17, component_poses, aspect):
    component, poses = component_poses[aspect]
    for i in range(4):
        start, goal = poses[2 * i], poses[2 * i + 1]
        result = plan(eq17, start, goal, seed=i, time_limit=0, progress=False)
        assert (result.component, result.aspect) == (component, aspect)
        _check_path(eq17, result, start, goal)


def test_the_papers_p1_to_p2(eq17):
    result = plan(eq17, paper.P1, paper.P2, seed=0, time_limit=0.3, progress=False)
    assert result.aspect == 1
    _check_path(eq17, result, np.array(paper.P1), np.array(paper.P2))
    assert result.first_path_samples <= result.best_samples <= result.samples
    assert result.history[0][2] >= result.history[-1][2]  # anytime: the best cost only falls
    values = [h[2] for h in result.history]
    assert all(a > b for a, b in zip(values[:-1], values[1:], strict=True))
    assert [h[1] for h in result.history] == sorted(h[1] for h in result.history)
    assert (result.history[0][1], result.history[-1][1]) == (
        result.first_path_samples,
        result.best_samples,
    )


def test_poses_off_the_nodes_are_planned_exactly(eq17, component_poses):
    _, poses = component_poses[1]
    rng = np.random.default_rng(3)
    for pose in poses[:10]:
        jittered = pose + rng.uniform(-0.2, 0.2, 6) * eq17.grid.spacing
        if Validity(eq17, eq17.largest_component(1), progress=False).is_valid(jittered):
            result = plan(eq17, jittered, poses[-1], seed=0, time_limit=0, progress=False)
            _check_path(eq17, result, jittered, poses[-1])
            return
    pytest.fail("no jittered pose stayed valid")


def test_the_length_objective_is_the_length(eq17, component_poses):
    _, poses = component_poses[-1]
    result = plan(
        eq17, poses[0], poses[1], objective="length", seed=0, time_limit=0.2, progress=False
    )
    index = (result.waypoints - np.array(eq17.grid.lower)) / eq17.grid.spacing
    # the search's best waypoint path, and the returned (smoothed) path
    waypoint_length = np.linalg.norm(np.diff(index, axis=0), axis=1).sum()
    assert result.history[-1][2] == pytest.approx(waypoint_length)
    assert result.objective == "length"
    assert result.objective_value == pytest.approx(result.length)


def test_more_budget_never_costs_more(eq17, component_poses):
    _, poses = component_poses[1]
    first = plan(eq17, poses[4], poses[5], seed=5, time_limit=0, progress=False)
    longer = plan(
        eq17, poses[4], poses[5], seed=5, max_samples=2000, time_limit=1e9, progress=False
    )
    assert longer.history[-1][2] <= first.history[-1][2] + 1e-12
    assert longer.first_path_samples == first.first_path_samples


@pytest.mark.parametrize("budget", [1, 33, 100, 2000])
def test_the_sample_budget_is_met_exactly(eq17, component_poses, budget):
    _, poses = component_poses[1]
    result = plan(
        eq17, poses[2], poses[3], seed=2, max_samples=budget, time_limit=1e9, progress=False
    )
    assert result.samples <= budget
    assert result.samples == budget


def test_a_kept_roadmap_answers_the_next_query(eq17, component_poses):
    _, poses = component_poses[1]
    planner = Planner(eq17, eq17.largest_component(1), seed=11, progress=False)
    planner.solve(poses[6], poses[7], max_samples=500, time_limit=1e9)
    nodes = len(planner.roadmap)
    again = planner.solve(poses[8], poses[9], time_limit=0)
    # the first path came from the kept roadmap (or the guide), without a new sample
    assert (again.samples, again.first_path_samples, planner.samples) == (0, 0, 500)
    assert len(planner.roadmap) >= nodes


_SUBPROCESS = """
import sys, numpy as np, sgpgrid

ws = sgpgrid.open_workspace(sys.argv[1])
start, goal = np.load(sys.argv[2])
result = sgpgrid.plan(ws, start, goal, seed=3, max_samples=600, time_limit=1e9, progress=False)
np.save(sys.argv[3], result.path)
"""


def test_same_seed_same_path_for_one_and_two_threads(eq17, component_poses, tmp_path):
    _, poses = component_poses[1]
    np.save(tmp_path / "query.npy", poses[10:12])
    paths = []
    for threads in (1, 2):
        out = tmp_path / f"path{threads}.npy"
        env = {"NUMBA_NUM_THREADS": str(threads), "PATH": "/usr/bin:/bin"}
        args = [sys.executable, "-c", _SUBPROCESS, str(eq17.location), str(tmp_path / "query.npy")]
        subprocess.run([*args, str(out)], check=True, env=env)
        paths.append(np.load(out))
    np.testing.assert_array_equal(paths[0], paths[1])


def test_start_outside_the_grid_names_the_coordinate_and_bound(eq17):
    pose = np.array(paper.P1)
    pose[1] = 3.5
    with pytest.raises(
        InvalidPoseError, match=r"start: y = 3.5 is outside the grid's upper bound 3"
    ):
        plan(eq17, pose, paper.P2)


def test_goal_outside_the_leg_limits_names_the_leg(eq17):
    far = np.array([2.5, 2.5, 1.9, 0.0, 0.0, 0.0])
    with pytest.raises(
        InvalidPoseError, match=r"goal: leg \d has length [\d.]+, outside its limit"
    ):
        plan(eq17, paper.P1, far)


def test_a_singular_start_is_refused(eq17):
    fichter = np.array([-0.4, 0.6, 0.8, np.pi / 2, 0.0, 0.0])  # legs inside, det K = 0
    assert int(eq17.mechanism.state(fichter)) == 0
    with pytest.raises(InvalidPoseError, match="singularity"):
        plan(eq17, fichter, paper.P2)


def test_different_aspects_have_no_singularity_free_path(eq17):
    with pytest.raises(DisconnectedError, match="between the positive and the negative aspect"):
        plan(eq17, paper.P1, paper.PX1)


def test_different_components_of_one_aspect_are_named(eq17):
    table = eq17.components
    fragment = int(table.ids_of(1)[1])  # the second-largest positive component
    cell = table.representative[fragment - 1]
    pose = eq17.grid.pose(cell)
    with pytest.raises(DisconnectedError, match=rf"component {fragment}, \d+ cells"):
        plan(eq17, paper.P1, pose)


def test_a_store_without_clearance_names_the_command(tmp_path):
    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    grid = sgpgrid.Grid(lower, upper, 7)
    ws = sgpgrid.build_workspace(
        sgpgrid.Mechanism.paper(),
        grid,
        tmp_path / "ws.zarr",
        progress=False,
    )
    with pytest.raises(StageMissingError, match="sgpgrid clearance"):
        plan(ws, paper.P1, paper.P2)


@pytest.mark.parametrize("certify", [True, False])
def test_results_written_as_csv_and_json(eq17, tmp_path, certify):
    result = plan(eq17, paper.P1, paper.P2, time_limit=0, certify=certify)
    assert result.certified == certify
    result.to_csv(tmp_path / "plan.csv")
    rows = np.loadtxt(tmp_path / "plan.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(rows[:, 1:7], result.path)
    np.testing.assert_array_equal(rows[:, 7:13], result.legs)
    np.testing.assert_array_equal(rows[:, 15], result.margins)
    assert np.all(rows[:, 16] == int(certify))  # the file says whether it is certified
    header = (tmp_path / "plan.csv").read_text().splitlines()[0].split(",")
    assert header[-3:] == ["clearance", "margin", "certified"]
    data = json.loads(result.to_json(tmp_path / "plan.json").read_text())
    assert data["smoothed"] == result.smoothed
    assert data["certified"] is certify
    np.testing.assert_array_equal(np.array(data["path"]), result.path)
    np.testing.assert_array_equal(np.array(data["margins"]), result.margins)
    if certify:
        assert_certified(result, eq17.mechanism)
        assert data["margin"] == result.margin > 0
    else:  # the sampled check proves nothing: no certified bound
        assert np.isnan(result.margin) and np.isnan(data["margin"])

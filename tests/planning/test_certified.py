"""Certified planning (issue 17): crossing motions refused, the margin band kept, the margin
objective's paths farther from singularities, and every plan's steps certified again here
by the model's certificate (``conftest.assert_certified``)."""

import math

import numpy as np
import pytest
from crossings import crossings, scaled_det
from planning_helpers import assert_certified

from sgpgrid import paper
from sgpgrid.errors import InvalidPoseError
from sgpgrid.model._kernels import certify as kc
from sgpgrid.model.certify import (
    CERTIFIED,
    DEFAULT_MAX_BOXES,
    certify_motion,
    certify_motions,
    margin,
    motion_arrays,
)
from sgpgrid.planning import Planner, Validity, plan

# the 21^6 grid: pointless without the JIT, so not in `make coverage`
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def largest(eq17):
    """Both aspects' largest components, certified and with the old sampled check."""
    return {
        aspect: (
            Validity(eq17, eq17.largest_component(aspect), progress=False),
            Validity(eq17, eq17.largest_component(aspect), certify=False, progress=False),
        )
        for aspect in (1, -1)
    }


@pytest.fixture(scope="module")
def crossing_motions(largest):
    return crossings([largest[1][0], largest[-1][0]], 8, seed=17)


def test_crossing_motions_are_what_the_issue_describes(largest, crossing_motions):
    """Both ends valid poses of the component, the cell walk in it, a dip of the other sign
    between them (dense float samples); the old sampled check accepts some of them."""
    accepted = 0
    for validity, a, b, t in crossing_motions:
        mech = validity.mechanism
        ends = np.sign(scaled_det(mech, np.stack([a, b])))
        assert ends.tolist() == [validity.aspect] * 2
        assert np.sign(scaled_det(mech, a + t * (b - a))) == -validity.aspect
        assert validity.is_valid(a) and validity.is_valid(b)
        sampled = largest[validity.aspect][1]
        accepted += sampled.motion_valid(a, b)
    assert accepted >= 2, accepted


def test_crossing_motions_are_refused_and_planned_around(eq17, crossing_motions):
    for validity, a, b, _ in crossing_motions:
        assert not validity.motion_valid(a, b)
        assert validity.motion_margin(a, b) == 0.0
        assert not validity.motion_valid_batch(a[None], b[None])[0]
        assert certify_motion(validity.mechanism, a, b).outcome != CERTIFIED  # independently
        result = plan(eq17, a, b, seed=0, time_limit=0, progress=False)
        assert_certified(result, eq17.mechanism)
        # never the straight motion through the singularity: a via point off the line
        assert result.waypoints.shape[0] > 2
        index = validity.to_index(result.path)
        line = validity.to_index(a) + np.outer(
            np.linspace(0, 1, len(index)), validity.to_index(b) - validity.to_index(a)
        )
        assert np.abs(index - line).max() > 1e-3


def test_a_pose_is_valid_only_with_its_aspect_proven(largest):
    validity, sampled = largest[1]
    poses = validity.cell_poses(np.arange(0, len(validity.component), 997))
    certified = validity.is_valid_batch(poses)
    assert certified.tolist() == [bool(validity.is_valid(p)) for p in poses]
    # each valid pose is a certified zero-length motion of the component's sign
    for pose in poses[certified][:20]:
        result = certify_motion(validity.mechanism, pose, pose)
        assert (result.outcome, result.sign) == (CERTIFIED, validity.aspect)
    assert np.all(sampled.is_valid_batch(poses)[certified])  # the float rule agrees
    assert not validity.is_valid(np.array(paper.PX1))  # the other aspect


def test_the_validity_margins_are_the_models(largest):
    validity, _ = largest[-1]
    poses = validity.cell_poses(np.arange(0, len(validity.component), 4999))
    np.testing.assert_array_equal(validity.margin_batch(poses), margin(validity.mechanism, poses))
    assert validity.margin(poses[0]) == float(margin(validity.mechanism, poses[0]))
    a, b = poses[0], validity.cell_poses([1])[0]
    if validity.motion_valid(a, b):
        bound = validity.motion_margin(a, b)
        assert bound == certify_motion(validity.mechanism, a, b).margin
        assert 0 < bound <= min(validity.margin(a), validity.margin(b))


def test_roadmap_edges_are_decided_as_with_every_margin_bound(largest, crossing_motions):
    """``check_edges`` (the certificate's DECIDE: a box's SLOPE bound only where the others
    do not certify it) accepts exactly the motions ``check_edge_margins`` (every bound) does,
    at the same costs; each accepted one is certified by the model with that margin bound."""
    for aspect in (1, -1):
        validity = largest[aspect][0]
        rng = np.random.default_rng(11 + aspect)
        n = 300
        a = validity.cell_poses(rng.integers(0, len(validity.component), n))
        b = a + rng.uniform(-1.5, 1.5, a.shape) * validity.component.spacing  # roadmap-like
        nodes, first = np.vstack([a, b]), np.arange(n)
        costs = validity.check_edges(nodes, first, first + n)
        full, margins = validity.check_edge_margins(nodes, first, first + n)
        np.testing.assert_array_equal(costs, full)
        accepted = np.isfinite(costs)
        assert 20 < accepted.sum() < n - 20, accepted.sum()  # both kinds, in numbers
        model = certify_motions(validity.mechanism, a[accepted], b[accepted])
        assert np.all(model.outcome == CERTIFIED) and np.all(model.sign == aspect)
        np.testing.assert_array_equal(margins[accepted], model.margin)
        # the same boxes too, on longer motions: each box decided as with every bound (and
        # not as with PERRON alone: SLOPE decides some boxes)
        far = a + rng.uniform(-5.0, 5.0, a.shape) * validity.component.spacing
        runs = {}
        for method in (kc.DEFAULT_METHOD, kc.DEFAULT_METHOD | kc.DECIDE, kc.PERRON):
            out, boxes = np.zeros((n, 6)), np.zeros(n, np.int64)
            kc.certify_serial(a, far, *motion_arrays(validity.mechanism), 0.0,
                              DEFAULT_MAX_BOXES, method, 1, out, boxes)  # fmt: skip
            runs[method] = (out[:, :4], boxes)
        decide, full = runs[kc.DEFAULT_METHOD | kc.DECIDE], runs[kc.DEFAULT_METHOD]
        np.testing.assert_array_equal(decide[0], full[0])
        np.testing.assert_array_equal(decide[1], full[1])
        assert not np.array_equal(runs[kc.PERRON][1], full[1])
    for validity, a, b, _ in crossing_motions:
        assert validity.check_edges(np.stack([a, b]), [0], [1])[0] == math.inf


def test_min_margin_is_kept_along_the_whole_path(eq17, largest):
    validity, _ = largest[1]
    rng = np.random.default_rng(5)
    m = eq17.mechanism
    for _ in range(3):
        a, b = validity.cell_poses(rng.integers(0, len(validity.component), 2))
        band = 0.5 * min(validity.margin(a), validity.margin(b))
        result = plan(eq17, a, b, min_margin=band, seed=1, time_limit=0.1, progress=False)
        assert result.min_margin == band and result.margin >= band
        assert_certified(result, m)  # each step certified again with min_margin = band


def test_a_query_inside_the_band_is_refused(eq17):
    m = eq17.mechanism
    low, high = float(margin(m, paper.P1)), float(margin(m, paper.P2))
    band = 1.01 * low
    assert low < band < high  # p1 is inside the band, p2 outside it
    with pytest.raises(InvalidPoseError, match="start: its singularity margin 0.36.* min_margin"):
        plan(eq17, paper.P1, paper.P2, min_margin=band, progress=False)
    with pytest.raises(InvalidPoseError, match="goal: its singularity margin 0.36"):
        plan(eq17, paper.P2, paper.P1, min_margin=band, progress=False)
    planner = Planner(eq17, eq17.component_of(paper.P1), min_margin=low / 2, progress=False)
    assert planner.validity.min_margin == low / 2
    assert_certified(planner.solve(paper.P1, paper.P2, time_limit=0), m)


def _contrasting_pairs(validity, count, seed):
    """Pairs of cell nodes not joined by a valid direct motion (an objective has a choice)."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < count:
        a, b = validity.cell_poses(rng.integers(0, len(validity.component), 2))
        if validity.is_valid(a) and validity.is_valid(b) and not validity.motion_valid(a, b):
            found.append((a, b))
    return found


def test_the_margin_objective_keeps_farther_from_singularities(eq17, largest):
    """On the same roadmap (same seed and sample budget), the margin objective's paths keep a
    larger smallest margin than the length objective's, for a few pairs of the negative
    aspect, and its value is the integral of 1 + w / margin(node) along the waypoints."""
    validity, _ = largest[-1]
    budget = {"time_limit": 1e9, "max_samples": 400, "smooth": False}
    nodes = validity.cell_poses(np.arange(len(validity.component)))
    node_margins = margin(eq17.mechanism, nodes).astype(np.float32)  # as the objective keeps them
    by_margin, by_length = [], []
    for i, (a, b) in enumerate(_contrasting_pairs(validity, 6, seed=3)):
        kept = Planner(eq17, validity=validity, objective="margin", seed=i).solve(a, b, **budget)
        short = Planner(eq17, validity=validity, objective="length", seed=i).solve(a, b, **budget)
        for result in (kept, short):
            assert_certified(result, eq17.mechanism)
        by_margin.append(kept.margin)
        by_length.append(short.margin)
        assert kept.length >= short.length * (1 - 1e-9)  # the shortest is the length's
        weights = (1 + 0.3 / np.maximum(node_margins, 1e-6)).astype(np.float32)
        steps = zip(kept.waypoints[:-1], kept.waypoints[1:], strict=True)
        value = sum(validity.cost(p, q, weights) for p, q in steps)
        assert kept.objective_value == pytest.approx(value, rel=1e-9)
    assert np.median(by_margin) > 1.5 * np.median(by_length), (by_margin, by_length)
    assert sum(k > s for k, s in zip(by_margin, by_length, strict=True)) >= 3


def test_sampled_plans_say_they_are_not_certified(eq17):
    result = plan(eq17, paper.P1, paper.P2, certify=False, time_limit=0, progress=False)
    assert not result.certified and math.isnan(result.margin)
    assert result.summary()["certified"] is False
    np.testing.assert_array_equal(result.margins, margin(eq17.mechanism, result.path))

"""Adaptive refinement of boundary cells against uniform grids and a direct-evaluation reference.

The references here share only the cell convention with :mod:`sgpgrid.analysis.adaptive` (cell ``i``
of level ``L`` centred at ``lo + (2 i + 1 - 2^L) h / 2^(L+1)``): they evaluate every centre
and every neighbour with ``mechanism.state``, with no keys, look-ups or reuse.
"""

import numpy as np
import pytest
from reference import rotation

from sgpgrid import Grid, Mechanism, paper
from sgpgrid.analysis.adaptive import AdaptiveVolume, adaptive_volume
from sgpgrid.errors import InputError
from sgpgrid.stages.evaluate import evaluate_box

PAPER_BOUNDS = paper.POSITION_BOUNDS  # Eq. 18
CUT_BOUNDS = ((-3.0, 3.0), (-3.0, 3.0), (0.0, 1.2))  # z = 1.2 cuts the workspace (z ~ 0.1-2)
RTOL = 1e-12


@pytest.fixture(scope="module")
def mech():
    return Mechanism.paper()


def _centres(cells, level, lo, h):
    return lo + (2 * cells + 1 - 2**level) * (h / 2 ** (level + 1))


def _states(mech, cells, level, lo, h, orientation=(0, 0, 0)):
    poses = np.zeros(cells.shape[:-1] + (6,))
    poses[..., :3] = _centres(cells, level, lo, h)
    poses[..., 3:] = orientation
    return mech.state(poses)


def _overlap(index, level, n, region):
    # Fraction of a cell's width inside the region on one axis, in units of h / 2^(L+1): a cell
    # spans [m - 1, m + 1]; the base cells span [-2^L, 2^L (2n - 1)], the box [0, 2^(L+1)(n-1)].
    m = 2 * index + 1 - 2**level
    if region == "cells":
        start, stop = -(2**level), 2**level * (2 * n - 1)
    else:
        start, stop = 0, 2 ** (level + 1) * (n - 1)
    return np.clip(np.minimum(m + 1, stop) - np.maximum(m - 1, start), 0, 2) / 2


def _weights(cells, level, n, region):
    return _overlap(cells, level, n, region).prod(axis=-1)


def _leg_verdict(mech, cells, level, lo, h, orientation):
    # 0: a leg out on the whole cell; 1: all legs in on the whole cell; 2: undecided.
    centres = _centres(cells, level, lo, h)
    half = h / 2 ** (level + 1)
    anchors = mech.base - mech.platform @ rotation(*orientation).T
    d = np.abs(centres[:, None, :] - anchors[None])
    near = np.sqrt((np.maximum(d - half, 0) ** 2).sum(-1)) * (1 - RTOL)
    far = np.sqrt(((d + half) ** 2).sum(-1)) * (1 + RTOL)
    out = ((near >= mech.leg_max) | (far <= mech.leg_min)).any(-1)
    inside = ((near > mech.leg_min) & (far < mech.leg_max)).all(-1)
    return np.where(out, 0, np.where(inside, 1, 2))


def reference(
    mech, n, depth, region, leg_bounds, bounds=PAPER_BOUNDS, orientation=(0, 0, 0), aspect=1
):
    """(cells, boundary, lower, upper, volume) per level, by direct evaluation."""
    lo = np.array([b[0] for b in bounds])
    h = (np.array([b[1] for b in bounds]) - lo) / (n - 1)
    steps = np.array([[(o >> a) & 1 for a in range(3)] for o in range(8)])
    cells = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3)
    lower, out = 0.0, []
    for level in range(depth + 1):
        if level:
            cells = (2 * cells[:, None, :] + steps).reshape(-1, 3)
        weight = _weights(cells, level, n, region)
        cells, weight = cells[weight > 0], weight[weight > 0]
        member = _states(mech, cells, level, lo, h, orientation) == aspect
        differs = np.zeros(len(cells), bool)
        for a in range(3):
            for sign in (1, -1):
                other = cells.copy()
                other[:, a] += sign
                beside = _states(mech, other, level, lo, h, orientation) == aspect
                beside &= _weights(other, level, n, region) > 0
                differs |= member != beside
        verdict = (
            _leg_verdict(mech, cells, level, lo, h, orientation)
            if leg_bounds
            else np.full(len(cells), 2)
        )
        split = (verdict != 0) & (differs | ((verdict == 2) & leg_bounds))
        unit = np.prod(h) / 8**level
        lower += weight[member & ~split].sum() * unit
        out.append(
            (
                len(cells),
                int(split.sum()),
                lower,
                lower + weight[split].sum() * unit,
                lower + weight[split & member].sum() * unit,
            )
        )
        cells = cells[split]
    return out


def fine_volume(mech, n, depth, region, bounds=PAPER_BOUNDS, orientation=(0, 0, 0), aspect=1):
    """Uniform-grid volume whose cells are the finest adaptive cells (2^depth per base cell)."""
    lo = np.array([b[0] for b in bounds])
    h = (np.array([b[1] for b in bounds]) - lo) / (n - 1)
    index = np.arange(n * 2**depth)
    axes = []
    for a in range(3):
        keep = _overlap(index, depth, n, region) > 0
        axes.append(_centres(index[keep], depth, lo[a], h[a]))
    poses = np.zeros(tuple(len(v) for v in axes) + (6,))
    poses[..., :3] = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    poses[..., 3:] = orientation
    count = int((mech.state(poses) == aspect).sum())
    return count, count * np.prod(h) / 8**depth, axes


def test_depth_zero_is_the_uniform_grid_exactly(mech):
    for n, table1 in ((11, 38), (21, 311), (51, 4701)):
        grid = Grid([-3, -3, 0], [3, 3, 2], n)
        states, _, _ = evaluate_box(mech, grid)
        count = int((states == 1).sum())
        assert count == table1
        for leg_bounds in (True, False):
            result = adaptive_volume(mech, base_n=n, depth=0, leg_bounds=leg_bounds)
            assert isinstance(result, AdaptiveVolume)
            assert result.volume == count * grid.cell_volume
            assert result.lower <= result.volume <= result.upper
            assert result.levels[0].cells == n**3


@pytest.mark.slow
@pytest.mark.parametrize(
    ("region", "leg_bounds", "bounds"),
    [
        ("cells", True, PAPER_BOUNDS),
        ("cells", False, PAPER_BOUNDS),
        ("box", True, CUT_BOUNDS),
        ("cells", True, CUT_BOUNDS),
    ],
)
def test_levels_match_direct_evaluation(mech, region, leg_bounds, bounds):
    result = adaptive_volume(
        mech, base_n=11, depth=3, region=region, leg_bounds=leg_bounds, bounds=bounds
    )
    expected = reference(mech, 11, 3, region, leg_bounds, bounds)
    assert len(result.levels) == 4
    for level, (cells, boundary, lower, upper, volume) in zip(result.levels, expected, strict=True):
        assert (level.cells, level.boundary) == (cells, boundary)
        assert level.lower == pytest.approx(lower, rel=1e-12)
        assert level.upper == pytest.approx(upper, rel=1e-12)
        assert level.volume == pytest.approx(volume, rel=1e-12)
    # reuse of refined neighbours' states: fewer evaluations than cells plus all 6 neighbours
    assert sum(v.evaluations for v in result.levels[1:]) < 4 * sum(
        v.cells for v in result.levels[1:]
    )


@pytest.mark.slow
@pytest.mark.parametrize("aspect", [1, -1])
def test_both_aspects_at_a_tilted_orientation_match_direct_evaluation(mech, aspect):
    # at beta = 1 rad both aspects lie in the box, face to face across a singular surface
    orientation = (0.0, 1.0, 0.0)
    result = adaptive_volume(mech, base_n=15, depth=3, orientation=orientation, aspect=aspect)
    expected = reference(mech, 15, 3, "cells", True, orientation=orientation, aspect=aspect)
    for level, (cells, boundary, lower, upper, volume) in zip(result.levels, expected, strict=True):
        assert (level.cells, level.boundary) == (cells, boundary)
        assert (level.lower, level.upper, level.volume) == pytest.approx(
            (lower, upper, volume), rel=1e-12
        )
    grid = Grid([-3, -3, 0], [3, 3, 2], 15, orientation=orientation)
    states, _, _ = evaluate_box(mech, grid)
    assert result.levels[0].volume == (states == aspect).sum() * grid.cell_volume
    _, v_fine, _ = fine_volume(mech, 15, 3, "cells", orientation=orientation, aspect=aspect)
    assert result.lower < v_fine < result.upper
    assert result.volume == pytest.approx(v_fine, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(("n", "depth"), [(11, 3), (21, 2)])
def test_interval_brackets_the_uniform_grid_of_the_finest_cells(mech, n, depth):
    count, v_fine, axes = fine_volume(mech, n, depth, "cells")
    # The same cells as a Grid: first and last fine centres, n 2^depth nodes. (Not
    # Grid(n=(n-1) 2^depth + 1) on the bounds: its cells overhang by half a fine cell only.)
    grid = Grid([a[0] for a in axes], [a[-1] for a in axes], n * 2**depth)
    np.testing.assert_allclose(grid.spacing, [a[1] - a[0] for a in axes], rtol=1e-12)
    states, _, _ = evaluate_box(mech, grid)
    assert int((states == 1).sum()) == count
    for leg_bounds in (True, False):
        result = adaptive_volume(mech, base_n=n, depth=depth, leg_bounds=leg_bounds)
        assert result.lower <= v_fine <= result.upper
        assert result.error_bound == pytest.approx(result.upper - result.lower)
    # with the leg-limit test, every fine centre agrees with the cell that holds it
    result = adaptive_volume(mech, base_n=n, depth=depth)
    assert result.volume == pytest.approx(v_fine, rel=1e-12)


@pytest.mark.slow
def test_neighbour_rule_alone_misses_the_thin_features(mech):
    # the tapered regions under the workspace: in no base cell's centre at n = 11
    _, v_fine, _ = fine_volume(mech, 11, 3, "cells")
    alone = adaptive_volume(mech, base_n=11, depth=3, leg_bounds=False)
    assert v_fine - alone.volume > 0.02


@pytest.mark.slow
def test_bound_shrinks_by_about_half_per_level(mech):
    result = adaptive_volume(mech, base_n=21, depth=5)
    bounds = np.array([v.bound for v in result.levels])
    assert np.all(np.diff(bounds) < 0)
    np.testing.assert_allclose(bounds[2:] / bounds[1:-1], 0.5, atol=0.05)
    assert result.error_bound == bounds[-1]
    lowers = [v.lower for v in result.levels]
    uppers = [v.upper for v in result.levels]
    assert np.all(np.diff(lowers) >= 0) and np.all(np.diff(uppers) <= 0)
    assert result.lower <= 2.712406 <= result.upper  # the uniform 801 grid (Table 1)
    assert result.volume == pytest.approx(2.712406, abs=2e-4)


@pytest.mark.slow
def test_box_region_against_cells_region(mech):
    # the workspace lies inside the paper's box: the same volume; "box" drops the overhang's
    # undecided (leg-limit) cells, so its interval is narrower
    cells = adaptive_volume(mech, base_n=21, depth=3, region="cells")
    box = adaptive_volume(mech, base_n=21, depth=3, region="box")
    assert (box.volume, box.lower) == (cells.volume, cells.lower)
    assert box.upper < cells.upper
    # z = 1.2 cuts it: "cells" also holds the slab z in [1.2, 1.2 + h/2] above the box
    cells = adaptive_volume(mech, base_n=21, depth=3, region="cells", bounds=CUT_BOUNDS)
    box = adaptive_volume(mech, base_n=21, depth=3, region="box", bounds=CUT_BOUNDS)
    _, v_cells, _ = fine_volume(mech, 21, 3, "cells", CUT_BOUNDS)
    _, v_box, _ = fine_volume(mech, 21, 3, "box", CUT_BOUNDS)
    assert box.lower <= v_box <= box.upper and cells.lower <= v_cells <= cells.upper
    assert box.volume == pytest.approx(v_box, rel=1e-12)
    assert cells.volume == pytest.approx(v_cells, rel=1e-12)
    assert cells.volume - box.volume > 0.05
    # depth 0 of "box": base cells on z = 0 and z = 1.2 count half
    grid = Grid([-3, -3, 0], [3, 3, 1.2], 21)
    states, _, _ = evaluate_box(mech, grid)
    weight = np.ones(21)
    weight[[0, -1]] = 0.5
    expected = ((states == 1) * weight).sum() * grid.cell_volume
    assert adaptive_volume(
        mech, base_n=21, depth=0, region="box", bounds=CUT_BOUNDS
    ).volume == pytest.approx(expected, rel=1e-12)


@pytest.mark.slow
def test_negative_aspect_is_the_mirror_image(mech):
    below = ((-3.0, 3.0), (-3.0, 3.0), (-2.0, 0.0))
    mirror = adaptive_volume(mech, base_n=21, depth=3, bounds=below, aspect=-1)
    upper = adaptive_volume(mech, base_n=21, depth=3)
    assert mirror.volume == pytest.approx(upper.volume, rel=1e-9)
    assert adaptive_volume(mech, base_n=21, depth=1, bounds=below).volume == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"region": "sphere"}, "region must be one of"),
        ({"aspect": 0}, "aspect must be"),
        ({"aspect": True}, "aspect must be"),
        ({"base_n": 1}, "base_n must be"),
        ({"base_n": (11, 11)}, "base_n must be"),
        ({"base_n": 11.5}, "base_n must be"),
        ({"depth": -1}, "depth must be"),
        ({"depth": 1.0}, "depth must be"),
        ({"depth": 30}, "too deep"),
        ({"bounds": ((0, 1), (0, 1))}, "bounds must be"),
        ({"bounds": ((0, 1), (0, 1), (1, 1))}, "lower bound must be below"),
        ({"bounds": ((0, 1), (0, 1), (0, np.inf))}, "bounds must be"),
        ({"orientation": (0, 0)}, "orientation must be"),
        ({"leg_bounds": "yes"}, "leg_bounds must be"),
        ({"orientation": "abc"}, "orientation must be"),
        ({"bounds": [(0, 1), (0, 1), (0,)]}, "bounds must be"),
        ({"base_n": "eleven"}, "base_n must be"),
        ({"region": ["cells"]}, "region must be one of"),
        ({"aspect": np.array([1, -1])}, "aspect must be"),
    ],
)
def test_bad_arguments(mech, kwargs, message):
    with pytest.raises(InputError, match=message):
        adaptive_volume(mech, **kwargs)


def test_mechanism_must_be_a_mechanism():
    with pytest.raises(InputError, match="mechanism must be"):
        adaptive_volume("paper33")

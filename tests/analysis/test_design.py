"""A design's figures (sgpgrid.analysis.design): in memory, on a store, and against the
paper's table functions, scipy's labelling and a plain-Python margin sample."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from sgpgrid import Grid, Mechanism, paper, volume_bounded_orientation, volume_fixed_orientation
from sgpgrid.analysis.design import measure_design
from sgpgrid.errors import GridError, InputError
from sgpgrid.model import margin
from sgpgrid.stages.evaluate.stage import evaluate_box
from sgpgrid.stages.label.in_memory import block_components

MASK64 = (1 << 64) - 1


def _skewed() -> Mechanism:
    """A 6-6 platform (no octahedral closed form), anchors perturbed from a hexagon."""
    rng = np.random.default_rng(7)
    angles = np.radians([10, 110, 130, 230, 250, 350])
    base = np.stack([1.1 * np.cos(angles), 1.1 * np.sin(angles), np.zeros(6)], 1)
    platform = np.stack([0.6 * np.cos(angles + 1.0), 0.6 * np.sin(angles + 1.0), np.zeros(6)], 1)
    platform[:, :2] += rng.normal(0, 0.03, (6, 2))
    return Mechanism(base, platform, 0.9, 2.1, name="skewed")


@settings(max_examples=40, deadline=None)
@given(arrays(np.int8, st.tuples(*[st.integers(1, 6)] * 3), elements=st.integers(-1, 1)))
def test_block_components_are_scipys_components(state):
    """The same partition as scipy.ndimage.label (faces), ids largest first, ties by the
    first cell in C order."""
    found = block_components(state)
    local = found.local.reshape(state.shape)
    faces = ndimage.generate_binary_structure(state.ndim, 1)
    expected = []
    for aspect in (1, -1):
        labels, count = ndimage.label(state == aspect, structure=faces)
        for k in range(1, count + 1):
            cells = labels == k
            ours = np.unique(local[cells])
            assert ours.size == 1 and ours[0] > 0  # one of ours per scipy component
            assert np.count_nonzero(local == ours[0]) == cells.sum()  # and no more
            expected.append((-int(cells.sum()), int(np.flatnonzero(cells)[0]), aspect, ours[0]))
    expected.sort()
    table = found.table
    assert table.cells.tolist() == [-e[0] for e in expected]
    assert table.aspect.tolist() == [e[2] for e in expected]
    assert found.local_of_id.tolist() == [e[3] for e in expected]
    assert (local[state == 0] == 0).all()


@pytest.mark.parametrize("mechanism", [Mechanism.paper(), _skewed()], ids=["paper", "6-6"])
def test_measures_equal_the_table_functions(mechanism):
    """Table 2 and Table 1 figures equal volume_bounded_orientation's and
    volume_fixed_orientation's (their own store, chunks and labeller)."""
    n = 7
    found = measure_design(mechanism, Grid(*zip(*paper.TABLE2_BOUNDS, strict=True), n))
    table2 = volume_bounded_orientation(mechanism, n, progress=False)
    table1 = {a: volume_fixed_orientation(mechanism, n, aspect=a, progress=False) for a in (1, -1)}
    assert found.volume_positive == table2.positive.volume
    assert found.volume_negative == table2.negative.volume
    assert found.volume_largest_positive == table2.positive.volume_largest
    assert found.volume_largest_negative == table2.negative.volume_largest
    assert found.components_positive == table2.positive.components
    assert found.components_negative == table2.negative.components
    largest = max(table2.positive.cells_6d_largest, table2.negative.cells_6d_largest)
    assert found.singularity_free_share == largest / n**6
    for aspect, name in ((1, "positive"), (-1, "negative")):
        assert getattr(found, f"fixed_volume_{name}") == table1[aspect].unfiltered_volume
        assert getattr(found, f"fixed_volume_largest_{name}") == table1[aspect].filtered_volume
    assert found.fixed_volume_positive + found.fixed_volume_negative > 0


def test_store_and_memory_agree(tmp_path):
    """A store cut into many chunks gives the in-memory figures, margins included (the
    sample does not depend on the chunking)."""
    grid = Grid(*zip(*paper.TABLE2_BOUNDS, strict=True), 8)
    mechanism = Mechanism.paper()
    memory = measure_design(mechanism, grid, margin_samples=64).as_dict()
    store = measure_design(
        mechanism, grid, margin_samples=64, store=tmp_path / "ws", chunks=(3, 4, 5, 3, 8, 2)
    ).as_dict()
    memory.pop("seconds"), store.pop("seconds")
    assert memory == store


def _reference_sample(cells: np.ndarray, stride: int) -> np.ndarray:
    """The sample rule in plain Python integers (docs/sweeps.md): Fibonacci hashing."""
    taken = []
    for flat in cells.tolist():
        h = (flat * 0x9E3779B97F4A7C15) & MASK64
        h ^= h >> 29
        if h % stride == 0:
            taken.append(flat)
    return np.array(taken, np.int64)


@pytest.mark.parametrize("samples", [1, 40, 100_000])
def test_margin_median_is_the_median_over_the_sample(samples):
    mechanism = _skewed()
    grid = Grid(*zip(*paper.TABLE2_BOUNDS, strict=True), 7)
    found = measure_design(mechanism, grid, margin_samples=samples)
    state = evaluate_box(mechanism, grid)[0]
    components = block_components(state)
    for aspect, value in ((1, found.margin_median_positive), (-1, found.margin_median_negative)):
        component = components.table.largest(aspect)
        if component == 0:
            assert np.isnan(value)
            continue
        cells = np.flatnonzero(components.local == components.local_label(component))
        stride = max(1, cells.size // samples)
        chosen = _reference_sample(cells, stride)
        poses = np.stack(
            [grid.nodes(a)[i] for a, i in enumerate(np.unravel_index(chosen, grid.shape))], 1
        )
        assert value == np.median(margin(mechanism, poses))
        if samples == 100_000:
            assert chosen.size == cells.size  # stride 1: every cell


def test_bad_arguments():
    with pytest.raises(GridError, match="6-D"):
        measure_design(Mechanism.paper(), Grid([-3, -3, 0], [3, 3, 2], 5))
    grid = Grid(*zip(*paper.TABLE2_BOUNDS, strict=True), 3)
    with pytest.raises(InputError, match="margin_samples"):
        measure_design(Mechanism.paper(), grid, margin_samples=0)
    with pytest.raises(InputError, match="fixed_orientation"):
        measure_design(Mechanism.paper(), grid, fixed_orientation=(0, 0))
    with pytest.raises(InputError, match="mechanism"):
        measure_design("paper", grid)

"""Stage ``label``: the out-of-core labeller against scipy.ndimage.label, resume and error
cases; on workspaces, paper Table 1's filtered counts, pose queries and the CLI."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.ndimage as ndi
import yaml
import zarr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sgpgrid.app.cli import main
from sgpgrid.errors import GridError, StageMissingError, StoreError
from sgpgrid.paper import TABLE1 as PAPER_TABLE1
from sgpgrid.stages.evaluate import evaluate
from sgpgrid.stages.label import passes, relabel
from sgpgrid.stages.label._kernels import unionfind as uf
from sgpgrid.stages.label.stage import label, label_array, label_group
from sgpgrid.workspace import Grid, Workspace, open_workspace
from sgpgrid.workspace.components import ComponentTable

MAX_CHUNKS = 48  # keeps each hypothesis example to a fraction of a second


def reference(state: np.ndarray) -> tuple[np.ndarray, int]:
    """scipy's labels of both aspects in one array (+1 components first)."""
    structure = ndi.generate_binary_structure(state.ndim, 1)
    pos, n_pos = ndi.label(state == 1, structure)
    neg, n_neg = ndi.label(state == -1, structure)
    ref = pos.astype(np.int64)
    ref[neg > 0] = neg[neg > 0] + n_pos
    return ref, n_pos + n_neg


def check_against_scipy(state: np.ndarray, labels: np.ndarray, table: ComponentTable):
    ref, n = reference(state)
    assert labels.shape == state.shape
    assert labels.dtype == np.int32
    np.testing.assert_array_equal(labels == 0, state == 0)
    assert len(table) == n
    np.testing.assert_array_equal(table.id, np.arange(1, n + 1))
    if n == 0:
        return
    mask = state != 0
    # Same partition up to renaming: the (ours, scipy's) pairs form a bijection.
    pairs = np.unique(np.stack([labels[mask].astype(np.int64), ref[mask]]), axis=1)
    assert pairs.shape[1] == n
    assert np.unique(pairs[0]).size == n and np.unique(pairs[1]).size == n
    ours_of_ref = np.zeros(n + 1, np.int64)
    ours_of_ref[pairs[1]] = pairs[0]

    row = ours_of_ref[1:] - 1  # table row of each scipy component
    cells = np.bincount(ref.ravel(), minlength=n + 1)[1:]
    np.testing.assert_array_equal(table.cells[row], cells)
    _, first = np.unique(ref.ravel(), return_index=True)
    first = first[1:] if ref.ravel()[first[0]] == 0 else first
    rep = np.stack(np.unravel_index(first, state.shape), axis=1)
    np.testing.assert_array_equal(table.representative[row], rep)
    np.testing.assert_array_equal(table.aspect[row], state.ravel()[first])
    for j, box in enumerate(ndi.find_objects(ref), start=1):
        i = ours_of_ref[j] - 1
        np.testing.assert_array_equal(table.bbox_lo[i], [s.start for s in box])
        np.testing.assert_array_equal(table.bbox_hi[i], [s.stop - 1 for s in box])
    # Documented numbering: decreasing size, ties by the representative's C order.
    order = np.lexsort((np.ravel_multi_index(table.representative.T, state.shape), -table.cells))
    np.testing.assert_array_equal(order, np.arange(n))


@st.composite
def grids(draw):
    ndim = draw(st.integers(2, 6))
    top = 9 if ndim <= 3 else 6 if ndim == 4 else 4
    shape = tuple(draw(st.lists(st.integers(3, top), min_size=ndim, max_size=ndim)))
    chunks = [draw(st.sampled_from(sorted({1, 2, 3, n - 1, n}))) for n in shape]
    # Coarsen the most-split axes until the chunk count is small; small sides survive.
    while np.prod([-(-n // c) for n, c in zip(shape, chunks, strict=True)]) > MAX_CHUNKS:
        a = int(np.argmax([-(-n // c) for n, c in zip(shape, chunks, strict=True)]))
        chunks[a] = min(shape[a], chunks[a] * 2)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    zeros = draw(st.sampled_from([0.0, 0.2, 0.4, 0.9]))
    if draw(st.booleans()):
        # Blocky field: big components that cross many chunk faces.
        coarse = rng.choice([-1, 1], size=tuple(-(-n // 2) for n in shape))
        sign = np.kron(coarse, np.ones((2,) * ndim, int))[tuple(slice(n) for n in shape)]
    else:
        sign = rng.choice([-1, 1], size=shape)
    state = np.where(rng.random(shape) < zeros, 0, sign).astype(np.int8)
    return state, tuple(chunks)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grids())
def test_matches_scipy(case):
    state, chunks = case
    labels, table = label_array(state, chunks, workers=1)
    check_against_scipy(state, labels, table)


def _snake_points(ndim: int, side: int):
    # Reflected mixed-radix order: consecutive points differ by 1 in one coordinate.
    if ndim == 0:
        yield ()
        return
    sub = list(_snake_points(ndim - 1, side))
    for i in range(side):
        for p in sub if i % 2 == 0 else reversed(sub):
            yield (i, *p)


def test_snake_through_many_chunks_6d():
    shape = (5,) * 6
    state = np.zeros(shape, np.int8)
    points = [np.array(p) * 2 for p in _snake_points(6, 3)]
    for p, q in zip(points, points[1:], strict=False):
        state[tuple(p)] = state[tuple((p + q) // 2)] = 1
    state[tuple(points[-1])] = 1
    # All-odd cells touch no snake cell and no each other: 64 single-cell components.
    odd = np.ix_(*[[1, 3]] * 6)
    state[odd] = -1
    chunks = (2, 3, 2, 3, 2, 3)
    labels, table = label_array(state, chunks, workers=2)
    check_against_scipy(state, labels, table)
    assert len(table) == 65
    assert table.cells[0] == 2 * 3**6 - 1 and table.aspect[0] == 1
    assert table.largest(1) == 1 and table.largest(-1) == 2
    np.testing.assert_array_equal(table.bbox_lo[0], 0)
    np.testing.assert_array_equal(table.bbox_hi[0], 4)
    # The snake enters every one of the 3*2*3*2*3*2 chunks.
    blocks = zarr.open_array(
        zarr.storage.MemoryStore(),
        mode="w",
        shape=shape,
        chunks=chunks,
        dtype="int32",
        fill_value=0,
    )
    blocks[...] = labels == 1
    assert all(blocks.blocks[idx].any() for idx in np.ndindex(*blocks.cdata_shape))


def test_independent_of_chunking_and_workers():
    rng = np.random.default_rng(7)
    state = rng.choice(np.array([-1, 0, 1], np.int8), size=(6, 7, 5, 4), p=[0.4, 0.2, 0.4])
    first = label_array(state, (6, 7, 5, 4), workers=1)
    for chunks, workers in [((1, 2, 5, 3), 2), ((4, 3, 2, 4), 1)]:
        labels, table = label_array(state, chunks, workers=workers)
        np.testing.assert_array_equal(labels, first[0])
        for name in ("id", "aspect", "cells", "bbox_lo", "bbox_hi", "representative"):
            np.testing.assert_array_equal(getattr(table, name), getattr(first[1], name))
    check_against_scipy(state, *first)


def _interrupt_after(monkeypatch, name: str, calls: int) -> list[int]:
    original = getattr(uf, name)
    count = [0]

    def wrapper(*args):
        if count[0] >= calls:
            raise KeyboardInterrupt("simulated kill")
        count[0] += 1
        return original(*args)

    monkeypatch.setattr(uf, name, wrapper)
    return count


def _interrupt_task_after(monkeypatch, task_class, calls: int) -> None:
    """Simulate a kill: the chunk task raises KeyboardInterrupt after ``calls`` chunks."""
    original = task_class.__call__
    count = [0]

    def wrapper(self, index):
        if count[0] >= calls:
            raise KeyboardInterrupt("simulated kill")
        count[0] += 1
        return original(self, index)

    monkeypatch.setattr(task_class, "__call__", wrapper)


def _count_calls(monkeypatch, task_class) -> list[int]:
    original = task_class.__call__
    count = [0]

    def wrapper(self, index):
        count[0] += 1
        return original(self, index)

    monkeypatch.setattr(task_class, "__call__", wrapper)
    return count


def _same_result(ws: Workspace, expected: Workspace):
    np.testing.assert_array_equal(ws.labels[...], expected.labels[...])
    assert ws.labels.dtype == expected.labels.dtype
    a, b = ws.components, expected.components
    for name in ("id", "aspect", "cells", "bbox_lo", "bbox_hi", "representative"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("stage", ["local", "relabel"])
def test_resume_after_interruption(monkeypatch, tmp_path, state_workspace, stage):
    rng = np.random.default_rng(3)
    state = rng.choice(np.array([-1, 0, 1], np.int8), size=(7, 6, 5), p=[0.45, 0.1, 0.45])
    chunks = (3, 2, 4)  # 3 * 3 * 2 = 18 chunks
    expected = state_workspace(tmp_path / "expected.zarr", state, chunks)
    label(expected, workers=1, progress=False)

    store = tmp_path / "ws.zarr"
    ws = state_workspace(store, state, chunks)
    task_class = passes.LocalTask if stage == "local" else relabel.RelabelTask
    _interrupt_task_after(monkeypatch, task_class, 7)
    with pytest.raises(KeyboardInterrupt):
        label(ws, workers=1, progress=False)
    monkeypatch.undo()
    assert "label" not in ws.stages
    assert int(ws.array(f"checkpoint/{passes.LOCAL_STAGE}")[...].sum()) == (
        7 if stage == "local" else 18
    )

    local_calls = _count_calls(monkeypatch, passes.LocalTask)
    relabel_calls = _count_calls(monkeypatch, relabel.RelabelTask)
    label(ws, workers=1, progress=False)
    # finished chunks are skipped, in whichever pass the run was killed
    assert local_calls[0] == (18 - 7 if stage == "local" else 0)
    assert relabel_calls[0] == (18 if stage == "local" else 18 - 7)
    _same_result(open_workspace(store), expected)
    record = ws.stages["label"]
    assert record["complete"] is True
    assert record["components"] == len(expected.components)
    assert ws.stages["evaluate"] == {"complete": True}
    assert not (store / passes.WORK).exists()
    assert not (store / "checkpoint" / passes.LOCAL_STAGE).exists()
    assert not (store / "checkpoint" / passes.RELABEL_STAGE).exists()


def _thin(rows) -> np.ndarray:
    """A 3-D state whose first layer is ``rows`` and whose second layer is empty."""
    state = np.zeros((*np.shape(rows), 2), np.int8)
    state[..., 0] = rows
    return state


def test_complete_store_is_noop_unless_overwrite(monkeypatch, tmp_path, state_workspace):
    state = _thin([[1, 1, 0, -1], [0, 1, 0, -1], [-1, 0, 1, 1]])
    store = tmp_path / "ws.zarr"
    ws = state_workspace(store, state, (2, 3, 2))
    table = label(ws, progress=False).components
    record = ws.stages["label"]
    assert (record["complete"], record["components"]) == (True, 4)
    calls = _interrupt_after(monkeypatch, "label_chunk", 0)
    again = label(store, progress=False).components  # would raise if it relabelled
    np.testing.assert_array_equal(again.cells, table.cells)
    monkeypatch.undo()
    calls = _count_calls(monkeypatch, passes.LocalTask)
    label(store, progress=False, overwrite=True)
    assert calls[0] == 4  # every chunk labelled again
    ws = open_workspace(store)
    check_against_scipy(state, ws.labels[...], ws.components)


def test_table_queries():
    state = np.array([[1, 1, 0, -1], [0, 1, 0, -1], [-1, 0, 1, 1]], np.int8)
    labels, table = label_array(state, 2)
    assert table.count() == 4 and table.count(1) == 2 and table.count(-1) == 2
    assert table.largest(1) == 1 and table.cells[0] == 3
    assert table.largest(-1) == 2  # the 2-cell column beats the single cell
    np.testing.assert_array_equal(table.ids_of(-1), [2, 4])
    assert table.ndim == 2
    _, empty = label_array(np.zeros((3, 4), np.int8), (2, 2))
    assert len(empty) == 0 and empty.largest(1) == 0 and empty.bbox_lo.shape == (0, 2)
    with pytest.raises(ValueError, match="aspect"):
        table.largest(0)


def test_all_zero_and_all_one():
    labels, table = label_array(np.zeros((4, 5, 3), np.int8), (3, 2, 2))
    assert not labels.any() and len(table) == 0
    labels, table = label_array(np.ones((4, 5, 3), np.int8), (3, 2, 2))
    assert (labels == 1).all() and table.cells.tolist() == [60]
    np.testing.assert_array_equal(table.bbox_hi[0], [3, 4, 2])


def test_errors():
    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    with pytest.raises(StoreError, match="no 'state'"):
        label_group(group, progress=False)
    with pytest.raises(StoreError, match="component table"):
        ComponentTable.load(group)
    group.create_array("state", shape=(3, 3), chunks=(2, 2), dtype="int16", fill_value=0)
    with pytest.raises(StoreError, match="int8"):
        label_group(group, progress=False)
    grid = group.create_array("grid", shape=(3, 3), chunks=(2, 2), dtype="int8")
    grid[...] = np.array([[0, 1, 2]] * 3)
    with pytest.raises(StoreError, match="values other than"):
        label_group(group, state_name="grid", progress=False)
    with pytest.raises(GridError):
        label_array(np.full((3, 3), 0.5), 2)


def test_label_dtype_widens():
    assert relabel.label_dtype(2**31 - 1) == np.int32
    assert relabel.label_dtype(2**31) == np.int64


def test_label_of_a_workspace_needs_its_evaluation(tmp_path, state_workspace):
    ws = state_workspace(tmp_path / "ws.zarr", _thin([[1, 0, 1], [1, 0, -1]]), (1, 2, 2))
    table = label(ws, progress=False).components
    assert table.cells.tolist() == [2, 1, 1]
    grid = Grid([0.0] * 3, [1.0] * 3, (2, 3, 2))
    bare = Workspace.create(tmp_path / "bare.zarr", ws.mechanism, grid, (1, 2, 2))
    with pytest.raises(StageMissingError, match="evaluate"):
        label(bare, progress=False)


# -- workspaces of the paper's mechanism ----------------------------------------------------

TABLE1 = [(n, row[1], row[3]) for n, row in PAPER_TABLE1.items() if n <= 101]  # paper Table 1


@pytest.mark.parametrize(("n", "unfiltered", "filtered"), TABLE1)
def test_table1_filtered_counts(paper, tmp_path, n, unfiltered, filtered):
    grid = Grid([-3, -3, 0], [3, 3, 2], n)
    ws = evaluate(paper, grid, tmp_path / "t1.zarr", chunks=(n // 3 + 1,) * 3, progress=False)
    table = label(ws, progress=False).components
    assert table.cells[table.aspect == 1].sum() == unfiltered
    largest = ws.largest_component(1)
    assert table.cells[largest - 1] == filtered
    assert ws.largest_component(-1) == 0  # no negative aspect at orientation 0


def test_component_of_a_pose_and_scipy_agreement(paper, tmp_path):
    h = np.pi / 6
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 9)
    ws = evaluate(paper, grid, tmp_path / "b.zarr", chunks=(4, 5, 3, 4, 4, 4), progress=False)
    label(ws, progress=False)
    state = ws.state[...]
    labels = ws.labels[...]
    structure = ndi.generate_binary_structure(6, 1)
    for aspect in (1, -1):
        ref, n = ndi.label(state == aspect, structure)
        assert ws.components.count(aspect) == n
        sizes = np.bincount(ref.ravel())[1:]
        assert ws.components.cells[ws.largest_component(aspect) - 1] == sizes.max()
    index = tuple(int(i) for i in np.argwhere(labels > 0)[0])
    assert ws.component_of(grid.pose(index)) == labels[index]


def test_label_needs_a_complete_evaluation(paper, tmp_path):
    grid = Grid([-3, -3, 0], [3, 3, 2], 11)
    ws = Workspace.create(tmp_path / "empty.zarr", paper, grid)
    with pytest.raises(StoreError, match="evaluate"):
        label(ws, progress=False)
    with pytest.raises(StoreError, match="label"):
        ws.labels  # noqa: B018


def test_cli_label_store_and_config(paper, tmp_path, capsys):
    data = {
        "name": "c",
        "grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "n": 21},
        "output": str(tmp_path / "out"),
    }
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["label", str(config), "--quiet"]) == 2  # not evaluated yet
    assert "evaluate" in capsys.readouterr().err
    assert main(["run", str(config), "--quiet"]) == 0
    store = tmp_path / "out" / "workspace.zarr"
    assert open_workspace(store).components.cells.max() == 307
    assert main(["label", str(store), "--quiet"]) == 0
    assert main(["label", str(tmp_path / "nothing"), "--quiet"]) == 2

"""The checked read path (sgpgrid.workspace.checked): on an intact store it reads what Zarr
reads, touching only the chunks a selection needs; on a damaged one it raises
StoreDamagedError naming the array, the chunk and the repair command, never zeros and never
a codec's ValueError."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sgpgrid.errors import InputError, StoreDamagedError, StoreError
from sgpgrid.store.blocks import chunk_key
from sgpgrid.workspace import checked, open_workspace

GRID_ARRAYS = ("state", "labels", "clearance")


def _chunk_file(ws, name: str, index) -> Path:
    return ws.path / chunk_key(ws.array(name).zarr, index)


def _occupied(ws) -> list[tuple[int, ...]]:
    """The chunks holding a nonzero state, from Zarr's own read of the intact state."""
    raw = ws.state.zarr
    return [i for i in np.ndindex(*raw.cdata_shape) if raw.blocks[i].any()]


def _empty(ws) -> list[tuple[int, ...]]:
    return sorted(set(np.ndindex(*ws.state.zarr.cdata_shape)) - set(_occupied(ws)))


def _selected_chunks(key: tuple, shape, chunks) -> set[tuple[int, ...]]:
    """The chunks a selection touches: numpy applies ``key`` to every cell's chunk index."""
    grid = tuple(-(-n // c) for n, c in zip(shape, chunks, strict=True))
    owner = np.arange(int(np.prod(grid))).reshape(grid)
    owner = owner[np.ix_(*(np.arange(n) // c for n, c in zip(shape, chunks, strict=True)))]
    return {np.unravel_index(int(f), grid) for f in np.unique(owner[key])}


# -- an intact store: the same values as Zarr ----------------------------------------------


@pytest.mark.parametrize("name", GRID_ARRAYS)
def test_whole_reads_equal_zarrs(built, name):
    array = getattr(open_workspace(built), name)
    raw = array.zarr[...]
    got = array[...]
    assert got.dtype == raw.dtype and got.shape == raw.shape == array.shape
    np.testing.assert_array_equal(got, raw)
    np.testing.assert_array_equal(np.asarray(array), raw)
    assert (array.name, array.chunks, array.ndim) == (name, tuple(array.zarr.chunks), 6)


def _axis_keys(n):
    integers = st.integers(-n, n - 1)
    bounds = st.one_of(st.none(), st.integers(-n - 2, n + 2))
    steps = st.one_of(st.none(), st.integers(1, n + 1), st.integers(-n - 1, -1))
    return st.one_of(integers, st.builds(slice, bounds, bounds, steps))


@st.composite
def selections(draw, shape):
    keys = [draw(_axis_keys(n)) for n in shape]
    cut = draw(st.integers(0, len(shape)))
    if draw(st.booleans()):  # an ellipsis standing for some axes
        start = draw(st.integers(0, cut))
        keys = keys[:start] + [Ellipsis] + keys[cut:]
    else:
        keys = keys[:cut]
    for _ in range(draw(st.integers(0, 2))):  # new axes anywhere
        keys.insert(draw(st.integers(0, len(keys))), None)
    return tuple(keys)


@settings(max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_selections_equal_zarrs_and_read_only_their_chunks(built, data, monkeypatch):
    ws = open_workspace(built)
    name = data.draw(st.sampled_from(GRID_ARRAYS))
    array = getattr(ws, name)
    key = data.draw(selections(array.shape))
    read = []
    original = checked.read_block
    with monkeypatch.context() as patch:  # undone after each example
        patch.setattr(
            checked, "read_block", lambda a, i, **kw: read.append(tuple(i)) or original(a, i, **kw)
        )
        got = array[key]
    expected = array.zarr[...][key]
    assert np.shape(got) == expected.shape and np.asarray(got).dtype == expected.dtype
    np.testing.assert_array_equal(got, expected)
    wanted = _selected_chunks(key, array.shape, array.chunks) if expected.size else set()
    wanted = {tuple(int(i) for i in w) for w in wanted}
    assert sorted(read) == sorted(wanted & set(_occupied(ws)))  # each once, none else


def test_a_single_cell_is_a_numpy_scalar(built):
    ws = open_workspace(built)
    index = tuple(int(i) for i in np.argwhere(ws.state.zarr[...] != 0)[0])
    value = ws.state[index]
    assert isinstance(value, np.int8) and value == ws.state.zarr[index]
    assert ws.labels[index] == ws.component_of(ws.grid.pose(index)) > 0


@pytest.mark.parametrize("name", GRID_ARRAYS)
def test_read_chunk_returns_each_chunk(built, name):
    ws = open_workspace(built)
    array = getattr(ws, name)
    raw = array.zarr
    for index in np.ndindex(*raw.cdata_shape):
        block = array.read_chunk(index)
        np.testing.assert_array_equal(block, raw.blocks[index])
    with pytest.raises(InputError, match="outside the chunk grid"):
        array.read_chunk((2, 0, 0, 0, 0, 0))
    with pytest.raises(InputError, match="a chunk index is 6 integers"):
        array.read_chunk((0, 0))


@pytest.mark.parametrize(
    ("key", "message"),
    [
        (([0, 1],), "only basic indexing"),
        ((np.array([0, 1]),), "only basic indexing"),
        ((np.zeros(7, bool),), "only basic indexing"),
        ((1.0,), "only basic indexing"),
        ((True,), "only basic indexing"),
        ((7,), "index 7 is out of bounds for axis 0 with size 7"),
        ((0, -7), "index -7 is out of bounds for axis 1 with size 6"),
        ((0,) * 7, "too many indices: 7"),
        ((..., 0, ...), "a single ellipsis"),
        ((slice(0, 3, 0),), "step cannot be zero"),
        ((slice(0.5, 3),), "slice bounds must be integers"),
    ],
)
def test_indexes_that_are_not_basic_are_input_errors(built, key, message):
    with pytest.raises(InputError, match=message):
        open_workspace(built).state[key]


# -- a damaged store: StoreDamagedError, naming the chunk ---------------------------------


@pytest.mark.parametrize("name", GRID_ARRAYS)
def test_a_deleted_chunk_is_damage_naming_the_chunk(copy, name):
    index = _occupied(copy)[5]
    _chunk_file(copy, name, index).unlink()
    array = getattr(copy, name)
    assert not array.zarr.blocks[index].any()  # Zarr alone reads zeros there, silently
    with pytest.raises(StoreDamagedError) as info:
        array[...]
    text = str(info.value)
    assert f"array '{name}', chunk {index}: the chunk is missing" in text
    assert f"`sgpgrid verify --repair {copy.path}`" in text
    with pytest.raises(StoreDamagedError, match=rf"chunk \({index[0]}, {index[1]},"):
        array.read_chunk(index)
    # a selection that does not touch the lost chunk is read as before
    other = next(i for i in _occupied(copy) if i[0] != index[0])
    part = (slice(other[0] * 4, other[0] * 4 + 4),)
    np.testing.assert_array_equal(array[part], array.zarr[part])


@pytest.mark.parametrize("name", GRID_ARRAYS)
@pytest.mark.parametrize("where", [0, 20, -1])
def test_a_flipped_bit_is_damage_naming_the_chunk(copy, name, where):
    index = _occupied(copy)[3]
    path = _chunk_file(copy, name, index)
    data = bytearray(path.read_bytes())
    data[where] ^= 0x08
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="checksum"):  # what Zarr alone raises
        getattr(copy, name).zarr[...]
    with pytest.raises(StoreDamagedError) as info:
        getattr(copy, name)[...]
    assert f"array '{name}', chunk {index}: cannot be decoded (checksum mismatch)" in str(
        info.value
    )
    assert not isinstance(info.value, ValueError)


def test_a_chunk_where_the_record_says_none_is_damage(copy):
    empty, full = _empty(copy)[0], _occupied(copy)[0]
    target = _chunk_file(copy, "state", empty)
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(_chunk_file(copy, "state", full), target)
    with pytest.raises(StoreDamagedError, match=rf"chunk {re_tuple(empty)}: the store holds"):
        copy.state[...]


def test_a_lost_record_chunk_is_damage(copy):
    cells = copy.array("components/cells")
    np.testing.assert_array_equal(cells[...], copy.components.cells)
    assert cells.name == "components/cells"
    _chunk_file(copy, "components/cells", (0,)).unlink()
    with pytest.raises(StoreDamagedError, match=r"array 'components/cells', chunk \(0,\)"):
        copy.array("components/cells")[...]


@pytest.mark.parametrize(
    ("lose", "message"),
    [("array", "per-chunk record is missing"), ("chunk", "'checkpoint/evaluate_data', chunk")],
)
def test_a_lost_occupancy_record_is_damage_not_an_empty_grid(copy, lose, message):
    record = copy.path / "checkpoint" / "evaluate_data"
    if lose == "array":
        shutil.rmtree(record)
    else:
        (copy.path / chunk_key(copy.array("checkpoint/evaluate_data").zarr, (0,) * 7)).unlink()
    with pytest.raises(StoreDamagedError, match=message):
        copy.state[...]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"fill_value": 1}, "fill value 1 is not 0"),
        ({"data_type": "int16"}, "data type int16 is not int8"),
    ],
)
def test_damaged_metadata_of_a_grid_array_is_damage(copy, change, message):
    meta_path = copy.path / "state" / "zarr.json"
    meta = json.loads(meta_path.read_text())
    meta.update(change)
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(StoreDamagedError, match=message):
        open_workspace(copy.path).state  # noqa: B018


def test_array_of_a_missing_member_is_a_store_error(built):
    ws = open_workspace(built)
    with pytest.raises(StoreError, match="has no array 'roadmap/nothing'"):
        ws.array("roadmap/nothing")
    with pytest.raises(StoreError, match="a group, not an array"):
        ws.array("components")
    np.testing.assert_array_equal(ws.array("state")[...], ws.state[...])


def re_tuple(index) -> str:
    return r"\(" + ", ".join(map(str, index)) + r"\)"

"""The one array-creation policy (sgpgrid.store.codecs): codecs by kind and data type, grid
arrays that leave empty chunks out, record arrays written whole, and the whole-chunk codec
path writing exactly Zarr's bytes for every grid data type."""

import numpy as np
import pytest
import zarr

from sgpgrid.errors import StoreError
from sgpgrid.store import keyvalue
from sgpgrid.store.blocks import chunk_key, chunk_present, read_block, write_block
from sgpgrid.store.chunking import chunk_slices
from sgpgrid.store.chunkio import ChunkCodec
from sgpgrid.store.codecs import create_grid_array, create_record_array, grid_codecs

GRID_TYPES = ["int8", "int32", "int64", "float32"]


def _group():
    return zarr.open_group(zarr.storage.MemoryStore(), mode="w")


def _codec_names(array) -> list[str]:
    return [type(c).__name__ for c in array.metadata.codecs]


@pytest.mark.parametrize("dtype", GRID_TYPES)
def test_grid_arrays_are_lz4_blosc_with_a_checksum_and_take_the_fast_path(dtype):
    array = create_grid_array(_group(), "a", shape=(5, 6), chunks=(3, 4), dtype=dtype)
    assert _codec_names(array) == ["BytesCodec", "BloscCodec", "Crc32cCodec"]
    blosc = array.metadata.codecs[1]
    assert (blosc.cname.value, blosc.clevel, blosc.shuffle.value) == ("lz4", 5, "noshuffle")
    assert blosc.typesize == np.dtype(dtype).itemsize
    assert array.fill_value == 0 and ChunkCodec.of(array) is not None


def test_state_and_labels_keep_the_codecs_of_sgpgrid_0_4():
    # the bytes of state and labels chunks must not change: these are 0.4's settings
    for dtype in ("int8", "int32"):
        (blosc, checksum) = grid_codecs(dtype)
        assert blosc.to_dict()["configuration"] == {
            "typesize": 1,  # tuned to the data type when the array is created
            "cname": "lz4",
            "clevel": 5,
            "shuffle": "noshuffle",
            "blocksize": 0,
        }
        assert isinstance(checksum, zarr.codecs.Crc32cCodec)


@pytest.mark.parametrize("dtype", GRID_TYPES)
def test_whole_chunks_are_written_as_zarr_writes_them(dtype):
    group = _group()
    ours = create_grid_array(group, "ours", shape=(7, 5, 6), chunks=(3, 4, 4), dtype=dtype)
    theirs = create_grid_array(group, "theirs", shape=(7, 5, 6), chunks=(3, 4, 4), dtype=dtype)
    rng = np.random.default_rng(3)
    values = (rng.integers(-3, 4, ours.shape) * (1.5 if dtype == "float32" else 1)).astype(dtype)
    for index in np.ndindex(*ours.cdata_shape):
        region = chunk_slices(index, ours.chunks, ours.shape)
        theirs.blocks[index] = values[region]
        write_block(ours, index, values[region])
        mine = keyvalue.get_bytes(group.store, chunk_key(ours, index))
        assert mine == keyvalue.get_bytes(group.store, chunk_key(theirs, index)), index
        np.testing.assert_array_equal(read_block(theirs, index), values[region])
    np.testing.assert_array_equal(ours[...], values)


def test_grid_arrays_leave_all_zero_chunks_out():
    array = create_grid_array(_group(), "state", shape=(4, 4), chunks=(2, 2), dtype="int8")
    values = np.zeros((4, 4), np.int8)
    values[3, 0] = 1
    array[...] = values
    present = {i for i in np.ndindex(2, 2) if chunk_present(array, i)}
    assert present == {(1, 0)}


@pytest.mark.parametrize("compressed", [False, True])
def test_record_arrays_write_every_chunk_even_all_zero(compressed):
    group = _group()
    array = create_record_array(
        group, "r/a", np.zeros((5, 3), np.int64), chunks=(2, 3), compressed=compressed
    )
    assert all(chunk_present(array, (i, 0)) for i in range(3))
    assert _codec_names(array)[-1] == "Crc32cCodec"
    assert ("BloscCodec" in _codec_names(array)) == compressed
    empty = create_record_array(group, "r/empty", np.zeros((0, 6)))
    assert empty.shape == (0, 6) and empty.nchunks == 0


def test_without_checksums_for_the_benchmarks(monkeypatch):
    monkeypatch.setenv("SGPGRID_CHECKSUMS", "off")
    array = create_grid_array(_group(), "state", shape=(4,), chunks=(2,), dtype="int8")
    assert _codec_names(array) == ["BytesCodec", "BloscCodec"]
    record = create_record_array(_group(), "r", np.arange(3))
    assert _codec_names(record) == ["BytesCodec"]


@pytest.mark.parametrize("dtype", ["uint8", "float64", "int16"])
def test_no_grid_array_of_another_type(dtype):
    with pytest.raises(StoreError, match=f"no grid array of data type {dtype}"):
        create_grid_array(_group(), "a", shape=(2,), chunks=(2,), dtype=dtype)

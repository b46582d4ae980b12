"""Whole-chunk I/O (:mod:`sgpgrid.store.blocks` over :mod:`sgpgrid.store.chunkio`): chunks
are written exactly as Zarr writes them and read back, padded or not; other codec pipelines
go through Zarr; damaged bytes and lost chunks are store damage naming the chunk."""

from __future__ import annotations

import numpy as np
import pytest
import zarr

from sgpgrid.errors import StoreDamagedError
from sgpgrid.store import keyvalue
from sgpgrid.store.blocks import chunk_key, read_block, write_block
from sgpgrid.store.chunking import chunk_slices
from sgpgrid.store.codecs import label_codec, state_codec

OTHER_BLOSC = (  # another Blosc configuration with a checksum: the same whole-chunk path
    zarr.codecs.BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle"),
    zarr.codecs.Crc32cCodec(),
)


def _pair(dtype, codecs, shape=(7, 5, 6), chunks=(3, 4, 4)):
    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    make = lambda name: group.create_array(  # noqa: E731
        name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0, compressors=codecs
    )
    return group, make("by_zarr"), make("by_sgpgrid")


@pytest.mark.parametrize(
    ("dtype", "codecs"),
    [("int8", state_codec()), ("int32", label_codec()), ("int8", OTHER_BLOSC)],
)
def test_chunks_are_written_as_zarr_writes_them(dtype, codecs):
    rng = np.random.default_rng(7)
    group, ours_ref, ours = _pair(dtype, codecs)
    values = rng.integers(-3, 4, ours.shape).astype(dtype)
    for index in np.ndindex(*ours.cdata_shape):
        region = chunk_slices(index, ours.chunks, ours.shape)
        ours_ref.blocks[index] = values[region]
        write_block(ours, index, values[region])
        stored = keyvalue.get_bytes(group.store, chunk_key(ours, index))
        assert stored == keyvalue.get_bytes(group.store, chunk_key(ours_ref, index)), index
        np.testing.assert_array_equal(read_block(ours, index), values[region])
        whole = read_block(ours_ref, index, padded=True)
        assert whole.shape == ours.chunks
        inside = tuple(slice(0, r.stop - r.start) for r in region)
        np.testing.assert_array_equal(whole[inside], values[region])
        assert np.count_nonzero(whole) == np.count_nonzero(values[region])  # zero padding
    np.testing.assert_array_equal(ours[...], values)  # Zarr reads what sgpgrid wrote


def test_other_pipelines_go_through_zarr():
    group, _, ours = _pair("int16", (zarr.codecs.ZstdCodec(),))
    block = np.arange(48, dtype=np.int16).reshape(3, 4, 4)
    write_block(ours, (0, 0, 0), block)
    np.testing.assert_array_equal(read_block(ours, (0, 0, 0)), block)
    np.testing.assert_array_equal(read_block(ours, (2, 1, 1)), np.zeros((1, 1, 2), np.int16))
    assert read_block(ours, (2, 1, 1), padded=True).shape == (3, 4, 4)


@pytest.mark.parametrize("damage", ["flip", "truncate", "foreign"])
def test_damaged_bytes_are_store_damage(damage):
    group, _, ours = _pair("int8", state_codec())
    write_block(ours, (1, 0, 0), np.ones((3, 4, 4), np.int8))
    key = chunk_key(ours, (1, 0, 0))
    data = bytearray(keyvalue.get_bytes(group.store, key))
    if damage == "flip":
        data[20] ^= 0x10
    elif damage == "truncate":
        data = data[:12]
    else:  # a valid chunk of another shape, checksum and all
        _, _, other = _pair("int8", state_codec(), shape=(4, 4), chunks=(2, 2))
        write_block(other, (0, 0), np.ones((2, 2), np.int8))
        data = keyvalue.get_bytes(other.store, chunk_key(other, (0, 0)))
    keyvalue.set_bytes(group.store, key, bytes(data))
    with pytest.raises(StoreDamagedError, match=r"chunk \(1, 0, 0\)"):
        read_block(ours, (1, 0, 0))


def test_a_missing_chunk_is_damage_only_when_expected():
    _, _, ours = _pair("int8", state_codec())
    assert not read_block(ours, (0, 1, 0)).any()
    with pytest.raises(StoreDamagedError, match="missing"):
        read_block(ours, (0, 1, 0), expected=True)

"""Chunk geometry: the default chunk shape (it feeds every store's hash), slices, numbers."""

import itertools
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.store.chunking import (
    MIN_CHUNKS,
    TARGET_CHUNK_CELLS,
    chunk_grid,
    chunk_slices,
    default_chunks,
    flat_chunk,
)

# The chunk shape is part of a workspace's definition hash: a change here makes every store
# written before refuse to resume. These are the shapes sgpgrid 0.1 chose.
PINNED = [
    ((21,) * 6, (11, 11, 11, 21, 21, 21)),
    ((41,) * 6, (11, 11, 21, 21, 21, 21)),
    ((51,) * 6, (13, 13, 13, 13, 26, 26)),
    ((11,) * 6, (6, 6, 6, 11, 11, 11)),
    ((801,) * 3, (201, 201, 401)),
    ((11,) * 3, (6, 6, 6)),
]


@pytest.mark.parametrize(("shape", "chunks"), PINNED)
def test_default_chunks_are_those_earlier_stores_were_hashed_with(shape, chunks):
    assert default_chunks(shape) == chunks


@given(st.lists(st.integers(1, 120), min_size=1, max_size=6))
def test_default_chunks_fit_the_target_and_give_enough_chunks(shape):
    chunks = default_chunks(tuple(shape))
    assert len(chunks) == len(shape)
    assert all(1 <= c <= n for c, n in zip(chunks, shape, strict=True))
    count = math.prod(chunk_grid(shape, chunks))
    if math.prod(shape) >= MIN_CHUNKS:
        assert math.prod(chunks) <= TARGET_CHUNK_CELLS
        assert count >= MIN_CHUNKS or all(c == 1 for c in chunks)


@given(st.lists(st.integers(1, 9), min_size=1, max_size=4), st.data())
def test_chunk_slices_tile_the_array_and_flat_numbers_are_c_order(shape, data):
    chunks = tuple(data.draw(st.integers(1, n)) for n in shape)
    grid = chunk_grid(shape, chunks)
    covered = 0
    for flat, index in enumerate(itertools.product(*map(range, grid))):
        assert flat_chunk(index, grid) == flat
        covered += math.prod(s.stop - s.start for s in chunk_slices(index, chunks, shape))
    assert covered == math.prod(shape)

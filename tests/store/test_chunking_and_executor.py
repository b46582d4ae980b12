"""Chunk geometry (it feeds every store's hash) and the chunk executor's contract."""

import math
import threading
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.store import map_chunks
from sgpgrid.store.chunking import (
    MIN_CHUNKS,
    TARGET_CHUNK_CELLS,
    chunk_grid,
    chunk_slices,
    default_chunks,
    flat_chunk,
)
from sgpgrid.store.executor import TASKS_PER_WORKER, _batches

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
    for flat, index in enumerate(__import__("itertools").product(*map(range, grid))):
        assert flat_chunk(index, grid) == flat
        covered += math.prod(s.stop - s.start for s in chunk_slices(index, chunks, shape))
    assert covered == math.prod(shape)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_task_error_reaches_the_caller(workers):
    def task(index):
        if index == (3,):
            raise RuntimeError("chunk 3 failed")
        return index[0]

    with pytest.raises(RuntimeError, match="chunk 3 failed"):
        list(map_chunks(task, [(i,) for i in range(8)], workers=workers, progress=False))


def test_at_most_twice_the_workers_are_in_flight():
    lock = threading.Lock()
    submitted = []
    running = {"now": 0, "most": 0}

    def task(index):
        with lock:
            running["now"] += 1
            running["most"] = max(running["most"], running["now"])
        time.sleep(0.002)
        with lock:
            running["now"] -= 1
        return index

    def chunks():
        for i in range(40):
            submitted.append(i)
            yield (i,)

    seen = 0
    for _ in map_chunks(task, chunks(), workers=2, progress=False):
        seen += 1
        # chunks are pulled lazily: never more than 2 x workers ahead of the results
        assert len(submitted) - seen <= 4
    assert seen == 40
    assert running["most"] <= 2


@given(st.integers(0, 300), st.integers(1, 70))
def test_dask_batches_hold_every_chunk_once_and_mix_the_grid(count, workers):
    chunks = [(i,) for i in range(count)]
    batches = _batches(chunks, workers)
    assert sorted(c for batch in batches for c in batch) == chunks
    assert len(batches) == min(count, TASKS_PER_WORKER * workers)
    if batches:
        sizes = [len(b) for b in batches]
        assert max(sizes) - min(sizes) <= 1  # even
        assert all(b == chunks[i :: len(batches)] for i, b in enumerate(batches))  # dealt

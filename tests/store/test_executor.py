"""The chunk executor's contract: errors reach the caller, bounded work in flight, and the
Dask batches."""

import threading
import time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.store import map_chunks
from sgpgrid.store.executor import TASKS_PER_WORKER, _batches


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

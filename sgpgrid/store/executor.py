"""Hand out chunks to workers: local threads (default) or a Dask cluster.

The executor only schedules; it never changes what a chunk task computes. A task is a
picklable callable taking one chunk index (a tuple of ints) and returning a small result.
Locally at most ``2 * workers`` chunks are in flight, so memory stays bounded by a few
chunks; on Dask the chunks are submitted at once in batches (:data:`TASKS_PER_WORKER` per
worker) and the scheduler bounds the work.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from numbers import Integral
from typing import Any

from tqdm.auto import tqdm

from sgpgrid._jit import num_threads
from sgpgrid.errors import InputError

ChunkIndex = tuple[int, ...]
DASK_RETRIES = 3
# Chunks go to Dask in batches: a task costs the scheduler a few milliseconds (4.5 ms each
# for no-op tasks on a 2-worker LocalCluster here), and 8 tasks per worker keep the load even.
TASKS_PER_WORKER = 8


@dataclass(frozen=True)
class Execution:
    """How a stage runs its chunk tasks.

    Attributes
    ----------
    workers : int or None
        Local threads; ``None`` means ``NUMBA_NUM_THREADS``.
    progress : bool
        Show a tqdm progress bar per pass.
    client : dask.distributed.Client or None
        Run the tasks on this cluster instead of local threads.
    """

    workers: int | None = None
    progress: bool = True
    client: Any = None

    def __post_init__(self):
        # every stage and long-running function builds one from its arguments: checked here
        workers = self.workers
        if workers is not None and (
            isinstance(workers, bool) or not isinstance(workers, Integral) or workers < 1
        ):
            raise InputError(f"workers must be None or an integer >= 1, got {workers!r}")
        if not isinstance(self.progress, bool):
            raise InputError(f"progress must be True or False, got {self.progress!r}")

    def map(self, task, chunks, description: str):
        """:func:`map_chunks` with these options; ``chunks`` is a list."""
        return map_chunks(
            task,
            chunks,
            total=len(chunks),
            workers=self.workers,
            description=description,
            progress=self.progress,
            client=self.client,
        )


def map_chunks(
    task: Callable[[ChunkIndex], Any],
    chunks: Iterable[ChunkIndex],
    *,
    total: int | None = None,
    workers: int | None = None,
    description: str = "chunks",
    progress: bool = True,
    client: Any = None,
) -> Iterator[tuple[ChunkIndex, Any]]:
    """Run ``task`` on every chunk index and yield ``(index, result)`` as each finishes.

    Parameters
    ----------
    task
        Called once per chunk index; must be thread-safe (it writes its own chunk only).
    chunks
        The chunk indices to run.
    total
        Number of chunks, for the progress bar.
    workers
        Threads; defaults to ``NUMBA_NUM_THREADS``.
    description
        Progress-bar label.
    progress
        Show a tqdm progress bar.
    client
        A ``dask.distributed.Client``: run the tasks on its workers instead of local threads.

    Yields
    ------
    tuple
        ``(chunk_index, result)`` in completion order.
    """
    workers = workers or num_threads()
    bar = tqdm(total=total, desc=description, unit="chunk", disable=not progress, leave=False)
    try:
        if client is not None:
            yield from _map_dask(task, chunks, client, bar)
            return
        if workers == 1:
            for index in chunks:
                result = task(index)
                bar.update()
                yield index, result
            return
        with ThreadPoolExecutor(max_workers=workers) as pool:
            pending: dict = {}
            for index in chunks:
                pending[pool.submit(task, index)] = index
                if len(pending) >= 2 * workers:
                    yield from _drain(pending, bar, FIRST_COMPLETED)
            while pending:
                yield from _drain(pending, bar, FIRST_COMPLETED)
    finally:
        bar.close()


def _drain(pending: dict, bar, return_when) -> Iterator[tuple[ChunkIndex, Any]]:
    done, _ = wait(pending, return_when=return_when)
    for future in done:
        index = pending.pop(future)
        result = future.result()  # re-raises a worker's exception here, in the caller
        bar.update()
        yield index, result


def _run_batch(task, indices):
    return [task(index) for index in indices]


def _batches(chunks: list, workers: int) -> list[list]:
    """Chunks dealt round-robin into about ``TASKS_PER_WORKER`` tasks per worker, so that
    cheap and dear chunks (a grid's edge and its middle) mix in every task."""
    count = min(len(chunks), max(1, TASKS_PER_WORKER * workers))
    return [chunks[b::count] for b in range(count)]


def _map_dask(task, chunks, client, bar) -> Iterator[tuple[ChunkIndex, Any]]:
    from distributed import as_completed

    # The task goes to every worker once, not with each chunk: it can hold tables (the
    # relabel pass's id lookup), and a worker keeps its arrays open from chunk to chunk.
    [shared] = client.scatter([task], broadcast=True, hash=False)
    workers = len(client.scheduler_info().get("workers", {})) or 1
    futures = {}
    for batch in _batches(list(chunks), workers):
        # retries: a chunk task writes only its own chunk, so running a batch again after
        # its worker died (or it failed transiently) gives the same chunks
        future = client.submit(_run_batch, shared, batch, pure=False, retries=DASK_RETRIES)
        futures[future] = batch
    for future in as_completed(futures):
        for index, result in zip(futures[future], future.result(), strict=True):
            bar.update()
            yield index, result

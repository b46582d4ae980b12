"""Chunk geometry of grid-shaped arrays: the default chunk shape, chunk counts and slices."""

from __future__ import annotations

import itertools
import math

# At most ~24 M cells a chunk (a few chunks per thread stay well under 2 GB) and at least
# 8 chunks, so two threads balance their load: measured on 21^6, 8 chunks of 12 M cells
# label in 0.9 s where 64 chunks of 1.8 M take 1.5 s (per-chunk costs and more faces) and 4
# chunks of 24 M take 1.5 s too (one thread waits for the densest chunk). The count is fixed,
# not tied to this machine's cores, because the chunk shape is part of a workspace's hash.
TARGET_CHUNK_CELLS = 24_000_000
MIN_CHUNKS = 8


def default_chunks(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Halve the longest chunk side until a chunk fits the target and there are enough.

    Ties split the leading axis first, so rows along the last axes (the kernels' inner
    loops) stay long.
    """
    chunks = list(shape)
    while math.prod(chunks) > TARGET_CHUNK_CELLS or chunk_count(shape, chunks) < MIN_CHUNKS:
        axis = max(range(len(chunks)), key=lambda a: chunks[a])
        if chunks[axis] == 1:
            break  # a grid of fewer than MIN_CHUNKS cells
        chunks[axis] = math.ceil(chunks[axis] / 2)
    return tuple(chunks)


def chunk_grid(shape, chunks) -> tuple[int, ...]:
    """Number of chunks along each axis of an array of ``shape`` cut into ``chunks``."""
    return tuple(math.ceil(n / c) for n, c in zip(shape, chunks, strict=True))


def chunk_count(shape, chunks) -> int:
    return math.prod(chunk_grid(shape, chunks))


def chunk_slices(index, chunks, shape) -> tuple[slice, ...]:
    """The slices of chunk ``index`` of an array of ``shape`` cut into ``chunks``."""
    return tuple(
        slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(index, chunks, shape, strict=True)
    )


def all_chunks(grid: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Every chunk index of a chunk grid, in C order."""
    return list(itertools.product(*(range(k) for k in grid)))


def flat_chunk(index, grid) -> int:
    """The C-order number of chunk ``index`` in a chunk grid."""
    flat = 0
    for i, k in zip(index, grid, strict=True):
        flat = flat * k + int(i)
    return flat

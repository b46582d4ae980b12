"""Which chunks of a stage are finished: one small uint8 array per stage in the store.

Only the coordinating thread writes it, after a chunk's data is safely in the store, so a
run killed at any moment loses at most the chunks in flight (they are redone on resume).
Zarr's local store writes each file atomically, so the record itself is never torn.
"""

from __future__ import annotations

import time

import numpy as np
import zarr

from sgpgrid.errors import StoreError


class ChunkProgress:
    """Finished-chunk record of one stage, flushed at most every ``flush_seconds``.

    Parameters
    ----------
    group
        The workspace's root Zarr group.
    stage
        Stage name (``"evaluate"``, ``"label_local"`` ...).
    chunk_grid
        Number of chunks along each axis of the array the stage writes.
    payload
        Width of an int64 record kept per chunk (e.g. cell counts), saved with the flags so
        that a resumed run still has the figures of the chunks finished before.
    """

    def __init__(
        self,
        group: zarr.Group,
        stage: str,
        chunk_grid: tuple[int, ...],
        *,
        payload: int = 0,
        flush_seconds: float = 1.0,
    ):
        self.stage = stage
        self.flush_seconds = flush_seconds
        name = f"progress/{stage}"
        if name in group:
            self._array = group[name]
            if tuple(self._array.shape) != tuple(chunk_grid):
                raise StoreError(f"progress record {name!r} does not match the chunk grid")
        else:
            self._array = group.create_array(
                name,
                shape=chunk_grid,
                chunks=chunk_grid,
                dtype="uint8",
                fill_value=0,
                compressors=None,
            )
        self._done = np.asarray(self._array[...], dtype=bool)
        self._data_array = None
        self._data = np.zeros(tuple(chunk_grid) + (payload,), dtype=np.int64)
        if payload:
            data_name = f"{name}_data"
            if data_name in group:
                self._data_array = group[data_name]
                self._data = np.asarray(self._data_array[...], dtype=np.int64)
            else:
                self._data_array = group.create_array(
                    data_name,
                    shape=self._data.shape,
                    chunks=self._data.shape,
                    dtype="int64",
                    fill_value=0,
                    compressors=None,
                )
        self._last_flush = time.monotonic()
        self._dirty = False

    @property
    def done(self) -> np.ndarray:
        """Boolean array over the chunk grid: True where the chunk is finished."""
        return self._done

    def pending(self) -> list[tuple[int, ...]]:
        """Chunk indices not yet finished, in C order."""
        return [tuple(int(i) for i in idx) for idx in np.argwhere(~self._done)]

    @property
    def data(self) -> np.ndarray:
        """The per-chunk int64 records, shape ``chunk_grid + (payload,)``."""
        return self._data

    def mark(self, index: tuple[int, ...], data=None) -> None:
        """Record ``index`` as finished (with its payload); flush if the last flush is old."""
        if data is not None:
            self._data[index] = data
        self._done[index] = True
        self._dirty = True
        if time.monotonic() - self._last_flush >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        if self._dirty:
            if self._data_array is not None:  # data first: a flag never precedes its data
                self._data_array[...] = self._data
            self._array[...] = self._done.astype(np.uint8)
            self._dirty = False
        self._last_flush = time.monotonic()

    @property
    def complete(self) -> bool:
        return bool(self._done.all())

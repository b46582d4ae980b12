"""Chunk-sized buffers kept per thread and reused from one chunk task to the next.

A fresh chunk-sized array costs a page fault per 4 KiB page on first touch: for the int32
label buffer of a large chunk the faults took longer than labelling the chunk. A task takes
a buffer for the length of a ``with`` block; buffers handed out zero-filled must be returned
zero-filled, which the task does cheaply by clearing only what it wrote (its nonempty rows).
If the block raises, the buffer is cleared whole. Buffers never leave the task that took
them (nothing returned to a caller aliases one).
"""

from __future__ import annotations

import threading
from contextlib import contextmanager

import numpy as np

_local = threading.local()


def _buffer(name: str, shape, dtype, zero: bool) -> np.ndarray:
    buffers = getattr(_local, "buffers", None)
    if buffers is None:
        buffers = _local.buffers = {}
    key = (name, tuple(int(n) for n in shape), np.dtype(dtype).str)
    buffer = buffers.get(key)
    if buffer is None:
        for old in [k for k in buffers if k[0] == name]:
            del buffers[old]  # one buffer per name: another shape replaces it
        buffer = buffers[key] = np.zeros(key[1], dtype) if zero else np.empty(key[1], dtype)
    return buffer


@contextmanager
def zeroed(name: str, shape, dtype, clear):
    """A zero-filled buffer of this thread; ``clear(buffer)`` must zero what the block wrote.

    Parameters
    ----------
    name : str
        What the buffer is for (one buffer per name and thread).
    shape, dtype
        Its shape and type.
    clear : callable
        Called with the buffer when the block ends normally; must leave it all zero.
    """
    buffer = _buffer(name, shape, dtype, zero=True)
    try:
        yield buffer
    except BaseException:
        buffer.fill(0)
        raise
    clear(buffer)


def reused(name: str, shape, dtype) -> np.ndarray:
    """A buffer of this thread whose contents are undefined (the caller overwrites it all)."""
    return _buffer(name, shape, dtype, zero=False)

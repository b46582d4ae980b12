"""Reading a chunk with its integrity checked: present when its record says it holds data,
and decoded with its checksum verified. Damage is a :class:`StoreDamagedError` naming the
array and the chunk, never a codec's traceback, and never zeros in place of lost data.

A chunk that holds only the fill value is never written (Zarr's default), so "no chunk
file" alone cannot tell an empty chunk from a lost one: the evaluation's per-chunk record
(cells of each aspect) can. ``state``, ``labels`` and ``clearance`` hold data exactly in the
chunks that have a cell of either aspect (docs/design.md, "Store integrity").
"""

from __future__ import annotations

import numpy as np
import zarr

from sgpgrid.errors import StoreDamagedError
from sgpgrid.store import chunkio


def chunk_key(array: zarr.Array, index) -> str:
    """The store key of chunk ``index`` of ``array``."""
    key = array.metadata.encode_chunk_key(tuple(int(i) for i in index))
    return f"{array.path}/{key}" if array.path else key


def damage_hint(array: zarr.Array) -> str:
    """The commands that list and repair damage in ``array``'s store."""
    store = getattr(array.store, "root", None) or str(array.store)  # a local store's directory
    return (
        f"`sgpgrid verify {store}` lists the damage and `sgpgrid verify --repair {store}` "
        "marks it for recomputation by the next run"
    )


def read_block(
    array: zarr.Array,
    index,
    *,
    expected: bool | None = None,
    padded: bool = False,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Chunk ``index`` of ``array``, decoded and checked.

    Parameters
    ----------
    array : zarr.Array
    index : tuple of int
        Chunk index.
    expected : bool, optional
        True if the chunk's record says it holds data (its file must then exist).
    padded : bool
        Return the whole chunk shape, with the fill value beyond the array's edge, instead
        of the chunk's valid region.
    out : ndarray, optional
        A chunk-shaped buffer the chunk may be decoded into (and then returned, or a view).

    Raises
    ------
    StoreDamagedError
        If the chunk is missing though expected, or fails to decode (checksum mismatch,
        truncated or garbled data).
    """
    index = tuple(int(i) for i in index)
    try:
        block = chunkio.fetch(array, index, chunk_key(array, index), padded=padded, out=out)
    except Exception as exc:  # codecs raise ValueError, RuntimeError, ... for bad bytes
        raise StoreDamagedError(
            f"array {array.path!r}, chunk {index}: cannot be decoded ({_reason(exc)}); "
            f"{damage_hint(array)}"
        ) from None
    if block is not None:
        return block
    if expected:
        raise StoreDamagedError(
            f"array {array.path!r}, chunk {index}: the chunk is missing from the store "
            f"although its record says it holds data; {damage_hint(array)}"
        )
    shape = array.chunks if padded else [r.stop for r in chunkio.valid_region(array, index)]
    return np.full(shape, array.fill_value, array.dtype)


def write_block(array: zarr.Array, index, block: np.ndarray) -> None:
    """Write chunk ``index`` of ``array``, whole: ``block`` is its valid region, or the chunk
    shape padded with the fill value beyond the array's edge."""
    index = tuple(int(i) for i in index)
    chunkio.store_chunk(array, index, chunk_key(array, index), block)


def read_whole(array: zarr.Array) -> np.ndarray:
    """All of a small (record) array, decoded and checked (see :func:`read_block`)."""
    try:
        return np.asarray(array[...])
    except Exception as exc:
        raise StoreDamagedError(
            f"array {array.path!r} cannot be decoded ({_reason(exc)}); {damage_hint(array)}"
        ) from None


def _reason(exc: Exception) -> str:
    text = str(exc)
    if "checksum" in text.lower():
        return "checksum mismatch"
    return f"{type(exc).__name__}: {text[:80]}"

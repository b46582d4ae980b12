"""The one array-creation policy of a store: every array's codecs and write configuration.

Two kinds of array exist, and every caller creates its arrays through the function of its
kind, never with ``create_array`` directly:

* a **grid array** (:func:`create_grid_array`): grid-shaped, chunked like the workspace,
  holding data exactly in the chunks the evaluation's occupancy record marks
  (:mod:`sgpgrid.store.occupancy`); a chunk that holds only the fill value 0 is never
  written, so a missing chunk file is "empty" or "lost" as the record says. Its codec is
  chosen by its data type (:func:`grid_codecs`): the int8 states, the integer component
  labels, the float32 clearance.
* a **record array** (:func:`create_record_array`): small or modest arrays written whole
  (checkpoints, component tables, projections, roadmaps, coordinates). Every chunk is
  written, also when it holds only the fill value, so a missing chunk file there is always
  damage, never "all zeros".

Every chunk ends with a CRC-32C checksum (Zarr v3's ``crc32c`` codec, last in the
pipeline), so damage on disk is an error when the chunk is read, never other data: a single
flipped bit in a Blosc stream can decode to different values without complaint.
``SGPGRID_CHECKSUMS=off`` leaves the checksum out of new arrays; it exists for the benchmarks
that measure the checksum's cost (docs/benchmarks.md, "Store integrity"), not for use.
"""

from __future__ import annotations

import os

import numpy as np
import zarr
import zarr.codecs

from sgpgrid.errors import StoreError

# Record arrays write every chunk, also one of fill values only: a missing chunk is damage.
RECORD_CONFIG = {"write_empty_chunks": True}
# Grid arrays write only chunks with data: an all-zero chunk is left out, as the occupancy
# record expects (the stages write whole chunks through chunkio, which skips Zarr's scan).
GRID_CONFIG = {"write_empty_chunks": False}


def checksums_enabled() -> bool:
    """Whether new arrays get the crc32c codec (``SGPGRID_CHECKSUMS`` is not ``off``)."""
    return os.environ.get("SGPGRID_CHECKSUMS", "on").lower() != "off"


def _with_checksum(*codecs) -> tuple:
    return (*codecs, zarr.codecs.Crc32cCodec()) if checksums_enabled() else tuple(codecs)


def _lz4() -> zarr.codecs.BloscCodec:
    return zarr.codecs.BloscCodec(cname="lz4", clevel=5, shuffle="noshuffle")


def state_codec() -> tuple:
    """Blosc/lz4 without shuffle, for the int8 states.

    zstd with bit-shuffle made chunks a sixth the size, but its decode (twice per chunk
    while labelling) and encode cost more than all the labelling kernels together; lz4 on a
    workspace chunk (mostly zeros) is memory-speed both ways.
    """
    return _with_checksum(_lz4())


def label_codec() -> tuple:
    """Blosc/lz4 without shuffle, for component labels (int32 or int64).

    Labels are mostly zeros and runs of one id, so lz4 compresses them well; byte shuffle
    made them smaller by a tenth and the labelling slower by a sixth, and zstd with
    bit-shuffle compressed them several times slower for little gain.
    """
    return _with_checksum(_lz4())


def clearance_codec() -> tuple:
    """Blosc/lz4 without shuffle, for the float32 clearance (docs/model.md section 8).

    Chosen for the clearance's own data, not borrowed from the labels: the array is zero at
    every state-0 cell (all but a few per cent of a workspace grid) and takes few distinct
    values elsewhere (square roots of small integers). Byte shuffle, the usual choice for
    floats, splits each zero run over four byte planes and made the chunks larger and
    slower to encode and decode, on the 21^6 Eq. 17 grid and on a 401^3 position grid
    alike; zstd made them smaller but several times slower to write and to read.
    """
    return _with_checksum(_lz4())


def record_codec() -> tuple:
    """No compression (small arrays), but the checksum: checkpoints, projections, roadmaps."""
    return _with_checksum()


def table_codec() -> tuple:
    """Blosc/lz4 and the checksum, for record arrays that can grow large (the component
    table: one row per component, mostly small integers)."""
    return _with_checksum(_lz4())


def grid_codecs(dtype) -> tuple:
    """The codecs of a grid array of ``dtype``: :func:`state_codec` (int8),
    :func:`label_codec` (int32, int64) or :func:`clearance_codec` (float32).

    Raises
    ------
    StoreError
        For any other data type (no grid array of that type exists).
    """
    dtype = np.dtype(dtype)
    if dtype == np.int8:
        return state_codec()
    if dtype in (np.dtype(np.int32), np.dtype(np.int64)):
        return label_codec()
    if dtype == np.float32:
        return clearance_codec()
    raise StoreError(f"no grid array of data type {dtype} exists (int8, int32, int64, float32)")


def create_grid_array(
    group: zarr.Group,
    name: str,
    *,
    shape,
    chunks,
    dtype,
    dimension_names=None,
    overwrite: bool = False,
) -> zarr.Array:
    """Create grid array ``name`` in ``group`` (fill value 0, codecs by ``dtype``).

    Parameters
    ----------
    group : zarr.Group
        The workspace's root group.
    name : str
        ``"state"``, ``"labels"``, ``"clearance"`` ...
    shape, chunks : tuple of int
        The grid's shape and the workspace's chunk shape.
    dtype
        int8, int32, int64 or float32 (:func:`grid_codecs`).
    dimension_names : tuple of str, optional
        The grid's axis names.
    overwrite : bool
        Replace an array already there.
    """
    return group.create_array(
        name,
        shape=tuple(shape),
        chunks=tuple(chunks),
        dtype=np.dtype(dtype),
        fill_value=0,
        compressors=grid_codecs(dtype),
        dimension_names=None if dimension_names is None else tuple(dimension_names),
        config=GRID_CONFIG,
        overwrite=overwrite,
    )


def create_record_array(
    group: zarr.Group,
    name: str,
    data=None,
    *,
    shape=None,
    dtype=None,
    chunks=None,
    compressed: bool = False,
    dimension_names=None,
    attributes: dict | None = None,
    overwrite: bool = False,
) -> zarr.Array:
    """Create record array ``name`` in ``group``, written whole, every chunk included.

    Parameters
    ----------
    group : zarr.Group
    name : str
        Its path in the group (``"checkpoint/evaluate"``, ``"components/cells"`` ...).
    data : array_like, optional
        The values, written at once; otherwise give ``shape`` and ``dtype`` and write it
        whole before anything reads it (its chunks are not there until then).
    shape, dtype
        Without ``data``: the array's shape and type (fill value 0).
    chunks : tuple of int, optional
        Chunk shape; default one chunk.
    compressed : bool
        Compress with :func:`table_codec` (large tables); default :func:`record_codec`.
    dimension_names : tuple of str, optional
    attributes : dict, optional
    overwrite : bool
        Replace an array already there.
    """
    if data is not None:
        data = np.asarray(data)
        shape, dtype = data.shape, data.dtype
    shape = tuple(int(n) for n in shape)
    array = group.create_array(
        name,
        shape=shape,
        chunks=tuple(chunks) if chunks is not None else tuple(max(1, n) for n in shape),
        dtype=np.dtype(dtype),
        fill_value=0,
        compressors=table_codec() if compressed else record_codec(),
        dimension_names=None if dimension_names is None else tuple(dimension_names),
        attributes=attributes,
        config=RECORD_CONFIG,
        overwrite=overwrite,
    )
    if data is not None:
        array[...] = data
    return array

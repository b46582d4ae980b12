"""The projection of a workspace onto position space, recorded while its labels are written.

A position cell belongs to an aspect if any orientation cell above it does (paper section
3.4; docs/model.md section 7), and to that aspect's largest component likewise. The relabel
pass of the labeller (:mod:`sgpgrid.stages.label.passes`) has every chunk's states and
final labels in memory, so it projects the chunk there and then, into a small per-chunk work
record; when the pass ends the records are OR-ed into the store's ``projection`` array
(the four masks, ``(4, nx, ny, nz)``; the layout the volume report already saved). Reading
the projection is then one small array instead of every state and labels chunk again.
"""

from __future__ import annotations

import numpy as np
import zarr

from sgpgrid.stages.label._kernels.projection import project_rows
from sgpgrid.stages.label._kernels.unionfind import nonempty_rows
from sgpgrid.store import keyvalue
from sgpgrid.store.blocks import read_whole
from sgpgrid.store.codecs import create_record_array

GROUP = "projection"
MASKS = ("positive", "negative", "largest_positive", "largest_negative")
POSITION_AXES = 3


def project_chunk(
    state: np.ndarray, labels: np.ndarray | None, largest=(0, 0), rows: np.ndarray | None = None
) -> np.ndarray:
    """Position masks (uint8, ``(4, *state.shape[:3])``) of one chunk; rows as :data:`MASKS`.

    Parameters
    ----------
    state : ndarray of int8
        The chunk (position axes first, then any orientation axes).
    labels : ndarray of int, optional
        Its component ids; needed when ``largest`` names a component.
    largest : (int, int)
        Ids of the largest positive and negative components (0: none).
    rows : ndarray of int64, optional
        The chunk's nonempty rows
        (:func:`~sgpgrid.stages.label._kernels.unionfind.nonempty_rows`), if already known.
    """
    state = np.ascontiguousarray(state)
    positions = state.shape[:POSITION_AXES]
    orientations = int(np.prod(state.shape[POSITION_AXES:], dtype=np.int64))
    flat_labels = (
        np.ascontiguousarray(labels).reshape(-1) if labels is not None else np.zeros(1, np.int32)
    )
    out = np.zeros((len(MASKS), int(np.prod(positions))), np.uint8)
    if state.size:
        flat = state.reshape(-1)
        project_rows(
            flat,
            flat_labels,
            state.shape[-1],
            nonempty_rows(flat, state.shape[-1]) if rows is None else rows,
            orientations,
            int(largest[0]),
            int(largest[1]),
            out,
        )
    return out.reshape((len(MASKS), *positions))


class ChunkProjections:
    """Per-chunk projections kept as work records under ``prefix`` in a Zarr store."""

    def __init__(self, store, prefix: str):
        self.store = store
        self.prefix = prefix

    def put(self, flat: int, masks: np.ndarray) -> None:
        keyvalue.set_bytes(self.store, f"{self.prefix}/{flat}", np.packbits(masks).tobytes())

    def get(self, flat: int, shape: tuple[int, ...]) -> np.ndarray | None:
        raw = keyvalue.get_bytes(self.store, f"{self.prefix}/{flat}")
        if raw is None:
            return None
        count = int(np.prod(shape))
        return np.unpackbits(np.frombuffer(raw, np.uint8), count=count).reshape(shape)

    def clear(self) -> None:
        keyvalue.delete_prefix(self.store, self.prefix)


def write_projection(group: zarr.Group, masks: np.ndarray, dimension_names=None) -> None:
    """Store the four masks (``(4, nx, ny, nz)``, rows as :data:`MASKS`) as the array
    ``projection`` (uint8; dimensions ``mask`` and the position axes)."""
    create_record_array(
        group,
        GROUP,
        np.asarray(masks, np.uint8),
        dimension_names=None if dimension_names is None else ("mask", *dimension_names),
        attributes={"masks": list(MASKS)},
        overwrite=True,
    )


def read_projection(group: zarr.Group) -> np.ndarray | None:
    """The stored masks (bool ``(4, nx, ny, nz)``), or None if the store has none."""
    array = group.get(GROUP)
    if not isinstance(array, zarr.Array) or array.ndim != 1 + POSITION_AXES:
        return None
    return read_whole(array).astype(bool)


def remove_projection(group: zarr.Group) -> None:
    """Delete the stored masks (a new labelling makes them stale)."""
    if GROUP in group:
        del group[GROUP]

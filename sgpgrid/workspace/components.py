"""The component table of a labelled workspace: one row per face-connected component."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import zarr

from sgpgrid.errors import StoreError
from sgpgrid.store.blocks import read_whole
from sgpgrid.store.codecs import RECORD_CONFIG, label_codec

TABLE = "components"
_FIELDS = ("id", "aspect", "cells", "bbox_lo", "bbox_hi", "representative")
_TABLE_CHUNK_ROWS = 1 << 18


@dataclass(frozen=True, eq=False)
class ComponentTable:
    """One row per component, sorted by id.

    Attributes
    ----------
    id : int64 (N,)
        Component ids, 1..N.
    aspect : int8 (N,)
        The component's state value, +1 or -1.
    cells : int64 (N,)
        Number of cells.
    bbox_lo, bbox_hi : int64 (N, d)
        Inclusive bounding box, in node indices.
    representative : int64 (N, d)
        One cell of the component (its first in C order).
    """

    id: np.ndarray
    aspect: np.ndarray
    cells: np.ndarray
    bbox_lo: np.ndarray
    bbox_hi: np.ndarray
    representative: np.ndarray

    def __len__(self) -> int:
        return int(self.id.size)

    @property
    def ndim(self) -> int:
        """Number of grid dimensions."""
        return int(self.bbox_lo.shape[1])

    def count(self, aspect: int | None = None) -> int:
        """Number of components, of one aspect (+1 or -1) or of both (``None``)."""
        if aspect is None:
            return len(self)
        return int(np.count_nonzero(self.aspect == _check_aspect(aspect)))

    def ids_of(self, aspect: int) -> np.ndarray:
        """Ids of the components of ``aspect`` (+1 or -1), ascending."""
        return self.id[self.aspect == _check_aspect(aspect)]

    def largest(self, aspect: int) -> int:
        """Id of the largest component of ``aspect`` (smallest id on ties), 0 if none."""
        mask = self.aspect == _check_aspect(aspect)
        if not mask.any():
            return 0
        cells = np.where(mask, self.cells, -1)
        return int(self.id[int(np.argmax(cells))])

    @classmethod
    def load(cls, group: zarr.Group) -> ComponentTable:
        """Read the table written by :func:`label_store` from ``group``."""
        if TABLE not in group:
            raise StoreError(f"the store has no component table {TABLE!r}; run labelling")
        table = group[TABLE]
        try:
            arrays = {name: read_whole(table[name]) for name in _FIELDS}
        except KeyError as error:
            raise StoreError(f"the component table is incomplete: {error}") from error
        return cls(**arrays)

    def save(self, group: zarr.Group) -> None:
        """Write the table into ``group`` (replacing one that is there)."""
        for name in _FIELDS:
            values = getattr(self, name)
            rows = max(1, min(len(self), _TABLE_CHUNK_ROWS))
            group.create_array(
                f"{TABLE}/{name}",
                shape=values.shape,
                chunks=(rows,) + values.shape[1:],
                dtype=values.dtype,
                fill_value=0,
                compressors=label_codec(),
                config=RECORD_CONFIG,
                overwrite=True,
            )[...] = values


def _check_aspect(aspect: int) -> int:
    if aspect not in (1, -1):
        raise ValueError(f"aspect must be +1 or -1, got {aspect!r}")
    return int(aspect)

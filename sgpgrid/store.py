"""The workspace store: one Zarr v3 group per workspace (state, labels, components ...).

Attributes record the sgpgrid version, the resolved workspace definition and its hash;
a store is never written by a configuration other than the one that created it.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import zarr
import zarr.codecs

from sgpgrid import __version__
from sgpgrid.config import workspace_hash
from sgpgrid.errors import ConfigMismatchError, StoreError
from sgpgrid.grid import Grid
from sgpgrid.mechanism import Mechanism
from sgpgrid.progress import ChunkProgress

STORE_FORMAT = 1
# At most ~24 M cells a chunk (a few chunks per thread stay well under 2 GB) and at least
# 8 chunks, so two threads balance their load: measured on 21^6, 8 chunks of 12 M cells
# label in 0.9 s where 64 chunks of 1.8 M take 1.5 s (per-chunk costs and more faces) and 4
# chunks of 24 M take 1.5 s too (one thread waits for the densest chunk). The count is fixed,
# not tied to this machine's cores, because the chunk shape is part of a workspace's hash.
TARGET_CHUNK_CELLS = 24_000_000
MIN_CHUNKS = 8


def compressor():
    """Blosc/zstd with bit-shuffle: int8 states of +-1/0 compress very well with it."""
    return zarr.codecs.BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle")


def default_chunks(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Halve the longest chunk side until a chunk fits the target and there are enough.

    Ties split the leading axis first, so rows along the last axes (the kernels' inner
    loops) stay long.
    """
    chunks = list(shape)

    def count():
        return math.prod(math.ceil(n / c) for n, c in zip(shape, chunks, strict=True))

    while math.prod(chunks) > TARGET_CHUNK_CELLS or count() < MIN_CHUNKS:
        axis = max(range(len(chunks)), key=lambda a: chunks[a])
        if chunks[axis] == 1:
            break  # a grid of fewer than MIN_CHUNKS cells
        chunks[axis] = math.ceil(chunks[axis] / 2)
    return tuple(chunks)


def chunk_slices(index, chunks, shape) -> tuple[slice, ...]:
    """The slices of chunk ``index`` of an array of ``shape`` cut into ``chunks``."""
    return tuple(
        slice(i * c, min((i + 1) * c, n)) for i, c, n in zip(index, chunks, shape, strict=True)
    )


class Workspace:
    """A workspace store on disk. Create with :meth:`create`, reopen with :func:`open_workspace`.

    Attributes
    ----------
    path : Path
    group : zarr.Group
    grid : Grid
    mechanism : Mechanism
    chunks : tuple of int
        Chunk shape of every grid-shaped array in the store.
    """

    def __init__(self, path: Path, group: zarr.Group):
        self.path = Path(path)
        self.group = group
        meta = dict(group.attrs).get("sgpgrid")
        if not isinstance(meta, dict) or "workspace" not in meta:
            raise StoreError(f"{path} is a Zarr group but not an sgpgrid workspace")
        if meta.get("format") != STORE_FORMAT:
            raise StoreError(
                f"{path} has store format {meta.get('format')}, this sgpgrid "
                f"reads format {STORE_FORMAT}; re-run the config into a new store"
            )
        self.meta = meta
        ws = meta["workspace"]
        self.grid = Grid.from_dict(ws["grid"])
        self.mechanism = Mechanism.from_dict(ws["mechanism"])
        self.chunks = tuple(ws["chunks"])
        self.hash = meta["hash"]

    # -- creation ---------------------------------------------------------------------------
    @classmethod
    def create(cls, path, mechanism: Mechanism, grid: Grid, chunks=None, *, config=None):
        """Create a workspace store, or reopen it if it was made by the same definition.

        Raises
        ------
        ConfigMismatchError
            If ``path`` holds a workspace of another mechanism, grid or chunking.
        StoreError
            If ``path`` exists but is not an sgpgrid workspace.
        """
        path = Path(path)
        chunks = tuple(int(c) for c in (chunks or default_chunks(grid.shape)))
        if len(chunks) != grid.ndim or any(c < 1 for c in chunks):
            raise StoreError(f"chunks {chunks} do not fit a {grid.ndim}-axis grid")
        chunks = tuple(min(c, n) for c, n in zip(chunks, grid.shape, strict=True))
        if math.prod(chunks) >= 2**31:
            # local labels and the in-chunk union-find forest are int32
            raise StoreError(f"chunks {chunks} hold {math.prod(chunks)} cells; at most 2^31 - 1")
        definition = {
            "mechanism": mechanism.to_dict(),
            "grid": grid.to_dict(),
            "chunks": list(chunks),
        }
        digest = workspace_hash(definition)
        if path.exists():
            existing = open_workspace(path)
            if existing.hash != digest:
                raise ConfigMismatchError(
                    _mismatch_message(path, existing.meta["workspace"], definition)
                )
            return existing
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create {path.parent}: {exc.strerror}") from None
        meta = {
            "format": STORE_FORMAT,
            "version": __version__,
            "workspace": definition,
            "hash": digest,
            "config": config or {},
        }
        # attributes go in with the group's own metadata: no store exists without them
        group = zarr.open_group(str(path), mode="w-", attributes={"sgpgrid": meta, "stages": {}})
        return cls(path, group)

    # -- geometry ---------------------------------------------------------------------------
    @property
    def chunk_grid(self) -> tuple[int, ...]:
        return tuple(math.ceil(n / c) for n, c in zip(self.grid.shape, self.chunks, strict=True))

    def chunk_slices(self, index) -> tuple[slice, ...]:
        return chunk_slices(index, self.chunks, self.grid.shape)

    def all_chunks(self) -> list[tuple[int, ...]]:
        return list(itertools.product(*(range(k) for k in self.chunk_grid)))

    def grid_array(self, name: str, dtype) -> zarr.Array:
        """Open or create a grid-shaped array with the workspace's chunks."""
        if name in self.group:
            arr = self.group[name]
            if arr.dtype != np.dtype(dtype) or tuple(arr.chunks) != self.chunks:
                raise StoreError(
                    f"{self.path}: array {name!r} has dtype {arr.dtype}, chunks "
                    f"{arr.chunks}; expected {np.dtype(dtype)}, {self.chunks}"
                )
            return arr
        return self.group.create_array(
            name,
            shape=self.grid.shape,
            chunks=self.chunks,
            dtype=dtype,
            fill_value=0,
            compressors=compressor(),
            overwrite=True,
        )

    # -- stages -----------------------------------------------------------------------------
    @property
    def stages(self) -> dict:
        return dict(self.group.attrs.get("stages", {}))

    def stage_complete(self, name: str) -> bool:
        return bool(self.stages.get(name, {}).get("complete", False))

    def set_stage(self, name: str, **info) -> None:
        stages = self.stages
        stages[name] = info
        self.group.attrs["stages"] = stages

    def progress(self, stage: str, payload: int = 0) -> ChunkProgress:
        """The finished-chunk record of ``stage`` (see :class:`ChunkProgress`)."""
        return ChunkProgress(self.group, stage, self.chunk_grid, payload=payload)

    # -- arrays -----------------------------------------------------------------------------
    @property
    def state(self) -> zarr.Array:
        """The int8 cell states (SPEC 3). Raises StoreError if evaluation has not run."""
        if "state" not in self.group:
            raise StoreError(f"{self.path}: no state yet; run `sgpgrid evaluate` first")
        return self.group["state"]

    @property
    def labels(self) -> zarr.Array:
        """Component id of every cell (0 = none). Raises StoreError before labelling."""
        self.require_complete("label", "run `sgpgrid label` first")
        return self.group["labels"]

    @property
    def components(self):
        """The :class:`~sgpgrid.label.ComponentTable` (id 1 is the largest component)."""
        from sgpgrid.label import ComponentTable

        self.require_complete("label", "run `sgpgrid label` first")
        if "_components" not in self.__dict__:
            self._components = ComponentTable.load(self.group)
        return self._components

    def component_of(self, pose) -> int:
        """Id of the component whose cell contains ``pose`` (0 if the cell is in none).

        Raises
        ------
        GridError
            If the pose is outside the grid.
        """
        index = self.grid.nearest_node(pose)
        return int(self.labels[index])

    def largest_component(self, aspect: int) -> int:
        """Id of the largest component of ``aspect`` (+1 or -1), 0 if it has none."""
        return self.components.largest(aspect)

    def require_complete(self, stage: str, hint: str) -> None:
        if not self.stage_complete(stage):
            raise StoreError(f"{self.path}: stage {stage!r} is not complete; {hint}")

    def __repr__(self) -> str:
        done = [s for s in self.stages if self.stage_complete(s)]
        return (
            f"Workspace({str(self.path)!r}, grid={self.grid.shape}, chunks={self.chunks}, "
            f"mechanism={self.mechanism.name!r}, stages={done})"
        )


def open_workspace(path) -> Workspace:
    """Open an existing workspace store.

    Raises
    ------
    StoreError
        If there is no store at ``path`` or it is not an sgpgrid workspace.
    """
    path = Path(path)
    if not (path / "zarr.json").exists():
        raise StoreError(f"{path}: no workspace store here")
    try:
        group = zarr.open_group(str(path), mode="r+")
    except Exception as exc:  # zarr raises several types for a broken store
        raise StoreError(f"{path}: cannot open as a Zarr group: {exc}") from None
    return Workspace(path, group)


def _mismatch_message(path: Path, existing: dict, wanted: dict) -> str:
    differ = [k for k in ("mechanism", "grid", "chunks") if existing.get(k) != wanted.get(k)]
    return (
        f"{path} holds a workspace of another configuration (its {', '.join(differ)} "
        f"differ); use another output directory or delete the store"
    )

"""The workspace store: one Zarr v3 group per workspace (state, labels, components ...).

Attributes record the sgpgrid version, the workspace definition (mechanism, grid, chunks)
and its hash; a store is never written by a definition other than the one that created it.
Every array is reached through the Zarr store abstraction (``Workspace.store``), so chunk tasks
work the same on a local directory, in memory, or on any store Zarr opens.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import zarr
from zarr.abc.store import Store

from sgpgrid._version import __version__
from sgpgrid.errors import ConfigMismatchError, StoreDamagedError, StoreError
from sgpgrid.model import Mechanism
from sgpgrid.store.blocks import read_block
from sgpgrid.store.checkpoint import Checkpoint
from sgpgrid.store.chunking import all_chunks, chunk_grid, chunk_slices, default_chunks
from sgpgrid.store.codecs import RECORD_CONFIG, record_codec, state_codec
from sgpgrid.store.location import as_store, store_exists
from sgpgrid.store.lock import writer_lock
from sgpgrid.store.stage import set_stage, stage_complete, stages_of
from sgpgrid.workspace.components import ComponentTable
from sgpgrid.workspace.grid import AXES, Grid

STORE_FORMAT = 1


def definition_hash(definition: dict) -> str:
    """SHA-256 of the canonical JSON of a workspace definition (mechanism, grid, chunks)."""
    text = json.dumps(definition, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Workspace:
    """A workspace store. Create with :meth:`create`, reopen with :func:`open_workspace`.

    Attributes
    ----------
    store : zarr.abc.store.Store
        The Zarr store holding the group (picklable: chunk tasks carry it to workers).
    path : Path or None
        The directory of a local store.
    group : zarr.Group
    grid : Grid
    mechanism : Mechanism
    chunks : tuple of int
        Chunk shape of every grid-shaped array in the store.
    hash : str
        :func:`definition_hash` of the definition.
    """

    def __init__(self, store: Store, group: zarr.Group, path: Path | None = None):
        self.store = store
        self.path = path
        self.group = group
        meta = dict(group.attrs).get("sgpgrid")
        if not isinstance(meta, dict) or "workspace" not in meta:
            raise StoreError(f"{self.location} is a Zarr group but not an sgpgrid workspace")
        if meta.get("format") != STORE_FORMAT:
            raise StoreError(
                f"{self.location} has store format {meta.get('format')} (written by sgpgrid "
                f"{meta.get('version', '?')}); this sgpgrid {__version__} reads format "
                f"{STORE_FORMAT}: re-run the config into a new store"
            )
        self.meta = meta
        try:
            definition = meta["workspace"]
            self.grid = Grid.from_dict(definition["grid"])
            self.mechanism = Mechanism.from_dict(definition["mechanism"])
            self.chunks = tuple(definition["chunks"])
            self.hash = meta["hash"]
        except (KeyError, TypeError) as exc:
            raise StoreDamagedError(
                f"{self.location}: the store's attributes are damaged (missing {exc}); the "
                "workspace definition cannot be read"
            ) from None

    @property
    def location(self) -> str:
        """The store's path or URL, for messages."""
        if self.path is not None:
            return str(self.path)
        fs, root = getattr(self.store, "fs", None), getattr(self.store, "path", None)
        if fs is not None and root is not None:  # an fsspec store: its URL
            protocol = fs.protocol[0] if isinstance(fs.protocol, tuple) else fs.protocol
            return f"{protocol}://{root.lstrip('/')}"
        return str(self.store)

    # -- creation ---------------------------------------------------------------------------
    @classmethod
    def create(cls, target, mechanism: Mechanism, grid: Grid, chunks=None, *, config=None):
        """Create a workspace store, or reopen it if it was made by the same definition.

        Parameters
        ----------
        target : str, Path or zarr.abc.store.Store
            A directory, or any Zarr store.
        mechanism, grid
            The workspace definition.
        chunks : tuple of int, optional
            Chunk shape; default :func:`~sgpgrid.store.chunking.default_chunks`.
        config : dict, optional
            The run configuration, recorded in the attributes.

        Raises
        ------
        ConfigMismatchError
            If ``target`` holds a workspace of another mechanism, grid or chunking.
        StoreError
            If ``target`` exists but is not an sgpgrid workspace, or cannot be created.
        """
        chunks = _checked_chunks(chunks, grid)
        definition = {"mechanism": mechanism.to_dict(), "grid": grid.to_dict(), "chunks": chunks}
        digest = definition_hash(definition)
        store, path = as_store(target)
        with writer_lock(store):  # no gap between "is there a store?" and creating it
            if store_exists(store, path):
                existing = open_workspace(target)
                if existing.hash != digest:
                    raise ConfigMismatchError(
                        _mismatch_message(existing.location, existing.meta["workspace"], definition)
                    )
                existing.write_coordinates()  # stores of sgpgrid 0.2 gain them when written
                return existing
            if path is not None:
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
            group = zarr.open_group(store, mode="w-", attributes={"sgpgrid": meta, "stages": {}})
            workspace = cls(store, group, path)
            workspace.write_coordinates()
            return workspace

    # -- geometry ---------------------------------------------------------------------------
    @property
    def chunk_grid(self) -> tuple[int, ...]:
        return chunk_grid(self.grid.shape, self.chunks)

    def chunk_slices(self, index) -> tuple[slice, ...]:
        return chunk_slices(index, self.chunks, self.grid.shape)

    def all_chunks(self) -> list[tuple[int, ...]]:
        return all_chunks(self.chunk_grid)

    def grid_array(self, name: str, dtype, codec=None) -> zarr.Array:
        """Open or create a grid-shaped array with the workspace's chunks."""
        if name in self.group:
            arr = self.group[name]
            if arr.dtype != np.dtype(dtype) or tuple(arr.chunks) != self.chunks:
                raise StoreError(
                    f"{self.location}: array {name!r} has dtype {arr.dtype}, chunks "
                    f"{arr.chunks}; expected {np.dtype(dtype)}, {self.chunks}"
                )
            return arr
        return self.group.create_array(
            name,
            shape=self.grid.shape,
            chunks=self.chunks,
            dtype=dtype,
            fill_value=0,
            compressors=codec or state_codec(),
            dimension_names=self.dimension_names,
            # every stage writes only the chunks that hold data (the evaluation record says
            # which): Zarr's scan of each chunk for "all fill value" would find nothing
            config=RECORD_CONFIG,
        )

    @property
    def dimension_names(self) -> tuple[str, ...]:
        """The grid's axis names, in order: x, y, z (and alpha, beta, gamma)."""
        return AXES[: self.grid.ndim]

    def write_coordinates(self) -> None:
        """Write the 1-D coordinate arrays of the grid's nodes (one per axis, named after it,
        angles in radians), so that ``xarray.open_zarr`` labels every grid-shaped array."""
        for axis, name in enumerate(self.dimension_names):
            if name in self.group:
                continue
            values = np.asarray(self.grid.nodes(axis), np.float64)
            array = self.group.create_array(
                name,
                shape=values.shape,
                chunks=values.shape,
                dtype="float64",
                compressors=record_codec(),
                config=RECORD_CONFIG,
                dimension_names=(name,),
                attributes={"units": "rad" if axis >= 3 else "length (as the mechanism)"},
            )
            array[...] = values

    def writing(self, *, wait: float = 0.0, client=None):
        """The store's writer lock (:func:`~sgpgrid.store.lock.writer_lock`), as a
        context manager: hold it while writing."""
        return writer_lock(self.store, wait=wait, client=client)

    def open_array(self, name: str, mode: str = "r") -> zarr.Array:
        """A fresh handle on array ``name`` through the store (for a chunk task)."""
        return zarr.open_array(self.store, path=name, mode=mode)

    # -- stages -----------------------------------------------------------------------------
    @property
    def stages(self) -> dict:
        return stages_of(self.group)

    def stage_complete(self, name: str) -> bool:
        return stage_complete(self.group, name)

    def set_stage(self, name: str, **record) -> None:
        set_stage(self.group, name, record)

    def checkpoint(self, stage: str, fields: tuple[str, ...] = ()) -> Checkpoint:
        """The finished-chunk record of ``stage`` (see :class:`Checkpoint`)."""
        return Checkpoint(self.group, stage, self.chunk_grid, fields=fields)

    def require_complete(self, stage: str, hint: str) -> None:
        if not self.stage_complete(stage):
            raise StoreError(f"{self.location}: stage {stage!r} is not complete; {hint}")

    # -- arrays -----------------------------------------------------------------------------
    @property
    def state(self) -> zarr.Array:
        """The int8 cell states (docs/model.md section 4). StoreError before evaluation."""
        if "state" not in self.group:
            raise StoreError(f"{self.location}: no state yet; run `sgpgrid evaluate` first")
        return self.group["state"]

    @property
    def labels(self) -> zarr.Array:
        """Component id of every cell (0 = none). Raises StoreError before labelling."""
        self.require_complete("label", "run `sgpgrid label` first")
        return self.group["labels"]

    @property
    def components(self):
        """The :class:`~sgpgrid.stages.label.stage.ComponentTable` (id 1 is the largest)."""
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
        chunk = tuple(i // c for i, c in zip(index, self.chunks, strict=True))
        block = read_block(self.labels, chunk)
        return int(block[tuple(i % c for i, c in zip(index, self.chunks, strict=True))])

    def largest_component(self, aspect: int) -> int:
        """Id of the largest component of ``aspect`` (+1 or -1), 0 if it has none."""
        return self.components.largest(aspect)

    def __repr__(self) -> str:
        done = [s for s in self.stages if self.stage_complete(s)]
        return (
            f"Workspace({self.location!r}, grid={self.grid.shape}, chunks={self.chunks}, "
            f"mechanism={self.mechanism.name!r}, stages={done})"
        )


def open_workspace(target) -> Workspace:
    """Open an existing workspace store (a directory path or a Zarr store).

    Raises
    ------
    StoreError
        If there is no store at ``target`` or it is not an sgpgrid workspace.
    """
    store, path = as_store(target)
    if not store_exists(store, path, group_only=True):
        raise StoreError(f"{path if path is not None else store}: no workspace store here")
    try:
        group = zarr.open_group(store, mode="r+")
    except Exception as exc:  # zarr raises several types for a broken store
        raise StoreError(f"{target}: cannot open as a Zarr group: {exc}") from None
    return Workspace(store, group, path)


def _checked_chunks(chunks, grid: Grid) -> list[int]:
    chunks = tuple(int(c) for c in (chunks or default_chunks(grid.shape)))
    if len(chunks) != grid.ndim or any(c < 1 for c in chunks):
        raise StoreError(f"chunks {chunks} do not fit a {grid.ndim}-axis grid")
    chunks = tuple(min(c, n) for c, n in zip(chunks, grid.shape, strict=True))
    if math.prod(chunks) >= 2**31:
        # local labels and the in-chunk union-find forest are int32
        raise StoreError(f"chunks {chunks} hold {math.prod(chunks)} cells; at most 2^31 - 1")
    return list(chunks)


def _mismatch_message(location: str, existing: dict, wanted: dict) -> str:
    differ = [k for k in ("mechanism", "grid", "chunks") if existing.get(k) != wanted.get(k)]
    return (
        f"{location} holds a workspace of another configuration (its {', '.join(differ)} "
        f"differ); use another output directory or delete the store"
    )

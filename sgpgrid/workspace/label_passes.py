"""The passes of the out-of-core labeller; :mod:`sgpgrid.workspace.labelling` is the public layer.

Work data while labelling, under the group holding ``state``::

    _label_work/<flat>.npz     one record per nonempty chunk (C-order chunk number): its
                               statistics rows (k_c rows, so k_c is implicit) and the nonzero
                               cells of its boundary hyperplanes (face positions + signed
                               local labels), written atomically through the Zarr store's
                               key-value API, so any store (local, memory, remote) works
    checkpoint/label_local_padded   finished chunks of the local pass
    checkpoint/label_relabel   finished chunks of the relabel pass

Faces are stored sparse (only nonzero cells): a workspace grid is mostly outside the leg
limits, so a face record is a small fraction of the face. Local labels are not stored at
all: the relabel pass recomputes them (the local labelling is deterministic), which costs
less than writing and re-reading an int32 copy of the grid. Chunks whose state is all zero
produce no record and are never written. The merge and resolve steps keep nothing on disk:
they are recomputed from the records on every run. Everything here is deleted at the end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numcodecs
import numcodecs.blosc
import numpy as np
import zarr

from sgpgrid.errors import StoreError
from sgpgrid.workspace import keyvalue, scratch
from sgpgrid.workspace._kernels import unionfind as uf
from sgpgrid.workspace._kernels.faces import walk_faces
from sgpgrid.workspace.blocks import read_block, write_block
from sgpgrid.workspace.checkpoint import Checkpoint, checkpoint_key, remove_checkpoint
from sgpgrid.workspace.chunking import all_chunks, flat_chunk
from sgpgrid.workspace.chunking import chunk_grid as _chunk_grid
from sgpgrid.workspace.chunkio import valid_region
from sgpgrid.workspace.codecs import RECORD_CONFIG, label_codec
from sgpgrid.workspace.executor import Execution
from sgpgrid.workspace.positions import (
    MASKS,
    POSITION_AXES,
    ChunkProjections,
    project_chunk,
    write_projection,
)
from sgpgrid.workspace.stage import run_pending

WORK = "_label_work"
# Records list face positions on the padded chunk shape (sgpgrid 0.4); a local pass of
# sgpgrid 0.3 (checkpoint "label_local", positions on the valid region) is not resumed.
LOCAL_STAGE = "label_local_padded"
_OLD_LOCAL_STAGE = "label_local"
RELABEL_STAGE = "label_relabel"


def chunk_grid(state: zarr.Array) -> tuple[int, ...]:
    """Number of chunks along each axis of ``state``."""
    return _chunk_grid(state.shape, state.chunks)


class Records:
    """Per-chunk records of the local pass, kept in the group's store (any Zarr store).

    A record is one value: an int64 header ``[k, columns, s, n_1 .. n_4d, b_1 .. b_4d]``,
    then the statistics rows (``k`` x ``columns`` int64, compressed to ``s`` bytes), then the
    face arrays (for each axis: lo cells, lo signed, hi cells, hi signed; ``n_j`` int32 values
    compressed to ``b_j`` bytes). Cells are ascending face positions, stored as differences,
    so they compress to a few bits each: uncompressed, the records of Table 2's n = 81 grid
    took 34 GB. Readers fetch byte ranges: the merge needs one face of a neighbour, not its
    whole record.
    """

    def __init__(self, group: zarr.Group, ndim: int):
        self.store = group.store
        self.ndim = ndim
        self.prefix = f"{group.path}/{WORK}" if group.path else WORK
        self.header_bytes = 8 * (3 + 8 * ndim)

    def _key(self, flat: int) -> str:
        return f"{self.prefix}/{flat}"

    def put(self, flat: int, stats: np.ndarray, faces: list[np.ndarray]) -> None:
        packed_stats = _pack(np.ascontiguousarray(stats, np.int64))
        packed = [
            _pack(np.diff(f, prepend=np.int32(0)).astype(np.int32) if j % 2 == 0 else f)
            for j, f in enumerate(np.ascontiguousarray(f, np.int32) for f in faces)
        ]
        header = np.array(
            [*stats.shape, len(packed_stats), *(f.size for f in faces), *map(len, packed)],
            np.int64,
        )
        data = b"".join([header.tobytes(), packed_stats, *packed])
        keyvalue.set_bytes(self.store, self._key(flat), data)

    def _ranges(self, requests: list[tuple[int, int, int]]) -> list[bytes | None]:
        return [keyvalue.get_bytes(self.store, self._key(f), a, b) for f, a, b in requests]

    def headers(self, flats: list[int]) -> list[np.ndarray | None]:
        """Headers of several records (None where a chunk has no record: all zero)."""
        raw = self._ranges([(f, 0, self.header_bytes) for f in flats])
        return [None if r is None else np.frombuffer(r, np.int64) for r in raw]

    def stats(self, flat: int, header: np.ndarray) -> np.ndarray:
        k, columns, size = (int(v) for v in header[:3])
        start = self.header_bytes
        (raw,) = self._ranges([(flat, start, start + size)])
        return _unpack(raw, np.int64, k * columns).reshape(k, columns)

    def faces(self, wanted: list[tuple[int, np.ndarray, int]]) -> list[np.ndarray]:
        """``(flat, header, j)`` -> face array j of that record, fetched in one round trip."""
        requests, counts = [], []
        faces = 4 * self.ndim
        for flat, header, j in wanted:
            sizes = header[3 + faces :]
            start = self.header_bytes + int(header[2]) + int(sizes[:j].sum())
            requests.append((flat, start, start + int(sizes[j])))
            counts.append((int(header[3 + j]), j))
        out = []
        for raw, (count, j) in zip(self._ranges(requests), counts, strict=True):
            values = _unpack(raw, np.int32, count)
            out.append(np.cumsum(values, dtype=np.int64).astype(np.int32) if j % 2 == 0 else values)
        return out

    def clear(self) -> None:
        keyvalue.delete_prefix(self.store, self.prefix)

    def keys(self) -> list[str]:
        """Keys of the records present (empty once labelling has cleaned up)."""
        return keyvalue.list_prefix(self.store, self.prefix)


_PACKER = numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE)


def _pack(values: np.ndarray) -> bytes:
    return bytes(_PACKER.encode(values)) if values.size else b""


def _unpack(raw: bytes | None, dtype, count: int) -> np.ndarray:
    if count == 0:
        return np.zeros(0, dtype)
    if raw is None:
        raise StoreError("a labelling work record is missing; rerun with overwrite=True")
    out = np.empty(count, dtype)
    numcodecs.blosc.decompress(raw, out)
    return out


def _face_index(side: str, axis: int) -> int:
    """Position of a face's cells array in a record (its signed labels follow it)."""
    return 4 * axis + (0 if side == "lo" else 2)


def remove_work(group: zarr.Group) -> None:
    """Delete the work records and both passes' checkpoints, if present."""
    Records(group, 0).clear()
    for stage in (LOCAL_STAGE, _OLD_LOCAL_STAGE, RELABEL_STAGE):
        remove_checkpoint(group, stage)


@dataclass
class _Chunk:
    """One chunk's state, flattened, with its nonempty rows and (once labelled) local labels."""

    state: np.ndarray
    shape: np.ndarray
    rows: np.ndarray
    labels: np.ndarray | None = None
    k: int = 0


def _flattened(block: np.ndarray) -> _Chunk:
    block = np.ascontiguousarray(block, dtype=np.int8)
    flat = block.reshape(-1)
    shape = np.asarray(block.shape, np.int64)
    return _Chunk(flat, shape, uf.nonempty_rows(flat, int(block.shape[-1])))


def _label_block(block: np.ndarray, index, labels: np.ndarray | None = None) -> _Chunk:
    """Local labels of one chunk (:func:`unionfind.label_chunk`), into ``labels`` if given
    (zero-filled, one int32 per cell)."""
    chunk = _flattened(block)
    chunk.labels = np.zeros(chunk.state.size, np.int32) if labels is None else labels
    k = uf.label_chunk(chunk.state, chunk.shape, chunk.rows, chunk.labels)
    if k < 0:
        raise StoreError(f"state chunk {index} holds values other than -1, 0 and +1")
    chunk.k = int(k)
    return chunk


def _read_state(state: zarr.Array, index, expected) -> np.ndarray:
    """Chunk ``index`` of ``state``, padded, decoded into this thread's state buffer."""
    buffer = scratch.reused("label: state", state.chunks, np.int8)
    return read_block(state, index, expected=expected, padded=True, out=buffer)


def _cleared_rows(chunk: _Chunk):
    """The clean-up of a zeroed scratch buffer that only ``chunk``'s rows were written in."""
    return lambda buffer: uf.clear_rows(buffer, int(chunk.shape[-1]), chunk.rows)


def chunk_faces(chunk: _Chunk, wanted) -> list[np.ndarray]:
    """The nonzero cells of a chunk's wanted faces, in record order: for each axis, lower
    face positions and signed labels, then the upper face's (empty where not wanted).

    Positions are flat C-order indices within the face, so two face-adjacent chunks (whose
    faces have the same shape) list the same cell under the same number, in ascending order.
    """
    wanted = np.asarray(wanted, bool)
    offsets = np.zeros(wanted.size, np.int64)
    none = np.zeros(0, np.int32)
    walk = (chunk.state, chunk.labels, chunk.shape, chunk.rows, wanted, offsets)
    counts = walk_faces(*walk, none, none, False)
    np.cumsum(counts[:-1], out=offsets[1:])
    total = int(counts.sum())
    cells, signed = np.empty(total, np.int32), np.empty(total, np.int32)
    walk_faces(*walk, cells, signed, True)
    faces = []
    for face in range(wanted.size):
        part = slice(int(offsets[face]), int(offsets[face] + counts[face]))
        faces.extend([cells[part], signed[part]])
    return faces


class LocalTask:
    """Label one chunk; record its statistics and the nonzero cells of its faces."""

    def __init__(self, group: zarr.Group, state: zarr.Array, occupied=None):
        self.records = Records(group, state.ndim)
        self.state = state
        self.occupied = occupied  # per chunk, from the evaluation's record (None: unknown)
        self.grid = chunk_grid(state)
        self.grid_strides = uf.c_strides(np.asarray(state.shape, np.int64))

    def __call__(self, index: tuple[int, ...]) -> int:
        expected = None if self.occupied is None else bool(self.occupied[index])
        if expected is False:
            return 0  # the evaluation wrote no cell here: the chunk is all zero
        block = _read_state(self.state, index, expected)
        chunk = _flattened(block)
        with scratch.zeroed("label: local", (block.size,), np.int32, _cleared_rows(chunk)) as buf:
            chunk = _label_block(block, index, buf)
            if chunk.k == 0:
                return 0
            self._record(index, chunk)
        return chunk.k

    def _record(self, index, chunk: _Chunk) -> None:
        origin = np.asarray(
            [i * c for i, c in zip(index, self.state.chunks, strict=True)], np.int64
        )
        stats = uf.chunk_stats(
            chunk.state, chunk.labels, chunk.shape, chunk.rows, chunk.k, origin, self.grid_strides
        )
        # The first chunk along an axis has no lower neighbour, the last no upper one.
        wanted = [
            side == 0 and index[a] > 0 or side == 1 and index[a] < self.grid[a] - 1
            for a in range(self.state.ndim)
            for side in (0, 1)
        ]
        self.records.put(flat_chunk(index, self.grid), stats, chunk_faces(chunk, wanted))


def local_pass(group: zarr.Group, state: zarr.Array, execution: Execution, occupied=None):
    """Pass 1: label every chunk not yet finished (a fresh start clears stale records).

    ``occupied`` (per chunk, from the evaluation's record) makes a lost state chunk an
    error instead of a chunk of zeros."""
    if checkpoint_key(group, LOCAL_STAGE) not in group:
        Records(group, state.ndim).clear()
        remove_checkpoint(group, _OLD_LOCAL_STAGE)
    checkpoint = Checkpoint(group, LOCAL_STAGE, chunk_grid(state))
    run_pending(checkpoint, LocalTask(group, state, occupied), execution, "label: local")


class _StatsReader:
    def __init__(self, group: zarr.Group, grid: tuple[int, ...], ndim: int):
        self.records = Records(group, ndim)
        self.grid = grid
        self.empty = np.zeros((0, uf.STAT_LO + 2 * ndim), np.int64)

    def __call__(self, index):
        flat = flat_chunk(index, self.grid)
        (header,) = self.records.headers([flat])
        return self.empty if header is None else self.records.stats(flat, header)


class _FaceReader:
    """The touching faces of one chunk and its upper neighbours: (upper, own hi, its lo)."""

    def __init__(self, group: zarr.Group, grid: tuple[int, ...], ndim: int):
        self.records = Records(group, ndim)
        self.grid = grid

    def __call__(self, index):
        axes = [a for a in range(len(self.grid)) if index[a] + 1 < self.grid[a]]
        uppers = [index[:a] + (index[a] + 1,) + index[a + 1 :] for a in axes]
        flats = [flat_chunk(i, self.grid) for i in [index, *uppers]]
        own, *others = self.records.headers(flats)
        if own is None:
            return []
        pairs, wanted = [], []
        for a, upper, flat, header in zip(axes, uppers, flats[1:], others, strict=True):
            if header is None:
                continue
            hi, lo = _face_index("hi", a), _face_index("lo", a)
            wanted += [
                (flats[0], own, hi),
                (flats[0], own, hi + 1),
                (flat, header, lo),
                (flat, header, lo + 1),
            ]
            pairs.append(upper)
        faces = self.records.faces(wanted)
        return [(upper, *faces[4 * i : 4 * i + 4]) for i, upper in enumerate(pairs)]


@dataclass
class Resolved:
    """Result of merge + resolve.

    ``rows`` are the components' statistics rows sorted by final id; ``lookup`` maps a
    provisional id (0-based) to its final id; ``offsets[c]`` / ``counts[c]`` locate chunk
    ``c``'s labels among the provisional ids.
    """

    rows: np.ndarray
    lookup: np.ndarray
    offsets: np.ndarray
    counts: np.ndarray
    aspects: np.ndarray  # int8 aspect of every provisional id


def merge_and_resolve(group: zarr.Group, state: zarr.Array, execution: Execution) -> Resolved:
    """Passes 2 and 3: union across chunk faces, then number the components."""
    grid = chunk_grid(state)
    chunks = all_chunks(grid)
    parts: list = [None] * len(chunks)
    reader = _StatsReader(group, grid, state.ndim)
    # the merge builds one table in this process: its reads run on local threads
    local = Execution(execution.workers, execution.progress)
    for index, stats in local.map(reader, chunks, "label: stats"):
        parts[flat_chunk(index, grid)] = stats
    counts = np.array([p.shape[0] for p in parts], np.int64)
    offsets = np.zeros(len(parts), np.int64)
    np.cumsum(counts[:-1], out=offsets[1:])
    stats = np.concatenate(parts, axis=0).astype(np.int64, copy=False)
    del parts
    total = int(counts.sum())

    parent = np.arange(total, dtype=np.int64)
    rank = np.zeros(total, np.uint8)
    for index, pairs in local.map(_FaceReader(group, grid, state.ndim), chunks, "label: merge"):
        lower = offsets[flat_chunk(index, grid)]
        for upper, cells_a, signed_a, cells_b, signed_b in pairs:
            uf.union_sparse_faces(
                parent,
                rank,
                cells_a,
                signed_a,
                cells_b,
                signed_b,
                lower,
                offsets[flat_chunk(upper, grid)],
            )
    del rank
    aspects = stats[:, uf.STAT_ASPECT].astype(np.int8)
    roots = uf.resolve_roots(parent)
    del parent
    uf.reduce_stats(roots, stats)

    components = np.flatnonzero(roots == np.arange(total, dtype=np.int64))
    rows = stats[components]
    del stats
    # Largest first; ties by the representative (first cell in C order), so ids depend
    # on the grid only, not on its chunking or on the order chunks finished in.
    order = np.lexsort((rows[:, uf.STAT_REP], -rows[:, uf.STAT_CELLS]))
    rows = rows[order]
    final = np.zeros(total, np.int64)
    final[components[order]] = np.arange(1, rows.shape[0] + 1, dtype=np.int64)
    lookup = final[roots]
    return Resolved(rows=rows, lookup=lookup, offsets=offsets, counts=counts, aspects=aspects)


def label_dtype(components: int) -> np.dtype:
    """int32 if the ids fit, else int64."""
    return np.dtype(np.int32 if components <= np.iinfo(np.int32).max else np.int64)


class RelabelTask:
    """Write one chunk of ``labels``: local labels (recomputed) through the final ids; with
    ``projections``, also record the chunk's position masks (:mod:`.positions`)."""

    def __init__(self, state, labels, resolved: Resolved, grid, projections=None):
        self.state = state
        self.labels = labels
        self.resolved = resolved
        self.grid = grid
        self.projections = projections
        self.largest = (_largest_id(resolved.rows, 1), _largest_id(resolved.rows, -1))

    def __call__(self, index: tuple[int, ...]) -> None:
        c = flat_chunk(index, self.grid)
        if self.resolved.counts[c] == 0:
            return  # all background (known from the local pass): the fill value says 0
        block = _read_state(self.state, index, True)
        chunk = _flattened(block)
        cleared = _cleared_rows(chunk)
        with (
            scratch.zeroed("label: local", (block.size,), np.int32, cleared) as local,
            scratch.zeroed("label: out", (block.size,), self.labels.dtype, cleared) as out,
        ):
            out = self._final_labels(chunk, block, index, c, local, out).reshape(block.shape)
            write_block(self.labels, index, out)
            if self.projections is not None:
                masks = project_chunk(block, out, self.largest, chunk.rows)
                region = valid_region(self.state, index)[:POSITION_AXES]
                self.projections.put(c, masks[(slice(None), *region)])

    def _final_labels(self, chunk: _Chunk, block, index, c: int, local, out) -> np.ndarray:
        """The chunk's final labels, in ``out`` (or in ``local`` when both are int32);
        both are zero-filled buffers of one value per cell."""
        k = int(self.resolved.counts[c])
        offset = int(self.resolved.offsets[c])
        ids = self.resolved.lookup[offset : offset + k]
        aspects = self.resolved.aspects[offset : offset + k]
        positive, negative = np.count_nonzero(aspects == 1), np.count_nonzero(aspects == -1)
        if positive <= 1 and negative <= 1:
            # One local component per aspect at most: the sign alone gives the label, no
            # union-find needed (the common case away from the workspace boundary).
            ids_by_sign = {int(a): int(i) for a, i in zip(aspects, ids, strict=True)}
            uf.relabel_by_sign(
                chunk.state,
                int(chunk.shape[-1]),
                chunk.rows,
                ids_by_sign.get(-1, 0),
                ids_by_sign.get(1, 0),
                out,
            )
            return out
        chunk = _label_block(block, index, local)
        if chunk.k != k:
            raise StoreError(
                f"state chunk {index} changed while labelling; rerun with overwrite=True"
            )
        lookup = np.zeros(k + 1, np.int64)
        lookup[1:] = ids
        # in place when the ids fit the local labels' int32
        target = chunk.labels if self.labels.dtype == np.int32 else out
        uf.relabel(int(chunk.shape[-1]), chunk.rows, chunk.labels, lookup, target)
        return target


def _largest_id(rows: np.ndarray, aspect: int) -> int:
    """Id of the largest component of ``aspect`` (rows are sorted by id: the first one)."""
    hits = np.flatnonzero(rows[:, uf.STAT_ASPECT] == aspect)
    return int(hits[0]) + 1 if hits.size else 0


def relabel_pass(
    group: zarr.Group,
    state: zarr.Array,
    resolved: Resolved,
    execution: Execution,
    project: bool = False,
) -> zarr.Array:
    """Pass 4: write ``labels`` chunk by chunk (resuming a relabel pass under way); with
    ``project``, also the position-space projection (:mod:`sgpgrid.workspace.positions`)."""
    dtype = label_dtype(resolved.rows.shape[0])
    key = checkpoint_key(group, RELABEL_STAGE)
    labels = group.get("labels")
    projections = ChunkProjections(group.store, f"{Records(group, 0).prefix}/projection")
    resuming = (
        key in group
        and isinstance(labels, zarr.Array)
        and labels.shape == state.shape
        and labels.chunks == state.chunks
        and labels.dtype == dtype
    )
    if not resuming:
        remove_checkpoint(group, RELABEL_STAGE)
        projections.clear()
        labels = group.create_array(
            "labels",
            shape=state.shape,
            chunks=state.chunks,
            dtype=dtype,
            fill_value=0,
            compressors=label_codec(),
            dimension_names=state.metadata.dimension_names,
            config=RECORD_CONFIG,  # only chunks with labels are written: no all-zero scan
            overwrite=True,
        )
    grid = chunk_grid(state)
    task = RelabelTask(state, labels, resolved, grid, projections if project else None)
    checkpoint = Checkpoint(group, RELABEL_STAGE, grid)
    run_pending(checkpoint, task, execution, "label: relabel")
    if project:
        _write_projection(group, state, resolved, projections, grid)
    return labels


def _write_projection(group, state, resolved: Resolved, projections, grid) -> None:
    """OR the chunks' recorded masks into the stored projection."""
    masks = np.zeros((len(MASKS), *state.shape[:POSITION_AXES]), bool)
    for index in all_chunks(grid):
        c = flat_chunk(index, grid)
        if resolved.counts[c] == 0:
            continue
        region = tuple(
            slice(i * n, min((i + 1) * n, size))
            for i, n, size in zip(index, state.chunks, state.shape, strict=True)
        )[:POSITION_AXES]
        shape = (len(MASKS), *(r.stop - r.start for r in region))
        recorded = projections.get(c, shape)
        if recorded is None:
            raise StoreError(
                f"the relabel pass left no projection record for chunk {index}; rerun the "
                "labelling with overwrite=True"
            )
        masks[(slice(None), *region)] |= recorded.astype(bool)
    names = state.metadata.dimension_names
    write_projection(group, masks, None if names is None else names[:POSITION_AXES])

"""The labeller's work records: per-chunk statistics and sparse faces, in any Zarr store.

Work data while labelling, under the group holding ``state``::

    _label_work/<flat>              one record per nonempty chunk (C-order chunk number): its
                                    statistics rows and the nonzero cells of its boundary
                                    hyperplanes (face positions + signed local labels),
                                    written atomically through the store's key-value API, so
                                    any store (local, memory, remote) works
    _label_work/projection/<flat>   the relabel pass's position masks of the chunk
    checkpoint/label_local_padded   finished chunks of the local pass
    checkpoint/label_relabel        finished chunks of the relabel pass

Everything here is deleted when a labelling ends.
"""

from __future__ import annotations

import numcodecs
import numcodecs.blosc
import numpy as np
import zarr

from sgpgrid.errors import StoreError
from sgpgrid.store import keyvalue
from sgpgrid.store.checkpoint import remove_checkpoint

WORK = "_label_work"
LOCAL_STAGE = "label_local_padded"  # face positions on the padded chunk shape
RELABEL_STAGE = "label_relabel"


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
    for stage in (LOCAL_STAGE, RELABEL_STAGE):
        remove_checkpoint(group, stage)

"""The output-sensitive pieces of the stages, each against a plain reference.

* whole-chunk I/O (:mod:`sgpgrid.store.chunkio`) writes exactly Zarr's bytes and reads
  them back, padded or not, and falls back to Zarr for other codec pipelines;
* the nonempty-row scan never misses a nonzero cell; the face walk lists what ``np.take``
  of every boundary hyperplane lists;
* the projection recorded by the relabel pass equals the one read back from the chunks,
  also after a relabel pass that was killed and resumed;
* the evaluation kernel's cap on Hadamard's bound holds at every pose with legs inside.
"""

from __future__ import annotations

import numpy as np
import pytest
import zarr
from hypothesis import given, settings
from hypothesis import strategies as st

from sgpgrid import Grid, Mechanism, evaluate, label
from sgpgrid.analysis import position_masks
from sgpgrid.errors import GridError, StoreDamagedError
from sgpgrid.model._kernels import kinematics as _k
from sgpgrid.stages.evaluate._kernels.evaluate import _hadamard_cap
from sgpgrid.stages.label import passes, relabel
from sgpgrid.stages.label._kernels import unionfind as uf
from sgpgrid.stages.label.projection import read_projection
from sgpgrid.stages.label.stage import label_store
from sgpgrid.store import keyvalue
from sgpgrid.store.blocks import chunk_key, read_block, write_block
from sgpgrid.store.chunking import chunk_slices
from sgpgrid.store.codecs import label_codec, state_codec

# -- whole-chunk I/O ------------------------------------------------------------------------

OLD_STATE_CODEC = (  # sgpgrid 0.3's state codec: stores written then must still be read
    zarr.codecs.BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle"),
    zarr.codecs.Crc32cCodec(),
)


def _pair(dtype, codecs, shape=(7, 5, 6), chunks=(3, 4, 4)):
    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    make = lambda name: group.create_array(  # noqa: E731
        name, shape=shape, chunks=chunks, dtype=dtype, fill_value=0, compressors=codecs
    )
    return group, make("by_zarr"), make("by_sgpgrid")


@pytest.mark.parametrize(
    ("dtype", "codecs"),
    [("int8", state_codec()), ("int32", label_codec()), ("int8", OLD_STATE_CODEC)],
)
def test_chunks_are_written_as_zarr_writes_them(dtype, codecs):
    rng = np.random.default_rng(7)
    group, ours_ref, ours = _pair(dtype, codecs)
    values = rng.integers(-3, 4, ours.shape).astype(dtype)
    for index in np.ndindex(*ours.cdata_shape):
        region = chunk_slices(index, ours.chunks, ours.shape)
        ours_ref.blocks[index] = values[region]
        write_block(ours, index, values[region])
        stored = keyvalue.get_bytes(group.store, chunk_key(ours, index))
        assert stored == keyvalue.get_bytes(group.store, chunk_key(ours_ref, index)), index
        np.testing.assert_array_equal(read_block(ours, index), values[region])
        whole = read_block(ours_ref, index, padded=True)
        assert whole.shape == ours.chunks
        inside = tuple(slice(0, r.stop - r.start) for r in region)
        np.testing.assert_array_equal(whole[inside], values[region])
        assert np.count_nonzero(whole) == np.count_nonzero(values[region])  # zero padding
    np.testing.assert_array_equal(ours[...], values)  # Zarr reads what sgpgrid wrote


def test_other_pipelines_go_through_zarr():
    group, _, ours = _pair("int16", (zarr.codecs.ZstdCodec(),))
    block = np.arange(48, dtype=np.int16).reshape(3, 4, 4)
    write_block(ours, (0, 0, 0), block)
    np.testing.assert_array_equal(read_block(ours, (0, 0, 0)), block)
    np.testing.assert_array_equal(read_block(ours, (2, 1, 1)), np.zeros((1, 1, 2), np.int16))
    assert read_block(ours, (2, 1, 1), padded=True).shape == (3, 4, 4)


@pytest.mark.parametrize("damage", ["flip", "truncate", "foreign"])
def test_damaged_bytes_are_store_damage(damage):
    group, _, ours = _pair("int8", state_codec())
    write_block(ours, (1, 0, 0), np.ones((3, 4, 4), np.int8))
    key = chunk_key(ours, (1, 0, 0))
    data = bytearray(keyvalue.get_bytes(group.store, key))
    if damage == "flip":
        data[20] ^= 0x10
    elif damage == "truncate":
        data = data[:12]
    else:  # a valid chunk of another shape, checksum and all
        _, _, other = _pair("int8", state_codec(), shape=(4, 4), chunks=(2, 2))
        write_block(other, (0, 0), np.ones((2, 2), np.int8))
        data = keyvalue.get_bytes(other.store, chunk_key(other, (0, 0)))
    keyvalue.set_bytes(group.store, key, bytes(data))
    with pytest.raises(StoreDamagedError, match=r"chunk \(1, 0, 0\)"):
        read_block(ours, (1, 0, 0))


def test_a_missing_chunk_is_damage_only_when_expected():
    _, _, ours = _pair("int8", state_codec())
    assert not read_block(ours, (0, 1, 0)).any()
    with pytest.raises(StoreDamagedError, match="missing"):
        read_block(ours, (0, 1, 0), expected=True)


# -- row scan and faces ---------------------------------------------------------------------

sparse_chunks = st.tuples(
    st.lists(st.integers(1, 6), min_size=1, max_size=5), st.floats(0, 0.3), st.integers(0, 2**31)
)


def _random_state(shape, density, seed):
    rng = np.random.default_rng(seed)
    state = rng.choice(np.array([-1, 1], np.int8), size=shape)
    return np.where(rng.random(shape) < density, state, 0).astype(np.int8)


@settings(max_examples=60, deadline=None)
@given(sparse_chunks)
def test_nonempty_rows_miss_no_cell(case):
    shape, density, seed = case
    state = _random_state(tuple(shape), density, seed).reshape(-1)
    length = shape[-1]
    rows = uf.nonempty_rows(state, length)
    truly = np.flatnonzero(state.reshape(-1, length).any(axis=1))
    assert set(truly) <= set(rows.tolist())
    assert np.all(np.diff(rows) > 0)
    unlisted = np.setdiff1d(np.arange(state.size // length), rows)
    assert not state.reshape(-1, length)[unlisted].any()


def _faces_by_take(state, labels, wanted):
    """sgpgrid 0.3's faces: np.take of each boundary hyperplane, its nonzero cells."""
    out = []
    for a in range(state.ndim):
        for side, position in ((0, 0), (1, -1)):
            if not wanted[2 * a + side]:
                out += [np.zeros(0, np.int32)] * 2
                continue
            face_state = np.take(state, position, axis=a).ravel()
            cells = np.flatnonzero(face_state).astype(np.int32)
            face_labels = np.take(labels, position, axis=a).ravel()
            out += [cells, face_labels[cells] * face_state[cells].astype(np.int32)]
    return out


@settings(max_examples=60, deadline=None)
@given(sparse_chunks, st.integers(0, 2**12 - 1))
def test_face_walk_lists_what_take_lists(case, mask):
    shape, density, seed = case
    state = _random_state(tuple(shape), max(density, 0.05), seed)
    chunk = passes._label_block(state, (0,) * state.ndim)
    wanted = [bool(mask >> f & 1) for f in range(2 * state.ndim)]
    got = passes.chunk_faces(chunk, wanted)
    expected = _faces_by_take(state, chunk.labels.reshape(state.shape), wanted)
    assert len(got) == len(expected)
    for g, e in zip(got, expected, strict=True):
        np.testing.assert_array_equal(g, e)


# -- the projection recorded while relabelling ----------------------------------------------


def _workspace(tmp_path, name="w.zarr"):
    h = np.pi / 5
    grid = Grid([-2, -2, 0.2, -h, -h, -h], [2, 2, 1.8, h, h, h], (7, 6, 7, 5, 4, 5))
    return evaluate(
        Mechanism.paper(), grid, tmp_path / name, chunks=(3, 4, 3, 3, 2, 4), progress=False
    )


def _from_chunks(workspace) -> np.ndarray:
    """The projection read back from every chunk (the path for stores without a record)."""
    record = dict(workspace.stages["label"])
    record.pop("projection", None)
    stages = dict(workspace.group.attrs["stages"])
    workspace.group.attrs["stages"] = {**stages, "label": record}
    try:
        masks = position_masks(workspace, progress=False)
    finally:
        workspace.group.attrs["stages"] = stages
    return np.stack(
        [masks.positive, masks.negative, masks.largest_positive, masks.largest_negative]
    )


def test_recorded_projection_equals_the_chunks(tmp_path):
    ws = _workspace(tmp_path)
    label(ws, progress=False)
    recorded = read_projection(ws.group)
    assert recorded is not None and ws.stages["label"]["projection"]
    assert recorded[0].any() and recorded[1].any()
    np.testing.assert_array_equal(recorded, _from_chunks(ws))
    state = ws.state[...]
    labels = ws.group["labels"][...]
    np.testing.assert_array_equal(recorded[0], (state == 1).any(axis=(3, 4, 5)))
    np.testing.assert_array_equal(recorded[1], (state == -1).any(axis=(3, 4, 5)))
    largest = labels == ws.largest_component(1)
    np.testing.assert_array_equal(recorded[2], largest.any(axis=(3, 4, 5)))


def test_a_resumed_relabel_pass_records_the_same_projection(tmp_path, monkeypatch):
    expected = _workspace(tmp_path, "a.zarr")
    label(expected, progress=False)
    ws = _workspace(tmp_path, "b.zarr")
    original = relabel.RelabelTask.__call__
    calls = [0]

    def killed_after_five(self, index):
        if calls[0] == 5:
            raise KeyboardInterrupt("simulated kill")
        calls[0] += 1
        return original(self, index)

    monkeypatch.setattr(relabel.RelabelTask, "__call__", killed_after_five)
    with pytest.raises(KeyboardInterrupt):
        label(ws, progress=False)
    monkeypatch.undo()
    assert read_projection(ws.group) is None  # nothing that looks finished
    label(ws, progress=False)
    np.testing.assert_array_equal(read_projection(ws.group), read_projection(expected.group))
    assert passes.Records(ws.group, 0).keys() == []


def test_a_projection_needs_position_axes():
    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    group.create_array("state", shape=(4, 4), chunks=(2, 2), dtype="int8")[...] = 1
    with pytest.raises(GridError, match="position space"):
        label_store(group, progress=False, project=True)


# -- the kernel's cap on Hadamard's bound ---------------------------------------------------


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.1, 3.0))
def test_hadamard_cap_bounds_every_pose_with_legs_inside(seed, spread):
    rng = np.random.default_rng(seed)
    base = spread * rng.normal(size=(6, 3))
    platform = spread * rng.normal(size=(6, 3))
    rm, offsets = np.empty((6, 3)), np.empty((6, 3))
    for pose in rng.uniform(-2, 2, size=(200, 6)):
        _k.pose_anchors(pose, base, platform, rm, offsets)
        longest = np.linalg.norm(pose[:3] + offsets, axis=1).max()
        # the tightest leg limit this pose satisfies: the cap must hold there too
        cap = _hadamard_cap(platform, np.nextafter(longest, np.inf))
        assert _k.twist_bound(pose[0], pose[1], pose[2], rm, offsets) <= cap


def test_the_app_reads_the_recorded_projection(tmp_path):
    """The volume report's saved projection and the labeller's recorded one are one array:
    the figures of a store labelled but never reported read it (they failed on a group)."""
    from sgpgrid.app.reports import load_projection
    from sgpgrid.store import Execution

    ws = _workspace(tmp_path)
    label(ws, progress=False)
    masks = load_projection(ws, Execution(progress=False))
    np.testing.assert_array_equal(masks.positive, read_projection(ws.group)[0])
    np.testing.assert_array_equal(masks.largest_negative, _from_chunks(ws)[3])

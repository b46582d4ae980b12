"""The labeller's chunk passes, each against a plain reference: the nonempty-row scan never
misses a nonzero cell, and the face walk lists what ``np.take`` of every boundary
hyperplane lists."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sgpgrid.stages.label import passes
from sgpgrid.stages.label._kernels import unionfind as uf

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
    """The plain reference: np.take of each boundary hyperplane, its nonzero cells."""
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

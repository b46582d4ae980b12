"""Stage ``clearance``: the out-of-core transform against scipy, skipped chunks, resume."""

import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zarr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.ndimage import distance_transform_edt, gaussian_filter

from sgpgrid.errors import StageMissingError
from sgpgrid.paper import PATH_BOUNDS
from sgpgrid.stages.clearance import clearance, stage
from sgpgrid.stages.clearance.edt import clearance_reference
from sgpgrid.stages.evaluate import evaluate
from sgpgrid.stages.label import label
from sgpgrid.store.chunking import all_chunks, chunk_count, chunk_grid, chunk_slices
from sgpgrid.workspace import Grid, Workspace, open_workspace

KINDS = ("blobby", "sparse", "random", "no_zero")


# -- helpers ----------------------------------------------------------------------------------
def make_state(shape, kind: str, seed: int) -> np.ndarray:
    """Random int8 states: thresholded smooth noise (interiors), sparse or uniform noise."""
    rng = np.random.default_rng(seed)
    if kind == "random":
        return rng.integers(-1, 2, size=shape).astype(np.int8)
    if kind == "sparse":
        return rng.choice(np.array([-1, 0, 1], np.int8), size=shape, p=[0.04, 0.92, 0.04])
    field = gaussian_filter(rng.standard_normal(shape), sigma=1.2, mode="wrap")
    if kind == "no_zero":  # distances come from the other aspect and the padding only
        return np.where(field >= 0, 1, -1).astype(np.int8)
    t = 0.4 * field.std()
    return ((field > t).astype(np.int8) - (field < -t).astype(np.int8)).astype(np.int8)


def scipy_clearance(state: np.ndarray) -> np.ndarray:
    """The oracle, written here: EDT of each aspect's mask padded by one layer of False."""
    out = np.zeros(state.shape, np.float32)
    inner = (slice(1, -1),) * state.ndim
    for s in (1, -1):
        mask = state == s
        dist = distance_transform_edt(np.pad(mask, 1))[inner]
        out[mask] = dist[mask]
    return out


def check_against_oracle(ws: Workspace, state: np.ndarray, workers=2) -> np.ndarray:
    result = clearance(ws, progress=False, workers=workers).clearance
    got = result[...]
    assert got.dtype == np.float32 and got.shape == state.shape
    assert tuple(result.chunks) == tuple(ws.state.chunks)
    expected = scipy_clearance(state)
    mismatch = np.argwhere(got != expected)
    assert mismatch.size == 0, (
        f"{len(mismatch)} cells differ, e.g. {tuple(mismatch[0])}: state "
        f"{state[tuple(mismatch[0])]}, got {got[tuple(mismatch[0])]}, "
        f"expected {expected[tuple(mismatch[0])]} (chunks {ws.chunks})"
    )
    record = ws.stages["clearance"]
    assert record["complete"] is True
    assert np.float32(record["max"]) == expected.max()
    return got


def chunk_file(store: Path, array: str, index) -> Path:
    """Zarr v3's default chunk key: ``<array>/c/i/j/k/...``."""
    return store.joinpath(array, "c", *(str(i) for i in index))


# -- 1. random states against scipy ---------------------------------------------------------
@st.composite
def layouts(draw):
    """A 6-D shape and a chunk shape (any size: whole axes, non-divisors, 1) of few chunks."""
    shape = tuple(draw(st.lists(st.integers(2, 7), min_size=6, max_size=6)))
    chunks = tuple(draw(st.integers(-(-n // 3), n)) for n in shape)
    return shape, chunks


@settings(max_examples=8, suppress_health_check=[HealthCheck.too_slow])
@given(
    layout=layouts().filter(lambda sc: chunk_count(*sc) <= 48),
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 2**32 - 1),
)
def test_clearance_equals_scipy_on_random_padded_masks(
    tmp_path_factory, state_workspace, layout, kind, seed
):
    shape, chunks = layout
    state = make_state(shape, kind, seed)
    ws = state_workspace(tmp_path_factory.mktemp("random") / "ws.zarr", state, chunks)
    check_against_oracle(ws, state)


@pytest.mark.parametrize(
    ("shape", "chunks", "kind"),
    [
        ((7, 6, 5, 5, 4, 6), (3, 4, 2, 5, 3, 4), "blobby"),  # axis 3 whole, others split
        ((8, 7, 6, 6, 7, 8), (3, 7, 6, 4, 7, 8), "blobby"),  # four whole axes, two split
        ((6, 7, 5, 6, 5, 7), (4, 4, 3, 4, 3, 4), "sparse"),  # every axis split: 6 passes
        ((6, 5, 6, 4, 5, 6), (6, 5, 6, 4, 5, 6), "random"),  # one chunk: one pass
        ((9, 4, 3, 3, 4, 9), (2, 4, 3, 3, 4, 4), "no_zero"),  # width-1 edge chunks
    ],
)
def test_clearance_equals_scipy_on_fixed_layouts(tmp_path, state_workspace, shape, chunks, kind):
    state = make_state(shape, kind, 2024)
    ws = state_workspace(tmp_path / "ws.zarr", state, chunks)
    check_against_oracle(ws, state)


# -- 2. all-zero chunks -----------------------------------------------------------------------
def test_all_zero_chunks_of_the_clearance_are_never_written(tmp_path, state_workspace):
    shape, chunks = (7, 6, 5, 5, 4, 6), (3, 4, 2, 5, 3, 4)
    state = make_state(shape, "blobby", 7)
    every = all_chunks(chunk_grid(shape, chunks))
    # zero every chunk of odd C-order number, and a whole column along axis 0 (a column
    # the pass along axis 0 skips)
    zeroed = [c for i, c in enumerate(every) if i % 2 or c[1:] == (1, 2, 0, 1, 1)]
    for index in zeroed:
        state[chunk_slices(index, chunks, shape)] = 0
    zero = [c for c in every if not np.any(state[chunk_slices(c, chunks, shape)])]
    store = tmp_path / "ws.zarr"
    # Zarr itself drops all-zero chunks by default: make it keep them, so that only the
    # stage's own skipping can keep a chunk key out of the store
    with zarr.config.set({"array.write_empty_chunks": True}):
        ws = state_workspace(store, state, chunks)
        got = check_against_oracle(ws, state)
    occupied = [c for c in every if c not in zero]
    assert len(zero) >= len(zeroed) > 10 and len(occupied) > 10
    for index in occupied:
        assert chunk_file(store, "clearance", index).is_file(), index
    for index in zero:
        assert not chunk_file(store, "clearance", index).exists(), index
        assert not np.any(got[ws.chunk_slices(index)])
        assert not np.any(ws.clearance.read_chunk(index))
    # the passes' work records and checkpoints are gone once the stage is complete
    assert not (store / stage.WORK).exists()
    assert not any((store / "checkpoint").glob("clearance_pass*"))


def test_an_all_zero_state_writes_no_chunk_and_records_max_zero(tmp_path, state_workspace):
    state = np.zeros((5, 4, 3, 3, 4, 5), np.int8)
    with zarr.config.set({"array.write_empty_chunks": True}):
        ws = state_workspace(tmp_path / "ws.zarr", state, (2, 4, 3, 2, 4, 3))
        got = check_against_oracle(ws, state)
    assert not np.any(got) and ws.stages["clearance"]["max"] == 0
    assert not list((tmp_path / "ws.zarr" / "clearance").rglob("c/*"))


# -- 3. the real workspace --------------------------------------------------------------------
def eq17_grid(n: int) -> Grid:
    lower, upper = zip(*PATH_BOUNDS, strict=True)
    return Grid(lower, upper, n)


def reference_in_box(state: np.ndarray) -> np.ndarray:
    """``clearance_reference`` on the bounding box of the nonzero cells (exactly the same:
    a node outside the box is farther from any box cell than its projection onto the box's
    one-cell shell, which is state 0 or padding), to keep scipy's 6-D EDT quick."""
    out = np.zeros(state.shape, np.float32)
    nonzero = np.argwhere(state)
    box = tuple(slice(a, b + 1) for a, b in zip(nonzero.min(0), nonzero.max(0), strict=True))
    out[box] = clearance_reference(state[box])
    return out


def test_paper_workspace_clearance_equals_the_reference(paper, tmp_path):
    chunks = (4, 4, 11, 6, 11, 6)  # 3 x 3 x 1 x 2 x 1 x 2 chunks, partial edge chunks
    ws = evaluate(paper, eq17_grid(11), tmp_path / "ws.zarr", chunks=chunks, progress=False)
    got = clearance(ws, progress=False, workers=2).clearance[...]
    state = ws.state[...]
    assert np.count_nonzero(state == 1) > 1000 and np.count_nonzero(state == -1) > 1000
    expected = reference_in_box(state)
    np.testing.assert_array_equal(got, expected)
    record = ws.stages["clearance"]
    assert np.float32(record["max"]) == got.max() > 1
    assert record["max"] == math.sqrt(round(float(got.max()) ** 2))
    np.testing.assert_array_equal(got > 0, state != 0)
    label(ws, progress=False)
    labels = ws.labels[...]
    largest = labels == 1
    assert np.count_nonzero(largest) > 100
    assert got[largest].min() >= 1
    assert got[labels > 0].min() >= 1


# -- 4. resume after SIGKILL ------------------------------------------------------------------
_KILL_CHILD = """
import sys
import time
from sgpgrid.stages.clearance import stage as clearance_stage
from sgpgrid.workspace import open_workspace
slow_pass = int(sys.argv[2])
original = clearance_stage.AxisPass.__call__
def throttled(self, column):
    result = original(self, column)  # the column's records are in the store already
    if self.number == slow_pass:
        time.sleep(0.25)  # widen the window in which the pass is partly flagged
    return result
clearance_stage.AxisPass.__call__ = throttled
clearance_stage.clearance(open_workspace(sys.argv[1]), workers=1, progress=False)
"""
KILL_CHUNKS = (6, 6, 6, 17, 17, 17)  # chunk grid (3, 3, 3, 1, 1, 1): 4 passes


def _flags(store: Path, number: int) -> np.ndarray | None:
    try:
        return open_workspace(store).array(f"checkpoint/clearance_pass{number}")[...]
    except Exception:  # not created yet, or being written
        return None


@pytest.mark.slow  # a subprocess evaluating n = 17: minutes without the JIT
def test_sigkill_mid_pass_resumes_bit_identical(paper, tmp_path):
    """A child process runs the stage on an evaluated Eq. 17 grid (n = 17) and is killed
    with SIGKILL inside pass 1 (pass 0, axes 3 to 5, finished; axis 0 partly flagged; the
    last, dense pass not begun). The child only sleeps after each column of that pass, to
    make the window reliable. The resumed result must be the uninterrupted one, bit for bit.
    """
    killed_pass = 1
    fresh_store = tmp_path / "fresh.zarr"
    evaluated = evaluate(paper, eq17_grid(17), fresh_store, chunks=KILL_CHUNKS, progress=False)
    assert len(stage.pass_axes(evaluated.chunk_grid)) == 4
    store = tmp_path / "killed.zarr"
    shutil.copytree(fresh_store, store)
    child = subprocess.Popen(
        [sys.executable, "-c", _KILL_CHILD, str(store), str(killed_pass)],
        env={**os.environ, "NUMBA_NUM_THREADS": "1"},
    )
    deadline = time.monotonic() + 120

    def partly_done() -> bool:
        flags = _flags(store, killed_pass)
        return flags is not None and 0 < np.count_nonzero(flags) < flags.size

    while not partly_done() and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    # a flush has just landed: let a few more columns finish unrecorded (the next flush is
    # due a second after this one), so the resume redoes columns whose output is written
    time.sleep(0.6)
    child.send_signal(signal.SIGKILL)
    child.wait()
    flags = _flags(store, killed_pass)
    assert flags is not None and 0 < np.count_nonzero(flags) < flags.size, (
        f"the kill must land inside pass {killed_pass} (flags {flags})"
    )
    killed = open_workspace(store)
    assert not killed.stage_complete("clearance")
    for number in range(killed_pass):
        assert _flags(store, number).all()  # the earlier passes were finished
    assert (store / stage.WORK).is_dir()  # the passes' work records are kept
    resumed = clearance(killed, progress=False, workers=1).clearance[...]
    fresh = clearance(evaluated, progress=False, workers=2).clearance[...]
    np.testing.assert_array_equal(resumed.view(np.uint32), fresh.view(np.uint32))
    assert fresh.max() > 1
    assert killed.stages["clearance"]["max"] == evaluated.stages["clearance"]["max"]
    assert not (store / stage.WORK).exists()


def test_interrupt_in_any_pass_resumes_to_the_oracle(tmp_path, monkeypatch, state_workspace):
    """In-process interruptions (KeyboardInterrupt) at several points of the passes."""
    shape, chunks = (7, 6, 5, 5, 4, 6), (4, 6, 3, 5, 4, 3)
    state = make_state(shape, "blobby", 11)
    original = stage.AxisPass.__call__
    calls = []

    def counting(self, column):
        calls.append(self.number)
        return original(self, column)

    monkeypatch.setattr(stage.AxisPass, "__call__", counting)
    check_against_oracle(state_workspace(tmp_path / "count.zarr", state, chunks), state, 1)
    total = len(calls)
    assert len(set(calls)) == 4
    for k, stop in enumerate([3, total // 2, total - 2]):
        done = [0]

        def interrupted(self, column, stop=stop, done=done):
            if done[0] == stop:
                raise KeyboardInterrupt
            done[0] += 1
            return original(self, column)

        monkeypatch.setattr(stage.AxisPass, "__call__", interrupted)
        ws = state_workspace(tmp_path / f"ws{k}.zarr", state, chunks)
        with pytest.raises(KeyboardInterrupt):
            clearance(ws, progress=False, workers=1)
        assert not ws.stage_complete("clearance")
        monkeypatch.setattr(stage.AxisPass, "__call__", original)
        check_against_oracle(open_workspace(tmp_path / f"ws{k}.zarr"), state, 1)


# -- 5. errors and reruns ---------------------------------------------------------------------
def test_clearance_needs_a_complete_evaluation(paper, tmp_path):
    ws = Workspace.create(tmp_path / "ws.zarr", paper, eq17_grid(5), (3,) * 6)
    with pytest.raises(StageMissingError, match="`sgpgrid evaluate CONFIG`"):
        clearance(ws, progress=False)
    ws.set_stage("evaluate", complete=False)
    with pytest.raises(StageMissingError, match="`sgpgrid evaluate CONFIG`"):
        clearance(ws, progress=False)
    assert not (tmp_path / "ws.zarr" / "clearance").exists()


def test_a_kill_in_the_cleanup_window_is_cleaned_up_by_the_next_run(
    tmp_path, monkeypatch, state_workspace
):
    shape, chunks = (6, 5, 4, 4, 5, 6), (3, 5, 2, 4, 5, 4)  # 3 passes
    state = make_state(shape, "blobby", 5)
    store = tmp_path / "ws.zarr"
    ws = state_workspace(store, state, chunks)

    def killed(*args):
        raise KeyboardInterrupt("killed after the stage was recorded complete")

    monkeypatch.setattr(stage, "_remove_work", killed)
    with pytest.raises(KeyboardInterrupt):
        clearance(ws, progress=False)
    monkeypatch.undo()
    assert ws.stage_complete("clearance")
    assert (store / stage.WORK).is_dir() and any((store / "checkpoint").glob("clearance_pass*"))

    def forbidden(self, column):
        raise AssertionError(f"pass {self.number} ran again on column {column}")

    monkeypatch.setattr(stage.AxisPass, "__call__", forbidden)
    got = check_against_oracle(open_workspace(store), state)
    assert not (store / stage.WORK).exists()
    assert not any((store / "checkpoint").glob("clearance_pass*"))
    np.testing.assert_array_equal(got, scipy_clearance(state))


def test_a_second_run_is_a_no_op(tmp_path, monkeypatch, state_workspace):
    shape, chunks = (6, 5, 4, 4, 5, 6), (3, 5, 2, 4, 5, 4)
    state = make_state(shape, "blobby", 3)
    ws = state_workspace(tmp_path / "ws.zarr", state, chunks)
    first = check_against_oracle(ws, state)
    record = ws.stages["clearance"]
    files = {p: p.stat().st_mtime_ns for p in (tmp_path / "ws.zarr" / "clearance").rglob("*")}

    def forbidden(self, column):
        raise AssertionError(f"pass {self.number} ran again on column {column}")

    monkeypatch.setattr(stage.AxisPass, "__call__", forbidden)
    again = clearance(tmp_path / "ws.zarr", progress=False).clearance
    assert again.name == "clearance"
    np.testing.assert_array_equal(again[...], first)
    assert open_workspace(tmp_path / "ws.zarr").stages["clearance"] == record
    now = {p: p.stat().st_mtime_ns for p in (tmp_path / "ws.zarr" / "clearance").rglob("*")}
    assert now == files


# -- 6. independence of workers and chunking --------------------------------------------------
def test_result_is_independent_of_workers_and_chunking(tmp_path, state_workspace):
    state = make_state((8, 7, 6, 6, 5, 7), "blobby", 99)
    results = []
    for k, (chunks, workers) in enumerate(
        [
            ((3, 4, 6, 6, 5, 7), 1),
            ((3, 4, 6, 6, 5, 7), 2),
            ((8, 7, 2, 4, 5, 3), 2),
            ((8, 7, 6, 6, 5, 7), 1),
        ]
    ):
        ws = state_workspace(tmp_path / f"ws{k}.zarr", state, chunks)
        results.append(clearance(ws, progress=False, workers=workers).clearance[...])
    for other in results[1:]:
        np.testing.assert_array_equal(other.view(np.uint32), results[0].view(np.uint32))
    np.testing.assert_array_equal(results[0], scipy_clearance(state))

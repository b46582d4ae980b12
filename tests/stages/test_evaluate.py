"""Stage 1: the jitted state grid against the numpy reference; store, skipping, resume."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import state_grid

from sgpgrid import Grid, Mechanism, evaluate, open_workspace
from sgpgrid.errors import ConfigMismatchError
from sgpgrid.stages.evaluate import evaluate_box
from sgpgrid.stages.evaluate._kernels.evaluate import evaluate_block

HALF_PI = np.pi / 2


@settings(max_examples=25)
@given(
    counts=st.lists(st.integers(2, 4), min_size=6, max_size=6),
    centre=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(0.6, 1.4)),
    half=st.floats(0.2, 1.2),
    angle=st.floats(0.1, HALF_PI),
    perturb=st.floats(0, 0.3),
    seed=st.integers(0, 2**31),
)
def test_state_grid_equals_numpy_reference(counts, centre, half, angle, perturb, seed):
    """Random small 6-D grids of the paper's mechanism and of perturbed (6-6) geometries."""
    paper = Mechanism.paper()
    rng = np.random.default_rng(seed)
    mech = Mechanism(
        paper.base + perturb * rng.standard_normal((6, 3)),
        paper.platform + perturb * rng.standard_normal((6, 3)),
    )
    lo = [centre[0] - half, centre[1] - half, centre[2] - half / 2, -angle, -angle, -angle]
    hi = [centre[0] + half, centre[1] + half, centre[2] + half / 2, angle, angle, angle]
    grid = Grid(lo, hi, counts)
    fast, _, _ = evaluate_box(mech, grid)
    np.testing.assert_array_equal(fast, state_grid(mech, grid))


def test_octahedral_closed_form_gives_the_general_kernels_states(paper):
    grid = Grid(
        [-1.5, -1.5, 0, -HALF_PI, -HALF_PI, -HALF_PI],
        [1.5, 1.5, 2, HALF_PI, HALF_PI, HALF_PI],
        [11, 11, 9, 9, 9, 9],
    )
    nodes = [grid.nodes(a) for a in range(6)]
    octa = paper.octahedral
    outs = []
    for closed_form in (True, False):
        out = np.zeros(grid.shape, np.int8)
        evaluate_block(
            tuple(nodes),
            grid.spacing[2],
            paper.base,
            paper.platform,
            paper.leg_min,
            paper.leg_max,
            octa.vertex_leg,
            octa.vertex_legs,
            octa.scale if closed_form else 0.0,  # scale 0 selects the general 6 x 6 kernel
            out,
            np.zeros(2, np.int64),
        )
        outs.append(out)
    assert np.count_nonzero(outs[0]) > 1000
    np.testing.assert_array_equal(outs[0], outs[1])


@pytest.mark.parametrize(("n", "cells"), [(11, 38), (21, 311), (51, 4701), (101, 37651)])
def test_table1_unfiltered_counts(paper, n, cells):
    states, _, _ = evaluate_box(paper, Grid([-3, -3, 0], [3, 3, 2], n))
    assert np.count_nonzero(states == 1) == cells
    assert np.count_nonzero(states == -1) == 0


def eq17_grid(n):
    return Grid([-3, -3, 0, -HALF_PI, -HALF_PI, -HALF_PI], [3, 3, 2, HALF_PI, HALF_PI, HALF_PI], n)


def test_store_round_trip_and_attributes(paper, tmp_path):
    grid = eq17_grid(9)
    ws = evaluate(paper, grid, tmp_path / "ws.zarr", chunks=(4,) * 6, progress=False)
    again = open_workspace(tmp_path / "ws.zarr")
    assert again.grid == grid and again.mechanism == paper
    assert again.state.dtype == np.int8 and tuple(again.state.chunks) == (4,) * 6
    np.testing.assert_array_equal(again.state[...], evaluate_box(paper, grid)[0])
    meta = again.meta
    assert meta["version"] and len(meta["hash"]) == 64
    codecs = str(again.state.zarr.metadata.codecs)
    assert "lz4" in codecs and "crc32c" in codecs.lower()
    assert ws.stages["evaluate"]["positive"] == int(np.count_nonzero(again.state[...] == 1))


@pytest.mark.slow
def test_chunk_skipping_changes_nothing(paper, tmp_path):
    grid = eq17_grid(11)
    a = evaluate(paper, grid, tmp_path / "a.zarr", chunks=(3,) * 6, progress=False)
    b = evaluate(paper, grid, tmp_path / "b.zarr", chunks=(3,) * 6, skip=False, progress=False)
    assert a.stages["evaluate"]["chunks_skipped"] > 100  # the test must exercise skipping
    assert b.stages["evaluate"]["chunks_skipped"] == 0
    np.testing.assert_array_equal(a.state[...], b.state[...])
    # all-zero chunks are never written
    chunk_files = [p for p in (tmp_path / "a.zarr" / "state").rglob("*") if p.is_file()]
    assert len(chunk_files) - 1 < a.stages["evaluate"]["chunks"]


def test_another_config_is_refused(paper, tmp_path):
    evaluate(paper, eq17_grid(5), tmp_path / "ws.zarr", progress=False)
    with pytest.raises(ConfigMismatchError, match="its grid"):
        evaluate(paper, eq17_grid(7), tmp_path / "ws.zarr", progress=False)
    other = Mechanism(paper.base, paper.platform, 0.9, 2.0)
    with pytest.raises(ConfigMismatchError, match="mechanism differ"):
        evaluate(other, eq17_grid(5), tmp_path / "ws.zarr", progress=False)


_CHILD = """
import sys
import numpy as np
from sgpgrid import Grid, Mechanism, evaluate
h = np.pi / 2
grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 21)
evaluate(Mechanism.paper(), grid, sys.argv[1], chunks=(11, 11, 11, 3, 3, 3), workers=1,
         progress=False)
"""


def _done_chunks(store: Path) -> int:
    try:
        return int(np.count_nonzero(open_workspace(store).array("checkpoint/evaluate")[...]))
    except Exception:  # not created yet, or being created
        return 0


@pytest.mark.slow
def test_sigkill_mid_run_resumes_bit_identical(paper, tmp_path):
    store = tmp_path / "killed.zarr"
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(store)], env={**os.environ, "NUMBA_NUM_THREADS": "1"}
    )
    total = 2**3 * 7**3
    deadline = time.monotonic() + 120
    while _done_chunks(store) < 40 and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    child.send_signal(signal.SIGKILL)
    child.wait()
    done = _done_chunks(store)
    assert 0 < done < total, f"the kill must land mid-run ({done} of {total} chunks done)"
    resumed = evaluate(paper, eq17_grid(21), store, chunks=(11, 11, 11, 3, 3, 3), progress=False)
    fresh = evaluate(
        paper, eq17_grid(21), tmp_path / "fresh.zarr", chunks=(11, 11, 11, 3, 3, 3), progress=False
    )
    np.testing.assert_array_equal(resumed.state[...], fresh.state[...])
    assert resumed.stages["evaluate"] == {
        **fresh.stages["evaluate"],
        "seconds_last_run": resumed.stages["evaluate"]["seconds_last_run"],
    }


def test_ctrl_c_keeps_every_finished_chunk(paper, tmp_path, monkeypatch):
    from sgpgrid.stages.evaluate.stage import EvaluateChunk

    original = EvaluateChunk.__call__
    calls = [0]

    def interrupted(self, index):
        if calls[0] == 5:
            raise KeyboardInterrupt
        calls[0] += 1
        return original(self, index)

    monkeypatch.setattr(EvaluateChunk, "__call__", interrupted)
    store = tmp_path / "ws.zarr"
    with pytest.raises(KeyboardInterrupt):
        evaluate(paper, eq17_grid(9), store, chunks=(3,) * 6, workers=1, progress=False)
    assert _done_chunks(store) == 5  # flushed on the way out, not only every second
    monkeypatch.undo()
    resumed = evaluate(paper, eq17_grid(9), store, chunks=(3,) * 6, progress=False)
    np.testing.assert_array_equal(resumed.state[...], evaluate_box(paper, eq17_grid(9))[0])


def test_chunks_too_large_for_int32_labels_are_refused(paper, tmp_path):
    from sgpgrid.errors import StoreError

    grid = Grid([-3, -3, 0, -1, -1, -1], [3, 3, 2, 1, 1, 1], 40)
    with pytest.raises(StoreError, match="at most 2"):
        evaluate(paper, grid, tmp_path / "big.zarr", chunks=(40,) * 6, progress=False)
    assert not (tmp_path / "big.zarr").exists()

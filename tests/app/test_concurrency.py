"""One writer per store, with real processes started at the same instant.

Before the writer lock, two ``sgpgrid evaluate`` of different grids on one output corrupted
the store in 4 of 6 trials and exited 0; ``sgpgrid label`` racing a run's label pass left a
"complete" labelling with every label 0.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import table2_config

from sgpgrid.errors import StoreLockedError
from sgpgrid.stages.evaluate import evaluate_box
from sgpgrid.stages.verify import verify
from sgpgrid.store import writer_lock
from sgpgrid.workspace import open_workspace

# Each child imports sgpgrid first, then sleeps until the common start time, so that both
# reach the store at the same instant (import time would otherwise decide the race).
_AT_ONCE = """
import sys, time
from sgpgrid.app.cli import main
time.sleep(max(0.0, float(sys.argv[1]) - time.time()))
sys.exit(main(sys.argv[2:]))
"""


def _config(directory: Path, name: str, n: int, output: Path) -> Path:
    data = table2_config(n, name=name, output=str(output), chunks=[4] * 6)
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _at_once(*commands) -> list[subprocess.CompletedProcess]:
    start = time.time() + 4.0  # after both children have imported sgpgrid
    children = [
        subprocess.Popen(
            [sys.executable, "-c", _AT_ONCE, str(start), *c],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for c in commands
    ]
    results = []
    for child in children:
        out, err = child.communicate(timeout=300)
        results.append(subprocess.CompletedProcess(child.args, child.returncode, out, err))
    return results


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(3))
def test_two_evaluations_of_one_output_never_corrupt_it(tmp_path, trial):
    output = tmp_path / "out"
    small = _config(tmp_path, "small", 9, output)
    large = _config(tmp_path, "large", 11, output)
    results = _at_once(["evaluate", str(small), "--quiet"], ["evaluate", str(large), "--quiet"])
    codes = sorted(r.returncode for r in results)
    assert codes == [0, 2], [(r.returncode, r.stderr[-300:]) for r in results]
    loser = next(r for r in results if r.returncode == 2)
    assert "is being written by" in loser.stderr or "another configuration" in loser.stderr
    assert "Traceback" not in loser.stderr
    winner = results.index(next(r for r in results if r.returncode == 0))
    ws = open_workspace(output / "workspace.zarr")
    n = (9, 11)[winner]
    assert ws.grid.shape == (n,) * 6
    expected = evaluate_box(ws.mechanism, ws.grid)[0]
    np.testing.assert_array_equal(ws.state[...], expected)
    assert verify(ws, progress=False).intact


@pytest.mark.slow
def test_label_racing_a_run_leaves_a_correct_labelling(tmp_path):
    output = tmp_path / "out"
    config = _config(tmp_path, "race", 11, output)
    reference_config = _config(tmp_path, "reference", 11, tmp_path / "reference")
    assert (
        subprocess.run(
            [sys.executable, "-m", "sgpgrid", "run", str(reference_config), "--quiet"],
            capture_output=True,
        ).returncode
        == 0
    )
    assert (
        subprocess.run(
            [sys.executable, "-m", "sgpgrid", "evaluate", str(config), "--quiet"],
            capture_output=True,
        ).returncode
        == 0
    )
    results = _at_once(["run", str(config), "--quiet"], ["label", str(config), "--quiet"])
    for r in results:
        assert r.returncode in (0, 2), r.stderr[-500:]
        assert "Traceback" not in r.stderr
        if r.returncode == 2:
            assert "is being written by" in r.stderr
    # whatever the order, a run afterwards completes and the labelling is the reference's
    assert (
        subprocess.run(
            [sys.executable, "-m", "sgpgrid", "run", str(config), "--quiet"], capture_output=True
        ).returncode
        == 0
    )
    got, want = (
        open_workspace(output / "workspace.zarr"),
        open_workspace(tmp_path / "reference" / "workspace.zarr"),
    )
    np.testing.assert_array_equal(got.labels[...], want.labels[...])
    assert len(got.components) == len(want.components) > 0
    assert verify(got, progress=False).intact


_HOLD = """
import sys, time
from sgpgrid.store import writer_lock
with writer_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(float(sys.argv[2]))
"""


def _holder(store: Path, seconds: float) -> subprocess.Popen:
    child = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(store), str(seconds)], stdout=subprocess.PIPE, text=True
    )
    assert child.stdout.readline().strip() == "held"
    return child


def test_a_second_writer_is_told_who_holds_the_store(tmp_path):
    store = tmp_path / "w.zarr"
    child = _holder(store, 60)
    try:
        with pytest.raises(StoreLockedError) as error, writer_lock(store):
            pass
        message = str(error.value)
        assert f"process {child.pid}" in message and "on host" in message and "since" in message
    finally:
        child.kill()
        child.wait()


def test_waiting_writer_gets_the_lock_when_the_holder_finishes(tmp_path):
    store = tmp_path / "w.zarr"
    child = _holder(store, 1.0)
    assert _try_lock(store) == "locked"  # not at once: the holder has it for a second
    with writer_lock(store, wait=30):
        assert child.wait(timeout=30) == 0  # ours only once the holder let go and ended


def test_a_killed_writers_lock_is_taken_over(tmp_path):
    store = tmp_path / "w.zarr"
    child = _holder(store, 60)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    with writer_lock(store):  # at once: the kernel dropped the dead process's lock
        pass


def test_another_thread_is_refused_but_the_same_thread_reenters(tmp_path):
    import threading

    store = tmp_path / "w.zarr"
    seen = []
    with writer_lock(store), writer_lock(store):  # re-entrant in one thread
        thread = threading.Thread(target=lambda: seen.append(_try_lock(store)))
        thread.start()
        thread.join()
    assert seen == ["locked"]
    assert _try_lock(store) == "free"


def _try_lock(store) -> str:
    try:
        with writer_lock(store):
            return "free"
    except StoreLockedError:
        return "locked"

"""One writer per store: real CLI processes racing for one output, released at one instant.

Before the writer lock, two ``sgpgrid evaluate`` of different grids on one output corrupted
the store in 4 of 6 trials and exited 0; ``sgpgrid label`` racing a run's label pass left a
"complete" labelling with every label 0. The lock itself is tested in tests/store/test_lock.py.
"""

import os
import select
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import table2_config

from sgpgrid.stages.evaluate import evaluate_box
from sgpgrid.stages.verify import verify
from sgpgrid.workspace import open_workspace

SIGNAL_TIMEOUT = 300.0  # seconds for every child to import sgpgrid; only a hung child nears it

# Each child imports sgpgrid, writes one byte to the "ready" pipe, then blocks reading the
# "go" pipe. The parent closes its end of "go" once every child is ready: each read returns
# at that instant, so import time cannot decide the race.
_AT_ONCE = """
import os, sys
from sgpgrid.app.cli import main
ready, go = int(sys.argv[1]), int(sys.argv[2])
os.write(ready, b"r")
os.close(ready)
os.read(go, 1)
os.close(go)
sys.exit(main(sys.argv[3:]))
"""


def _config(directory: Path, name: str, n: int, output: Path) -> Path:
    data = table2_config(n, name=name, output=str(output), chunks=[4] * 6)
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _at_once(*commands) -> list[subprocess.CompletedProcess]:
    ready_read, ready_write = os.pipe()
    go_read, go_write = os.pipe()
    children = [
        subprocess.Popen(
            [sys.executable, "-c", _AT_ONCE, str(ready_write), str(go_read), *c],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            pass_fds=(ready_write, go_read),
        )
        for c in commands
    ]
    os.close(ready_write)
    os.close(go_read)
    try:
        _wait_until_ready(ready_read, children)
    finally:
        os.close(go_write)  # go: every child's read returns now
        os.close(ready_read)
    results = []
    for child in children:
        out, err = child.communicate(timeout=SIGNAL_TIMEOUT)
        results.append(subprocess.CompletedProcess(child.args, child.returncode, out, err))
    return results


def _wait_until_ready(ready_read: int, children: list[subprocess.Popen]) -> None:
    """Block until every child has written its byte; fail if one dies or hangs instead."""
    seen = 0
    while seen < len(children):
        readable, _, _ = select.select([ready_read], [], [], SIGNAL_TIMEOUT)
        got = os.read(ready_read, len(children)) if readable else b""
        if not got:  # a timeout, or every child closed the pipe without signalling
            for child in children:
                child.kill()
            errors = [child.communicate()[1][-500:] for child in children]
            pytest.fail(f"{seen} of {len(children)} children got ready: {errors}")
        seen += len(got)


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

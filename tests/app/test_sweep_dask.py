"""Design sweeps on a Dask cluster: the threads' dataset, and a worker killed mid-sweep."""

import os
import signal
import threading
import time

import numpy as np
import pytest
import yaml
from helpers import table2_config

from sgpgrid.app.sweep import records
from sgpgrid.app.sweep.run import run_sweep
from sgpgrid.app.sweep.spec import load_sweep

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
        env={"NUMBA_NUM_THREADS": "1"},
    )  # fmt: skip
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def _spec(tmp_path, count):
    base = table2_config(6)
    base["mechanism"] = {"preset": "paper33", "leg_limits": [0.917823, 2.134458]}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    values = [1.9 + 0.02 * k for k in range(count)]
    data = {"name": "d", "base": "base.yaml", "parameters": {"mechanism.leg_limits[1]": values},
            "output": str(tmp_path / "out"), "margin_samples": 4000}  # fmt: skip
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(data, sort_keys=False))
    return load_sweep(tmp_path / "sweep.yaml")


def _same(a, b):
    assert (a.status == b.status).all()
    for name, values in a.measures.items():
        if name != "seconds":
            np.testing.assert_array_equal(values, b.measures[name], err_msg=name)


@pytest.mark.slow
def test_a_killed_worker_loses_nothing_finished(client, tmp_path):
    """One worker is killed once designs are logged: Dask reruns its designs elsewhere, and
    the sweep ends with the threads' dataset."""
    spec = _spec(tmp_path, 40)
    log = tmp_path / "out" / records.LOG
    pids = client.run(os.getpid)
    victim = next(iter(pids.values()))
    killed = threading.Event()

    def kill_when_logged():
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if log.exists() and log.read_bytes().count(b"\n") >= 4:
                os.kill(victim, signal.SIGKILL)
                killed.set()
                return
            time.sleep(0.01)

    watcher = threading.Thread(target=kill_when_logged, daemon=True)
    watcher.start()
    run = run_sweep(spec, client=client, progress=False, figures=False)
    watcher.join()
    assert killed.is_set() and run.computed == 40
    local = run_sweep(spec.__class__(**{**spec.__dict__, "output": None}), workers=2,
                      progress=False)  # fmt: skip
    _same(run.dataset, local.dataset)
    assert len(records.read_log(tmp_path / "out")) == 40

"""The same chunk tasks on a Dask cluster (worker processes): results identical to threads."""

import numpy as np
import pytest

from sgpgrid import Grid, evaluate, label

# the 21^6 grid (or a Dask cluster): pointless without the JIT, so not in `make coverage`
pytestmark = pytest.mark.slow

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


def test_evaluate_and_label_on_dask_match_local_threads(paper, tmp_path, client):
    h = np.pi / 4
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 9)
    local = evaluate(paper, grid, tmp_path / "local.zarr", chunks=(5,) * 6, progress=False)
    remote = evaluate(
        paper, grid, tmp_path / "dask.zarr", chunks=(5,) * 6, progress=False, client=client
    )
    np.testing.assert_array_equal(remote.state[...], local.state[...])
    assert remote.stages["evaluate"]["positive"] == local.stages["evaluate"]["positive"]
    label(local, progress=False)
    label(remote, progress=False, client=client)
    np.testing.assert_array_equal(remote.labels[...], local.labels[...])
    np.testing.assert_array_equal(remote.components.cells, local.components.cells)


def test_clearance_on_dask_matches_local_threads(paper, tmp_path, client):
    from sgpgrid.stages.clearance import clearance

    h = np.pi / 4
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 9)
    stores = []
    for name, on in (("local", None), ("dask", client)):
        ws = evaluate(paper, grid, tmp_path / f"{name}.zarr", chunks=(4,) * 6, progress=False)
        clearance(ws, progress=False, client=on)
        stores.append(ws)
    np.testing.assert_array_equal(stores[1].clearance[...], stores[0].clearance[...])


def test_a_worker_killed_mid_evaluation_still_gives_the_local_store(paper, tmp_path, monkeypatch):
    """A real worker process is SIGKILLed after the third finished chunk; the scheduler
    re-runs its chunks elsewhere (the nanny restarts it) and the store is identical."""
    import os
    import signal

    from sgpgrid.store import checkpoint

    h = np.pi / 4
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 10)
    local = evaluate(paper, grid, tmp_path / "local.zarr", chunks=(4,) * 6, progress=False)
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    killed = []
    original = checkpoint.Checkpoint.mark

    def mark_then_kill(self, index, figures=None):
        original(self, index, figures)
        if self.stage == "evaluate" and not killed and self.done.sum() == 3:
            worker = next(iter(client.scheduler_info()["workers"]))
            pid = client.run(os.getpid, workers=[worker])[worker]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    monkeypatch.setattr(checkpoint.Checkpoint, "mark", mark_then_kill)
    with distributed.Client(cluster) as client:
        remote = evaluate(
            paper, grid, tmp_path / "dask.zarr", chunks=(4,) * 6, progress=False, client=client
        )
    cluster.close()
    assert killed, "no worker was killed"
    np.testing.assert_array_equal(remote.state[...], local.state[...])
    assert remote.stages["evaluate"]["positive"] == local.stages["evaluate"]["positive"]

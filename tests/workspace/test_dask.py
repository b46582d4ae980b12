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

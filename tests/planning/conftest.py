"""The planning fixtures: the paper's 21^6 path-planning grid (Eq. 17), built once."""

import numpy as np
import pytest

import sgpgrid
from sgpgrid import paper
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.pipeline import build_workspace


@pytest.fixture(scope="session")
def eq17(tmp_path_factory):
    """The 21^6 Eq. 17 workspace: evaluated, labelled, with clearance."""
    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    grid = sgpgrid.Grid(lower, upper, paper.PATH_N)
    path = tmp_path_factory.mktemp("eq17") / "workspace.zarr"
    ws = build_workspace(sgpgrid.Mechanism.paper(), grid, path, progress=False)
    clearance(ws, progress=False)
    return ws


@pytest.fixture(scope="session")
def component_poses(eq17):
    """Valid poses at cell centres of each aspect's largest component: {aspect: (id, poses)}."""
    from sgpgrid.planning import Validity

    rng = np.random.default_rng(7)
    found = {}
    for aspect in (1, -1):
        component = eq17.largest_component(aspect)
        validity = Validity(eq17, component, progress=False)
        poses = validity.cell_poses(rng.integers(0, len(validity.component), 200))
        found[aspect] = (component, poses[validity.is_valid_batch(poses)])
    return found

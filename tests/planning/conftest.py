"""The planning fixtures: the paper's 21^6 path-planning grid (Eq. 17), built once."""

import numpy as np
import pytest

import sgpgrid
from sgpgrid import paper
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.pipeline import build_workspace


def store_with_state(path, state: np.ndarray, chunks, mechanism=None, grid=None):
    """A workspace whose state is ``state`` (as if evaluated), ready for labelling: as the
    evaluation does, only the chunks that hold a cell are written, and the occupancy record
    counts each chunk's cells."""
    from sgpgrid.store.blocks import write_block
    from sgpgrid.store.occupancy import COUNT_FIELDS

    mechanism = mechanism or sgpgrid.Mechanism.paper()
    ws = sgpgrid.Workspace.create(path, mechanism, grid, chunks)
    array = ws.grid_array("state", np.int8)
    checkpoint = ws.checkpoint("evaluate", COUNT_FIELDS)
    for index in ws.all_chunks():
        block = state[ws.chunk_slices(index)]
        if np.any(block):
            write_block(array, index, block)
        checkpoint.mark(index, [int((block == 1).sum()), int((block == -1).sum()), 0, 0])
    checkpoint.flush()
    ws.set_stage("evaluate", complete=True)
    return ws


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


def assert_certified(plan, mechanism):
    """Every step of ``plan.path`` is a certified motion of the plan's aspect, checked here
    independently by :func:`sgpgrid.model.certify.certify_motions` (with the plan's
    ``min_margin``), and the plan's margin figures are what those certificates and the
    pointwise margin say."""
    from sgpgrid.model.certify import CERTIFIED, certify_motions, margin

    assert plan.certified
    path = plan.path
    results = certify_motions(mechanism, path[:-1], path[1:], min_margin=plan.min_margin)
    assert np.all(results.outcome == CERTIFIED), results.reason[results.outcome != CERTIFIED]
    assert np.all(results.sign == plan.aspect)
    assert plan.margin == results.margin.min()  # the smallest of the steps' proven bounds
    assert plan.min_margin <= plan.margin <= plan.margins.min()
    np.testing.assert_array_equal(plan.margins, margin(mechanism, path))

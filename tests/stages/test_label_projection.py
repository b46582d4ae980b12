"""The projection onto position space recorded while the labels are written
(:mod:`sgpgrid.stages.label.projection`): equal to the projection of the stored state and
labels, also after a relabel pass that was killed and resumed, and read by the app."""

from __future__ import annotations

import numpy as np
import pytest
import zarr

from sgpgrid import Grid, Mechanism, evaluate, label
from sgpgrid.errors import GridError
from sgpgrid.stages.label import passes, relabel
from sgpgrid.stages.label.stage import label_group


def _workspace(tmp_path, name="w.zarr"):
    h = np.pi / 5
    grid = Grid([-2, -2, 0.2, -h, -h, -h], [2, 2, 1.8, h, h, h], (7, 6, 7, 5, 4, 5))
    return evaluate(
        Mechanism.paper(), grid, tmp_path / name, chunks=(3, 4, 3, 3, 2, 4), progress=False
    )


def _reference(workspace) -> np.ndarray:
    """The four masks computed here from the whole state and labels (docs/model.md
    section 7: a position belongs to a set if any orientation above it does)."""
    state, labels = workspace.state[...], workspace.labels[...]
    orientations = (3, 4, 5)
    return np.stack(
        [
            (state == 1).any(axis=orientations),
            (state == -1).any(axis=orientations),
            (labels == workspace.largest_component(1)).any(axis=orientations)
            & (workspace.largest_component(1) > 0),
            (labels == workspace.largest_component(-1)).any(axis=orientations)
            & (workspace.largest_component(-1) > 0),
        ]
    )


def test_recorded_projection_equals_the_chunks(tmp_path):
    ws = _workspace(tmp_path)
    label(ws, progress=False)
    recorded = ws.array("projection")[...].astype(bool)
    assert ws.stages["label"]["projection"]
    assert recorded[0].any() and recorded[1].any()
    np.testing.assert_array_equal(recorded, _reference(ws))
    state = ws.state[...]
    labels = ws.labels[...]
    np.testing.assert_array_equal(recorded[0], (state == 1).any(axis=(3, 4, 5)))
    np.testing.assert_array_equal(recorded[1], (state == -1).any(axis=(3, 4, 5)))
    largest = labels == ws.largest_component(1)
    np.testing.assert_array_equal(recorded[2], largest.any(axis=(3, 4, 5)))


def test_a_resumed_relabel_pass_records_the_same_projection(tmp_path, monkeypatch):
    expected = _workspace(tmp_path, "a.zarr")
    label(expected, progress=False)
    ws = _workspace(tmp_path, "b.zarr")
    original = relabel.RelabelTask.__call__
    calls = [0]

    def killed_after_five(self, index):
        if calls[0] == 5:
            raise KeyboardInterrupt("simulated kill")
        calls[0] += 1
        return original(self, index)

    monkeypatch.setattr(relabel.RelabelTask, "__call__", killed_after_five)
    with pytest.raises(KeyboardInterrupt):
        label(ws, progress=False)
    monkeypatch.undo()
    assert not (tmp_path / "b.zarr" / "projection").exists()  # nothing that looks finished
    label(ws, progress=False)
    got, want = ws.array("projection")[...], expected.array("projection")[...]
    np.testing.assert_array_equal(got, want)
    assert not (tmp_path / "b.zarr" / passes.WORK).exists()


def test_a_projection_needs_position_axes():
    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    group.create_array("state", shape=(4, 4), chunks=(2, 2), dtype="int8")[...] = 1
    with pytest.raises(GridError, match="position space"):
        label_group(group, progress=False, project=True)


def test_the_app_reads_the_recorded_projection(tmp_path):
    """The volume report's saved projection and the labeller's recorded one are one array:
    the figures of a store labelled but never reported read it (they failed on a group)."""
    from sgpgrid.app.reports import load_projection
    from sgpgrid.store import Execution

    ws = _workspace(tmp_path)
    label(ws, progress=False)
    masks = load_projection(ws, Execution(progress=False))
    np.testing.assert_array_equal(masks.positive, ws.array("projection")[0].astype(bool))
    np.testing.assert_array_equal(masks.largest_negative, _reference(ws)[3])

"""The stage registry: a stage declared once, in its own module, is run, verified and repaired.

A toy stage ``parity`` (an int8 grid array, 1 where the state is nonzero; it needs the
evaluation) is defined and registered here and nowhere else. The pipeline runs it, verify
finds a lost chunk of it, a wrong chunk and a missing array, repair resets it (and the next
run recomputes it), and resetting the evaluation resets it too. The fixture unregisters it,
so the other tests see the real stages only.
"""

import shutil
from pathlib import Path

import numpy as np
import pytest

from sgpgrid.errors import InputError, SgpgridError, StageMissingError
from sgpgrid.model import Mechanism
from sgpgrid.stages import registry
from sgpgrid.stages.evaluate import evaluate_box
from sgpgrid.stages.pipeline import build_workspace, run_stage, stage_status
from sgpgrid.stages.registry import StageSpec
from sgpgrid.stages.verify import repair, reset_stage, verify
from sgpgrid.store.blocks import read_block, write_block
from sgpgrid.store.occupancy import chunk_counts, occupied
from sgpgrid.workspace import Grid, Workspace, open_workspace

GRID = Grid([-3, -3, 0], [3, 3, 2], 11)  # paper Table 1, n = 11: 38 cells of aspect +1
CHUNKS = (4, 4, 4)  # 3 x 3 x 3 chunks
STATE = evaluate_box(Mechanism.paper(), GRID)[0]  # the reference, evaluated in memory


def run_parity(workspace, *, workers=None, progress=True, client=None) -> None:
    """The toy stage: ``parity`` = 1 where the state is nonzero, chunk by chunk."""
    registry.require_complete(workspace, "evaluate", "parity")
    with workspace.writing(client=client):
        if workspace.stage_complete("parity"):
            return
        counts = chunk_counts(workspace)
        array = workspace.grid_array("parity", np.int8)
        state = workspace.state.zarr
        cells = 0
        for index in map(tuple, np.argwhere(occupied(counts)).tolist()):
            block = (read_block(state, index, expected=True) != 0).astype(np.int8)
            write_block(array, index, block)
            cells += int(block.sum())
        workspace.set_stage("parity", complete=True, cells=cells)


def check_parity(index, blocks, counts):
    """The toy's own chunk check: values 0 and 1 only."""
    if np.any((blocks["parity"] != 0) & (blocks["parity"] != 1)):
        return [("parity", "values other than 0 and 1")]
    return []


PARITY = StageSpec(
    name="parity",
    run=run_parity,
    description="1 where the state is nonzero (a test's toy stage)",
    depends=("evaluate",),
    arrays=("parity",),
    grid_arrays=("parity",),
    check_chunk=check_parity,
)


@pytest.fixture(autouse=True)
def parity_stage():
    registry.register(PARITY)
    yield PARITY
    registry.unregister("parity")


@pytest.fixture
def store(tmp_path) -> Path:
    """A store built by the pipeline with the toy stage (and its dependency) only."""
    return _build(tmp_path / "ws.zarr")


def _build(path: Path) -> Path:
    """Run the toy stage (and so the evaluation) into the store at ``path``."""
    build_workspace(
        Mechanism.paper(), GRID, path, stages=("parity",), chunks=CHUNKS, progress=False
    )
    return path


def _parity_chunks(store: Path) -> list[Path]:
    return sorted(p for p in (store / "parity" / "c").rglob("*") if p.is_file())


def _index_of(store: Path, chunk_file: Path) -> tuple[int, ...]:
    return tuple(int(p) for p in chunk_file.relative_to(store / "parity" / "c").parts)


def _assert_parity_is_right(store: Path) -> None:
    ws = open_workspace(store)
    assert ws.stage_complete("parity")
    np.testing.assert_array_equal(ws.array("parity")[...], (STATE != 0).astype(np.int8))
    assert ws.stages["parity"]["cells"] == 38


def test_the_toy_stage_is_ordered_after_its_dependency():
    names = registry.names()
    assert "parity" in names and names.index("evaluate") < names.index("parity")
    assert [s.name for s in registry.specs(["parity"])] == ["evaluate", "parity"]
    assert "parity" in registry.dependents("evaluate")
    assert registry.get("parity") is PARITY


def test_build_workspace_runs_the_toy_stage_and_its_dependency(store):
    ws = open_workspace(store)
    assert sorted(ws.stages) == ["evaluate", "parity"]  # label was not asked for
    np.testing.assert_array_equal(ws.state[...], STATE)
    _assert_parity_is_right(store)
    assert len(_parity_chunks(store)) == int(occupied(chunk_counts(ws)).sum()) > 1
    status = {s.name: s for s in stage_status(ws)}
    assert status["parity"].status == "complete" and status["parity"].ready
    assert status["parity"].description == PARITY.description
    assert status["label"].status == "absent" and status["label"].ready
    assert verify(ws, progress=False).intact


def test_a_deleted_chunk_of_the_toy_array_is_found_and_recomputed(store):
    victim = _parity_chunks(store)[1]
    index = _index_of(store, victim)
    victim.unlink()
    for checksums in (False, True):
        found = verify(open_workspace(store), checksums=checksums, progress=False)
        assert [(d.array, d.chunk, d.problem, d.stage) for d in found.damage] == [
            ("parity", index, "chunk file missing", "parity")
        ]
    lines = repair(open_workspace(store), found.damage)
    assert lines == ["parity: reset, to be recomputed"]
    ws = open_workspace(store)
    assert not ws.stage_complete("parity") and ws.stage_complete("evaluate")
    assert not (store / "parity").exists()
    _build(store)
    _assert_parity_is_right(store)
    assert verify(open_workspace(store), progress=False).intact


def test_a_missing_toy_array_is_found_and_recomputed(store):
    shutil.rmtree(store / "parity")
    found = verify(open_workspace(store), progress=False)
    assert [(d.array, d.chunk, d.problem, d.stage) for d in found.damage] == [
        ("parity", None, "missing", "parity")
    ]
    assert repair(store, found.damage) == ["parity: reset, to be recomputed"]
    run_stage(store, "parity", progress=False)
    _assert_parity_is_right(store)


def test_wrong_content_of_the_toy_array_is_found_by_both_checks(store):
    ws = open_workspace(store)
    parity = ws.array("parity")
    index = _index_of(store, _parity_chunks(store)[0])
    block = parity.read_chunk(index)
    cell = tuple(np.argwhere(block)[0])
    zeroed, doubled = block.copy(), block * 2
    zeroed[cell] = 0
    for wrong, problem in ((zeroed, "nonzero cells differ from the state's"),
                           (doubled, "values other than 0 and 1")):  # fmt: skip
        write_block(parity.zarr, index, wrong)  # a valid chunk, checksum and all
        found = verify(open_workspace(store), progress=False)
        assert [(d.array, d.chunk, d.problem) for d in found.damage] == [("parity", index, problem)]
        assert verify(open_workspace(store), checksums=False, progress=False).intact
    repair(store, found.damage)
    run_stage(store, "parity", progress=False)
    _assert_parity_is_right(store)


def test_resetting_the_evaluation_resets_the_toy_stage(store):
    shutil.rmtree(store / "checkpoint" / "evaluate_data")  # the evaluation's record is lost
    found = verify(open_workspace(store), progress=False)
    assert {d.stage for d in found.damage} == {"evaluate"}
    lines = repair(open_workspace(store), found.damage)
    assert "evaluate: reset, to be recomputed" in lines
    assert "parity: reset, to be recomputed" in lines
    ws = open_workspace(store)
    assert ws.stages == {}
    assert not (store / "parity").exists() and not (store / "state").exists()
    _build(store)
    _assert_parity_is_right(store)
    assert verify(open_workspace(store), progress=False).intact
    reset = reset_stage(store, "evaluate")  # every stage depending on it, and only those
    assert reset[0] == "evaluate" and sorted(reset[1:]) == ["clearance", "label", "parity"]
    assert open_workspace(store).stages == {}


def test_the_toy_stage_needs_its_dependency(tmp_path):
    ws = Workspace.create(tmp_path / "empty.zarr", Mechanism.paper(), GRID, CHUNKS)
    with pytest.raises(StageMissingError, match=r"stage 'evaluate' is not complete.*parity"):
        run_stage(ws, "parity", progress=False)
    assert [(s.name, s.status, s.ready) for s in stage_status(ws) if s.name == "parity"] == [
        ("parity", "absent", False)
    ]


def test_unknown_stages_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(InputError, match="unknown stage 'nothing'"):
        build_workspace(Mechanism.paper(), GRID, tmp_path / "ws.zarr", stages=("nothing",))
    assert not (tmp_path / "ws.zarr").exists()
    with pytest.raises(InputError, match="unknown stage"):
        run_stage(tmp_path, "nothing")


def _toy(name, depends=()):
    return StageSpec(name=name, run=run_parity, description="a toy", depends=depends)


def test_bad_declarations_are_refused():
    with pytest.raises(InputError, match="identifier"):
        _toy("not a name")
    with pytest.raises(InputError, match="depends on itself"):
        _toy("loop", ("loop",))
    with pytest.raises(InputError, match="grid arrays"):
        StageSpec("g", run_parity, "a toy", arrays=("a",), grid_arrays=("b",))
    with pytest.raises(InputError, match="already registered"):
        registry.register(_toy("evaluate"))  # another module's name
    assert registry.get("evaluate").run.__module__ == "sgpgrid.stages.evaluate.stage"


@pytest.mark.parametrize(
    ("declared", "message"),
    [
        ([("toy_a", ("toy_b",)), ("toy_b", ("toy_a",))], "cycle: toy_a -> toy_b -> toy_a"),
        ([("toy_a", ("toy_missing",))], "unknown stage 'toy_missing' \\(a dependency of 'toy_a'"),
    ],
)
def test_cycles_and_unknown_dependencies_are_refused(declared, message):
    try:
        for name, depends in declared:
            registry.register(_toy(name, depends))
        with pytest.raises(SgpgridError, match=message):
            registry.specs()
    finally:
        for name, _ in declared:
            registry.unregister(name)
    assert "toy_a" not in registry.names()

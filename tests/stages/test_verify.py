"""Store integrity: damage on disk is found, reported and recomputed, never served as data.

Each case damages real chunk files of a real store (deleted, truncated, bytes flipped) or
its records, then checks ``sgpgrid verify`` (exit 1, the array and chunk named), the read
path (a StoreDamagedError naming the chunk, not zeros and not a codec traceback) and
``sgpgrid run`` (recomputes, ending bit-identical to an undamaged store).
"""

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import table2_config

from sgpgrid.app.cli import main
from sgpgrid.errors import StoreDamagedError
from sgpgrid.stages.label import label
from sgpgrid.stages.verify import verify
from sgpgrid.workspace import open_workspace

CHUNKS = [4, 4, 3, 4, 4, 4]  # 9^6 grid: 3 x 3 x 3 x 3 x 3 x 3 chunks, uneven edges


def _config(directory: Path) -> Path:
    data = table2_config(9, name="damage", output=str(directory / "out"), chunks=CHUNKS)
    data["stages"] = ["evaluate", "label", "clearance", "volume"]
    path = directory / "damage.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    """A finished store (evaluate, label, clearance, volume), never modified."""
    directory = tmp_path_factory.mktemp("pristine")
    config = _config(directory)
    assert main(["run", str(config), "--quiet"]) == 0
    return directory


@pytest.fixture
def damaged(pristine, tmp_path):
    """A copy of the finished store, with its config, to damage."""
    shutil.copytree(pristine / "out", tmp_path / "out")
    return _config(tmp_path), tmp_path / "out" / "workspace.zarr"


def _chunk_files(store: Path, array: str) -> list[Path]:
    return sorted(p for p in (store / array / "c").rglob("*") if p.is_file())


def _contents(store: Path) -> dict:
    ws = open_workspace(store)
    out = {name: getattr(ws, name)[...] for name in ("state", "labels", "clearance")}
    table = ws.components
    out |= {f"table_{f}": getattr(table, f) for f in ("aspect", "cells", "representative")}
    stages = {k: {f: v for f, v in r.items() if "seconds" not in f} for k, r in ws.stages.items()}
    return out | {"stages": stages}


def _assert_identical(store: Path, reference: Path) -> None:
    got, want = _contents(store), _contents(reference)
    assert got["stages"] == want["stages"]
    for key in want:
        if key != "stages":
            np.testing.assert_array_equal(got[key], want[key], err_msg=key)


def _verify_exit(store: Path, capsys) -> tuple[int, str]:
    code = main(["verify", str(store), "--quiet"])
    return code, capsys.readouterr().out


def test_an_intact_store_verifies(pristine, capsys):
    code, out = _verify_exit(pristine / "out" / "workspace.zarr", capsys)
    assert code == 0 and "intact" in out


def test_a_deleted_chunk_is_reported_and_recomputed(pristine, damaged, capsys):
    config, store = damaged
    victim = _chunk_files(store, "state")[3]
    victim.unlink()
    index = tuple(int(p) for p in victim.relative_to(store / "state" / "c").parts)
    code, out = _verify_exit(store, capsys)
    assert code == 1 and f"state chunk {index}: chunk file missing" in out
    assert main(["info", str(store)]) == 0
    assert "DAMAGED" in capsys.readouterr().out  # info runs the cheap checks too
    with pytest.raises(StoreDamagedError, match=rf"'state', chunk \({index[0]}, "):
        label(open_workspace(store), overwrite=True, progress=False)
    assert main(["run", str(config), "--quiet"]) == 0
    capsys.readouterr()
    assert _verify_exit(store, capsys)[0] == 0
    _assert_identical(store, pristine / "out" / "workspace.zarr")


def test_a_truncated_chunk_is_an_error_naming_it(pristine, damaged, capsys):
    config, store = damaged
    victim = _chunk_files(store, "labels")[0]
    victim.write_bytes(victim.read_bytes()[:10])
    code, out = _verify_exit(store, capsys)
    assert code == 1 and "labels chunk" in out and "cannot be decoded" in out
    # a read of the labels: one error naming the array, the chunk and the repair command
    with pytest.raises(StoreDamagedError, match=r"array 'labels', chunk .*sgpgrid verify"):
        open_workspace(store).labels[...]  # noqa: B018
    # the projection recorded with the labels is part of the labelling: once lost, the next
    # run's checks reset the labelling, which rewrites the damaged chunk too
    shutil.rmtree(store / "projection")
    assert "projection: missing (stage label)" in _verify_exit(store, capsys)[1]
    assert main(["run", str(config), "--quiet"]) == 0
    assert "Traceback" not in capsys.readouterr().err
    assert _verify_exit(store, capsys)[0] == 0
    _assert_identical(store, pristine / "out" / "workspace.zarr")


@pytest.mark.parametrize("array", ["state", "labels", "clearance"])
def test_every_single_bit_flip_is_detected(damaged, array):
    _, store = damaged
    files = _chunk_files(store, array)
    rng = np.random.default_rng(len(array))
    for trial in range(12):
        victim = files[rng.integers(len(files))]
        original = victim.read_bytes()
        flipped = bytearray(original)
        position = int(rng.integers(len(flipped)))
        flipped[position] ^= 1 << int(rng.integers(8))
        victim.write_bytes(bytes(flipped))
        found = verify(open_workspace(store), progress=False)
        assert not found.intact, f"trial {trial}: flip at byte {position} of {victim} unseen"
        assert any(d.array == array for d in found.damage)
        victim.write_bytes(original)
    assert verify(open_workspace(store), progress=False).intact


def test_lost_evaluation_figures_are_recomputed_not_zero(pristine, damaged, capsys):
    config, store = damaged
    shutil.rmtree(store / "checkpoint" / "evaluate_data")
    code, out = _verify_exit(store, capsys)
    assert code == 1 and "checkpoint/evaluate" in out
    assert main(["run", str(config), "--quiet"]) == 0
    _assert_identical(store, pristine / "out" / "workspace.zarr")
    reference = (pristine / "out" / "volume.json").read_text()
    assert (store.parent / "volume.json").read_text() == reference


def test_repair_marks_a_corrupt_chunk_for_the_next_run(pristine, damaged, capsys):
    config, store = damaged
    victim = _chunk_files(store, "clearance")[1]
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0x10
    victim.write_bytes(bytes(data))
    assert main(["verify", "--repair", str(store), "--quiet"]) == 1
    assert "clearance: reset" in capsys.readouterr().out
    assert not open_workspace(store).stage_complete("clearance")
    assert main(["run", str(config), "--quiet"]) == 0
    _assert_identical(store, pristine / "out" / "workspace.zarr")


def test_a_chunk_where_the_record_says_empty_is_damage(damaged, capsys):
    _, store = damaged
    present = {p.relative_to(store / "state" / "c").parts for p in _chunk_files(store, "state")}
    ws = open_workspace(store)
    empty = next(
        i for i in np.ndindex(*ws.chunk_grid) if tuple(map(str, i)) not in present
    )  # a chunk with no cell of either aspect: no file
    state = ws.state.zarr
    state.blocks[empty] = np.ones(state.blocks[empty].shape, np.int8)
    code, out = _verify_exit(store, capsys)
    assert code == 1 and f"state chunk {empty}: holds data where the record says" in out

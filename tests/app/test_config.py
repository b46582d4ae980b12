"""Config loading: every error names the file and the key, exits 2 and writes nothing."""

import math
from pathlib import Path

import pytest
import yaml
from helpers import table2_config

from sgpgrid import ConfigError, load_config
from sgpgrid.app.cli import main

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

BASE = table2_config(5)
BASE["mechanism"]["leg_limits"] = [0.917823, 2.134458]


def write(tmp_path, data, name="c.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def variant(**changes):
    data = yaml.safe_load(yaml.safe_dump(BASE))
    for dotted, value in changes.items():
        keys = dotted.split("__")
        target = data
        for k in keys[:-1]:
            target = target[k]
        if value is None:
            del target[keys[-1]]
        else:
            target[keys[-1]] = value
    return data


@pytest.mark.parametrize("name", ["quick", "table1", "table2", "path_planning"])
def test_shipped_configs_load(name):
    config = load_config(CONFIGS / f"{name}.yaml")
    assert config.name == name
    if name == "path_planning":
        assert config.grid.shape == (21,) * 6
        assert config.grid.upper[3] == pytest.approx(math.pi / 2)  # degrees -> radians


BAD = [
    (variant(colour="red"), "colour: unknown key"),
    (variant(grid__nn=3), "grid.nn: unknown key"),
    (variant(grid__n=1), "grid.n: must be at least 2"),
    (variant(grid__n=[5, 5, 5]), "grid.n: give one integer or 6"),
    (variant(grid__n="five"), "grid.n: must be integers"),
    (variant(grid__x=[3, -3]), "grid.x: lower bound 3.0 must be below"),
    (variant(grid__z=[0, "two"]), r"grid.z\[1\]: must be a finite number"),
    (variant(grid__alpha=None), "give all three of alpha, beta, gamma"),
    (variant(grid__y=None), "grid.y: missing"),
    (variant(mechanism__leg_limits=[2.0, 1.0]), "mechanism.leg_limits: need 0 < leg_min"),
    (variant(mechanism__leg_limits=[1.0]), "mechanism.leg_limits: must be a list of 2"),
    (variant(mechanism__preset="nope"), "mechanism.preset: unknown preset"),
    (
        variant(mechanism={"base": [[0, 0, 0]] * 5, "platform": [[0, 0, 0]] * 6}),
        "mechanism.base: must be a list of 6 points",
    ),
    (variant(chunks=[4, 4]), "chunks: must be 'auto' or a list of 6"),
    (variant(stages=["evaluate", "dance"]), "stages: unknown stage 'dance'"),
    (variant(mechanism__preset=["paper33"]), "mechanism.preset: unknown preset"),
    (variant(grid__n=10**30), "grid.n: at most 100000 nodes per axis"),
    (variant(grid__x=[-1e308, 1e308]), "grid.x: the range inf is not a finite number"),
    (variant(stages=["label", "evaluate"]), "stages: each stage at most once, in the order"),
    (variant(stages=["evaluate", "evaluate"]), "stages: each stage at most once"),
    ("grid: [unclosed", "not valid YAML"),
    ("- just\n- a list\n", "must be a mapping"),
]


@pytest.mark.parametrize(("data", "message"), BAD)
def test_config_errors_name_file_key_and_problem(tmp_path, data, message):
    path = write(tmp_path, data)
    with pytest.raises(ConfigError, match=message) as info:
        load_config(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(("data", "message"), BAD[:6])
def test_cli_exits_2_and_writes_nothing(tmp_path, capsys, data, message, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if isinstance(data, dict):
        data = {**data, "output": str(tmp_path / "out")}
    path = write(tmp_path, data)
    for command in ("evaluate", "run"):
        assert main([command, str(path), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("sgpgrid: error: ") and "Traceback" not in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "results").exists()


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "absent.yaml")


def test_fixed_orientation_grid_in_degrees(tmp_path):
    data = variant(grid__alpha=None, grid__beta=None, grid__gamma=None)
    data["grid"]["orientation"] = [90, 0, 0]
    config = load_config(write(tmp_path, data))
    assert config.grid.ndim == 3
    assert config.grid.orientation[0] == pytest.approx(math.pi / 2)


def test_non_utf8_file_is_a_config_error(tmp_path):
    path = tmp_path / "latin.yaml"
    path.write_bytes(b'name: "\xff\xfe"\n')
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(path)

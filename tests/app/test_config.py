"""Config validation: every error is one line naming the file and the key, exits 2 and
writes nothing; angles in degrees, outputs and names kept where they belong."""

import math
import os
from pathlib import Path

import pytest
import yaml
from app_helpers import GRID, exits_2_writing_nothing, refused, write
from helpers import table2_config
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.app.cli import main
from sgpgrid.app.config import config_from_dict, load_config, pose_from_degrees
from sgpgrid.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

BASE = table2_config(5)
BASE["mechanism"]["leg_limits"] = [0.917823, 2.134458]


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


# -- angles within +-180 degrees, beta within +-90 -----------------------------------------


def grid_text(**axes):
    lines = [f"  {k}: {v}" for k, v in {**yaml.safe_load(GRID)["grid"], **axes}.items()]
    return "grid:\n" + "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            grid_text(alpha=[-720, 720]),
            r"grid\.alpha\[0\]: .*within \[-180, 180\] degrees, got -720",
        ),
        (grid_text(gamma=[0, 181]), r"grid\.gamma\[1\]: .*within \[-180, 180\] degrees, got 181"),
        (grid_text(beta=[-100, 10]), r"grid\.beta\[0\]: .*within \[-90, 90\] degrees, got -100"),
        (
            "grid: {x: [-3, 3], y: [-3, 3], z: [0, 2], n: 5, orientation: [0, 91, 0]}\n",
            r"grid\.orientation\[1\]: .*within \[-90, 90\] degrees, got 91",
        ),
        (
            GRID + "plan: {start: [0, 0, 1, 0, 120, 0], goal: [0, 0, 1, 0, 0, 0]}\n",
            r"plan\.start\[4\]: .*within \[-90, 90\] degrees, got 120",
        ),
        (
            GRID + "assembly: {pose: [0, 0, 1, 720, 0, 0]}\n",
            r"assembly\.pose\[3\]: .*within \[-180, 180\] degrees, got 720",
        ),
    ],
)
def test_angles_out_of_range_are_refused(tmp_path, text, message):
    refused(tmp_path, text, message)


def test_angle_bounds_at_the_limits_are_accepted(tmp_path):
    config = load_config(write(tmp_path, grid_text(alpha=[-180, 180], beta=[-90, 90])))
    assert config.grid.upper[3] == math.pi and config.grid.upper[4] == math.pi / 2


def test_command_line_poses_are_range_checked():
    with pytest.raises(ConfigError, match=r"command line: --start\[5\]: .*got -200"):
        pose_from_degrees([0, 0, 1, 0, 0, -200], "--start", "command line")


def test_720_degree_bounds_exit_2_and_write_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\n" + grid_text(alpha=[-720, 720])
    exits_2_writing_nothing(tmp_path, capsys, text, "grid.alpha[0]")


# -- degenerate mechanisms ------------------------------------------------------------------


def mechanism_text(base, platform):
    return f"mechanism:\n  base: {base}\n  platform: {platform}\n" + GRID


HEX = [[math.cos(a), math.sin(a), 0.0] for a in (0.2, 1.1, 2.2, 3.1, 4.2, 5.1)]


@pytest.mark.parametrize(
    ("base", "platform", "message"),
    [
        ([[k, 0, 0] for k in range(6)], HEX, "mechanism: base: .*one line"),
        (HEX, [[0.5, 0.5, 0]] * 6, "mechanism: platform: .*one line"),
        (HEX[:5] + HEX[:1], HEX[:5] + HEX[:1], r"mechanism: legs 1 and 6 .*same"),
    ],
)
def test_degenerate_mechanisms_are_config_errors(tmp_path, base, platform, message):
    refused(tmp_path, mechanism_text(base, platform), message)


@pytest.mark.parametrize(
    ("limits", "message"),
    [
        ("[0, 2]", r"mechanism\.leg_limits: need 0 < leg_min < leg_max"),
        ("[1, 1e309]", r"mechanism\.leg_limits\[1\]: must be a finite number, got inf"),
    ],
)
def test_leg_limits_must_be_positive_and_finite(tmp_path, limits, message):
    refused(tmp_path, f"mechanism: {{preset: paper33, leg_limits: {limits}}}\n" + GRID, message)


def test_a_collinear_mechanism_exits_2_and_writes_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\n" + mechanism_text([[k, 0, 0] for k in range(6)], HEX)
    exits_2_writing_nothing(tmp_path, capsys, text, "one line")


# -- short one-line messages, whatever the value -------------------------------------------


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("grid.x", [0.0] * 1_000_000),
        ("grid.n", 10**5000),  # str() of it alone raises in Python >= 3.11
        ("grid.n", [10**5000] * 6),
        ("plan.seed", "s" * 1_000_000),
        ("stages", ["x" * 1_000_000]),
        ("chunks", [[1] * 1_000_000] * 6),
        ("name", "\n" * 1000),
    ],
    ids=lambda v: v if isinstance(v, str) and len(v) < 20 else type(v).__name__,
)
def test_messages_show_only_a_short_prefix_of_a_value(key, value):
    with pytest.raises(ConfigError) as info:
        config_from_dict(at(key, value))
    assert len(str(info.value)) < 300 and "\n" not in str(info.value)


def at(dotted, value):
    data = table2_config(5)
    *parents, last = dotted.split(".")
    target = data
    for k in parents:
        target = target.setdefault(k, {})
    target[last] = value
    return data


values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=300),
    lambda inner: st.lists(inner, max_size=40) | st.dictionaries(st.text(max_size=80), inner),
    max_leaves=200,
)
KEYS = ["name", "output", "grid.x", "grid.n", "grid.orientation", "mechanism.leg_limits"]
KEYS += ["mechanism.base", "chunks", "stages", "plan.start", "plan.seed", "assembly.pose"]
KEYS += ["mechanism.preset", "plan.objective", "grid", "mechanism", "plan", "colour", "grid.ñ\n"]


@given(key=st.sampled_from(KEYS), value=values)
def test_any_value_anywhere_gives_a_short_one_line_message_or_a_config(key, value):
    try:
        config_from_dict(at(key, value))
    except ConfigError as exc:
        assert len(str(exc)) < 400 and "\n" not in str(exc), str(exc)


# -- total number of cells ------------------------------------------------------------------


def test_the_total_number_of_cells_is_limited(tmp_path):
    text = "grid: {x: [-3, 3], y: [-3, 3], z: [0, 2], n: [10000, 10000, 100000]}\n"
    message = refused(tmp_path, text, r"grid\.n: the grid has 10,000,000,000,000 cells")
    assert "1,099,511,627,776" in message and "90.0 TB" in message


def test_a_10_to_the_13_cell_grid_exits_2_and_writes_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\ngrid: {{x: [-3, 3], y: [-3, 3], z: [0, 2], n: 21544}}\n"
    exits_2_writing_nothing(tmp_path, capsys, text, "cells")


# -- output and name stay where they belong ------------------------------------------------


@pytest.mark.parametrize(
    "output", ["/", "/etc", "/usr/", "/lib64", "//", "/tmp/..", "/proc", "/var", "/root"]
)
def test_system_roots_are_refused_as_output(tmp_path, output):
    refused(tmp_path, f"output: {output}\n" + GRID, r"c\.yaml: output: ")


def test_the_home_directory_itself_is_refused_as_output(tmp_path, monkeypatch):
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    refused(tmp_path, f"output: {tmp_path / 'home'}\n" + GRID, r"output: .*home directory")
    config = load_config(write(tmp_path, f"output: {tmp_path / 'home' / 'r'}\n" + GRID))
    assert config.output == tmp_path / "home" / "r"


@pytest.mark.parametrize(
    ("output", "message"),
    [
        ("../elsewhere", "'..'"),
        ("results/../../x", "'..'"),
        ('"a\\0b"', "NUL"),
        ('""', "must be a directory path"),
    ],
)
def test_outputs_that_leave_the_working_directory_are_refused(tmp_path, output, message):
    refused(tmp_path, f"output: {output}\n" + GRID, f"output: .*{message}")


@pytest.mark.parametrize(
    "name", ["../../escape", "a/b", "..", ".", "a..b", '"a\\0b"', "x" * 201, '""', "/abs"]
)
def test_names_must_be_plain_file_names(tmp_path, name):
    refused(tmp_path, f"name: {name}\n" + GRID, r"c\.yaml: name: ")


def test_plain_names_and_relative_outputs_are_accepted(tmp_path):
    config = load_config(write(tmp_path, "name: run-1.b_2\noutput: results/x\n" + GRID))
    assert config.name == "run-1.b_2" and config.output == Path("results/x")
    assert load_config(write(tmp_path, "name: " + "x" * 200 + "\n" + GRID)).name == "x" * 200


def test_a_name_with_dot_dot_exits_2_and_writes_nothing(tmp_path, capsys, monkeypatch):
    work = tmp_path / "work" / "sub"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    exits_2_writing_nothing(
        tmp_path, capsys, "name: ../../escape\n" + GRID, "name:", out=tmp_path / "escape"
    )
    assert os.listdir(work) == []


def test_output_slash_exits_2(tmp_path, capsys):
    exits_2_writing_nothing(tmp_path, capsys, "output: /\n" + GRID, "output:")


# -- the shipped configs still load ---------------------------------------------------------


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_config_loads(path):
    if path.stem.startswith("sweep_"):  # a sweep's definition (docs/sweeps.md)
        from sgpgrid.app.sweep.spec import load_sweep

        assert load_sweep(path).name == path.stem
        return
    assert load_config(path).name == path.stem

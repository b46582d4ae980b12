"""Malformed configs that used to get through: each is one line, names its key, writes nothing."""

import math
import os
from pathlib import Path

import pytest
import yaml
from helpers import table2_config
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid import ConfigError, config_from_dict, load_config
from sgpgrid.app.cli import main
from sgpgrid.app.config import pose_from_degrees

CONFIGS = Path(__file__).resolve().parents[2] / "configs"

GRID = """\
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-30, 30]
  beta: [-30, 30]
  gamma: [-30, 30]
  n: 5
"""


def write(tmp_path, text, name="c.yaml"):
    path = tmp_path / name
    path.write_text(text if isinstance(text, str) else yaml.safe_dump(text))
    return path


def refused(tmp_path, text, match):
    """The ConfigError of a YAML text, checked to be one line naming the file."""
    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def exits_2_writing_nothing(tmp_path, capsys, text, match, out=None):
    """`sgpgrid evaluate` and `run` of the config exit 2 with one line and write nothing."""
    out = out or tmp_path / "out"
    path = write(tmp_path, text)
    for command in ("evaluate", "run"):
        assert main([command, str(path), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("sgpgrid: error: ") and err.count("\n") == 1, err
        assert match in err
    assert not out.exists()


# -- 1. duplicate keys ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "name: a\nname: b\n" + GRID,
            r"line 2, column \d+: duplicate key 'name' \(first on line 1\)",
        ),
        (GRID + "  n: 7\n", r"line 9, column \d+: duplicate key 'n' \(first on line 8\)"),
        (
            "mechanism:\n  preset: paper33\n  leg_limits: [1, 2]\n  preset: paper33\n" + GRID,
            r"line 4, column \d+: duplicate key 'preset' \(first on line 2\)",
        ),
        (
            GRID + "plan:\n  start: {a: 1, a: 2}\n",
            r"line 10, column \d+: duplicate key 'a' \(first on line 10\)",
        ),
    ],
)
def test_duplicate_keys_are_refused_at_any_depth(tmp_path, text, message):
    refused(tmp_path, text, message)


def test_a_duplicate_key_exits_2_and_writes_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\n" + GRID + "  n: 7\n"
    exits_2_writing_nothing(tmp_path, capsys, text, "duplicate key 'n'")


# -- 2. angles within +-180 degrees, beta within +-90 ---------------------------------------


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


# -- 3. degenerate mechanisms ---------------------------------------------------------------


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


# -- 4. exponent numbers --------------------------------------------------------------------


def test_numbers_with_an_exponent_and_no_dot_are_numbers(tmp_path):
    text = (
        GRID.replace("x: [-3, 3]", "x: [-3e0, 3E0]").replace("z: [0, 2]", "z: [-2e-3, +2e+0]")
        + "mechanism: {preset: paper33, leg_limits: [9.17823e-1, 2.134458e0]}\n"
        + "plan: {start: [0, 0, 1, 0, 0, 0], goal: [0, 0, 1, 0, 0, 0], time_limit: 1e2}\n"
    )
    config = load_config(write(tmp_path, text))
    assert config.grid.lower[:3] == (-3.0, -3.0, -0.002) and config.grid.upper[2] == 2.0
    assert config.mechanism.leg_min == 0.917823 and config.plan.time_limit == 100.0


def test_1e308_is_a_number_and_1e309_is_not_finite(tmp_path):
    plan = "plan: {start: [0, 0, 1, 0, 0, 0], goal: [0, 0, 1, 0, 0, 0], time_limit: %s}\n"
    config = load_config(write(tmp_path, GRID + plan % "1e308"))
    assert config.plan.time_limit == 1e308
    message = r"plan\.time_limit: must be a finite number, got inf$"
    refused(tmp_path, GRID + plan % "1e309", message)


# -- 5. short messages, bounded alias expansion ---------------------------------------------


def alias_bomb(depth):
    """Nested YAML aliases: ``depth`` levels of 9 copies, 9^(depth+1) numbers once expanded."""
    value = "&a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"
    for k in range(1, depth + 1):
        value = f"&a{k} [{value}" + f", *a{k - 1}" * 8 + "]"
    return value


def test_alias_bombs_are_refused_before_anything_expands(tmp_path, monkeypatch):
    from sgpgrid.app.yaml_loader import ConfigLoader

    text = GRID.replace("x: [-3, 3]", f"x: {alias_bomb(6)}")  # 4.8 million numbers
    constructed = []
    original = ConfigLoader.construct_object

    def counting(self, node, deep=False):
        constructed.append(node)
        return original(self, node, deep=deep)

    monkeypatch.setattr(ConfigLoader, "construct_object", counting)
    message = r"line 2, column \d+: YAML aliases \(here \*a\d\) expand to more than 10,000 values"
    message = refused(tmp_path, text, message)
    # refused while composing: not one value of the expansion was built
    assert constructed == [] and len(message) < 300


def test_an_alias_bomb_exits_2_and_writes_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\n" + GRID.replace("x: [-3, 3]", f"x: {alias_bomb(9)}")
    exits_2_writing_nothing(tmp_path, capsys, text, "YAML aliases")


def test_a_recursive_alias_is_refused(tmp_path):
    refused(tmp_path, GRID.replace("x: [-3, 3]", "x: &x [-3, *x]"), r"alias \*x refers to a value")


def test_small_aliases_as_yaml_dump_writes_them_are_accepted(tmp_path):
    data = table2_config(5, output=str(tmp_path / "out"))
    bounds = [-3, 3]
    data["grid"].update(x=bounds, y=bounds)  # one list twice: safe_dump writes &id001, *id001
    path = write(tmp_path, data)
    assert "*id001" in path.read_text()
    assert load_config(path).grid.lower[:2] == (-3.0, -3.0)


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
KEYS += ["mechanism.preset", "plan.cost", "grid", "mechanism", "plan", "colour", "grid.ñ\n"]


@given(key=st.sampled_from(KEYS), value=values)
def test_any_value_anywhere_gives_a_short_one_line_message_or_a_config(key, value):
    try:
        config_from_dict(at(key, value))
    except ConfigError as exc:
        assert len(str(exc)) < 400 and "\n" not in str(exc), str(exc)


def test_deeply_nested_yaml_is_a_config_error(tmp_path):
    text = "name: " + "[" * 100_000 + "]" * 100_000 + "\n"
    refused(tmp_path, text, r"line 1, column \d+: nested more than 64 levels deep")


# -- 6. total number of cells ---------------------------------------------------------------


def test_the_total_number_of_cells_is_limited(tmp_path):
    text = "grid: {x: [-3, 3], y: [-3, 3], z: [0, 2], n: [10000, 10000, 100000]}\n"
    message = refused(tmp_path, text, r"grid\.n: the grid has 10,000,000,000,000 cells")
    assert "1,099,511,627,776" in message and "90.0 TB" in message


def test_a_10_to_the_13_cell_grid_exits_2_and_writes_nothing(tmp_path, capsys):
    text = f"output: {tmp_path / 'out'}\ngrid: {{x: [-3, 3], y: [-3, 3], z: [0, 2], n: 21544}}\n"
    exits_2_writing_nothing(tmp_path, capsys, text, "cells")


# -- 7. output and name stay where they belong ---------------------------------------------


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
    assert load_config(path).name == path.stem

"""The YAML loader of configs: duplicate keys, bounded aliases and nesting, 1e5 a number.

Each refusal is one line naming the file, the line and the column, and writes nothing.
"""

import pytest
from app_helpers import GRID, exits_2_writing_nothing, refused, write
from helpers import table2_config

from sgpgrid.app.config import load_config
from sgpgrid.app.yaml_loader import MAX_EXPANDED, ConfigLoader, Refused, parse_yaml

# -- duplicate keys -------------------------------------------------------------------------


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


# -- numbers with an exponent ---------------------------------------------------------------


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


def test_plain_strings_stay_strings():
    # the exponent pattern needs digits on both sides of the e: names stay names
    assert parse_yaml("a: e5\nb: 1e\nc: paper33\nd: 2e3\n") == {
        "a": "e5",
        "b": "1e",
        "c": "paper33",
        "d": 2000.0,
    }


# -- bounded alias expansion and nesting ----------------------------------------------------


def alias_bomb(depth):
    """Nested YAML aliases: ``depth`` levels of 9 copies, 9^(depth+1) numbers once expanded."""
    value = "&a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"
    for k in range(1, depth + 1):
        value = f"&a{k} [{value}" + f", *a{k - 1}" * 8 + "]"
    return value


def test_alias_bombs_are_refused_before_anything_expands(tmp_path, monkeypatch):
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


def test_aliases_up_to_the_limit_are_accepted():
    # one alias of a list of MAX_EXPANDED - 1 numbers adds MAX_EXPANDED nodes (the list too)
    items = ", ".join(["1"] * (MAX_EXPANDED - 1))
    data = parse_yaml(f"a: &big [{items}]\nb: *big\n")
    assert len(data["b"]) == MAX_EXPANDED - 1
    with pytest.raises(Refused, match="expand to more than"):
        parse_yaml(f"a: &big [{items}, 1]\nb: *big\n")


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


def test_deeply_nested_yaml_is_a_config_error(tmp_path):
    text = "name: " + "[" * 100_000 + "]" * 100_000 + "\n"
    refused(tmp_path, text, r"line 1, column \d+: nested more than 64 levels deep")

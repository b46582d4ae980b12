"""The ``mechanism:`` section's families (docs/cli.md, "The mechanism section"): every key a
plain number a sweep can substitute, every bad or degenerate value a one-line ConfigError
naming its key, and runs of the families end to end."""

import json
import math

import numpy as np
import pytest
import yaml
from app_helpers import exits_2_writing_nothing, refused, run_cli
from helpers import table2_config
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import state_grid

from sgpgrid import Mechanism, open_workspace, paper
from sgpgrid.app.config import config_from_dict
from sgpgrid.app.config_mechanism import FAMILY_KEYS, LEG_KEYS
from sgpgrid.errors import ConfigError

SEMI = {"family": "semi_regular", "base_radius": 1.0, "platform_radius": 0.6}
SEMI |= {"base_half_angle": 10, "platform_half_angle": 20}
PAPER33 = {"family": "paper33", "base_size": 2.0, "platform_size": 1.2}
ANCHORS = {"base": paper.anchors()[0].tolist(), "platform": paper.anchors()[1].tolist()}


def mechanism(section):
    return config_from_dict(table2_config(5) | {"mechanism": section}).mechanism


def refusal(section) -> str:
    with pytest.raises(ConfigError) as info:
        mechanism(section)
    message = str(info.value)
    assert "\n" not in message and len(message) < 400, message
    return message


# -- what is accepted ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "section",
    [
        {"family": "paper33"},
        {"family": "paper33", "base_size": 2 / 3**0.25, "platform_size": 0.6 * 2 / 3**0.25},
        {"preset": "paper33", "leg_min": 0.917823, "stroke": 1.216635},
        {"family": "paper33", "leg_limits": [0.917823, 2.134458]},
        {"family": "anchors", **ANCHORS, "name": "paper33"},
        {**ANCHORS, "name": "paper33"},
    ],
    ids=["family", "default sizes", "leg_min and stroke", "leg_limits", "anchors", "implicit"],
)
def test_the_papers_platform_written_any_way_is_the_preset(section):
    preset = mechanism({"preset": "paper33"})
    assert preset == Mechanism.paper()
    got = mechanism(section)
    assert got.to_dict() == preset.to_dict()  # the store's definition: anchors, limits, name
    assert got.base.tobytes() == preset.base.tobytes()


def test_semi_regular_degrees_in_yaml_radians_in_the_api():
    got = mechanism(SEMI | {"leg_limits": [0.8, 1.9], "name": "hexa"})
    want = Mechanism.semi_regular(1.0, 0.6, math.radians(10), math.radians(20), (0.8, 1.9))
    assert np.array_equal(got.base, want.base) and np.array_equal(got.platform, want.platform)
    assert (got.name, got.leg_min, got.leg_max) == ("hexa", 0.8, 1.9)
    assert mechanism(SEMI).name == "semi_regular"
    assert (mechanism(SEMI).leg_min, mechanism(SEMI).leg_max) == paper.LEG_LIMITS


@pytest.mark.parametrize(
    ("legs", "limits"),
    [
        ({}, paper.LEG_LIMITS),
        ({"leg_min": 1.0, "stroke": 0.5}, (1.0, 1.5)),
        ({"stroke": 1.0}, (0.917823, 0.917823 + 1.0)),  # leg_min: the paper's
        ({"leg_min": 1.0}, (1.0, 1.0 + 1.216635)),  # stroke: the paper's
        ({"leg_limits": [0.5, 3]}, (0.5, 3.0)),
    ],
)
def test_legs_as_limits_or_as_leg_min_and_stroke(legs, limits):
    for section in (SEMI, PAPER33, {"preset": "paper33"}, ANCHORS):
        got = mechanism(section | legs)
        assert (got.leg_min, got.leg_max) == limits


@pytest.mark.parametrize(
    ("key", "value", "check"),
    [
        ("base_radius", 2.0, lambda m: np.linalg.norm(m.base, axis=1) == pytest.approx(2.0)),
        (
            "platform_radius",
            0.3,
            lambda m: np.linalg.norm(m.platform, axis=1) == pytest.approx(0.3),
        ),
        (
            "base_half_angle",
            30,
            lambda m: (
                np.linalg.norm(m.base[1] - m.base[2]) == pytest.approx(2 * math.sin(math.pi / 6))
            ),
        ),
        (
            "platform_half_angle",
            45,
            lambda m: (
                np.linalg.norm(m.platform[0] - m.platform[1])
                == pytest.approx(2 * 0.6 * math.sin(math.pi / 4))
            ),
        ),
        ("stroke", 0.25, lambda m: m.leg_max == 0.917823 + 0.25),
        ("leg_min", 0.5, lambda m: (m.leg_min, m.leg_max) == (0.5, 0.5 + 1.216635)),
    ],
)
def test_a_sweep_can_substitute_each_semi_regular_key(key, value, check):
    """What the sweep does: one number replaced in the mapping changes the design."""
    assert check(mechanism(SEMI | {key: value}))
    assert not check(mechanism(SEMI))


@pytest.mark.parametrize("key", ["base_size", "platform_size"])
def test_a_sweep_can_substitute_each_paper33_key(key):
    got = mechanism(PAPER33 | {key: 3.0})
    points = got.base if key == "base_size" else got.platform
    distinct = np.unique(points, axis=0)
    sides = [np.linalg.norm(distinct[i] - distinct[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
    assert sides == pytest.approx([3.0] * 3)


# -- what is refused, naming the key ---------------------------------------------------------
NEAR_60 = 60 - 1e-13  # within rounding of 60 degrees: the pair's anchors nearly merge
BAD = [
    ({"family": "hexapod"}, "mechanism.family: unknown family 'hexapod'"),
    ({"family": ["paper33"]}, "mechanism.family: unknown family"),
    ({"family": "paper33", "preset": "paper33"}, "mechanism: give either 'family' or 'preset'"),
    ({"preset": "paper66"}, "mechanism.preset: unknown preset"),
    ({"base_radius": 1.0}, "mechanism.base_radius: a key of family semi_regular: add 'family"),
    ({"base_size": 1.0}, "mechanism.base_size: a key of family paper33: add 'family: paper33'"),
    ({}, "mechanism: needs 'family'"),
    ({"family": "anchors"}, r"mechanism.base: missing: family anchors needs \['base'"),
    ({"family": "anchors", "base": ANCHORS["base"]}, "mechanism.platform: missing"),
    # mixing families, unknown keys: the family's allowed keys are named
    (
        SEMI | {"base_size": 1.0},
        r"mechanism.base_size: a key of family paper33, not of family semi",
    ),
    (PAPER33 | {"base_radius": 1.0}, "mechanism.base_radius: a key of family semi_regular, not"),
    (PAPER33 | {"base": ANCHORS["base"]}, "mechanism.base: a key of family anchors, not of"),
    (ANCHORS | {"platform_half_angle": 3}, "mechanism.platform_half_angle: a key of family semi"),
    (
        {"preset": "paper33", "base_size": 1.0},
        "mechanism.base_size: a key of family paper33, not of preset",
    ),
    ({"preset": "paper33", **ANCHORS}, "mechanism.base: a key of family anchors, not of preset"),
    (PAPER33 | {"name": "x"}, "mechanism.name: a key of family semi_regular or anchors, not of"),
    (
        SEMI | {"colour": "red"},
        r"mechanism.colour: unknown key; allowed for family semi_regular: \[",
    ),
    (
        PAPER33 | {"colour": "red"},
        r"mechanism.colour: unknown key; allowed for family paper33: \['base_size'",
    ),
    (
        ANCHORS | {"colour": "red"},
        r"mechanism.colour: unknown key; allowed for family anchors: \['base'",
    ),
    (SEMI | {"name": 7}, "mechanism.name: must be a string"),
    # semi_regular values
    *[
        (
            {k: v for k, v in SEMI.items() if k != key},
            f"mechanism.{key}: missing: family semi_regular needs",
        )
        for key in FAMILY_KEYS["semi_regular"]
    ],
    (SEMI | {"base_radius": -1}, "mechanism.base_radius: must be a positive finite number"),
    (SEMI | {"platform_radius": "big"}, "mechanism.platform_radius: must be a finite number"),
    (SEMI | {"base_radius": 0}, "mechanism.base_radius: base: the anchors lie on one line"),
    (
        SEMI | {"platform_radius": 1e-12},
        "mechanism.platform_radius: platform: the anchors lie on one line",
    ),
    (SEMI | {"platform_radius": 1e-310}, "mechanism.platform_radius: must be 0 or a normal float"),
    (SEMI | {"base_radius": float("inf")}, "mechanism.base_radius: must be a finite number"),
    (SEMI | {"base_half_angle": -1}, r"mechanism.base_half_angle: must lie in \[0, 60\) degrees"),
    (
        SEMI | {"base_half_angle": 60},
        r"mechanism.base_half_angle: must lie in \[0, 60\) degrees, got 60",
    ),
    (SEMI | {"platform_half_angle": 90}, r"mechanism.platform_half_angle: must lie in \[0, 60\)"),
    (
        SEMI | {"platform_half_angle": float("nan")},
        "mechanism.platform_half_angle: must be a finite",
    ),
    (SEMI | {"platform_half_angle": True}, "mechanism.platform_half_angle: must be a finite"),
    (
        SEMI | {"base_half_angle": NEAR_60, "platform_half_angle": 0},
        "mechanism.base_half_angle: legs 1 and 2 join the same base and platform anchors",
    ),
    (
        SEMI | {"base_half_angle": 0, "platform_half_angle": NEAR_60},
        "mechanism.platform_half_angle: legs .* join the same base and platform anchors",
    ),
    # paper33 values
    (
        PAPER33 | {"base_size": -2},
        r"mechanism.base_size: must be a positive finite number \(a side",
    ),
    (
        PAPER33 | {"platform_size": 0},
        "mechanism.platform_size: platform: the anchors lie on one line",
    ),
    (PAPER33 | {"base_size": 1e-11}, "mechanism.base_size: base: the anchors lie on one line"),
    (PAPER33 | {"platform_size": [1]}, "mechanism.platform_size: must be a finite number"),
    # legs
    (SEMI | {"leg_limits": [1, 2], "stroke": 1}, "mechanism.stroke: give either leg_limits or"),
    (PAPER33 | {"leg_limits": [1, 2], "leg_min": 1}, "mechanism.leg_min: give either leg_limits"),
    (SEMI | {"leg_min": 0}, "mechanism.leg_min: must be positive, got 0"),
    (SEMI | {"leg_min": -1, "stroke": 1}, "mechanism.leg_min: must be positive"),
    (PAPER33 | {"stroke": 0}, "mechanism.stroke: must be positive, got 0"),
    (PAPER33 | {"stroke": "long"}, "mechanism.stroke: must be a finite number"),
    ({"preset": "paper33", "stroke": 1e-20}, "mechanism.stroke: 1e-20 is too small"),
    (
        {"preset": "paper33", "leg_min": 1e308, "stroke": 1e308},
        "mechanism.stroke: leg_min \\+ stroke is not",
    ),
    (SEMI | {"leg_limits": [2, 1]}, "mechanism.leg_limits: need 0 < leg_min < leg_max"),
    (PAPER33 | {"leg_limits": [1]}, "mechanism.leg_limits: must be a list of 2"),
]


@pytest.mark.parametrize(("section", "message"), BAD, ids=[m[:60] for _, m in BAD])
def test_bad_keys_and_values_are_config_errors_naming_the_key(section, message):
    import re

    assert re.search(message, refusal(section)), refusal(section)


def test_a_degenerate_semi_regular_exits_2_and_writes_nothing(tmp_path, capsys):
    section = SEMI | {"platform_radius": 1e-12}
    text = yaml.safe_dump(table2_config(5, output=str(tmp_path / "out")) | {"mechanism": section})
    exits_2_writing_nothing(tmp_path, capsys, text, "mechanism.platform_radius: platform:")


def test_a_refusal_in_a_file_names_the_file(tmp_path):
    text = yaml.safe_dump(table2_config(5) | {"mechanism": SEMI | {"base_half_angle": 75}})
    refused(tmp_path, text, r"mechanism\.base_half_angle: must lie in \[0, 60\) degrees, got 75")


VALUES = st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=30)
VALUES |= st.lists(st.floats(), max_size=4)
KEYS = sorted({k for keys in FAMILY_KEYS.values() for k in keys} | set(LEG_KEYS))
KEYS += ["family", "preset", "name", "colour"]


@settings(max_examples=300, deadline=None)
@given(
    base=st.sampled_from([SEMI, PAPER33, ANCHORS, {"preset": "paper33"}]),
    changes=st.dictionaries(st.sampled_from(KEYS), VALUES, max_size=3),
)
def test_any_values_give_a_mechanism_or_a_one_line_config_error(base, changes):
    try:
        got = mechanism(base | changes)
    except ConfigError as exc:
        assert "\n" not in str(exc) and len(str(exc)) < 400, str(exc)
        assert str(exc).startswith("<api>: mechanism"), str(exc)
    else:
        assert 0 < got.leg_min < got.leg_max < math.inf


# -- runs end to end -------------------------------------------------------------------------
def _run(tmp_path, name, section, grid, stages=("evaluate", "label", "volume")):
    data = table2_config(5, name=name, output=str(tmp_path / name))
    data |= {"mechanism": section, "grid": grid, "stages": list(stages)}
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    status, _ = run_cli("run", path, "--quiet")
    assert status == 0
    return tmp_path / name


def test_sgpgrid_run_of_a_semi_regular_config(tmp_path):
    """A 5^6 grid: the store records the anchors (and the family's name), its states are the
    plain-numpy reference's, and its volume report counts them."""
    section = SEMI | {"leg_min": 0.9, "stroke": 0.8}
    grid = table2_config(5)["grid"]
    out = _run(tmp_path, "hexapod", section, grid)
    ws = open_workspace(out / "workspace.zarr")
    want = Mechanism.semi_regular(1.0, 0.6, math.radians(10), math.radians(20), (0.9, 0.9 + 0.8))
    assert ws.mechanism.to_dict() == want.to_dict() and ws.mechanism.name == "semi_regular"
    states = ws.state[...]
    assert np.array_equal(states, state_grid(want, ws.grid))
    assert np.count_nonzero(states) > 0  # the comparison is not of two empty grids
    report = json.loads((out / "volume.json").read_text())
    for aspect, key in ((1, "positive"), (-1, "negative")):
        assert report[key]["cells_6d"] == np.count_nonzero(states == aspect)


def test_a_paper33_family_run_gives_the_presets_volumes_and_table_1(tmp_path):
    """Paper Table 1 at n = 11 (38 cells, 33 in the largest component), from a family config
    with the default sizes written out, and the same report as the preset's."""
    grid = {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "orientation": [0, 0, 0], "n": 11}
    sizes = {"base_size": 2 / 3**0.25, "platform_size": 0.6 * 2 / 3**0.25}
    family = _run(tmp_path, "family", {"family": "paper33", **sizes}, grid)
    preset = _run(tmp_path, "preset", {"preset": "paper33"}, grid)
    reports = [json.loads((out / "volume.json").read_text()) for out in (family, preset)]
    assert reports[0] == reports[1]
    states = open_workspace(family / "workspace.zarr").state[...]
    mech = Mechanism.paper()
    assert np.array_equal(states, state_grid(mech, open_workspace(preset / "workspace.zarr").grid))
    cells, filtered = paper.TABLE1[11][1], paper.TABLE1[11][3]  # 38 and 33
    assert np.count_nonzero(states == 1) == cells
    positive = reports[0]["positive"]
    assert (positive["position_cells"], positive["position_cells_largest"]) == (cells, filtered)


def test_the_section_is_still_importable_from_config_sections():
    from sgpgrid.app import config_mechanism, config_sections

    assert config_sections.mechanism_section is config_mechanism.mechanism_section
    assert config_sections.PRESETS is config_mechanism.PRESETS
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        config_sections.nothing  # noqa: B018

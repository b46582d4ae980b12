"""The plan: and assembly: sections of a config, and the plan and assembly commands' errors."""

import math

import pytest
import yaml
from helpers import table2_config

from sgpgrid.app.cli import main
from sgpgrid.app.config import config_from_dict, load_config
from sgpgrid.errors import ConfigError

P1 = [-0.3, 1.2, 1.4, -27, 9, -9]
P2 = [-0.6, 0.6, 0.9, -9, -54, 0]


def _config(**sections):
    data = table2_config(5)
    data.update(sections)
    return data


def test_the_plan_section_in_degrees_becomes_radians():
    config = config_from_dict(
        _config(plan={"start": P1, "goal": P2, "seed": 3, "objective": "length"})
    )
    assert config.plan.start[3] == pytest.approx(math.radians(-27))
    assert config.plan.goal[:3] == (-0.6, 0.6, 0.9)
    assert (config.plan.seed, config.plan.objective, config.plan.time_limit) == (3, "length", 1.0)
    assert config.stages[-1] == "plan"  # a plan section adds the stage by default
    assert (config.plan.min_margin, config.plan.margin_weight) == (0.0, 0.3)
    banded = config_from_dict(
        _config(plan={"start": P1, "goal": P2, "min_margin": 0.05}, assembly={"pose": P1})
    )
    assert (banded.plan.min_margin, banded.plan.objective) == (0.05, "margin")  # the default
    assert (banded.assembly.min_margin, banded.assembly.objective) == (0.0, "margin")


def test_the_assembly_section_defaults_to_the_nearest_mode():
    config = config_from_dict(_config(assembly={"pose": [0.3, 0.9, 0.4, -90, -45, 45]}))
    assert config.assembly.target is None
    assert config.assembly.pose[4] == pytest.approx(math.radians(-45))


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({"plan": {"start": P1, "goal": P2, "speed": 2}}, r"plan\.speed: unknown key"),
        ({"plan": {"start": P1[:5], "goal": P2}}, r"plan\.start: must be a list of 6 numbers"),
        ({"plan": {"start": P1, "goal": P2, "seed": -1}}, r"plan\.seed: must be a non-negative"),
        ({"plan": {"start": P1, "goal": P2, "time_limit": -1}}, r"plan\.time_limit: must be >= 0"),
        (
            {"plan": {"start": P1, "goal": P2, "objective": "yes"}},
            r"plan\.objective: must be one of \['margin', 'clearance', 'length'\], got 'yes'",
        ),
        ({"plan": {"start": P1, "goal": P2, "min_margin": -0.1}}, r"plan\.min_margin: must be >="),
        ({"plan": {"start": P1, "goal": P2, "min_margin": "x"}}, r"plan\.min_margin: must be a"),
        ({"plan": {"start": P1, "goal": P2, "margin_weight": -1}}, r"plan\.margin_weight: must"),
        ({"assembly": {"pose": P1, "min_margin": -1}}, r"assembly\.min_margin: must be >= 0"),
        (
            {"plan": {"start": P1, "goal": P2, "cost": True}},
            r"plan\.cost: unknown key; allowed here: .*'objective'",
        ),
        ({"plan": {"start": P1}, "stages": ["evaluate", "plan"]}, r"plan: the plan stage needs"),
        ({"assembly": {"target": P1}}, r"assembly: the assembly stage needs"),
        ({"assembly": [1, 2]}, r"assembly: must be a mapping"),
    ],
)
def test_bad_plan_and_assembly_sections_name_the_key(section, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict(_config(**section))


def test_planning_needs_a_six_axis_grid():
    data = {
        "grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "n": 5},
        "plan": {"start": P1, "goal": P2},
    }
    with pytest.raises(ConfigError, match="6-axis grid"):
        config_from_dict(data)


def test_plan_command_with_a_bad_start_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(_config(output=str(out), plan={"start": P1, "goal": P2})))
    assert main(["plan", str(path), "--quiet", "--start", "9", "0", "1", "0", "0", "0"]) == 2
    assert "x = 9 is outside the grid's upper bound 3" in capsys.readouterr().err
    assert not out.exists()  # refused before any stage ran


def test_plan_command_needs_a_start_and_a_goal(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(_config(output=str(tmp_path / "o"))))
    assert main(["plan", str(path), "--quiet"]) == 2
    assert "give a start and a goal" in capsys.readouterr().err


def test_shipped_path_planning_config_asks_for_p1_to_p2_and_px1(tmp_path):
    from pathlib import Path

    config = load_config(Path(__file__).resolve().parents[2] / "configs" / "path_planning.yaml")
    assert config.stages == ("evaluate", "label", "clearance", "plan", "assembly")
    assert config.plan.start[0] == -0.3 and config.assembly.pose[0] == 0.3

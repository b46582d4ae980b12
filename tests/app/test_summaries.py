"""What ``sgpgrid plan`` and ``sgpgrid assembly`` print: the plan's figures, exactly."""

import json
import math

import numpy as np
import pytest

from sgpgrid.app.summaries import assembly_summary, plan_rows, plan_summary
from sgpgrid.planning import AssemblyMode, Plan


def a_plan(**changes) -> Plan:
    """A plan of 5 poses through one via point, with figures chosen to read back."""
    path = np.zeros((5, 6))
    path[:, 0] = np.linspace(0.0, 1.0, 5)
    path[-1, 3:] = np.radians([10.0, -20.0, 30.0])
    legs = np.ones((5, 6))
    legs[-1] += 2e-9
    fields = {
        "path": path,
        "legs": legs,
        "det_b": np.ones(5),
        "clearance": np.array([3.0, 2.5, np.nan, 1.25, 4.0]),
        "waypoints": path[[0, 2, 4]],
        "length": 12.3456,
        "objective": "clearance",
        "objective_value": 20.125,
        "first_path_seconds": 0.0421,
        "seconds": 1.5,
        "samples": 12345,
        "first_path_samples": 17,
        "best_samples": 900,
        "smoothed": True,
        "component": 2,
        "aspect": -1,
        "seed": 0,
        "certified": True,
        "margin": 0.0123,
        "margins": np.array([0.3, 0.2, 0.0201, 0.1, 0.4]),
    }
    fields.update(changes)
    return Plan(**fields)


def test_the_rows_say_what_the_plan_found():
    assert plan_rows(a_plan()) == [
        ("first path", "42.1 ms, after 17 samples"),
        ("total time", "1.5 s, 12,345 samples"),
        ("length", "12.35 cell widths (5 points, 1 via points)"),
        ("objective", "clearance = 20.12 (length plus the clearance penalty)"),
        ("min clearance", "1.25 cell widths"),
        ("margin", ">= 0.0123 along the whole path, certified (smallest at a pose 0.0201)"),
        ("smoothed", "yes (cubic spline)"),
        ("component", "2 (negative aspect)"),
    ]
    rows = dict(plan_rows(a_plan(min_margin=0.01)))
    assert rows["margin"].endswith("(smallest at a pose 0.0201, required >= 0.01)")
    rows = dict(plan_rows(a_plan(certified=False, margin=math.nan)))
    assert rows["margin"] == "not certified (sampled motion checks); smallest at a pose 0.0201"
    rows = dict(plan_rows(a_plan(objective="length", smoothed=False, first_path_samples=0)))
    assert rows["objective"] == "length = 20.12 (length alone)"
    assert rows["smoothed"] == "no (the piecewise-linear path)"
    assert rows["first path"].startswith("42.1 ms, before any roadmap sample")


def test_the_plan_summary_lists_the_files_under_their_directory(tmp_path):
    files = [tmp_path / "plan.csv", tmp_path / "plan.json"]
    lines = plan_summary(a_plan(), files, title="q").splitlines()
    assert lines[0] == "plan of 'q': a singularity-free path from start to goal"
    assert lines[1] == "  first path      42.1 ms, after 17 samples"
    assert lines[-1] == f"  written to      {tmp_path}: plan.csv, plan.json"
    assert len(lines) == 1 + 8 + 1


def test_the_assembly_summary_counts_the_modes_and_shows_the_mode_reached(tmp_path):
    def mode(reachable):
        return AssemblyMode(np.zeros(6), 1.0, 1, True, 1, reachable, "" if reachable else "x")

    text = assembly_summary(
        a_plan(), [mode(True), mode(False), mode(True)], [tmp_path / "a.csv"], title="m"
    )
    lines = text.splitlines()
    assert lines[0] == (
        "assembly-mode change of 'm': 3 other assembly mode(s) of the pose's legs, "
        "2 reachable without a singularity"
    )
    assert lines[1] == ("  reached         x 1, y 0, z 0; alpha 10, beta -20, gamma 30 degrees")
    assert (
        lines[-2] == "  legs            the same at both ends, to 2.0e-09 (another assembly mode)"
    )
    assert lines[2:-2] == [f"  {label:<15} {text}" for label, text in plan_rows(a_plan())]


def test_sgpgrid_plan_prints_the_figures_of_the_plan_it_wrote(plan_run):
    config, status, out = plan_run
    assert status == 0, out
    written = json.loads((config.parent / "out" / "plan.json").read_text())
    rows = dict(
        (line[2:17].strip(), line[18:]) for line in out.splitlines()[1:] if line.startswith("  ")
    )
    assert rows["total time"].endswith(f", {written['samples']:,} samples")
    assert rows["length"].startswith(f"{written['length']:.4g} cell widths ")
    assert f"({written['points']:,} points, {written['via_points']:,} via points)" in rows["length"]
    assert rows["objective"].startswith(f"margin = {written['objective_value']:.4g} ")
    assert rows["min clearance"] == f"{written['min_clearance']:.3g} cell widths"
    assert written["certified"] is True and 0 < written["margin"] <= written["min_pose_margin"]
    assert rows["margin"].startswith(f">= {written['margin']:.3g} along the whole path, cert")
    assert rows["smoothed"].startswith("yes" if written["smoothed"] else "no")
    assert rows["component"].startswith(f"{written['component']} (")
    names = rows["written to"].split(": ", 1)[1].split(", ")
    assert names == ["plan.csv", "plan.json", "plan.png", "plan_costing.png"]
    assert all((config.parent / "out" / name).is_file() for name in names)
    assert not math.isnan(written["min_clearance"]) and written["seed"] == 3


def test_the_objective_option_replaces_the_configs(plan_run, capsys):
    from sgpgrid.app.cli import main

    config = plan_run[0]
    assert main(["plan", str(config), "--quiet", "--objective", "length"]) == 0
    out = capsys.readouterr().out
    assert "  objective       length = " in out
    written = json.loads((config.parent / "out" / "plan.json").read_text())
    assert written["objective"] == "length"
    assert written["objective_value"] == pytest.approx(written["length"])
    assert "plan_costing.png" in out  # Fig. 9 compares every objective, whichever is chosen

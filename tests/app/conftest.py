"""Stores the app tests share: one small labelled store with clearance, and one plan run."""

import pytest
import yaml
from app_helpers import run_cli
from helpers import table2_config

# a query of the 9^6 grid below: both poses in the positive aspect's largest component
START = [-0.3, 1.2, 1.4, -27, 9, -9]
GOAL = [-0.6, 0.6, 0.9, -9, -24, 0]


@pytest.fixture(scope="session")
def small_store(tmp_path_factory):
    """A 7^6 store of Table 2's bounds: evaluated, labelled, with clearance and a volume
    report; returns the store's path and the config's."""
    directory = tmp_path_factory.mktemp("small")
    data = table2_config(7, name="small", output=str(directory / "out"))
    data["stages"] = ["evaluate", "label", "clearance", "volume"]
    config = directory / "small.yaml"
    config.write_text(yaml.safe_dump(data))
    status, _ = run_cli("run", config, "--quiet")
    assert status == 0
    return directory / "out" / "workspace.zarr", config


@pytest.fixture(scope="session")
def plan_run(tmp_path_factory):
    """``sgpgrid plan`` of a 9^6 config: the config's path, the exit status and the output."""
    directory = tmp_path_factory.mktemp("plan")
    data = table2_config(9, name="planned", output=str(directory / "out"))
    data["plan"] = {"start": START, "goal": GOAL, "time_limit": 0.1, "seed": 3}
    config = directory / "planned.yaml"
    config.write_text(yaml.safe_dump(data))
    status, out = run_cli("plan", config, "--quiet")
    return config, status, out

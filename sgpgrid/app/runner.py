"""Run a configuration: its stages on the store, then its analyses and reports.

The CLI is a thin shell over these functions; library users call the same ones.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sgpgrid.app.config import AssemblyConfig, Config, PlanConfig
from sgpgrid.errors import ConfigError, StoreError
from sgpgrid.planning.checks import checked_pose
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.label import label_workspace
from sgpgrid.stages.pipeline import build_workspace
from sgpgrid.store import Execution, writer_lock
from sgpgrid.workspace import Workspace, open_workspace


@dataclass
class RunResult:
    """What a run produced: the store, a summary and the files written."""

    workspace: Workspace
    summary: dict = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)


def config_record(config: Config) -> dict:
    """The resolved config as recorded in the workspace's attributes."""
    return {
        "name": config.name,
        "source": config.source,
        "output": str(config.output),
        "stages": list(config.stages),
    }


def workspace_of(config: Config) -> Workspace:
    """The config's existing store; refuses a missing store or one of another config."""
    if not config.store_path.exists():
        raise StoreError(
            f"{config.store_path}: no workspace store yet; run `sgpgrid evaluate "
            f"{config.source}` first"
        )
    return Workspace.create(
        config.store_path,
        config.mechanism,
        config.grid,
        config.chunks,
        config=config_record(config),
    )


def evaluate_config(
    config: Config, *, workers=None, progress=True, client=None, skip=True
) -> Workspace:
    """Stage ``evaluate`` of a config (``sgpgrid evaluate``)."""
    return build_workspace(
        config.mechanism,
        config.grid,
        config.store_path,
        stages=("evaluate",),
        chunks=config.chunks,
        execution=Execution(workers, progress, client),
        config=config_record(config),
        skip=skip,
    )


def label_config(config: Config, **options) -> Workspace:
    """Stage ``label`` of a config (``sgpgrid label``); needs a complete evaluation."""
    workspace = workspace_of(config)
    label_workspace(workspace, **options)
    return workspace


def clearance_config(config: Config, *, workers=None, progress=True, client=None) -> Workspace:
    """Stage ``clearance`` of a config (``sgpgrid clearance``); needs a complete evaluation."""
    workspace = workspace_of(config)
    clearance(workspace, workers=workers, progress=progress, client=client)
    return workspace


def prepare_for_planning(config: Config, *, workers=None, progress=True, client=None) -> Workspace:
    """Run whichever of evaluate, label and clearance the config's store still lacks."""
    execution = Execution(workers, progress, client)
    workspace = build_workspace(
        config.mechanism,
        config.grid,
        config.store_path,
        chunks=config.chunks,
        execution=execution,
        config=config_record(config),
    )
    clearance(workspace, workers=workers, progress=progress, client=client)
    return workspace


def plan_config(
    config: Config, *, workers=None, progress=True, client=None, start=None, goal=None
) -> list:
    """Stage ``plan``: the config's query (or ``start``/``goal``), its files and figures."""
    from sgpgrid.app.reports import plan_report

    settings = config.plan or PlanConfig()
    start = start if start is not None else settings.start
    goal = goal if goal is not None else settings.goal
    if start is None or goal is None:
        raise ConfigError(f"{config.source}: plan: give a start and a goal (or --start, --goal)")
    for name, pose in (("start", start), ("goal", goal)):
        checked_pose(config, pose, name)  # before any stage runs: nothing written for bad input
    workspace = prepare_for_planning(config, workers=workers, progress=progress, client=client)
    return plan_report(workspace, config.output, settings, start, goal, title=config.name)


def assembly_config(
    config: Config, *, workers=None, progress=True, client=None, pose=None, target=None
) -> list:
    """Stage ``assembly``: an assembly-mode change from the config's pose (or ``pose``)."""
    from sgpgrid.app.reports import assembly_report

    settings = config.assembly or AssemblyConfig()
    pose = pose if pose is not None else settings.pose
    target = target if target is not None else settings.target
    if pose is None:
        raise ConfigError(f"{config.source}: assembly: give a pose (or --pose)")
    checked_pose(config, pose, "pose")
    if target is not None:
        checked_pose(config, target, "target")
    workspace = prepare_for_planning(config, workers=workers, progress=progress, client=client)
    return assembly_report(workspace, config.output, settings, pose, target, title=config.name)


def volume_config(config: Config, *, workers=None, progress=True, client=None) -> list:
    """Stage ``volume``: volumes and cell counts by aspect, as JSON and markdown."""
    from sgpgrid.app.reports import volume_report

    execution = Execution(workers, progress, client)
    return volume_report(workspace_of(config), config.output, execution)


def figures_config(config: Config, *, workers=None, progress=True, client=None) -> list:
    """Stage ``figures``: PNG figures of the position workspace (paper Figs. 5-6)."""
    from sgpgrid.app.reports import figure_report

    execution = Execution(workers, progress, client)
    return figure_report(workspace_of(config), config.output, _title(config), execution)


def _title(config: Config) -> str:
    grid = config.grid
    if grid.ndim == 3:
        angles = ", ".join(f"{np.degrees(a):.0f}" for a in grid.orientation)
        return f"{config.name}: n = {grid.n[0]}, fixed orientation ({angles}) degrees"
    half = np.degrees(grid.upper[3])
    return f"{config.name}: n = {grid.n[0]}, orientation within +-{half:.0f} degrees"


STAGE_FUNCTIONS = {
    "evaluate": evaluate_config,
    "label": label_config,
    "clearance": clearance_config,
    "plan": plan_config,
    "assembly": assembly_config,
    "volume": volume_config,
    "figures": figures_config,
}


def repair_damage(store: Path, *, log=print) -> list[str]:
    """Find damage in an existing store (records and chunk presence, no chunk read) and mark
    it for recomputation; the lines logged. Nothing happens if there is no store yet."""
    from sgpgrid.stages.verify import repair, verify

    if not (Path(store) / "zarr.json").exists():
        return []
    workspace = open_workspace(store)
    with writer_lock(workspace.store):
        found = verify(workspace, checksums=False, progress=False)
        if found.intact:
            return []
        lines = [found.report(limit=5), *repair(workspace, found.damage)]
    for line in lines:
        log(line)
    log("recomputing what was damaged")
    return lines


def run_config(config: Config, *, workers=None, progress=True, client=None) -> RunResult:
    """Run every stage of ``config`` in order; write ``summary.json`` into its output.

    The store's writer lock is held for the whole run."""
    with writer_lock(config.store_path, client=client):
        return _run_stages(config, workers=workers, progress=progress, client=client)


def _run_stages(config: Config, *, workers, progress, client) -> RunResult:
    timings = {}
    files = []
    for stage in config.stages:
        start = time.perf_counter()
        produced = STAGE_FUNCTIONS[stage](config, workers=workers, progress=progress, client=client)
        if isinstance(produced, list):
            files.extend(produced)
        timings[stage] = round(time.perf_counter() - start, 3)
    workspace = workspace_of(config)
    result = RunResult(workspace, files=files)
    result.summary = {
        "name": config.name,
        "store": str(config.store_path),
        "grid": list(config.grid.shape),
        "seconds": timings,
        "stages": workspace.stages,
    }
    summary_path = config.output / "summary.json"
    summary_path.write_text(json.dumps(result.summary, indent=2) + "\n")
    result.files.append(summary_path)
    return result

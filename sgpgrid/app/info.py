"""``sgpgrid info``: a store's definition, its stages and its volumes, read without writing.

:func:`info_record` gathers everything as a JSON-ready dict (``sgpgrid info --json``);
:func:`info_text` lays the same record out as tables for people. The stage list comes from
the stage registry (:func:`~sgpgrid.stages.pipeline.stage_status`), so a new stage shows up
here with its figures without an edit.
"""

from __future__ import annotations

import math

from sgpgrid.errors import StoreDamagedError
from sgpgrid.workspace import Workspace

ASPECTS = ((1, "positive"), (-1, "negative"))
_STATUS_WORDS = {"complete": "complete", "partial": "partial", "absent": "not run"}


def info_record(workspace: Workspace) -> dict:
    """Everything ``sgpgrid info`` shows, as a JSON-ready dict; nothing is written.

    Keys: ``store``, ``format``, ``version``, ``mechanism``, ``grid``, ``chunks``,
    ``config``, ``stages`` (one entry per registered stage: ``name``, ``description``,
    ``status`` (complete, partial or absent), ``ready``, ``depends``, ``command``, ``seconds``,
    ``figures``), ``volumes`` (per aspect, None where the store does not hold the figure)
    and ``check`` (the quick verification: ``intact`` and ``damage`` lines).
    """
    from sgpgrid.stages import registry
    from sgpgrid.stages.pipeline import stage_status
    from sgpgrid.stages.verify import verify

    grid = workspace.grid
    config = dict(workspace.meta.get("config") or {})
    stages = []
    for status in stage_status(workspace):
        figures = {
            k: v for k, v in status.record.items() if k not in ("complete", "seconds_last_run")
        }
        stages.append(
            {
                "name": status.name,
                "description": status.description,
                "status": status.status,
                "ready": status.ready,
                "depends": list(status.depends),
                "command": _command(registry.get(status.name).command, workspace, config),
                "seconds": _seconds(status.record.get("seconds_last_run")),
                "figures": figures,
            }
        )
    found = verify(workspace, checksums=False, progress=False)
    damage = [str(d) for d in found.damage]
    try:
        figures_by_aspect = volumes(workspace)
    except StoreDamagedError as exc:  # a damaged table or projection: reported, not raised
        figures_by_aspect = volumes(workspace, records_only=True)
        damage.append(f"volumes: {exc}")
    return {
        "store": workspace.location,
        "format": workspace.meta.get("format"),
        "version": workspace.meta.get("version"),
        "mechanism": {
            "name": workspace.mechanism.name,
            "leg_limits": [workspace.mechanism.leg_min, workspace.mechanism.leg_max],
        },
        "grid": {"axes": list(grid.axes), **grid.to_dict(), "cells": grid.size},
        "chunks": {"shape": list(workspace.chunks), "count": len(workspace.all_chunks())},
        "config": config,
        "stages": stages,
        "volumes": figures_by_aspect,
        "check": {"intact": not damage, "damage": damage},
    }


def _command(command: str, workspace: Workspace, config: dict) -> str:
    """A stage's command with the store's location (and its config's source) filled in."""
    command = command.replace("STORE", workspace.location)
    source = config.get("source")
    return command.replace("CONFIG", source) if source and source != "<api>" else command


def _seconds(value) -> float | None:
    """A stage's seconds: the one figure, or the sum of its passes'."""
    if isinstance(value, dict):
        value = sum(v for v in value.values() if isinstance(v, int | float))
    return float(value) if isinstance(value, int | float) else None


def volumes(workspace: Workspace, *, records_only: bool = False) -> dict:
    """Per aspect: cells, components, the largest component's cells and the position
    workspace (cells and volume, all cells and the largest component's), from the records
    and the recorded projection; None where the store does not hold a figure (computing it
    would read every chunk: ``sgpgrid run CONFIG`` with the volume stage does).

    With ``records_only``, only the stage records are read (not the component table nor
    the projection)."""
    keys = (
        "cells", "components", "largest_component_cells", "position_cells",
        "position_volume", "largest_position_cells", "largest_position_volume",
    )  # fmt: skip
    out = {name: dict.fromkeys(keys) for _, name in ASPECTS}
    evaluated = workspace.stages.get("evaluate", {})
    if not evaluated.get("complete"):
        return out
    cell_volume = workspace.grid.cell_volume
    for _, name in ASPECTS:
        out[name]["cells"] = int(evaluated.get(name, 0))
    labelled = workspace.stage_complete("label") and not records_only
    if labelled:
        from sgpgrid.analysis import grid_summary

        summary = grid_summary(workspace)
        for _, name in ASPECTS:
            out[name]["components"] = summary[name]["components"]
            out[name]["largest_component_cells"] = summary[name]["largest"]
    masks = _recorded_masks(workspace, labelled)
    for _, name in ASPECTS:
        row = out[name]
        if workspace.grid.ndim == 3:  # the grid is position space itself
            row["position_cells"] = row["cells"]
            row["largest_position_cells"] = row["largest_component_cells"]
        elif masks is not None:
            row["position_cells"] = masks.cells(name)
            row["largest_position_cells"] = masks.cells(f"largest_{name}")
        for cells, volume in (
            ("position_cells", "position_volume"),
            ("largest_position_cells", "largest_position_volume"),
        ):
            if row[cells] is not None:
                row[volume] = row[cells] * cell_volume
    return out


def _recorded_masks(workspace: Workspace, labelled: bool):
    """The position projection the labelling recorded (a read of one small array), or None."""
    if workspace.grid.ndim == 3 or not labelled:
        return None
    if not workspace.stages["label"].get("projection"):
        return None
    from sgpgrid.analysis import position_masks

    return position_masks(workspace, progress=False)


# -- the text ---------------------------------------------------------------------------------


def info_text(record: dict) -> str:
    """The record of :func:`info_record` as tables: the store, its stages, its volumes."""
    lines = _definition_lines(record)
    lines += ["", *_stage_table(record["stages"])]
    lines += ["", *_volume_table(record)]
    lines.append("")
    check = record["check"]
    if check["intact"]:
        lines.append(
            f"records and chunk files: consistent (`sgpgrid verify {record['store']}` also "
            "reads every chunk)"
        )
    else:
        lines.append(f"DAMAGED: {len(check['damage'])} problem(s)")
        lines += [f"  {d}" for d in check["damage"][:5]]
        if len(check["damage"]) > 5:
            lines.append(f"  ... and {len(check['damage']) - 5} more")
        lines.append(f"run `sgpgrid verify --repair {record['store']}`, then the config again")
    following = _next_stage(record["stages"])
    if following is not None and check["intact"]:
        lines.append(f"next: `{following['command']}` adds stage {following['name']!r}")
    return "\n".join(lines)


def _definition_lines(record: dict) -> list[str]:
    grid, mech = record["grid"], record["mechanism"]
    legs = mech["leg_limits"]
    shape = grid["n"]
    cells = f"{' x '.join(map(str, shape))} = {grid['cells']:,} cells"
    bounds = []
    for axis, (lo, hi) in enumerate(zip(grid["lower"], grid["upper"], strict=True)):
        name = ("x", "y", "z", "alpha", "beta", "gamma")[axis]
        if axis >= 3:
            lo, hi = math.degrees(lo), math.degrees(hi)
        bounds.append(f"{name} [{lo:.4g}, {hi:.4g}]")
    where = ", ".join(bounds) + (" (angles in degrees)" if len(shape) == 6 else "")
    if len(shape) == 3:
        angles = ", ".join(f"{math.degrees(a):.4g}" for a in grid.get("orientation", (0, 0, 0)))
        where += f"; orientation fixed at ({angles}) degrees"
    chunks = record["chunks"]
    config = record["config"]
    lines = [
        f"store      {record['store']} (store format {record['format']}, "
        f"written by sgpgrid {record['version']})",
        f"mechanism  {mech['name']}, legs {legs[0]:.7g} to {legs[1]:.7g}",
        f"grid       {cells}",
        f"bounds     {where}",
        f"chunks     {' x '.join(map(str, chunks['shape']))} ({chunks['count']:,} chunks)",
    ]
    if config.get("name"):
        lines.append(f"config     {config['name']!r} from {config.get('source', '?')}")
    return lines


def _stage_table(stages: list[dict]) -> list[str]:
    rows = [
        [
            s["name"],
            _STATUS_WORDS.get(s["status"], s["status"]),
            "-" if s["seconds"] is None else f"{s['seconds']:.3f}",
            figures_text(s["figures"]) or "-",
        ]
        for s in stages
    ]
    return _table(["stage", "status", "seconds", "figures"], rows, right=(2,))


def figures_text(figures: dict) -> str:
    """A stage record's figures as ``name value`` pairs (``chunks_skipped 1``)."""
    parts = []
    for key, value in figures.items():
        if isinstance(value, dict):
            value = ", ".join(f"{k} {_value(v)}" for k, v in value.items())
            parts.append(f"{key.replace('_', ' ')} ({value})")
        else:
            parts.append(f"{key.replace('_', ' ')} {_value(value)}")
    return ", ".join(parts)


def _value(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _volume_table(record: dict) -> list[str]:
    def cell(value, volume=False):
        if value is None:
            return "-"
        return f"{value:.6g}" if volume else f"{value:,}"

    rows = []
    for _, name in ASPECTS:
        v = record["volumes"][name]
        rows.append(
            [
                name,
                cell(v["cells"]),
                cell(v["components"]),
                cell(v["largest_component_cells"]),
                cell(v["position_cells"]),
                cell(v["position_volume"], volume=True),
                cell(v["largest_position_volume"], volume=True),
            ]
        )
    header = [
        "aspect", "cells", "components", "largest", "position cells", "volume", "largest's",
    ]  # fmt: skip
    lines = _table(header, rows, right=tuple(range(1, 7)))
    lines += [
        "cells: of the grid; largest: the largest component's cells; position cells and volume:",
        "their projection onto x, y, z (paper Tables 1-3; volume in length units cubed), of",
        "every component and of the largest alone; -: not in the store yet",
    ]
    return lines


def _table(header: list[str], rows: list[list[str]], right=()) -> list[str]:
    """Plain-text columns: left-aligned except the columns in ``right``."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def line(cells):
        return "  ".join(
            c.rjust(w) if i in right else c.ljust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    return [line(header), *map(line, rows)]


def _next_stage(stages: list[dict]) -> dict | None:
    """The first stage not complete whose dependencies are complete."""
    for stage in stages:
        if stage["status"] != "complete" and stage["ready"]:
            return stage
    return None

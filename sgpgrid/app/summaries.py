"""What the commands print: short summaries of a plan and of an assembly-mode change, and the
``info`` of a store (a table for people, a JSON record for machines).

Each summary is built from the objects the API returns (:class:`~sgpgrid.planning.Plan`, the
stage statuses of :func:`~sgpgrid.stages.pipeline.stage_status`), so the command line shows
exactly what a library user gets.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

OBJECTIVE_WORDS = {
    "margin": "length plus the singularity-margin penalty",
    "clearance": "length plus the clearance penalty",
    "length": "length alone",
}
_LABEL_WIDTH = 15  # the summaries' left column


# -- plans ------------------------------------------------------------------------------------


def plan_rows(plan) -> list[tuple[str, str]]:
    """The figures of a plan, as (label, text) rows, in the order they are printed."""
    points, via = int(plan.path.shape[0]), int(plan.waypoints.shape[0]) - 2
    words = OBJECTIVE_WORDS.get(plan.objective, plan.objective)
    first = (
        "before any roadmap sample (the direct motion or the lattice guide)"
        if plan.first_path_samples == 0
        else f"after {plan.first_path_samples:,} samples"
    )
    rows = [
        ("first path", f"{_seconds(plan.first_path_seconds)}, {first}"),
        ("total time", f"{_seconds(plan.seconds)}, {plan.samples:,} samples"),
        ("length", f"{plan.length:.4g} cell widths ({points:,} points, {via:,} via points)"),
        ("objective", f"{plan.objective} = {plan.objective_value:.4g} ({words})"),
        ("min clearance", f"{plan.min_clearance:.3g} cell widths"),
        ("margin", _margin_text(plan)),
        ("smoothed", "yes (cubic spline)" if plan.smoothed else "no (the piecewise-linear path)"),
        ("component", f"{plan.component} ({_aspect_name(plan.aspect)} aspect)"),
    ]
    return rows


def plan_summary(plan, files, *, title: str) -> str:
    """``sgpgrid plan``'s summary: what it found and the files it wrote."""
    lines = [f"plan of {title!r}: a singularity-free path from start to goal"]
    lines += _rows(plan_rows(plan))
    lines += _files(files)
    return "\n".join(lines)


def assembly_summary(plan, modes, files, *, title: str) -> str:
    """``sgpgrid assembly``'s summary: the modes found, the motion planned, the files."""
    reachable = sum(1 for m in modes if m.reachable)
    lines = [
        f"assembly-mode change of {title!r}: {len(modes)} other assembly mode(s) of the "
        f"pose's legs, {reachable} reachable without a singularity"
    ]
    spread = float(np.abs(plan.legs[0] - plan.legs[-1]).max())
    rows = [("reached", _pose_text(plan.path[-1])), *plan_rows(plan)]
    rows.append(("legs", f"the same at both ends, to {spread:.1e} (another assembly mode)"))
    lines += _rows(rows)
    lines += _files(files)
    return "\n".join(lines)


def _margin_text(plan) -> str:
    """The singularity margin: the certified bound along the path, or why there is none."""
    at_poses = f"smallest at a pose {plan.min_pose_margin:.3g}"
    band = f", required >= {plan.min_margin:.3g}" if plan.min_margin > 0 else ""
    if not plan.certified:
        return f"not certified (sampled motion checks); {at_poses}"
    return f">= {plan.margin:.3g} along the whole path, certified ({at_poses}{band})"


def _pose_text(pose) -> str:
    x, y, z = (float(v) for v in pose[:3])
    a, b, g = (math.degrees(float(v)) for v in pose[3:])
    return f"x {x:.4g}, y {y:.4g}, z {z:.4g}; alpha {a:.4g}, beta {b:.4g}, gamma {g:.4g} degrees"


def _seconds(value: float) -> str:
    return f"{value * 1000:.3g} ms" if value < 1 else f"{value:.3g} s"


def _aspect_name(aspect: int) -> str:
    return {1: "positive", -1: "negative"}.get(int(aspect), str(aspect))


def _rows(rows) -> list[str]:
    return [f"  {label:<{_LABEL_WIDTH}} {text}" for label, text in rows]


def _files(files) -> list[str]:
    """The files written, under their common directory."""
    files = [Path(f) for f in files]
    if not files:
        return ["  no files written"]
    directories = {f.parent for f in files}
    if len(directories) == 1:
        return [
            f"  {'written to':<{_LABEL_WIDTH}} {files[0].parent}: "
            + ", ".join(f.name for f in files)
        ]
    return [f"  {'written':<{_LABEL_WIDTH}} " + ", ".join(str(f) for f in files)]

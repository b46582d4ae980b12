"""Figures of planned trajectories: task space, joint space and det B (paper Figs. 7-9)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from sgpgrid._png import DPI, save_png

_POSITION = ("x", "y", "z")
_ANGLES = ("alpha", "beta", "gamma")


def trajectory_figure(plan, path, *, title: str):
    """Task space (position, orientation), joint space and det B along one plan (Fig. 7/8)."""
    fig = Figure(figsize=(12, 8), dpi=DPI)
    axes = fig.subplots(2, 2)
    steps = np.arange(plan.path.shape[0])
    for i, name in enumerate(_POSITION):
        axes[0, 0].plot(steps, plan.path[:, i], label=name)
    _label(axes[0, 0], "(a) task space: position", "unit")
    for i, name in enumerate(_ANGLES):
        axes[0, 1].plot(steps, np.degrees(plan.path[:, 3 + i]), label=name)
    _label(axes[0, 1], "(b) task space: orientation", "degrees")
    for i in range(6):
        axes[1, 0].plot(steps, plan.legs[:, i], label=f"leg {i + 1}")
    _label(axes[1, 0], "(c) joint space: leg lengths", "unit")
    axes[1, 1].plot(steps, plan.det_b, color="black")
    axes[1, 1].axhline(0.0, color="grey", linewidth=0.8)
    _label(axes[1, 1], "(d) det B along the path (one sign: singularity-free)", "det B")
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def costing_figure(costed, uncosted, path, *, title: str):
    """det B along two plans of the same query under two objectives, e.g. the clearance one
    and the length alone (paper Fig. 9); each curve is labelled with its plan's objective."""
    fig = Figure(figsize=(9, 5), dpi=DPI)
    ax = fig.subplots()
    for plan in (costed, uncosted):
        t = np.linspace(0.0, 1.0, plan.det_b.size)
        ax.plot(
            t,
            plan.det_b,
            label=f"objective {plan.objective!r}: length {plan.length:.1f} cells, "
            f"min clearance {plan.min_clearance:.2f}",
        )
    ax.axhline(0.0, color="grey", linewidth=0.8)
    _label(ax, title, "det B")
    ax.set_xlabel("path parameter (start = 0, goal = 1)")
    fig.tight_layout()
    return save_png(fig, path)


def _label(ax, title: str, unit: str) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("time step")
    ax.set_ylabel(unit)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")

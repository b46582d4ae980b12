"""Figures of planned trajectories: task space, joint space and det B (paper Figs. 7-9), and
det B with the singularity margin along the plans of one query under each objective (Fig. 9
redone)."""

from __future__ import annotations

import numpy as np
from matplotlib import ticker
from matplotlib.figure import Figure

from sgpgrid._png import DPI, save_png
from sgpgrid.planning.objective import OBJECTIVES

CANDIDATES = 6  # pairs tried for the second query of the objectives figure
SCREEN_SAMPLES = 200  # the length-only budget of each candidate (samples: deterministic)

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


_COLOURS = {"margin": "tab:blue", "clearance": "tab:orange", "length": "tab:green"}


def objectives_figure(queries, spacing, path, *, title: str):
    """det B and the margin along the plans of each query, one curve per objective (paper
    Fig. 9 redone, with the certified margin).

    Parameters
    ----------
    queries : list of (str, str, dict)
        Each query's label, a line about it (its poses, or that every objective took the
        direct motion) and its plans by objective name.
    spacing : array_like, 6 values
        The grid's cell widths: the curves are drawn against the arc length in cell widths.
    path : path-like
        The PNG to write.
    title : str
    """
    rows = len(queries)
    fig = Figure(figsize=(13, 4.6 * rows + 0.5), dpi=DPI)
    axes = fig.subplots(rows, 2, squeeze=False)
    spacing = np.asarray(spacing, np.float64)
    for row, (label, note, plans) in enumerate(queries):
        det_ax, margin_ax = axes[row]
        lowest = np.inf
        for name, plan in plans.items():
            colour = _COLOURS.get(name)
            s = _arc_length(plan.path, spacing)
            det_ax.plot(s, plan.det_b, color=colour, label=_legend(name, plan))
            margin_ax.plot(s, plan.margins, color=colour, label=_legend(name, plan))
            if np.isfinite(plan.margin):
                margin_ax.axhline(plan.margin, color=colour, linestyle=":", linewidth=1.4)
            lowest = min(lowest, _lowest(plan))
        det_ax.axhline(0.0, color="grey", linewidth=0.8)
        # a log scale: what matters is how near zero a path comes, over decades
        margin_ax.set_yscale("log")
        margin_ax.yaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
        margin_ax.yaxis.set_major_formatter(ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        margin_ax.yaxis.set_minor_formatter(ticker.NullFormatter())
        if np.isfinite(lowest) and lowest > 0:
            margin_ax.set_ylim(bottom=lowest / 1.5)
        _label(det_ax, f"{label}: det B (one sign: singularity-free)\n{note}", "det B")
        _label(
            margin_ax,
            f"{label}: margin 1 / ||K_n^-1||, dotted: its certified lower bound\n{note}",
            "margin (log scale)",
        )
        for ax in (det_ax, margin_ax):
            ax.set_xlabel("arc length (cell widths)")
    fig.suptitle(title)
    fig.tight_layout()
    return save_png(fig, path)


def _lowest(plan) -> float:
    values = np.concatenate([plan.margins, [plan.margin]])
    values = values[np.isfinite(values) & (values > 0)]
    return float(values.min()) if values.size else np.inf


def objective_queries(workspace, start, goal, plan, *, time_limit: float, **options):
    """The queries of :func:`objectives_figure`: ``start -> goal`` planned under every
    objective (``plan`` is one of them, already made), and, if every objective gave the
    direct motion, a second query where they differ.

    The second query joins the nodes of two well-conditioned cells of the same component,
    drawn with the plan's seed: of :data:`CANDIDATES` pairs whose direct motion is not
    valid, the one whose length-only path comes nearest a singularity relative to its two
    ends (the most room for an objective to keep away). Returns ``(label, note, plans)``
    per query, as :func:`objectives_figure` takes them.

    ``options`` are :class:`~sgpgrid.planning.Planner`'s (``min_margin``, the weights,
    ``progress``); every plan gets ``time_limit``.
    """
    from sgpgrid.planning.planner import Planner
    from sgpgrid.planning.validity import Validity

    validity = Validity(
        workspace,
        plan.component,
        min_margin=plan.min_margin,
        certify=plan.certified,
        progress=options.get("progress", True),
    )

    def solve(name, a, b, **budget):
        planner = Planner(workspace, validity=validity, objective=name, seed=plan.seed, **options)
        return planner.solve(a, b, **(budget or {"time_limit": time_limit}))

    first = {name: plan if name == plan.objective else solve(name, start, goal)
             for name in OBJECTIVES}  # fmt: skip
    poses = f"{_pose_text(start)} -> {_pose_text(goal)}"
    if any(p.waypoints.shape[0] > 2 for p in first.values()):
        return [("query", poses, first)]
    direct = f"{poses}\nthe direct motion for every objective: the curves coincide"
    queries = [("query", direct, first)]
    pair = _contrasting_pair(
        validity,
        plan.seed,
        lambda a, b: solve("length", a, b, time_limit=1e9, max_samples=SCREEN_SAMPLES),
    )
    if pair is not None:
        a, b = pair
        second = {name: solve(name, a, b) for name in OBJECTIVES}
        queries.append(("second query", f"{_pose_text(a)} -> {_pose_text(b)}", second))
    return queries


def _contrasting_pair(validity, seed: int, by_length):
    """Of :data:`CANDIDATES` drawn pairs of well-conditioned cell nodes (margin in the
    component's top quarter) not joined by a valid direct motion, the one whose length-only
    path's smallest margin is the smallest share of its ends'."""
    margins = validity.cell_margins
    good = np.flatnonzero(margins >= np.quantile(margins, 0.75))
    rng = np.random.default_rng(seed)
    best, best_share, tried = None, np.inf, 0
    for _ in range(100 * CANDIDATES):  # most draws are kept: this bound is never reached
        if tried == CANDIDATES:
            break
        a, b = validity.cell_poses(rng.choice(good, 2))
        if not (validity.is_valid(a) and validity.is_valid(b)) or validity.motion_valid(a, b):
            continue
        tried += 1
        found = by_length(a, b)
        low = found.margin if np.isfinite(found.margin) else found.min_pose_margin
        share = low / min(validity.margin(a), validity.margin(b))
        if share < best_share:
            best, best_share = (a, b), share
    return best


def _pose_text(pose) -> str:
    x, y, z = pose[:3]
    angles = ", ".join(f"{v:.0f}" for v in np.degrees(pose[3:]))
    return f"({x:.2g}, {y:.2g}, {z:.2g}; {angles} deg)"


def _arc_length(path: np.ndarray, spacing: np.ndarray) -> np.ndarray:
    steps = np.linalg.norm(np.diff(path / spacing, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _legend(name: str, plan) -> str:
    bound = f"margin >= {plan.margin:.3g}" if np.isfinite(plan.margin) else "not certified"
    return f"{name}: length {plan.length:.1f} cells, {bound}"


def _label(ax, title: str, unit: str) -> None:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("time step")
    ax.set_ylabel(unit)
    ax.grid(True, alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="best")

"""The figures of a sweep: each measure against each parameter, heat maps, Pareto fronts.

Every function draws on its own :class:`matplotlib.figure.Figure` with an Agg canvas (never
``pyplot``) and writes one PNG of exactly ``figsize * DPI`` pixels by create-and-rename
(:func:`sgpgrid._png.save_png`), creating its directory. Designs that are not ok are never
drawn; the title counts them.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from sgpgrid._png import DPI
from sgpgrid.app.sweep._checks import (
    check_dataset,
    check_measure,
    measure_values,
    not_shown,
    output_directory,
)
from sgpgrid.app.sweep._drawing import nan_reduce, no_data, safe_name, write_png
from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.app.sweep.heatmap import heat_map
from sgpgrid.app.sweep.measures import MEASURES
from sgpgrid.app.sweep.pareto import best_designs, design_label, pareto_front

FEW_VALUES = 6  # a second grid parameter with at most this many values: one line per value
PARETO_FIGSIZE = (10.0, 6.0)
HEAT_MAP_MEASURES = ("volume_positive", "volume_negative")
PARETO_PAIRS = (
    ("volume_positive", "volume_negative", "pareto_volume.png"),
    ("volume_largest_positive", "volume_largest_negative", "pareto_largest.png"),
)


def measures_figsize(n_panels: int) -> tuple[float, float]:
    """Size in inches of one figure of :func:`measure_figures` with ``n_panels`` measures."""
    columns = min(4, max(n_panels, 1))
    rows = -(-max(n_panels, 1) // columns)
    return (3.4 * columns, 2.8 * rows + 0.7)


def _measure_names(dataset: SweepDataset, measures) -> list[str]:
    if measures is None:
        measures = [m for m in MEASURES if m in dataset.measures and m != "seconds"]
        measures += ["seconds"] * ("seconds" in dataset.measures)
    elif isinstance(measures, str):
        measures = [measures]
    return [check_measure(dataset, m) for m in measures]


def measure_figures(dataset: SweepDataset, directory, measures=None) -> list[Path]:
    """One figure per parameter: a panel per measure against that parameter.

    Parameters
    ----------
    dataset : SweepDataset
    directory : str or Path
        Where to write ``measures_vs_<parameter>.png`` (created if missing).
    measures : sequence of str, optional
        The measures to draw, one panel each; default every measure the dataset holds,
        ``seconds`` last.

    Returns
    -------
    list of Path
        The PNGs, in the order of the parameters; each :func:`measures_figsize` times
        :data:`~sgpgrid._png.DPI` pixels.

    Raises
    ------
    InputError
        For an unknown measure or a directory that cannot be created or written.

    Notes
    -----
    A grid sweep: the measure along the parameter; with one other parameter of at most
    :data:`FEW_VALUES` values, one line per value of it; with other parameters otherwise, the
    median over them and their min-max band. A sample: every ok design as a point, and a
    running median (medians of consecutive groups of designs along the parameter).

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.figures import measure_figures
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> r = np.linspace(1.0, 2.0, 5)
    >>> ds = SweepDataset(
    ...     dims=("base_radius",), parameters=("base_radius",),
    ...     paths={"base_radius": "mechanism.base_radius"}, values={"base_radius": r},
    ...     coords={"base_radius": r}, measures={m: r**2 for m in MEASURES},
    ...     status=np.array(["ok"] * 4 + ["degenerate"]), reason=np.array([""] * 4 + ["legs"]))
    >>> [p.name for p in measure_figures(ds, tempfile.mkdtemp())]
    ['measures_vs_base_radius.png']
    """
    dataset = check_dataset(dataset)
    names = _measure_names(dataset, measures)
    directory = output_directory(directory)
    paths = []
    for parameter in dataset.parameters:
        fig = Figure(figsize=measures_figsize(len(names)), dpi=DPI, layout="constrained")
        columns = min(4, max(len(names), 1))
        for k, name in enumerate(names):
            ax = fig.add_subplot(-(-len(names) // columns), columns, k + 1)
            _measure_panel(ax, dataset, parameter, name, legend=k == 0)
        title = f"measures against {parameter} ({dataset.label(parameter)})"
        fig.suptitle("\n".join(t for t in (title, not_shown(dataset)) if t), fontsize=11)
        paths.append(write_png(fig, directory / f"measures_vs_{safe_name(parameter)}.png"))
    return paths


def _measure_panel(ax, dataset: SweepDataset, parameter: str, name: str, legend: bool) -> None:
    values = measure_values(dataset, name)
    ax.set_title(textwrap.fill(dataset.label(name), 44), fontsize=7)
    ax.set_xlabel(parameter, fontsize=7)
    ax.tick_params(labelsize=6)
    ax.grid(True, alpha=0.3)
    if not np.isfinite(values).any():
        no_data(ax, "no ok design with a value")
        return
    if dataset.is_grid and parameter in dataset.dims:
        _grid_lines(ax, dataset, parameter, values, legend)
    else:
        _design_scatter(ax, np.ravel(dataset.values[parameter]), values.ravel())


def _grid_lines(ax, dataset, parameter, values, legend) -> None:
    axis = dataset.dims.index(parameter)
    coords = np.asarray(dataset.coords[parameter], dtype=np.float64)
    order = np.argsort(coords, kind="stable")
    values = np.moveaxis(values, axis, 0)[order].reshape(len(coords), -1)
    coords = coords[order]
    others = [d for d in dataset.dims if d != parameter]
    if len(others) == 1 and len(dataset.coords[others[0]]) <= FEW_VALUES:
        other = others[0]
        for k, v in enumerate(np.asarray(dataset.coords[other], dtype=np.float64)):
            ax.plot(coords, values[:, k], "o-", ms=3, lw=1, label=f"{other}={v:.4g}")
        if legend:
            ax.legend(fontsize=6)
        return
    if others:
        low, high = (nan_reduce(f, values, 1) for f in (np.nanmin, np.nanmax))
        band = np.isfinite(low)
        ax.fill_between(coords[band], low[band], high[band], alpha=0.25, label="min-max")
        median = nan_reduce(np.nanmedian, values, 1)
        ax.plot(coords, median, "o-", ms=3, lw=1, label=f"median over {', '.join(others)}")
        if legend:
            ax.legend(fontsize=6)
        return
    ax.plot(coords, values[:, 0], "o-", ms=3, lw=1)


def _design_scatter(ax, xs, values) -> None:
    xs = np.asarray(xs, dtype=np.float64)
    keep = np.isfinite(xs) & np.isfinite(values)
    xs, values = xs[keep], values[keep]
    ax.scatter(xs, values, s=8, alpha=0.6, linewidths=0)
    if xs.size >= 8:
        order = np.argsort(xs, kind="stable")
        groups = np.array_split(order, int(np.clip(xs.size // 5, 2, 20)))
        mx = [np.median(xs[g]) for g in groups]
        my = [np.median(values[g]) for g in groups]
        ax.plot(mx, my, "-", color="tab:red", lw=1.2, label="running median")


def pareto_figure(
    dataset: SweepDataset,
    path,
    x: str = "volume_positive",
    y: str = "volume_negative",
    count: int = 8,
) -> Path:
    """The Pareto front of two measures (both maximised), its best designs named.

    Parameters
    ----------
    dataset : SweepDataset
    path : str or Path
        The PNG to write (:data:`PARETO_FIGSIZE` times :data:`~sgpgrid._png.DPI` pixels); its
        directory is created.
    x, y : str
        Two measures (e.g. ``volume_largest_positive``, ``volume_largest_negative``).
    count : int
        At most this many designs of the front are named (:func:`best_designs`: spread along
        it).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        For an unknown measure, a ``count`` below 1 or a path that cannot be written.

    Notes
    -----
    Every ok design with both measures is a grey point; the front (:func:`pareto_front`) is
    joined in red; each named design carries a number, and the key
    beside the axes gives its parameter values and its ``(x, y)``.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.figures import pareto_figure
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> r = np.linspace(1.0, 2.0, 5)
    >>> measures = {m: np.zeros(5) for m in MEASURES}
    >>> measures["volume_positive"], measures["volume_negative"] = r, (2 - r) * r
    >>> ds = SweepDataset(
    ...     dims=("base_radius",), parameters=("base_radius",),
    ...     paths={"base_radius": "mechanism.base_radius"}, values={"base_radius": r},
    ...     coords={"base_radius": r}, measures=measures,
    ...     status=np.array(["ok"] * 5), reason=np.array([""] * 5))
    >>> pareto_figure(ds, tempfile.mkdtemp() + "/pareto.png").name
    'pareto.png'
    """
    best = best_designs(dataset, x, y, count)  # checks the dataset, the measures and count
    xs, ys = measure_values(dataset, x).ravel(), measure_values(dataset, y).ravel()
    front = pareto_front(xs, ys, np.ravel(dataset.ok))
    drawn = np.isfinite(xs) & np.isfinite(ys)
    fig = Figure(figsize=PARETO_FIGSIZE, dpi=DPI, layout="constrained")
    ax, key = fig.subplots(1, 2, width_ratios=(3.0, 1.4))
    key.axis("off")
    if front.size:
        ax.scatter(xs[drawn], ys[drawn], s=12, color="0.6", linewidths=0, label="designs")
        ax.plot(xs[front], ys[front], "o-", color="tab:red", ms=4, lw=1.2, label="Pareto front")
        lines = []
        for k, design in enumerate(best, start=1):
            ax.annotate(
                str(k),
                (design.x, design.y),
                xytext=(5, 5),
                textcoords="offset points",
                fontsize=8,
                fontweight="bold",
            )
            name = design_label(dataset, design.index, separator="\n    ")
            lines.append(f"{k}  {name}\n    ({design.x:.4g}, {design.y:.4g})")
        text = "\n".join(lines)
        size = float(np.clip(380 / (text.count("\n") + 1), 4, 7))  # the key fits the height
        key.text(0, 1, text, va="top", fontsize=size, family="monospace", transform=key.transAxes)
        ax.legend(fontsize=7, loc="lower left")
    else:
        no_data(ax, f"no ok design with values of {x} and {y}")
    ax.set_xlabel(dataset.label(x))
    ax.set_ylabel(dataset.label(y))
    ax.grid(True, alpha=0.3)
    title = f"Pareto front of {x} and {y}: {front.size} of {int(drawn.sum())} designs"
    fig.suptitle("\n".join(t for t in (title, not_shown(dataset)) if t), fontsize=11)
    return write_png(fig, path)


def sweep_figures(dataset: SweepDataset, directory) -> list[Path]:
    """Every figure of a sweep, with the default choices, in ``directory``.

    Parameters
    ----------
    dataset : SweepDataset
    directory : str or Path
        Where to write the PNGs (created if missing).

    Returns
    -------
    list of Path
        :func:`measure_figures` (``measures_vs_<parameter>.png``); with at least two
        parameters, :func:`~sgpgrid.app.sweep.heatmap.heat_map` of the first two for each of
        :data:`HEAT_MAP_MEASURES` (``heat_map_<measure>.png``; skipped with one parameter);
        :func:`pareto_figure` of each pair of :data:`PARETO_PAIRS` (``pareto_volume.png``,
        ``pareto_largest.png``). A measure the dataset lacks skips its figures.

    Raises
    ------
    InputError
        If ``dataset`` is not a :class:`~sgpgrid.app.sweep.dataset.SweepDataset` or the
        directory cannot be created or written.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.figures import sweep_figures
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> r = np.linspace(1.0, 2.0, 3)
    >>> ds = SweepDataset(
    ...     dims=("base_radius",), parameters=("base_radius",),
    ...     paths={"base_radius": "mechanism.base_radius"}, values={"base_radius": r},
    ...     coords={"base_radius": r}, measures={m: r for m in MEASURES},
    ...     status=np.array(["ok"] * 3), reason=np.array([""] * 3))
    >>> [p.name for p in sweep_figures(ds, tempfile.mkdtemp())]
    ['measures_vs_base_radius.png', 'pareto_volume.png', 'pareto_largest.png']
    """
    dataset = check_dataset(dataset)
    directory = output_directory(directory)
    paths = measure_figures(dataset, directory)
    if len(dataset.parameters) >= 2:
        for measure in HEAT_MAP_MEASURES:
            if measure in dataset.measures:
                target = directory / f"heat_map_{measure}.png"
                paths.append(heat_map(dataset, None, None, measure, target))
    for x, y, name in PARETO_PAIRS:
        if x in dataset.measures and y in dataset.measures:
            paths.append(pareto_figure(dataset, directory / name, x, y))
    return paths

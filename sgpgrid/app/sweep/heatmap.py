"""A heat map of one measure of a sweep over two of its parameters.

For a grid sweep the map is the measure's array over the two parameters, the median taken over
any other parameters; for a sample (a ``design`` dimension) it is the median of the designs in
each cell of a regular grid of bins, or the designs themselves coloured when they are few.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from sgpgrid._png import DPI
from sgpgrid.app.sweep._checks import (
    check_dataset,
    check_measure,
    check_parameter,
    measure_values,
    not_shown,
)
from sgpgrid.app.sweep._drawing import nan_reduce, no_data, write_png
from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.errors import InputError

HEAT_MAP_FIGSIZE = (7.0, 5.6)
FEW_DESIGNS = 16  # below this many designs a sample is drawn as coloured points, not bins
MAX_BINS = 12
_ANNOTATE_CELLS = 48  # write each cell's value when the map has at most this many cells


class HeatMapData(NamedTuple):
    """What :func:`heat_map` draws."""

    kind: str
    """``"grid"`` (a grid sweep), ``"bins"`` or ``"points"`` (a sample)."""
    x: np.ndarray
    """grid: the x parameter's coordinates; bins: the ``nx + 1`` bin edges; points: each
    drawn design's x."""
    y: np.ndarray
    """The same for the y parameter."""
    values: np.ndarray
    """grid, bins: shape ``(nx, ny)``, the median (NaN where no ok design); points: each
    drawn design's measure."""
    reduced: tuple[str, ...]
    """grid: the parameters the median is taken over; otherwise ``()``."""


def default_pair(dataset: SweepDataset, x=None, y=None) -> tuple[str, str]:
    """``x`` and ``y``, the first two parameters standing in for ``None``; InputError if the
    sweep has fewer than two parameters, a name is unknown or the two are the same."""
    dataset = check_dataset(dataset)
    if len(dataset.parameters) < 2:
        raise InputError(
            f"a heat map needs two parameters, the sweep has {len(dataset.parameters)}"
        )
    x = dataset.parameters[0] if x is None else check_parameter(dataset, x)
    if y is None:
        y = next(p for p in dataset.parameters if p != x)
    y = check_parameter(dataset, y)
    if x == y:
        raise InputError(f"a heat map needs two different parameters, got {x!r} twice")
    return x, y


def heat_map_data(dataset: SweepDataset, x=None, y=None, measure="volume_positive"):
    """The array :func:`heat_map` draws.

    Parameters
    ----------
    dataset, x, y, measure
        As for :func:`heat_map`.

    Returns
    -------
    HeatMapData
        A grid sweep: the measure over ``x`` and ``y`` (``values[i, j]`` at the ``i``-th
        coordinate of ``x`` and ``j``-th of ``y``, in the dataset's order), the median over
        the other parameters (NaN where none of their designs is ok). A sample of at least
        :data:`FEW_DESIGNS` ok designs with a finite measure: ``b x b`` bins, ``b`` the
        integer part of ``sqrt(n / 2)`` within 2 and :data:`MAX_BINS`, regular over the
        designs' range; a design at ``v`` is in bin ``i`` when ``edges[i] <= v <
        edges[i + 1]`` (the last bin closed). Fewer designs: the designs themselves.

    Raises
    ------
    InputError
        As for :func:`heat_map`.

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.heatmap import heat_map_data
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> a, b = np.array([1.0, 2.0]), np.array([0.5, 0.6, 0.7])
    >>> A, B = np.meshgrid(a, b, indexing="ij")
    >>> ds = SweepDataset(
    ...     dims=("a", "b"), parameters=("a", "b"), paths={"a": "x.a", "b": "x.b"},
    ...     values={"a": A, "b": B}, coords={"a": a, "b": b},
    ...     measures={m: A * B for m in MEASURES}, status=np.full((2, 3), "ok"),
    ...     reason=np.full((2, 3), ""))
    >>> data = heat_map_data(ds, "b", "a")
    >>> data.kind, data.values.shape
    ('grid', (3, 2))
    """
    x, y = default_pair(dataset, x, y)
    values = measure_values(dataset, check_measure(dataset, measure))
    if dataset.is_grid and x in dataset.dims and y in dataset.dims:
        return _grid_data(dataset, x, y, values)
    xs, ys = (np.ravel(dataset.values[p]).astype(np.float64) for p in (x, y))
    values = values.ravel()
    keep = np.isfinite(xs) & np.isfinite(ys) & np.isfinite(values)
    xs, ys, values = xs[keep], ys[keep], values[keep]
    if xs.size < FEW_DESIGNS:
        return HeatMapData("points", xs, ys, values, ())
    bins = int(np.clip(np.sqrt(xs.size / 2), 2, MAX_BINS))
    edges = [_edges(v, bins) for v in (xs, ys)]
    cell = [
        np.clip(np.searchsorted(e, v, side="right") - 1, 0, bins - 1)
        for e, v in zip(edges, (xs, ys), strict=True)
    ]
    medians = np.full((bins, bins), np.nan)
    for i, j in set(zip(cell[0].tolist(), cell[1].tolist(), strict=True)):
        medians[i, j] = np.median(values[(cell[0] == i) & (cell[1] == j)])
    return HeatMapData("bins", edges[0], edges[1], medians, ())


def _grid_data(dataset: SweepDataset, x: str, y: str, values: np.ndarray) -> HeatMapData:
    axes = (dataset.dims.index(x), dataset.dims.index(y))
    others = tuple(a for a in range(values.ndim) if a not in axes)
    reduced = nan_reduce(np.nanmedian, values, others) if others else values
    if axes[0] > axes[1]:
        reduced = reduced.T
    coords = [np.asarray(dataset.coords[p], dtype=np.float64) for p in (x, y)]
    return HeatMapData(
        "grid", coords[0], coords[1], reduced, tuple(dataset.dims[a] for a in others)
    )


def _edges(values: np.ndarray, bins: int) -> np.ndarray:
    """``bins + 1`` regular edges over the values' range (a unit-wide range around one value)."""
    lo, hi = float(values.min()), float(values.max())
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    return np.linspace(lo, hi, bins + 1)


def _cell_edges(coords: np.ndarray) -> np.ndarray:
    """Edges around sorted, distinct coordinates: midway between neighbours, half a step out."""
    if coords.size == 1:
        half = 0.5 * (abs(coords[0]) or 1.0) * 0.2
        return np.array([coords[0] - half, coords[0] + half])
    middle = 0.5 * (coords[1:] + coords[:-1])
    return np.r_[2 * coords[0] - middle[0], middle, 2 * coords[-1] - middle[-1]]


def heat_map(dataset: SweepDataset, x=None, y=None, measure="volume_positive", path=None) -> Path:
    """A heat map of one measure over two parameters of a sweep, as a PNG.

    Parameters
    ----------
    dataset : SweepDataset
    x, y : str, optional
        The parameters along the horizontal and vertical axes; default the sweep's first two.
    measure : str
        A name of :data:`~sgpgrid.app.sweep.measures.MEASURES`; the colour bar gives its
        label and unit.
    path : str or Path
        The PNG to write (:data:`HEAT_MAP_FIGSIZE` times :data:`~sgpgrid._png.DPI` pixels);
        its directory is created.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        For an unknown measure or parameter, fewer than two parameters, ``x == y``, or a path
        that cannot be written.

    Notes
    -----
    A grid sweep: each cell is a design of the two parameters, the median over the other
    parameters' designs (said in the title). A sample of at least :data:`FEW_DESIGNS` designs:
    the median of the designs in each cell of a regular grid of bins over the designs' range;
    fewer designs are drawn as points coloured by the measure. Grey cells hold no ok design;
    designs that are not ok are counted in the title. :func:`heat_map_data` gives the array.

    Examples
    --------
    >>> import tempfile, numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.heatmap import heat_map
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> a, b = np.array([1.0, 2.0]), np.array([0.5, 0.6, 0.7])
    >>> A, B = np.meshgrid(a, b, indexing="ij")
    >>> ds = SweepDataset(
    ...     dims=("a", "b"), parameters=("a", "b"), paths={"a": "x.a", "b": "x.b"},
    ...     values={"a": A, "b": B}, coords={"a": a, "b": b},
    ...     measures={m: A * B for m in MEASURES}, status=np.full((2, 3), "ok"),
    ...     reason=np.full((2, 3), ""))
    >>> heat_map(ds, path=tempfile.mkdtemp() + "/heat.png").name
    'heat.png'
    """
    if path is None:
        raise InputError("heat_map needs the path of the PNG to write")
    data = heat_map_data(dataset, x, y, measure)
    x, y = default_pair(dataset, x, y)
    fig = Figure(figsize=HEAT_MAP_FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    if np.isfinite(data.values).any():
        artist = _draw(ax, data)
        fig.colorbar(artist, ax=ax, label=dataset.label(measure))
    else:
        no_data(ax, f"no ok design with a value of {measure}")
    ax.set_xlabel(dataset.label(x))
    ax.set_ylabel(dataset.label(y))
    ax.set_title(_title(dataset, data, measure), fontsize=10)
    return write_png(fig, path)


def _draw(ax, data: HeatMapData):
    cmap = colormaps["viridis"].with_extremes(bad="0.85")
    if data.kind == "points":
        return ax.scatter(data.x, data.y, c=data.values, cmap=cmap, s=60, edgecolors="0.2")
    values, edges = data.values, [data.x, data.y]
    if data.kind == "grid":
        orders = [np.argsort(c, kind="stable") for c in (data.x, data.y)]
        coords = [c[o] for c, o in zip((data.x, data.y), orders, strict=True)]
        values = values[np.ix_(*orders)]
        if all(np.all(np.diff(c) > 0) for c in coords):
            edges = [_cell_edges(c) for c in coords]
        else:  # repeated coordinates: one cell per index
            edges = [np.arange(c.size + 1) - 0.5 for c in coords]
    artist = ax.pcolormesh(*edges, np.ma.masked_invalid(values).T, cmap=cmap)
    if values.size <= _ANNOTATE_CELLS:
        centres = [0.5 * (e[1:] + e[:-1]) for e in edges]
        for (i, j), v in np.ndenumerate(values):
            if np.isfinite(v):
                ax.text(
                    centres[0][i],
                    centres[1][j],
                    f"{v:.3g}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="w" if artist.norm(v) < 0.5 else "k",
                )
    return artist


def _title(dataset: SweepDataset, data: HeatMapData, measure: str) -> str:
    if data.kind == "grid":
        how = f"median over {', '.join(data.reduced)}" if data.reduced else ""
    elif data.kind == "bins":
        how = "median of the designs in each of {} x {} bins".format(*data.values.shape)
    else:
        how = f"{data.values.size} design{'s' * (data.values.size != 1)}"
    lines = [measure, "; ".join(t for t in (how, not_shown(dataset)) if t)]
    return "\n".join(t for t in lines if t)

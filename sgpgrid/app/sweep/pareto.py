"""The Pareto front of a sweep: the designs no other design beats in two measures at once.

Both measures are maximised (volumes: more is better). A design *dominates* another when it is
at least as good in both measures and better in one; the front is the set of ok designs that
no ok design dominates. Designs that are not ok, or whose measures are NaN or infinite, are
never on it and dominate nothing.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sgpgrid.app.sweep._checks import check_dataset, measure_values
from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.errors import InputError


def pareto_front(x, y, ok=None) -> np.ndarray:
    """Flat indices of the non-dominated designs, maximising both ``x`` and ``y``.

    Parameters
    ----------
    x, y : array_like of float
        Two measures of every design, of one shape (the dataset's).
    ok : array_like of bool, optional
        Which designs may be on the front (:attr:`SweepDataset.ok`); default: all.

    Returns
    -------
    ndarray of int64
        Indices into the flattened (C order) arrays, ordered by ``x`` ascending (so ``y``
        descending), equal points by index. Designs with the same ``x`` and ``y`` are both on
        the front or both off it: neither dominates the other.

    Raises
    ------
    InputError
        If the arrays are not numeric, their shapes differ, or ``ok`` is not a boolean array
        of their shape.

    Notes
    -----
    O(n log n), a sort by ``x`` descending, then ``y`` descending: a design is on the
    front when its ``y`` is the largest among the designs of its ``x`` and larger than every
    ``y`` of a larger ``x``. NaN and infinite values are left out first.

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.app.sweep.pareto import pareto_front
    >>> x = np.array([1.0, 2.0, 3.0, 2.0, np.nan])
    >>> y = np.array([3.0, 1.0, 1.0, 2.5, 9.0])
    >>> pareto_front(x, y).tolist()
    [0, 3, 2]
    >>> pareto_front(x, y, ok=[True, True, True, False, True]).tolist()
    [0, 2]
    """
    x, y = _float_array(x, "x"), _float_array(y, "y")
    if x.shape != y.shape:
        raise InputError(f"x and y must have one shape, got {x.shape} and {y.shape}")
    usable = np.isfinite(x) & np.isfinite(y)
    if ok is not None:
        ok = np.asarray(ok)
        if ok.dtype != np.bool_ or ok.shape != x.shape:
            raise InputError(f"ok must be a boolean array of shape {x.shape}, got {ok.shape}")
        usable &= ok
    index = np.flatnonzero(usable)
    xs, ys = x.ravel()[index], y.ravel()[index]
    order = np.lexsort((index, -ys, -xs))  # x descending, then y descending, then index
    xs, ys, index = xs[order], ys[order], index[order]
    if index.size == 0:
        return index.astype(np.int64)
    first = np.r_[True, xs[1:] != xs[:-1]]  # where each run of one x starts
    group = np.cumsum(first) - 1
    best_y = ys[first][group]  # the largest y of each design's x
    running = np.maximum.accumulate(ys)
    # the largest y among strictly larger x: the running maximum just before the run starts
    before = np.r_[-np.inf, running[np.flatnonzero(first)[1:] - 1]]
    on_front = (ys == best_y) & (best_y > before[group])  # finite values: > -inf
    front = index[on_front]
    keys = np.lexsort((front, x.ravel()[front]))  # x ascending, equal points by index
    return front[keys].astype(np.int64)


def _float_array(values, name: str) -> np.ndarray:
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise InputError(f"{name} must be an array of numbers: {error}") from error
    return array


class BestDesign(NamedTuple):
    """One named design of a Pareto front."""

    index: int
    """Flat index into the dataset's shape."""
    label: str
    """Its name, from its parameter values (:func:`design_label`)."""
    x: float
    """Its first measure."""
    y: float
    """Its second measure."""


def design_label(dataset: SweepDataset, index: int, separator: str = ", ") -> str:
    """A short name of one design from its parameter values.

    Parameters
    ----------
    dataset : SweepDataset
    index : int
        Flat index into the dataset's shape.
    separator : str
        Between the ``name=value`` parts.

    Returns
    -------
    str
        ``"base_radius=1.2, platform_radius=0.6"`` (values to 4 significant digits); for a
        ``design`` dimension ``"design 17: base_radius=1.2, ..."``.

    Raises
    ------
    InputError
        If ``index`` is not an index into the dataset.

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> from sgpgrid.app.sweep.pareto import design_label
    >>> r = np.array([1.0, 1.2, 1.5])
    >>> ds = SweepDataset(
    ...     dims=("base_radius",), parameters=("base_radius",),
    ...     paths={"base_radius": "mechanism.base_radius"}, values={"base_radius": r},
    ...     coords={"base_radius": r}, measures={m: r**3 for m in MEASURES},
    ...     status=np.array(["ok"] * 3), reason=np.array([""] * 3))
    >>> design_label(ds, 1)
    'base_radius=1.2'
    """
    dataset = check_dataset(dataset)
    size = int(np.prod(dataset.shape))
    if isinstance(index, bool) or not isinstance(index, int | np.integer):
        raise InputError(f"a design's index must be an integer, got {index!r}")
    if not 0 <= index < size:
        raise InputError(f"design index {index} is outside the dataset's {size} designs")
    if not isinstance(separator, str):
        raise InputError(f"separator must be a str, got {separator!r}")
    parts = [f"{p}={float(np.ravel(dataset.values[p])[index]):.4g}" for p in dataset.parameters]
    text = separator.join(parts)
    if dataset.is_grid:
        return text
    number = int(np.ravel(dataset.coords["design"])[index])
    return f"design {number}: {text}" if text else f"design {number}"


def best_designs(
    dataset: SweepDataset,
    x: str = "volume_positive",
    y: str = "volume_negative",
    count: int = 8,
) -> list[BestDesign]:
    """The designs of the Pareto front of ``x`` against ``y``, at most ``count`` of them, named.

    Parameters
    ----------
    dataset : SweepDataset
    x, y : str
        Two measures (names of :data:`~sgpgrid.app.sweep.measures.MEASURES`), both maximised.
    count : int
        At most this many designs (at least 1): the whole front if it is no longer, else
        designs spread evenly along it by arc length (both ends included).

    Returns
    -------
    list of BestDesign
        Along the front, ``x`` ascending; empty if no ok design has both measures.

    Raises
    ------
    InputError
        For an unknown measure or a ``count`` below 1.

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.app.sweep.dataset import SweepDataset
    >>> from sgpgrid.app.sweep.measures import MEASURES
    >>> from sgpgrid.app.sweep.pareto import best_designs
    >>> r = np.array([1.0, 1.2, 1.5])
    >>> measures = {m: np.zeros(3) for m in MEASURES}
    >>> measures["volume_positive"], measures["volume_negative"] = r, 3 - r
    >>> ds = SweepDataset(
    ...     dims=("design",), parameters=("base_radius",),
    ...     paths={"base_radius": "mechanism.base_radius"}, values={"base_radius": r},
    ...     coords={"design": np.arange(3)}, measures=measures,
    ...     status=np.array(["ok", "ok", "degenerate"]), reason=np.array(["", "", "legs"]))
    >>> [d.label for d in best_designs(ds)]
    ['design 0: base_radius=1', 'design 1: base_radius=1.2']
    """
    dataset = check_dataset(dataset)
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise InputError(f"count must be a positive integer, got {count!r}")
    xs, ys = measure_values(dataset, x), measure_values(dataset, y)
    front = pareto_front(xs, ys, np.asarray(dataset.ok, dtype=bool))
    chosen = spread_along(xs.ravel()[front], ys.ravel()[front], count, scale=(xs, ys))
    return [
        BestDesign(
            int(i), design_label(dataset, int(i)), float(xs.ravel()[i]), float(ys.ravel()[i])
        )
        for i in front[chosen]
    ]


def spread_along(fx, fy, count: int, scale=None) -> np.ndarray:
    """Positions of at most ``count`` points spread evenly by arc length along a front.

    ``fx``, ``fy`` are the front's points in order; lengths are measured with each axis
    divided by its range (over ``scale``'s arrays, NaN ignored, if given; else the front's).
    Both ends are always chosen; each target length takes its nearest point, once."""
    fx, fy = np.asarray(fx, dtype=np.float64), np.asarray(fy, dtype=np.float64)
    if fx.size <= count:
        return np.arange(fx.size)
    ranges = []
    for reference in scale or (fx, fy):
        finite = np.asarray(reference, dtype=np.float64)
        finite = finite[np.isfinite(finite)]
        span = float(finite.max() - finite.min()) if finite.size else 0.0
        ranges.append(span if span > 0 else 1.0)
    steps = np.hypot(np.diff(fx) / ranges[0], np.diff(fy) / ranges[1])
    length = np.r_[0.0, np.cumsum(steps)]
    targets = np.linspace(0.0, length[-1], count)
    nearest = np.abs(length[None, :] - targets[:, None]).argmin(axis=1)
    nearest[-1] = fx.size - 1  # the last end even if it ties with an earlier point
    return np.unique(nearest)

"""Sections of a run configuration that describe the workspace: the grid and the chunks, and
the checks every section shares (finite numbers, vectors, angle ranges).

The mechanism section is in :mod:`sgpgrid.app.config_mechanism` (``mechanism_section`` and
``PRESETS`` are still importable from here). Each parser raises one-line ConfigErrors
through :class:`ConfigErrors` (file, key, problem).
"""

from __future__ import annotations

import math
import sys

from sgpgrid.errors import ConfigError, GridError
from sgpgrid.workspace import AXES, Grid
from sgpgrid.workspace.grid import cell_count_problem, short_repr

MAX_NODES = 100_000  # per axis; far beyond any grid that fits a disk, and safe from overflow
_GRID_KEYS = set(AXES) | {"n", "orientation"}
ANGLE_LIMITS = {"alpha": 180, "beta": 90, "gamma": 180}  # degrees: one turn, beta half of one


class ConfigErrors:
    """Makes the one-line ConfigErrors of one source: 'source: key: message'."""

    def __init__(self, source: str):
        self.source = source

    def __call__(self, key: str, message: str) -> ConfigError:
        where = f"{self.source}: {key}" if key else self.source
        return ConfigError(f"{where}: {message}")

    def unknown_keys(self, key: str, mapping: dict, allowed: set[str]) -> None:
        for k in mapping:
            if k not in allowed:
                prefix = f"{key}." if key else ""
                shown = k if isinstance(k, str) and k.isidentifier() else short_repr(k, 40)
                raise self(f"{prefix}{shown}", f"unknown key; allowed here: {sorted(allowed)}")


def number(value, key: str, err: ConfigErrors) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise err(key, f"must be a finite number, got {short_repr(value)}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond the float range
        number = math.inf
    if not math.isfinite(number):
        raise err(key, f"must be a finite number, got {short_repr(value)}")
    if number != 0 and abs(number) < sys.float_info.min:  # nothing sgpgrid computes is this small
        raise err(key, f"must be 0 or a normal float (not denormal), got {short_repr(value)}")
    return number


def vector(value, length: int, key: str, err: ConfigErrors) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != length:
        raise err(key, f"must be a list of {length} numbers, got {short_repr(value)}")
    return [number(v, f"{key}[{i}]", err) for i, v in enumerate(value)]


def check_degrees(value: float, axis: str, key: str, err: ConfigErrors) -> None:
    """Alpha and gamma within one turn, beta within half a turn: wider counts poses twice."""
    limit = ANGLE_LIMITS[axis]
    if abs(value) > limit:
        raise err(key, f"{axis} must lie within [-{limit}, {limit}] degrees, got {value:g}")


def grid_section(data, err: ConfigErrors) -> Grid:
    if not isinstance(data, dict):
        raise err("grid", "must be a mapping with x, y, z (and alpha, beta, gamma) and n")
    err.unknown_keys("grid", data, _GRID_KEYS)
    angles = [a for a in AXES[3:] if a in data]
    if angles and len(angles) != 3:
        raise err("grid", "give all three of alpha, beta, gamma, or none (fixed orientation)")
    axes = AXES if angles else AXES[:3]
    lower, upper = _grid_bounds(data, axes, err)
    counts = _grid_counts(data, len(axes), err)
    orientation = (0.0, 0.0, 0.0)
    if "orientation" in data:
        if angles:
            raise err("grid.orientation", "only for a fixed-orientation (x, y, z) grid")
        degrees = vector(data["orientation"], 3, "grid.orientation", err)
        for i, (axis, value) in enumerate(zip(AXES[3:], degrees, strict=True)):
            check_degrees(value, axis, f"grid.orientation[{i}]", err)
        orientation = tuple(math.radians(a) for a in degrees)
    try:
        return Grid(lower, upper, counts, orientation)
    except GridError as exc:  # the checks above cover Grid's own, but for the node spacing
        raise err("grid", str(exc)) from None


def _grid_bounds(data: dict, axes, err: ConfigErrors) -> tuple[list[float], list[float]]:
    """Bounds per axis, angles range-checked in degrees and returned in radians."""
    for a in axes:
        if a not in data:
            raise err(f"grid.{a}", "missing: give [lower, upper]")
    lower, upper = [], []
    for a in axes:
        bounds = vector(data[a], 2, f"grid.{a}", err)
        if a in ANGLE_LIMITS:
            for i, value in enumerate(bounds):
                check_degrees(value, a, f"grid.{a}[{i}]", err)
        lo, hi = bounds
        if lo >= hi:
            raise err(f"grid.{a}", f"lower bound {lo} must be below upper bound {hi}")
        if not math.isfinite(hi - lo):
            raise err(f"grid.{a}", f"the range {hi - lo} is not a finite number")
        scale = math.pi / 180 if a in ANGLE_LIMITS else 1.0  # degrees in YAML, radians in the API
        lower.append(lo * scale)
        upper.append(hi * scale)
    return lower, upper


def _grid_counts(data: dict, ndim: int, err: ConfigErrors) -> list[int]:
    """Nodes per axis: 2 to MAX_NODES each, and at most MAX_CELLS cells in all."""
    if "n" not in data:
        raise err("grid.n", "missing: nodes per axis (one integer, or one per axis)")
    n = data["n"]
    counts = n if isinstance(n, list) else [n]
    for i, k in enumerate(counts):
        if isinstance(k, bool) or not isinstance(k, int):
            raise err("grid.n", f"must be integers, got {short_repr(k)}")
        if k < 2:
            raise err("grid.n", f"must be at least 2 on every axis, got {short_repr(k)} (axis {i})")
        if k > MAX_NODES:
            raise err(
                "grid.n", f"at most {MAX_NODES} nodes per axis, got {short_repr(k)} (axis {i})"
            )
    if isinstance(n, list) and len(n) != ndim:
        raise err("grid.n", f"give one integer or {ndim}, got {len(n)}")
    counts = counts * ndim if len(counts) == 1 else counts
    problem = cell_count_problem(counts)  # before any store exists
    if problem:
        raise err("grid.n", problem)
    return counts


def chunks_section(value, grid: Grid, err: ConfigErrors) -> tuple[int, ...] | None:
    if value == "auto" or value is None:
        return None
    if not isinstance(value, list) or len(value) != grid.ndim:
        raise err("chunks", f"must be 'auto' or a list of {grid.ndim} positive integers")
    for c in value:
        if isinstance(c, bool) or not isinstance(c, int) or c < 1:
            raise err("chunks", f"must be positive integers, got {short_repr(c)}")
    return tuple(min(c, n) for c, n in zip(value, grid.n, strict=True))


def __getattr__(name: str):
    """``mechanism_section`` and ``PRESETS``, moved to config_mechanism (which imports this
    module, so they are looked up on first use rather than imported above)."""
    if name in ("mechanism_section", "PRESETS"):
        from sgpgrid.app import config_mechanism

        return getattr(config_mechanism, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

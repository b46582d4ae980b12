"""The argument checks the sweep's Pareto front and figures share (no matplotlib here)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.app.sweep.measures import MEASURES, STATUSES
from sgpgrid.errors import InputError


def check_dataset(dataset) -> SweepDataset:
    """``dataset`` itself, or InputError if it is not a :class:`SweepDataset`."""
    if not isinstance(dataset, SweepDataset):
        raise InputError(f"expected a SweepDataset, got {type(dataset).__name__}")
    return dataset


def check_measure(dataset: SweepDataset, name) -> str:
    """``name`` if it is a measure the dataset holds, else InputError naming the choices."""
    if not isinstance(name, str) or name not in MEASURES or name not in dataset.measures:
        known = ", ".join(m for m in MEASURES if m in dataset.measures)
        raise InputError(f"unknown measure {name!r}: the dataset's measures are {known}")
    return name


def check_parameter(dataset: SweepDataset, name) -> str:
    """``name`` if it is one of the dataset's parameters, else InputError naming them."""
    if not isinstance(name, str) or name not in dataset.parameters:
        known = ", ".join(dataset.parameters) or "(none)"
        raise InputError(f"unknown parameter {name!r}: the sweep's parameters are {known}")
    return name


def measure_values(dataset: SweepDataset, name: str) -> np.ndarray:
    """The measure as float64 of the dataset's shape, NaN wherever the design is not ok."""
    values = np.asarray(dataset.measures[check_measure(dataset, name)], dtype=np.float64)
    ok = np.asarray(dataset.ok, dtype=bool)
    if values.shape != ok.shape:
        raise InputError(
            f"measure {name!r} has shape {values.shape}, the dataset's status {ok.shape}"
        )
    return np.where(ok, values, np.nan)


def not_shown(dataset: SweepDataset) -> str:
    """ "3 degenerate designs not shown" (every status but ok, counted), or ""."""
    status = np.asarray(dataset.status)
    counts = [(s, int(np.count_nonzero(status == s))) for s in STATUSES[1:]]
    other = int(status.size - np.count_nonzero(np.isin(status, STATUSES)))
    counts.append(("other", other))
    parts = [f"{n} {s}" for s, n in counts if n]
    if not parts:
        return ""
    total = sum(n for _, n in counts)
    return f"{', '.join(parts)} design{'s' * (total != 1)} not shown"


def output_path(path) -> Path:
    """``path`` as a Path whose directory exists (created if missing), else InputError."""
    try:
        path = Path(path)
    except TypeError as error:
        raise InputError(f"a figure's path must be a str or Path, got {path!r}") from error
    if path.name in ("", ".", ".."):
        raise InputError(f"a figure's path must name a file, got {str(path)!r}")
    return output_directory(path.parent) / path.name


def output_directory(directory) -> Path:
    """``directory`` as a Path, created if missing; InputError if it cannot be."""
    try:
        directory = Path(directory)
    except TypeError as error:
        raise InputError(f"a directory must be a str or Path, got {directory!r}") from error
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"cannot create the directory {str(directory)!r}: {error}") from error
    return directory

"""``sgpgrid.sweep``: a design sweep from Python, through the same checks as ``SWEEP.yaml``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.app.sweep.run import run_sweep
from sgpgrid.app.sweep.spec import DEFAULT_IN_MEMORY_CELLS, sweep_from_dict
from sgpgrid.errors import ConfigError

_SAMPLED = ("random", "lhs")


def sweep(
    base_config,
    parameters: dict,
    *,
    combine: str = "grid",
    samples: int | None = None,
    seed: int = 0,
    output=None,
    name: str = "sweep",
    fixed_orientation=(0.0, 0.0, 0.0),
    margin_samples: int = 512,
    in_memory_cells: int = DEFAULT_IN_MEMORY_CELLS,
    workers: int | None = None,
    client=None,
    progress: bool = True,
    overwrite: bool = False,
    figures: bool = True,
    allow_output_anywhere: bool = False,
) -> SweepDataset:
    """Analyse every design of a parameter sweep over a base run config (docs/sweeps.md).

    Each design is the base config with the parameters' values put in, checked as
    ``sgpgrid run`` checks a config; its figures are those of
    :class:`~sgpgrid.analysis.design.DesignMeasures`. A design that is not a valid mechanism
    or grid is recorded with its reason.

    Parameters
    ----------
    base_config : str, Path or dict
        A run config's YAML file, or its mapping (YAML units: angles in degrees).
    parameters : dict
        Config key (``"mechanism.base_radius"``, ``"mechanism.leg_limits[1]"``) -> its
        values: a list, ``{"from": a, "to": b, "count": k}``, or, for ``combine="random"``
        or ``"lhs"``, ``{"bounds": [a, b]}``.
    combine : {"grid", "zip", "random", "lhs"}
        Every combination of the values, their zip, or a seeded random or Latin-hypercube
        sample of ``samples`` designs over the bounds.
    samples, seed : int
        The sample's size and seed (``"random"`` and ``"lhs"`` only).
    output : str or Path, optional
        Where the design log, the design stores, the dataset (``sweep.zarr``, ``sweep.csv``,
        ``sweep.md``) and the figures go; the sweep resumes from the log. Default: nothing
        is written.
    name : str
        The sweep's name (in titles).
    fixed_orientation : 3 floats
        The Table 1 volume's orientation, degrees.
    margin_samples : int
        Cells per largest component whose margin is evaluated (about).
    in_memory_cells : int
        Designs whose grid has more cells are built on a store under ``output``.
    workers, client, progress
        Threads (default ``NUMBA_NUM_THREADS``), a Dask client (designs as tasks), a
        progress bar.
    overwrite : bool
        Discard another sweep's results in ``output`` instead of refusing.
    figures : bool
        Draw the figures (with an ``output``).
    allow_output_anywhere : bool
        As for :func:`~sgpgrid.load_config`.

    Returns
    -------
    SweepDataset

    Raises
    ------
    ConfigError
        For a malformed base config or parameter, naming the key.
    ConfigMismatchError
        If ``output`` holds another sweep's results and not ``overwrite``.

    Examples
    --------
    The paper's mechanism with three longest-leg limits, on a coarse Table 2 grid:

    >>> import sgpgrid
    >>> base = {"mechanism": {"preset": "paper33", "leg_limits": [0.917823, 2.134458]},
    ...         "grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "alpha": [-30, 30],
    ...                  "beta": [-30, 30], "gamma": [-30, 30], "n": 5}}
    >>> ds = sgpgrid.sweep(base, {"mechanism.leg_limits[1]": [1.9, 2.1, 2.3]}, progress=False)
    >>> ds.dims, ds.shape
    (('leg_limits_1',), (3,))
    >>> bool((ds.measures["volume_positive"][1:] >= ds.measures["volume_positive"][:-1]).all())
    True
    """
    data = {
        "name": name,
        "base": str(base_config) if isinstance(base_config, Path) else base_config,
        "parameters": _parameters(parameters),
        "fixed_orientation": list(fixed_orientation) if _sequence(fixed_orientation) else None,
        "margin_samples": margin_samples,
        "in_memory_cells": in_memory_cells,
    }
    if combine in _SAMPLED:
        data["sample"] = {"method": combine, "count": samples, "seed": seed}
    elif samples is not None:
        raise ConfigError(f"samples: only for combine='random' or 'lhs', not {combine!r}")
    else:
        data["combine"] = combine
    if output is not None:
        data["output"] = str(output) if isinstance(output, Path) else output
    spec = sweep_from_dict(data, allow_output_anywhere=allow_output_anywhere)
    run = run_sweep(spec, workers=workers, client=client, progress=progress,
                    overwrite=overwrite, figures=figures)  # fmt: skip
    return run.dataset


def _parameters(parameters) -> dict:
    if not isinstance(parameters, dict):
        raise ConfigError(
            f"parameters must be a dict of config key -> values, got {type(parameters).__name__}"
        )
    out = {}
    for key, values in parameters.items():
        if isinstance(values, np.ndarray | tuple | range):
            values = np.asarray(values).tolist()
        out[key] = values
    return out


def _sequence(value) -> bool:
    return isinstance(value, list | tuple | np.ndarray)

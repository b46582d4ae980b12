"""The grids the benchmarks measure and the warm-up every timed task runs first.

Shared by :mod:`benchmarks.tasks` and :mod:`benchmarks.scale_tasks` (it imports neither).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from sgpgrid import Grid, Mechanism, evaluate, label, paper
from sgpgrid.analysis import bounded_volume_of
from sgpgrid.errors import GridError
from sgpgrid.stages.label import label_array

GRID_KINDS = ("eq17", "table2", "table1")


def grid_of(kind: str, n: int) -> Grid:
    """The paper's grids (docs/model.md section 6): Eq. 17, Table 2 (Eq. 20) and Table 1's
    position box (Eq. 18)."""
    bounds = {
        "eq17": paper.PATH_BOUNDS,
        "table2": paper.TABLE2_BOUNDS,
        "table1": paper.POSITION_BOUNDS,
    }.get(kind)
    if bounds is None:
        raise GridError(f"unknown grid kind {kind!r}; choose from {', '.join(GRID_KINDS)}")
    lower, upper = zip(*bounds, strict=True)
    return Grid(lower, upper, n)


def warm_up() -> float:
    """Compile or load every kernel a run uses, on a tiny grid; return the seconds."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        ws = evaluate(Mechanism.paper(), grid_of("table2", 5), Path(tmp) / "w.zarr", progress=False)
        label(ws, progress=False)
        bounded_volume_of(ws, progress=False)
    # a chunk with several components per aspect takes the relabel pass's union-find path
    label_array(np.random.default_rng(0).choice(np.array([-1, 0, 1], np.int8), (8, 8)), 4)
    return time.perf_counter() - start

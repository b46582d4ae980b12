"""One design of a sweep as a task: a picklable payload in, a JSON record out.

The same function runs on a thread of this process or on a Dask worker; a worker keeps its
compiled kernels from one task to the next (they load once per process). A design that is
not a valid mechanism or grid is a record with its reason, never an exception.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

from sgpgrid._version import __version__
from sgpgrid.analysis.design import measure_design
from sgpgrid.app.config import config_from_dict
from sgpgrid.app.sweep.measures import DEGENERATE, FAILED, MEASURES, OK
from sgpgrid.errors import ConfigError, SgpgridError


@dataclass(frozen=True)
class DesignTask:
    """What a worker needs for one design.

    Attributes
    ----------
    index : int
        The design's flat index in the sweep (C order over the dataset's shape).
    mapping : dict
        Its run config mapping (YAML units).
    fixed_orientation : tuple of 3 floats
    margin_samples, in_memory_cells : int
    stores : str or None
        The directory of the design stores (designs above ``in_memory_cells`` cells); None
        for a sweep without an output (a temporary directory is used).
    """

    index: int
    mapping: dict
    fixed_orientation: tuple
    margin_samples: int
    in_memory_cells: int
    stores: str | None

    @property
    def key(self) -> str:
        """A digest of everything the design's figures depend on, the version of sgpgrid
        and the measures' names included (a record of another version is recomputed)."""
        text = json.dumps(
            [self.mapping, self.fixed_orientation, self.margin_samples, __version__,
             list(MEASURES)], sort_keys=True,
        )  # fmt: skip
        return hashlib.sha256(text.encode()).hexdigest()[:32]


def run_design(task: DesignTask) -> dict:
    """The design's record: ``index``, ``key``, ``status``, ``reason``, ``measures``, ``store``."""
    record = {"index": task.index, "key": task.key, "reason": "", "measures": {}, "store": None}
    start = time.perf_counter()
    try:
        config = config_from_dict(
            task.mapping, source=f"design {task.index}", allow_output_anywhere=True
        )
    except ConfigError as exc:  # a degenerate geometry or grid: the message says which
        return {**record, "status": DEGENERATE, "reason": _reason(exc)}
    store = None
    if config.grid.size > task.in_memory_cells:
        store = _store_path(task)
        record["store"] = str(store)
    try:
        found = measure_design(
            config.mechanism,
            config.grid,
            fixed_orientation=task.fixed_orientation,
            margin_samples=task.margin_samples,
            store=store,
        )
    except SgpgridError as exc:
        return {**record, "status": FAILED, "reason": _reason(exc)}
    measures = found.as_dict()
    measures["seconds"] = time.perf_counter() - start
    return {**record, "status": OK, "measures": measures}


def _store_path(task: DesignTask) -> Path:
    if task.stores is None:
        raise ConfigError(
            f"design {task.index} has more than in_memory_cells cells and needs a store: "
            "give the sweep an output directory"
        )
    return Path(task.stores) / f"design-{task.index}-{task.key[:12]}.zarr"


def _reason(exc: Exception) -> str:
    text = str(exc)
    return (text.split(": ", 1)[1] if text.startswith("design ") else text)[:300]

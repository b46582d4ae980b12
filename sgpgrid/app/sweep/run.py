"""Run a sweep: every design not yet finished, on threads or a Dask cluster, then its dataset.

The coordinator (this process) is the only writer of the sweep's output: workers compute a
design and return its record, and the coordinator appends it to the design log at once
(:mod:`sgpgrid.app.sweep.records`). So a killed worker loses only the designs it was
running (Dask runs them again elsewhere), and a killed sweep only the designs in flight.
The dataset, its CSV and markdown table and the figures are written when every design is
finished, each by create-and-rename.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from sgpgrid._jit import num_threads
from sgpgrid.app.sweep import records
from sgpgrid.app.sweep.dataset import SweepDataset, dataset_from_records
from sgpgrid.app.sweep.measures import DEGENERATE, OK
from sgpgrid.app.sweep.spec import SweepSpec
from sgpgrid.app.sweep.task import DesignTask, run_design
from sgpgrid.store import writer_lock
from sgpgrid.store.executor import Execution

DASK_RETRIES = 3
STORES = "stores"
FINAL = (OK, DEGENERATE)  # what a rerun keeps; a failed design runs again


@dataclass
class SweepRun:
    """What a sweep produced.

    Attributes
    ----------
    dataset : SweepDataset
    files : list of Path
        The dataset, CSV, markdown table and figures written (none without an output).
    computed, reused : int
        Designs analysed in this run, and designs whose records an earlier run left.
    """

    dataset: SweepDataset
    files: list[Path] = field(default_factory=list)
    computed: int = 0
    reused: int = 0


def run_sweep(
    spec: SweepSpec,
    *,
    workers: int | None = None,
    client=None,
    progress: bool = True,
    overwrite: bool = False,
    figures: bool = True,
) -> SweepRun:
    """Run (or resume) ``spec``; its :class:`SweepRun`. docs/sweeps.md."""
    Execution(workers, progress, client)  # the options' checks, before anything is written
    with ExitStack() as stack:
        stores, earlier, log = _output_of(spec, stack, overwrite)
        tasks = design_tasks(spec, stores)
        done = _reusable(earlier, tasks)
        pending = [t for t in tasks if t.index not in done]
        reused = len(done)
        bar = tqdm(total=len(tasks), initial=reused, desc=f"sweep {spec.name}", unit="design",
                   disable=not progress, dynamic_ncols=True)  # fmt: skip
        stack.callback(bar.close)
        for record in _results(pending, workers, client):
            done[record["index"]] = record
            if log is not None:
                log.append(record)
            bar.update()
        bar.close()
        dataset = dataset_from_records(spec, [done[i] for i in range(len(tasks))])
        # under the writer lock still: a second sweep of this output waits until they are written
        files = [] if spec.output is None else write_outputs(dataset, spec.output, figures=figures)
    return SweepRun(dataset, files, len(pending), reused)


def _output_of(spec: SweepSpec, stack: ExitStack, overwrite: bool):
    """The design stores' directory, the records an earlier run left and the design log
    (None without an output: a temporary directory, nothing earlier, no log)."""
    if spec.output is None:
        return stack.enter_context(tempfile.TemporaryDirectory(prefix="sgpgrid-sweep-")), {}, None
    stack.enter_context(writer_lock(spec.output))
    reuse = records.check_manifest(
        spec.output, spec.definition(), spec.definition_hash(), overwrite=overwrite
    )
    earlier = records.read_log(spec.output) if reuse else {}
    log = stack.enter_context(records.DesignLog(spec.output))
    # absolute: a Dask worker need not share this process's working directory
    return str((spec.output / STORES).resolve()), earlier, log


def _reusable(earlier: dict[int, dict], tasks: list[DesignTask]) -> dict[int, dict]:
    """The earlier records still valid: the same design, and final (a failed design, say
    on a store another process held, runs again)."""
    return {
        i: r
        for i, r in earlier.items()
        if i < len(tasks) and r.get("key") == tasks[i].key and r.get("status") in FINAL
    }


def design_tasks(spec: SweepSpec, stores: str | None) -> list[DesignTask]:
    """Every design of ``spec`` as a task, by flat index (C order over the dataset)."""
    values = spec.values()
    flat = {name: v.reshape(-1) for name, v in values.items()}
    count = int(np.prod(spec.shape))
    return [
        DesignTask(
            i,
            spec.design_mapping({name: v[i] for name, v in flat.items()}),
            spec.fixed_orientation,
            spec.margin_samples,
            spec.in_memory_cells,
            stores,
        )
        for i in range(count)
    ]


def _results(tasks: list[DesignTask], workers, client) -> Iterator[dict]:
    if not tasks:
        return
    if client is not None:
        yield from _dask_results(tasks, client)
        return
    workers = workers or num_threads()
    if workers == 1:
        yield from map(run_design, tasks)
        return
    with ThreadPoolExecutor(max_workers=workers) as pool:
        pending = set()
        for task in tasks:
            pending.add(pool.submit(run_design, task))
            if len(pending) >= 2 * workers:  # a few designs in flight: memory stays bounded
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                yield from (f.result() for f in finished)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            yield from (f.result() for f in finished)


def _run_batch(tasks: list[DesignTask]) -> list[dict]:
    return [run_design(t) for t in tasks]


def _dask_results(tasks: list[DesignTask], client) -> Iterator[dict]:
    from distributed import as_completed

    workers = len(client.scheduler_info().get("workers", {})) or 1
    # a few designs per task: a task costs the scheduler milliseconds, a design tens of
    # them; small batches keep what a killed worker takes with it small
    size = max(1, min(8, len(tasks) // (16 * workers)))
    batches = [tasks[i : i + size] for i in range(0, len(tasks), size)]
    futures = [
        client.submit(_run_batch, batch, pure=False, retries=DASK_RETRIES) for batch in batches
    ]
    for future in as_completed(futures):
        yield from future.result()


def write_outputs(dataset: SweepDataset, output: Path, *, figures: bool) -> list[Path]:
    """The dataset as Zarr, CSV and a markdown table, and its figures, under ``output``."""
    from sgpgrid.app.sweep.writers import write_csv, write_markdown, write_zarr

    files = [write_zarr(dataset, output / "sweep.zarr"), write_csv(dataset, output / "sweep.csv")]
    files.append(write_markdown(dataset, output / "sweep.md"))
    if figures:
        from sgpgrid.app.sweep.figures import sweep_figures

        files += sweep_figures(dataset, output / "figures")
    return files

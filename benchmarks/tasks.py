"""Benchmark tasks, each run in a fresh process by :mod:`benchmarks.measure`.

``python -m benchmarks.tasks TASK JSON_ARGS`` prints one JSON line. Every task that times
sgpgrid first runs a tiny warm-up so that Numba's compile (or cache load) is timed apart.
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from sgpgrid import (
    Grid,
    Mechanism,
    evaluate,
    label,
    label_array,
    label_store,
    open_workspace,
    paper,
)
from sgpgrid.analysis import (
    bounded_volume_of,
    grid_summary,
    volume_bounded_orientation,
    volume_fixed_orientation,
)


def grid_of(kind: str, n: int) -> Grid:
    """The paper's grids (docs/model.md section 6): Eq. 17 and Table 2 (Eq. 20) bounds."""
    bounds = {"eq17": paper.PATH_BOUNDS, "table2": paper.TABLE2_BOUNDS}.get(kind)
    if bounds is not None:
        lower, upper = zip(*bounds, strict=True)
        return Grid(lower, upper, n)
    if kind == "table1":
        lower, upper = zip(*paper.POSITION_BOUNDS, strict=True)
        return Grid(lower, upper, n)
    raise ValueError(f"unknown grid kind {kind!r}")


def _warm_up() -> float:
    """Compile or load every kernel a run uses, on a tiny grid; return the seconds."""
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        ws = evaluate(Mechanism.paper(), grid_of("table2", 5), Path(tmp) / "w.zarr", progress=False)
        label(ws, progress=False)
        bounded_volume_of(ws, progress=False)
    # a chunk with several components per aspect takes the relabel pass's union-find path
    label_array(np.random.default_rng(0).choice(np.array([-1, 0, 1], np.int8), (8, 8)), 4)
    return time.perf_counter() - start


def _du(path: Path) -> int:
    return sum(p.stat().st_size for p in Path(path).rglob("*") if p.is_file())


def task_compile() -> dict:
    """First call of the kernels in a process whose Numba cache directory is empty."""
    return {"compile_seconds": round(_warm_up(), 3)}


def task_evaluate(kind: str, n: int, store: str | None = None) -> dict:
    warm = _warm_up()
    grid = grid_of(kind, n)
    tmp = tempfile.mkdtemp(prefix="sgpgrid-bench-")
    path = Path(store) if store else Path(tmp) / "w.zarr"
    start = time.perf_counter()
    ws = evaluate(Mechanism.paper(), grid, path, progress=False)
    seconds = time.perf_counter() - start
    stats = ws.stages["evaluate"]
    result = {
        "kind": kind,
        "n": n,
        "cells": grid.size,
        "seconds": round(seconds, 3),
        "cells_per_second": grid.size / seconds,
        "store_bytes": _du(path),
        "warm_up_seconds": round(warm, 3),
        **stats,
    }
    if not store:
        shutil.rmtree(tmp)
    return result


def task_label(store: str) -> dict:
    warm = _warm_up()
    ws = open_workspace(store)
    start = time.perf_counter()
    table = label_store(ws.group, progress=False, overwrite=True)
    seconds = time.perf_counter() - start
    largest = {}
    for aspect, name in ((1, "positive"), (-1, "negative")):
        cells = np.sort(table.cells[table.aspect == aspect])[::-1]
        largest[name] = {
            "components": int(cells.size),
            "two_largest": cells[:2].tolist(),
            "cells": int(cells.sum()),
        }
    return {
        "seconds": round(seconds, 3),
        "components": len(table),
        "cells": ws.grid.size,
        "warm_up_seconds": round(warm, 3),
        **largest,
    }


def task_scipy_label(store: str) -> dict:
    import scipy.ndimage as ndi

    state = open_workspace(store).state[...]
    structure = ndi.generate_binary_structure(state.ndim, 1)
    start = time.perf_counter()
    counts = {}
    for aspect, name in ((1, "positive"), (-1, "negative")):
        _, counts[name] = ndi.label(state == aspect, structure)
    return {"seconds": round(time.perf_counter() - start, 3), **counts}


def task_dask_label(store: str) -> dict:
    import dask.array as da
    import scipy.ndimage as ndi
    from dask_image.ndmeasure import label as dask_label

    ws = open_workspace(store)
    state = da.from_zarr(ws.state)
    structure = ndi.generate_binary_structure(state.ndim, 1)
    start = time.perf_counter()
    counts = {}
    for aspect, name in ((1, "positive"), (-1, "negative")):
        labels, n = dask_label(state == aspect, structure)
        labels.max().compute(scheduler="threads")
        counts[name] = int(n.compute())
    return {"seconds": round(time.perf_counter() - start, 3), **counts}


def task_table1(n: int) -> dict:
    warm = _warm_up()
    r = volume_fixed_orientation(Mechanism.paper(), n, progress=False)
    return {**r.as_dict(), "warm_up_seconds": round(warm, 3)}


def task_table2(n: int) -> dict:
    """Bounded orientation, timed stage by stage (evaluate, label, project)."""
    warm = _warm_up()
    mech = Mechanism.paper()
    grid = grid_of("table2", n)
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        t0 = time.perf_counter()
        ws = evaluate(mech, grid, Path(tmp) / "w.zarr", progress=False)
        t1 = time.perf_counter()
        label(ws, progress=False)
        t2 = time.perf_counter()
        positive, negative, _ = bounded_volume_of(ws, progress=False)
        t3 = time.perf_counter()
        disk = _du(Path(tmp))
        passes = ws.stages["label"]["seconds_last_run"]
    return {
        "n": n,
        "cells": grid.size,
        "positive": positive.__dict__,
        "negative": negative.__dict__,
        "evaluate_seconds": round(t1 - t0, 3),
        "label_seconds": round(t2 - t1, 3),
        "project_seconds": round(t3 - t2, 3),
        "label_pass_seconds": passes,
        "seconds": round(t3 - t0, 3),
        "store_bytes": disk,
        "warm_up_seconds": round(warm, 3),
    }


def _kernel_seconds(kernel, mech, grid, chunks, encode=None) -> tuple[float, np.ndarray]:
    """One thread: ``kernel`` over every chunk box in turn (no store); its seconds (the
    kernel calls only) and the states' counts, and with ``encode`` (a chunk codec's encode)
    the nanoseconds spent encoding the chunks that hold a cell."""
    from sgpgrid.store.chunking import all_chunks, chunk_grid, chunk_slices

    octa = mech.octahedral
    total = np.zeros(3, np.int64)
    seconds = 0.0
    for index in all_chunks(chunk_grid(grid.shape, chunks)):
        slices = chunk_slices(index, chunks, grid.shape)
        nodes = tuple(grid.nodes(a)[s] for a, s in enumerate(slices))
        out = np.zeros(tuple(len(v) for v in nodes), np.int8)
        args = (nodes, float(grid.spacing[2]), mech.base, mech.platform, mech.leg_min,
                mech.leg_max, octa.vertex_leg, octa.vertex_legs, octa.scale, out)  # fmt: skip
        # the plain kernel is the tests' reference (tests/reference_evaluate.py)
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from reference_evaluate import evaluate_block_plain

        from sgpgrid.stages.evaluate._kernels.evaluate import evaluate_block

        start = time.perf_counter()  # the kernel alone: not the allocation, not the check
        if kernel == "plain":
            evaluate_block_plain(*args)
        else:
            evaluate_block(*args, np.zeros(2, np.int64))
        seconds += time.perf_counter() - start
        total += [np.count_nonzero(out == 1), np.count_nonzero(out == -1), 0]
        if encode is not None and total.any():
            padded = np.zeros(chunks, np.int8)
            padded[tuple(slice(0, n) for n in out.shape)] = out
            start = time.perf_counter()
            encode(padded)
            total[2] += int(1e9 * (time.perf_counter() - start))
    return seconds, total


def _state_codec(chunks):
    """The state array's whole-chunk codec, on a throwaway in-memory array."""
    import zarr

    from sgpgrid.store.chunkio import ChunkCodec
    from sgpgrid.store.codecs import state_codec

    array = zarr.create_array(
        zarr.storage.MemoryStore(), shape=chunks, chunks=chunks, dtype="int8",
        fill_value=0, compressors=state_codec(),
    )  # fmt: skip
    return ChunkCodec.of(array)


def task_evaluate_engine(n: int) -> dict:
    """Table 2's grid at ``n``: the plain kernel and the output-sensitive one over every chunk
    (one thread, no store), then the engine (store, threads): seconds each."""
    import numba

    from sgpgrid.store.chunking import default_chunks

    warm = _warm_up()
    mech, grid = Mechanism.paper(), grid_of("table2", n)
    chunks = default_chunks(grid.shape)
    _kernel_seconds("plain", mech, grid_of("table2", 5), default_chunks((5,) * 6))
    _kernel_seconds("sparse", mech, grid_of("table2", 5), default_chunks((5,) * 6))
    plain, plain_counts = _kernel_seconds("plain", mech, grid, chunks)
    codec = _state_codec(chunks)
    sparse, sparse_counts = _kernel_seconds("sparse", mech, grid, chunks, codec.encode)
    assert (plain_counts[:2] == sparse_counts[:2]).all(), "the kernels disagree"
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        t0 = time.perf_counter()
        ws = evaluate(mech, grid, Path(tmp) / "w.zarr", progress=False)
        engine = time.perf_counter() - t0
        stage = ws.stages["evaluate"]
        assert (stage["positive"], stage["negative"]) == tuple(plain_counts[:2].tolist())
        disk = _du(Path(tmp))
    return {
        "n": n,
        "cells": grid.size,
        "plain_kernel_seconds": round(plain, 3),
        "sparse_kernel_seconds": round(sparse, 3),
        "engine_seconds": round(engine, 3),
        "encode_seconds": round(sparse_counts[2] / 1e9, 3),
        "threads": numba.config.NUMBA_NUM_THREADS,
        "nodes_in_leg_limits": stage["nodes_in_leg_limits"],
        "chunks": stage["chunks"],
        "chunks_skipped": stage["chunks_skipped"],
        "store_bytes": disk,
        "warm_up_seconds": round(warm, 3),
    }


def task_table2_api(n: int) -> dict:
    """The same through the one-call public API (what a user runs)."""
    _warm_up()
    r = volume_bounded_orientation(Mechanism.paper(), n, progress=False)
    return {"n": n, "seconds": round(r.seconds, 3)}


def task_prepare(kind: str, n: int, store: str, labelled: bool = False) -> dict:
    ws = evaluate(Mechanism.paper(), grid_of(kind, n), store, progress=False)
    if labelled:
        label_store(ws.group, progress=False)
    return {"store": store}


def task_summary(store: str) -> dict:
    return grid_summary(open_workspace(store))


TASKS = {name[5:]: fn for name, fn in globals().items() if name.startswith("task_")}


def _scale_tasks() -> dict:
    from benchmarks import scale_tasks  # it imports this module: loaded on first use

    return {n[5:]: f for n, f in vars(scale_tasks).items() if n.startswith("task_")}


if __name__ == "__main__":
    name, args = sys.argv[1], json.loads(sys.argv[2])
    task = TASKS.get(name) or _scale_tasks()[name]
    print(json.dumps(task(**args), default=float))

"""Benchmark tasks of the scale tables (issue 11), each run in a fresh process.

Reached through ``python -m benchmarks.tasks TASK JSON_ARGS`` (:mod:`benchmarks.tasks` merges
:data:`TASKS` into its own). ``task_evaluate_engine``: the plain kernel, the output-sensitive
kernel and the engine on one grid. ``task_cluster``: Table 2 end to end on local threads, then
on a 2-worker ``LocalCluster`` (worker processes), same grid, same results.
``task_chunk_sample``: the per-chunk seconds of every chunk pass, measured on a random sample
of the chunks of a grid too large to run here (n = 101), for the written estimate of a
cluster run.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import store_bytes, tasks_of
from benchmarks.workloads import grid_of, warm_up
from sgpgrid import Mechanism, evaluate, label
from sgpgrid.analysis import bounded_volume_of
from sgpgrid.model.bounds import box_outside_leg_limits
from sgpgrid.stages.evaluate.stage import EvaluateChunk
from sgpgrid.stages.label import passes
from sgpgrid.stages.label._kernels import unionfind as uf
from sgpgrid.stages.label.projection import project_chunk
from sgpgrid.store.blocks import read_block, write_block
from sgpgrid.store.chunking import all_chunks, chunk_grid, chunk_slices, default_chunks
from sgpgrid.workspace.workspace import Workspace

TESTS = str(Path(__file__).resolve().parents[1] / "tests")  # tests/reference_evaluate.py


def _table2(path: Path, n: int, client=None) -> tuple[float, dict]:
    mech = Mechanism.paper()
    start = time.perf_counter()
    ws = evaluate(mech, grid_of("table2", n), path, progress=False, client=client)
    label(ws, progress=False, client=client)
    positive, negative, _ = bounded_volume_of(ws, progress=False, client=client)
    seconds = time.perf_counter() - start
    return seconds, {"positive": positive.__dict__, "negative": negative.__dict__}


def task_cluster(n: int, repeats: int = 3) -> dict:
    """Threads against a 2-worker LocalCluster (one thread each), Table 2 at ``n``: the
    runs alternate, ``repeats`` of each, and the medians are compared (one run on two cores
    moves by 20 % from run to run)."""
    import distributed

    warm_up()
    threads, on_dask = [], []
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        start = time.perf_counter()
        cluster = distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        )
        with distributed.Client(cluster) as client:
            started = time.perf_counter() - start
            warm = time.perf_counter()
            client.run(warm_up)  # every worker loads the compiled kernels
            warm = time.perf_counter() - warm
            for i in range(repeats):
                seconds, local = _table2(Path(tmp) / f"threads{i}.zarr", n)
                threads.append(seconds)
                seconds, remote = _table2(Path(tmp) / f"dask{i}.zarr", n, client)
                on_dask.append(seconds)
                assert local == remote, "the cluster run differs from the local one"
        cluster.close()
    return {
        "n": n,
        "threads_seconds": round(float(np.median(threads)), 3),
        "cluster_seconds": round(float(np.median(on_dask)), 3),
        "threads_runs": [round(t, 3) for t in threads],
        "cluster_runs": [round(t, 3) for t in on_dask],
        "cluster_start_seconds": round(started, 3),
        "cluster_warm_up_seconds": round(warm, 3),
        "chunks": int(np.prod(chunk_grid(grid_of("table2", n).shape, _chunks(n)))),
    }


def _kernel_seconds(kernel, mech, grid, chunks, encode=None) -> tuple[float, np.ndarray]:
    """One thread: ``kernel`` over every chunk box in turn (no store); its seconds (the
    kernel calls only) and the states' counts, and with ``encode`` (a chunk codec's encode)
    the nanoseconds spent encoding the chunks that hold a cell."""
    if TESTS not in sys.path:
        sys.path.insert(0, TESTS)
    from reference_evaluate import evaluate_block_plain  # the tests' reference kernel

    from sgpgrid.stages.evaluate._kernels.evaluate import evaluate_block

    octa = mech.octahedral
    total = np.zeros(3, np.int64)
    seconds = 0.0
    for index in all_chunks(chunk_grid(grid.shape, chunks)):
        slices = chunk_slices(index, chunks, grid.shape)
        nodes = tuple(grid.nodes(a)[s] for a, s in enumerate(slices))
        out = np.zeros(tuple(len(v) for v in nodes), np.int8)
        args = (nodes, float(grid.spacing[2]), mech.base, mech.platform, mech.leg_min,
                mech.leg_max, octa.vertex_leg, octa.vertex_legs, octa.scale, out)  # fmt: skip
        start = time.perf_counter()  # the kernel alone: not the allocation, not the check
        if kernel == "plain":
            evaluate_block_plain(*args)
        else:
            evaluate_block(*args, np.zeros(2, np.int64))
        seconds += time.perf_counter() - start
        total += [np.count_nonzero(out == 1), np.count_nonzero(out == -1), 0]
        if encode is not None and out.any():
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
    from sgpgrid.store.codecs import create_grid_array

    group = zarr.open_group(zarr.storage.MemoryStore(), mode="w")
    array = create_grid_array(group, "state", shape=chunks, chunks=chunks, dtype=np.int8)
    return ChunkCodec.of(array)


def task_evaluate_engine(n: int) -> dict:
    """Table 2's grid at ``n``: the plain kernel and the output-sensitive one over every chunk
    (one thread, no store), then the engine (store, threads): seconds each."""
    import numba

    warm = warm_up()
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
        disk = store_bytes(Path(tmp))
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


def _chunks(n: int) -> tuple[int, ...]:
    return default_chunks(grid_of("table2", n).shape)


def _timed(function, *args):
    start = time.perf_counter()
    result = function(*args)
    return time.perf_counter() - start, result


def task_chunk_sample(n: int, samples: int, seed: int = 0) -> dict:
    """Seconds per chunk of each pass, on ``samples`` random chunks of Table 2's grid at ``n``
    that interval bounds do not skip (the others cost microseconds): evaluate (kernel,
    encode, write), the local labelling (read, label, statistics, faces, record) and a
    relabel pass's work (read, label, relabel, write the int32 labels, project)."""
    warm_up()
    mech, grid = Mechanism.paper(), grid_of("table2", n)
    chunks = _chunks(n)
    every = all_chunks(chunk_grid(grid.shape, chunks))
    start = time.perf_counter()
    kept = [index for index in every if not _skipped(mech, grid, chunks, index)]
    bounds_seconds = time.perf_counter() - start
    rng = np.random.default_rng(seed)
    picked = [kept[i] for i in rng.choice(len(kept), size=min(samples, len(kept)), replace=False)]
    rows = []
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        ws = Workspace.create(Path(tmp) / "w.zarr", mech, grid, chunks)
        state = ws.grid_array("state", np.int8)
        labels = ws.grid_array("labels", np.int32)
        evaluate_chunk = EvaluateChunk(ws)
        local = passes.LocalTask(ws.group, state)
        for index in picked:
            t_eval, figures = _timed(evaluate_chunk, index)
            t_local, _ = _timed(local, index)
            t_relabel = _relabel_seconds(state, labels, index) if figures[:2].sum() else 0.0
            rows.append([t_eval, t_local, t_relabel, int(figures[:2].sum() > 0)])
    rows = np.array(rows)
    return {
        "n": n,
        "chunk_shape": list(chunks),
        "chunks": len(every),
        "chunks_not_skipped": len(kept),
        "interval_bounds_seconds": round(bounds_seconds, 3),
        "samples": len(picked),
        "sampled_with_cells": int(rows[:, 3].sum()),
        "evaluate_mean_seconds": float(rows[:, 0].mean()),
        "local_mean_seconds": float(rows[:, 1].mean()),
        "relabel_mean_seconds": float(rows[:, 2].mean()),
        "evaluate_p95_seconds": float(np.percentile(rows[:, 0], 95)),
    }


def _skipped(mech, grid, chunks, index) -> bool:
    slices = chunk_slices(index, chunks, grid.shape)
    nodes = [grid.nodes(a)[s] for a, s in enumerate(slices)]
    lo, hi = np.array([v[0] for v in nodes]), np.array([v[-1] for v in nodes])
    return box_outside_leg_limits(lo, hi, mech.base, mech.platform, mech.leg_min, mech.leg_max)


def _relabel_seconds(state, labels, index) -> float:
    """A relabel task's work on one chunk, with union-find (its dearer branch)."""
    start = time.perf_counter()
    block = read_block(state, index, expected=True, padded=True)
    chunk = passes._label_block(block, index)
    lookup = np.arange(chunk.k + 1, dtype=np.int64)
    uf.relabel(int(chunk.shape[-1]), chunk.rows, chunk.labels, lookup, chunk.labels)
    out = chunk.labels.reshape(block.shape)
    write_block(labels, index, out)
    project_chunk(block, out, (1, 2), chunk.rows)
    return time.perf_counter() - start


TASKS = tasks_of(globals())

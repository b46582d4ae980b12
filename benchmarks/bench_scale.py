"""The scale tables (issue 11): ``engine``, ``cluster`` and ``estimate``.

* ``engine``: evaluation of Table 2's grid at n = 31 and 51, the plain Numba kernel of
  sgpgrid 0.2 (one thread, no store) against the output-sensitive kernel (one thread, no
  store) and the engine (kernel, codec, store, two threads), in one process per row;
* ``cluster``: Table 2 end to end at n = 31 on local threads and on a 2-worker
  ``LocalCluster`` (worker processes), the same store contents;
* ``estimate``: per-chunk seconds of every chunk pass measured on sampled chunks of the
  n = 101 grid, and from them (with the merge time and the Dask overhead per task measured
  in this run) an estimate of an n = 101 run on 64 workers.

Each table's raw results are kept in ``results/NAME.json`` so later tables of the same run
can use them.
"""

from __future__ import annotations

import json

from benchmarks.common import RESULTS, run_task, write_table
from benchmarks.common import fmt_seconds as fmt

WORKERS = 64
ESTIMATE_N = 101
SAMPLES = 48


def _save(name: str, rows: list[dict]) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{name}.json").write_text(json.dumps(rows, indent=1))


def _load(name: str) -> list[dict]:
    path = RESULTS / f"{name}.json"
    return json.loads(path.read_text()) if path.exists() else []


def bench_engine(args):
    rows, raw = [], []
    for n in (31, 51):
        if n**6 > args.max_cells or n > args.max_n:
            continue
        r = run_task("evaluate_engine", {"n": n})
        raw.append(r)
        plain = r["plain_kernel_seconds"]
        rows.append(
            [
                f"{n}^6",
                f"{r['cells']:,}",
                f"{r['nodes_in_leg_limits']:,}",
                f"{r['chunks_skipped']} of {r['chunks']}",
                fmt(plain),
                f"{fmt(r['sparse_kernel_seconds'])} ({r['sparse_kernel_seconds'] / plain:.2f}x)",
                fmt(r["encode_seconds"]),
                fmt(r["engine_seconds"]),
                f"**{r['engine_seconds'] / plain:.2f}x**",
                r["peak_rss_mb"],
            ]
        )
    _save("engine", raw)
    write_table(
        "engine",
        "Evaluation of Table 2's grid: the engine against the plain Numba kernel",
        [
            "grid",
            "cells",
            "legs inside (det K evaluated)",
            "chunks skipped by bounds",
            "plain kernel (1 thread)",
            "output-sensitive kernel (1 thread)",
            "encode, chunks with cells (1 thread)",
            "engine (2 threads, store)",
            "engine / plain",
            "peak RSS MB",
        ],
        rows,
        "The kernels run over every chunk box in turn with no store; the engine is "
        "`sgpgrid.evaluate` (interval bounds, the kernel, the codec and the store writes, on "
        "two threads); 'encode' is the state codec alone (lz4 and crc32c) on the chunks that "
        "hold a cell, one thread; the rest of the engine's time is the store's I/O and the "
        "executor. All three give the same states (the task checks the counts; the "
        "tests check every state bit for bit). Target: engine at most 0.25x the plain kernel.",
    )


def bench_cluster(args):
    r = run_task("cluster", {"n": 31})
    _save("cluster", [r])
    ratio = r["cluster_seconds"] / r["threads_seconds"]
    write_table(
        "cluster",
        "Table 2 at n = 31 end to end: local threads against a 2-worker LocalCluster",
        [
            "grid",
            "chunks",
            "2 local threads (median)",
            "LocalCluster, 2 worker processes (median)",
            "overhead ratio",
            "cluster start",
            "workers' warm-up",
        ],
        [
            [
                "31^6",
                r["chunks"],
                fmt(r["threads_seconds"]),
                fmt(r["cluster_seconds"]),
                f"**{ratio:.2f}**",
                fmt(r["cluster_start_seconds"]),
                fmt(r["cluster_warm_up_seconds"]),
            ]
        ],
        "Evaluate, label (local pass, merge, relabel) and project, the same store contents "
        "(the task compares the volumes and counts); medians of 3 alternating runs each, "
        f"threads {' / '.join(fmt(t) for t in r['threads_runs'])}, cluster "
        f"{' / '.join(fmt(t) for t in r['cluster_runs'])}. The cluster is started and its workers "
        "load the compiled kernels (the benchmarks' warm-up, run on every worker) before the "
        "timed run; chunks go to the workers in batches, 8 tasks per worker and pass. "
        "Target: ratio at most 1.3.",
    )


def bench_estimate(args):
    s = run_task("chunk_sample", {"n": ESTIMATE_N, "samples": SAMPLES})
    table2 = {r["n"]: r for r in _load("table2")}
    cluster = _load("cluster")
    kept = s["chunks_not_skipped"]
    per_chunk = s["evaluate_mean_seconds"] + s["local_mean_seconds"] + s["relabel_mean_seconds"]
    compute = kept * per_chunk
    largest = max(table2) if table2 else None
    if largest:
        merge_measured = table2[largest]["label_pass_seconds"]["merge"]
        merge = merge_measured * (ESTIMATE_N / largest) ** 6
    else:
        merge_measured = merge = None
    if cluster:
        c = cluster[0]
        tasks = 3 * c["chunks"]  # evaluate, local and relabel tasks, over two workers
        overhead = max(c["cluster_seconds"] - c["threads_seconds"], 0.0) * 2 / tasks
    else:
        overhead = None
    scheduling = None if overhead is None else 3 * s["chunks"] * overhead / WORKERS
    total = compute / WORKERS + (merge or 0.0) + (scheduling or 0.0)
    result = {
        **s,
        "compute_core_seconds": compute,
        "merge_seconds_from": [largest, merge_measured],
        "merge_seconds": merge,
        "overhead_per_task": overhead,
        "scheduling_seconds": scheduling,
        "estimate_seconds": total,
    }
    _save("estimate", [result])
    mean = lambda key: f"{1e3 * s[key]:.0f} ms"  # noqa: E731
    rows = [
        ["chunks (shape)", f"{s['chunks']:,} ({'x'.join(map(str, s['chunk_shape']))})"],
        ["chunks not skipped by interval bounds", f"{kept:,}"],
        [
            f"sampled chunks ({s['samples']}; {s['sampled_with_cells']} with cells)",
            f"evaluate {mean('evaluate_mean_seconds')}, local pass "
            f"{mean('local_mean_seconds')}, relabel {mean('relabel_mean_seconds')} per chunk",
        ],
        ["chunk passes, all chunks, one core", fmt(compute)],
        [f"... on {WORKERS} workers", fmt(compute / WORKERS)],
        [
            "merge (serial, on the client)",
            "-"
            if merge is None
            else f"{fmt(merge)} (n = {largest}: {fmt(merge_measured)}, scaled by cells)",
        ],
        [
            "Dask overhead",
            "-"
            if scheduling is None
            else f"{fmt(scheduling)} ({1e3 * overhead:.1f} ms per task, from the cluster table)",
        ],
        [f"**estimate, n = {ESTIMATE_N} on {WORKERS} workers**", f"**{fmt(total)}**"],
    ]
    write_table(
        "estimate",
        f"Estimate: Table 2 at n = {ESTIMATE_N} on {WORKERS} Dask workers",
        ["quantity", "value"],
        rows,
        "Per-chunk seconds measured here on one core for a random sample of the chunks "
        "interval bounds keep (the others cost microseconds), times the number of such "
        "chunks, divided among the workers; plus the merge, which runs on the client and is "
        "scaled from this run's largest Table 2 row by the number of cells, and the Dask "
        "overhead per task measured against local threads. It assumes storage that keeps "
        "up (a chunk is under 1 MB on disk) and workers as fast as this machine's cores.",
    )

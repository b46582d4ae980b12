"""Design sweeps (docs/sweeps.md) of the semi-regular 6-6 family on Table 2 grids, one run.

Run as ``python -m benchmarks.bench_sweep`` (about 15 min) or with the other tables,
``python -m benchmarks --tables sweep``. Options: ``--designs`` (1000, the n = 16 sweep),
``--quick`` (small counts, for a try). Writes ``benchmarks/results/sweep.md`` and
``sweep.csv``. Every part runs in a fresh process after a warm-up sweep that loads the
kernels; the designs are Latin-hypercube samples of ``configs/sweep_semiregular.yaml``'s
bounds (base and platform radius, both half angles, stroke):

1. Designs per second at n = 11, 16 and 21 on this machine (2 threads), the n = 16 sweep of
   ``--designs`` designs being the issue's target (at most 5 minutes for 1,000).
2. The sweep's time against the engine's alone for the same designs, on one thread:
   :func:`~sgpgrid.analysis.design.measure_design` called in a loop on mechanisms and grids
   made beforehand, against ``run_sweep`` with its output (configs checked per design, the
   design log, the dataset's Zarr, CSV and markdown; no figures), alternating, medians.
3. Against a loop of ``sgpgrid run`` processes (stages evaluate, label, volume) for a few of
   the same designs: seconds per design.
4. A Dask LocalCluster (2 worker processes, 1 thread each, started and warmed beforehand)
   against 2 threads, the same designs, alternating.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from benchmarks.common import ROOT, run_task, task_main, tasks_of, write_tables

MODULE = "benchmarks.bench_sweep"
EXAMPLE = ROOT / "configs" / "sweep_semiregular.yaml"


def _sweep_data(n: int, count: int, seed: int, output: str | None) -> dict:
    """The example sweep at ``n`` nodes per axis: ``count`` LHS designs over its bounds."""
    data = yaml.safe_load(EXAMPLE.read_text())
    base = data["base"]
    base["grid"]["n"] = n
    data["base"] = base
    data["sample"] = {"method": "lhs", "count": count, "seed": seed}
    data.pop("output", None)
    if output is not None:
        data["output"] = output
    return data


def _spec(n, count, seed, output=None):
    from sgpgrid.app.sweep.spec import sweep_from_dict

    return sweep_from_dict(_sweep_data(n, count, seed, output), allow_output_anywhere=True)


def _warm(workers=1, client=None):
    from sgpgrid.app.sweep.run import run_sweep

    run_sweep(_spec(5, 4, 99), workers=workers, client=client, progress=False)


# -- child tasks ---------------------------------------------------------------------------------
def task_rate(n: int, count: int, workers: int) -> dict:
    from sgpgrid.app.sweep.run import run_sweep

    _warm()
    with tempfile.TemporaryDirectory(prefix="sgpgrid-sweep-") as tmp:
        spec = _spec(n, count, 0, f"{tmp}/out")
        started = time.perf_counter()
        run = run_sweep(spec, workers=workers, progress=False, figures=False)
        seconds = time.perf_counter() - started
        started = time.perf_counter()
        from sgpgrid.app.sweep.figures import sweep_figures

        figures = len(sweep_figures(run.dataset, Path(tmp) / "figures"))
        figure_seconds = time.perf_counter() - started
    ds = run.dataset
    return {
        "n": n,
        "designs": count,
        "seconds": seconds,
        "ok": int(ds.ok.sum()),
        "engine_seconds": float(ds.measures["seconds"][ds.ok].sum()),
        "figures": figures,
        "figure_seconds": figure_seconds,
    }


def task_overhead(n: int, count: int, repeats: int) -> dict:
    """Engine alone against the sweep, one thread, alternating."""
    from sgpgrid.analysis.design import measure_design
    from sgpgrid.app.config import config_from_dict
    from sgpgrid.app.sweep.run import design_tasks, run_sweep

    _warm()
    spec = _spec(n, count, 1)
    designs = []
    for task in design_tasks(spec, None):
        try:
            config = config_from_dict(task.mapping, allow_output_anywhere=True)
        except Exception:  # a degenerate design: the sweep records it, the engine skips it
            continue
        designs.append((config.mechanism, config.grid))
    engine, sweep = [], []
    for r in range(repeats):
        for part in ("engine", "sweep") if r % 2 == 0 else ("sweep", "engine"):
            if part == "engine":
                started = time.perf_counter()
                for mechanism, grid in designs:
                    measure_design(
                        mechanism,
                        grid,
                        fixed_orientation=spec.fixed_orientation,
                        margin_samples=spec.margin_samples,
                    )
                engine.append(time.perf_counter() - started)
            else:
                with tempfile.TemporaryDirectory(prefix="sgpgrid-sweep-") as tmp:
                    started = time.perf_counter()
                    run_sweep(
                        _spec(n, count, 1, f"{tmp}/out"), workers=1, progress=False, figures=False
                    )
                    sweep.append(time.perf_counter() - started)
    return {"n": n, "designs": count, "valid": len(designs), "engine": engine, "sweep": sweep}


def task_run_loop(n: int, count: int) -> dict:
    """The same designs as separate `sgpgrid run` processes, then as one sweep (2 threads)."""
    from sgpgrid.app.sweep.run import design_tasks, run_sweep

    spec = _spec(n, count, 2)
    times = []
    with tempfile.TemporaryDirectory(prefix="sgpgrid-runs-") as tmp:
        for task in design_tasks(spec, None):
            mapping = {
                **task.mapping,
                "name": f"d{task.index}",
                "output": f"{tmp}/d{task.index}",
                "stages": ["evaluate", "label", "volume"],
            }
            path = Path(tmp) / f"d{task.index}.yaml"
            path.write_text(yaml.safe_dump(mapping))
            started = time.perf_counter()
            done = subprocess.run(
                [sys.executable, "-m", "sgpgrid", "run", str(path), "--quiet"],
                cwd=tmp,
                capture_output=True,
            )
            times.append(time.perf_counter() - started)
            if done.returncode not in (0, 2):
                raise RuntimeError(done.stderr.decode()[-2000:])
        _warm()
        started = time.perf_counter()
        run_sweep(_spec(n, count, 2, f"{tmp}/sweep"), progress=False, figures=False)
        sweep = time.perf_counter() - started
    return {"n": n, "designs": count, "runs": times, "sweep": sweep}


def task_cluster(n: int, count: int, repeats: int) -> dict:
    from distributed import Client, LocalCluster

    from sgpgrid.app.sweep.run import run_sweep

    started = time.perf_counter()
    cluster = LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        env={"NUMBA_NUM_THREADS": "1"},
    )
    client = Client(cluster)
    _warm(client=client)
    startup = time.perf_counter() - started
    _warm(workers=2)
    local, dask = [], []
    try:
        for r in range(repeats):
            for part in ("threads", "dask") if r % 2 == 0 else ("dask", "threads"):
                with tempfile.TemporaryDirectory(prefix="sgpgrid-sweep-") as tmp:
                    spec = _spec(n, count, 3, f"{tmp}/out")
                    started = time.perf_counter()
                    if part == "dask":
                        run_sweep(spec, client=client, progress=False, figures=False)
                        dask.append(time.perf_counter() - started)
                    else:
                        run_sweep(spec, workers=2, progress=False, figures=False)
                        local.append(time.perf_counter() - started)
    finally:
        client.close()
        cluster.close()
    return {"n": n, "designs": count, "threads": local, "dask": dask, "startup": startup}


# -- the tables ----------------------------------------------------------------------------------
def _load() -> str:
    return ", ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog=f"python -m {MODULE}", description=__doc__)
    parser.add_argument("--designs", type=int, default=1000)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    q = args.quick
    blocks = [_rates(args.designs if not q else 40, q), _overhead(q), _run_loop(q), _cluster(q)]
    write_tables(
        "sweep", "Design sweeps (issue 19): semi-regular 6-6 designs on Table 2 grids", blocks, NOTE
    )
    return 0


def _child(task: str, args: dict) -> dict:
    return run_task(task, args, module=MODULE)


def _rates(designs: int, quick: bool):
    rows = []
    for n, count in ((11, 20 if quick else 300), (16, designs), (21, 4 if quick else 60)):
        load = _load()
        r = _child("rate", {"n": n, "count": count, "workers": 2})
        target = (
            "-"
            if n != 16
            else f"{r['seconds'] / 60:.2f} min for {count} (target <= 5 min per 1,000)"
        )
        rows.append(
            [
                f"{n}^6",
                count,
                r["ok"],
                f"{r['seconds']:.1f} s",
                f"{count / r['seconds']:.2f}",
                f"{r['engine_seconds'] / r['ok'] * 1e3:.0f} ms" if r["ok"] else "-",
                r["peak_rss_mb"],
                f"{r['figures']} in {r['figure_seconds']:.1f} s",
                target,
                load,
            ]
        )
    header = [
        "grid",
        "designs",
        "ok",
        "sweep wall time",
        "designs/s",
        "engine time per design (one thread)",
        "peak RSS MB",
        "figures",
        "target",
        "load before (1, 5, 15 min)",
    ]
    return "1. Designs per second, LHS designs, 2 threads", header, rows


def _overhead(quick: bool):
    load = _load()
    r = _child("overhead", {"n": 16, "count": 10 if quick else 100, "repeats": 2 if quick else 4})
    engine, sweep = statistics.median(r["engine"]), statistics.median(r["sweep"])
    row = [
        f"{r['n']}^6",
        r["designs"],
        r["valid"],
        f"{engine:.2f} s",
        f"{sweep:.2f} s",
        f"{100 * (sweep / engine - 1):+.1f} % (target <= 10 %)",
        " / ".join(f"{e:.2f}" for e in r["engine"]),
        " / ".join(f"{s:.2f}" for s in r["sweep"]),
        load,
    ]
    header = [
        "grid",
        "designs",
        "valid designs",
        "engine alone, median",
        "sweep, median",
        "overhead",
        "engine runs (s)",
        "sweep runs (s)",
        "load before",
    ]
    return (
        "2. The sweep against the engine alone, one thread, the same designs (alternating)",
        header,
        [row],
    )


def _run_loop(quick: bool):
    load = _load()
    r = _child("run_loop", {"n": 16, "count": 3 if quick else 10})
    per_run = statistics.median(r["runs"])
    per_sweep = r["sweep"] / r["designs"]
    row = [
        f"{r['n']}^6",
        r["designs"],
        f"{per_run:.2f} s",
        f"{per_sweep:.3f} s",
        f"{per_run / per_sweep:.0f}x",
        load,
    ]
    header = [
        "grid",
        "designs",
        "`sgpgrid run` per design (median, a process each)",
        "sweep per design (2 threads)",
        "run loop / sweep",
        "load before",
    ]
    return "3. Against a loop of `sgpgrid run` processes (evaluate, label, volume)", header, [row]


def _cluster(quick: bool):
    load = _load()
    r = _child("cluster", {"n": 16, "count": 20 if quick else 200, "repeats": 2 if quick else 3})
    threads, dask = statistics.median(r["threads"]), statistics.median(r["dask"])
    row = [
        f"{r['n']}^6",
        r["designs"],
        f"{threads:.1f} s",
        f"{dask:.1f} s",
        f"{dask / threads:.2f}x (target <= 1.3x)",
        f"{r['startup']:.1f} s",
        load,
    ]
    header = [
        "grid",
        "designs",
        "2 threads, median",
        "LocalCluster 2 x 1, median",
        "LocalCluster / threads",
        "cluster start and warm-up (not counted)",
        "load before",
    ]
    return "4. A Dask LocalCluster against threads, the same designs (alternating)", header, [row]


NOTE = (
    "The designs are Latin-hypercube samples over configs/sweep_semiregular.yaml's bounds; each "
    "part runs in a fresh process after a warm-up sweep (kernels loaded from Numba's cache). "
    "Engine time is `measure_design`'s: evaluation, labelling and projection in memory, the "
    "Table 1 grid and the margin sample."
)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--task":
        sys.exit(task_main(tasks_of(globals()), sys.argv[1:]))
    sys.exit(main())

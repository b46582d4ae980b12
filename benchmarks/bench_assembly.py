"""The paper's assembly-mode change px1 -> px2 (section 5.4) against the paper and OMPL.

Run as ``python -m benchmarks.bench_assembly [STORE]`` (default: a temporary 21^6 Eq. 17
workspace, built first). Writes ``benchmarks/results/assembly.md`` and ``assembly.csv``:

* sgpgrid's ``plan_assembly_change`` for seeds 0-4: first-path time, and over a 10 s budget
  the time at which the best objective value was first reached within 1 %, beside the
  paper's 5.220 s and
  30.470 s; every path re-checked with the plain-numpy state rule (negative throughout) and
  its legs at both ends compared;
* OMPL's planners through :mod:`sgpgrid.planning.ompl` on the same query (px1 to the nearest
  node of px2 that a straight valid motion joins to px2, as in paper Eq. 27) with the same
  validity checker and motion validator: solved seeds of 5 within 10 s and the median time.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import RESULTS, measured_line, write_result
from sgpgrid import (
    Grid,
    Mechanism,
    Validity,
    assembly_modes,
    build_workspace,
    open_workspace,
    paper,
    plan_assembly_change,
)
from sgpgrid.errors import NoPathFoundError
from sgpgrid.planning.assembly import _nearest_node

SEEDS = range(5)
BUDGET = 10.0
OMPL_PLANNERS = ("RRTConnect", "PRM", "PRMstar", "BITstar")


def workspace(store):
    if store is not None:
        return open_workspace(store)
    lower, upper = zip(*paper.PATH_BOUNDS, strict=True)
    path = Path(tempfile.mkdtemp(prefix="sgpgrid-bench-")) / "workspace.zarr"
    ws = build_workspace(
        Mechanism.paper(),
        Grid(lower, upper, paper.PATH_N),
        path,
        stages=("evaluate", "label", "clearance"),
        progress=False,
    )
    return ws


def reference_negative(ws, path) -> bool:
    """The plain state rule (tests/reference.py's arithmetic) at every pose and midpoint."""
    m = ws.mechanism
    poses = np.vstack([path, (path[:-1] + path[1:]) / 2])
    from sgpgrid.model._kernels.kinematics import state_pose  # jitted twin, for speed

    return all(state_pose(p, m.base, m.platform, m.leg_min, m.leg_max) == -1 for p in poses)


def ours(ws) -> list[dict]:
    rows = []
    options = {"progress": False}
    plan_assembly_change(ws, paper.PX1, seed=99, time_limit=0, **options)  # warm-up
    for seed in SEEDS:  # each call: a new planner, an empty roadmap
        first = plan_assembly_change(ws, paper.PX1, seed=seed, time_limit=0, **options)
        full = plan_assembly_change(ws, paper.PX1, seed=seed, time_limit=BUDGET, **options)
        best = full.objective_value
        reached = next(s for s, _, value in full.history if value <= best * 1.01)
        rows.append(
            {
                "seed": seed,
                "first": first.first_path_seconds,
                "reached": reached,
                "value_first": first.objective_value,
                "value_best": best,
                "vias": len(full.waypoints) - 2,
                "samples": full.samples,
                "smoothed": full.smoothed,
                "legs": float(np.abs(full.legs[0] - full.legs[-1]).max()),
                "negative": reference_negative(ws, first.path)
                and reference_negative(ws, full.path),
            }
        )
    return rows


def ompl_runs(ws) -> dict:
    from sgpgrid.planning import ompl as so

    home = ws.component_of(paper.PX1)
    validity = Validity(ws, home, progress=False)
    target = next(m for m in assembly_modes(ws, paper.PX1) if m.reachable).pose
    goal = _nearest_node(validity, target)
    results = {}
    for name in OMPL_PLANNERS:
        runs = []
        for seed in SEEDS:
            setup = so.setup_for(
                validity, planner=name, seed=seed, cost_threshold=so.FIRST_SOLUTION
            )
            try:
                r = so.solve(setup, np.array(paper.PX1), goal, time_limit=BUDGET)
            except NoPathFoundError:  # no exact solution within the budget
                runs.append(None)
            else:
                runs.append(r.first_path_seconds)
        results[name] = runs
    return results


def table(rows, omplr) -> list[str]:
    first = np.median([r["first"] for r in rows])
    reached = np.median([r["reached"] for r in rows])
    lines = [
        "## Assembly-mode change px1 -> px2 (paper section 5.4) on the 21^6 Eq. 17 grid",
        "",
        measured_line(),
        "",
        "| seed | first path | best objective value reached (within 1 %) | first value | "
        "best value | "
        "via points | samples | smoothed | legs at both ends differ by | "
        "negative throughout (dense re-check) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['seed']} | {r['first'] * 1e3:.1f} ms | {r['reached']:.3g} s | "
            f"{r['value_first']:.2f} | "
            f"{r['value_best']:.2f} | {r['vias']} | {r['samples']} | {r['smoothed']} | "
            f"{r['legs']:.1e} | {r['negative']} |"
        )
    lines += [
        "",
        f"Median first path {first * 1e3:.1f} ms against the paper's "
        f"{paper.ASSEMBLY_FIRST_PATH_SECONDS} s "
        f"({paper.ASSEMBLY_FIRST_PATH_SECONDS / first:.0f}x); "
        f'best objective value (`"clearance"`) reached after a median {reached:.3g} s '
        f"against the paper's "
        f"{paper.ASSEMBLY_CONVERGED_SECONDS} s to convergence.",
        "",
        "| OMPL planner (same checks) | solved within 10 s | median first solution |",
        "|---|---|---|",
    ]
    for name, runs in omplr.items():
        solved = [t for t in runs if t is not None]
        median = f"{np.median(solved):.3g} s" if solved else "-"
        lines.append(f"| {name} | {len(solved)} of {len(runs)} | {median} |")
    lines += ["", f"Load average at the end: {', '.join(f'{v:.2f}' for v in os.getloadavg())}."]
    return lines


def main(argv) -> int:
    ws = workspace(argv[1] if len(argv) > 1 else None)
    start = time.perf_counter()
    rows = ours(ws)
    omplr = ompl_runs(ws)
    text = (
        "\n".join(table(rows, omplr))
        + f"\n\nScript run time {time.perf_counter() - start:.0f} s.\n"
    )
    write_result("assembly", text)
    with open(RESULTS / "assembly.csv", "w") as f:
        f.write(",".join(rows[0]) + "\n")
        for r in rows:
            f.write(",".join(str(v) for v in r.values()) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

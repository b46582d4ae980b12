"""Adaptive refinement of boundary cells against the uniform grids of the paper's Table 1.

Run as ``python -m benchmarks.bench_adaptive``. Prints a markdown table and writes it to
``benchmarks/results/adaptive.md`` and ``adaptive.csv``:

* base n = 51 on the paper's box, depths 0..8 (a region stops after a depth over 60 s), for
  the regions "cells" (the base cells, the paper's convention) and "box" (exactly the bounds);
* the uniform 801 grid (Table 1's finest), timed with ``evaluate_box`` in this run, the
  paper's converged 2.712 and Jiang and Gosselin's 2.758013;
* two checks on the comparison: a larger box (does the box cut the workspace?) and the
  neighbour rule without the leg-limit test (what does it miss?).
"""

from __future__ import annotations

import csv
import resource
import sys
import time

from benchmarks.common import RESULTS, markdown_table, measured_line, write_result
from sgpgrid import Grid, Mechanism, adaptive_volume, paper
from sgpgrid.stages.evaluate import evaluate_box

BASE_N = 51
DEPTHS = range(9)
STOP_AFTER = 60.0  # seconds: no deeper run once a depth took longer
# Table 1, n = 801: volume, cells, seconds (on a cluster)
PAPER_801 = (paper.TABLE1[801][0], paper.TABLE1[801][1], paper.TABLE1[801][4])
PAPER_CONVERGED = paper.TABLE1_CONVERGED
JIANG_GOSSELIN = paper.JIANG_GOSSELIN
# same finest cells as base 51 (0.12 x 0.12 x 0.04 at level 0), on x, y in [-3.6, 3.6] and
# z in [-1, 3]: the workspace (x -1.7..0.8, y -0.8..2.0, z 0.1..2.0) is nowhere near it
LARGE_BOUNDS = ((-3.6, 3.6), (-3.6, 3.6), (-1.0, 3.0))
LARGE_N = (61, 61, 101)
CHECK_DEPTH = 6


def sig(value: float, digits: int = 5) -> str:
    return f"{value:.{digits}g}"


def main() -> int:
    mech = Mechanism.paper()
    started = time.perf_counter()
    adaptive_volume(mech, base_n=11, depth=2)  # compile (or load from cache) the kernels
    compile_seconds = time.perf_counter() - started

    grid = Grid([-3, -3, 0], [3, 3, 2], 801)
    evaluate_box(mech, Grid([-3, -3, 0], [3, 3, 2], 11))  # its kernel, compiled apart
    started = time.perf_counter()
    states, evaluated, _ = evaluate_box(mech, grid)
    uniform_seconds = time.perf_counter() - started
    uniform_cells = int((states == 1).sum())
    del states
    uniform_volume = uniform_cells * grid.cell_volume
    assert uniform_cells == PAPER_801[1], uniform_cells

    header = [
        "region", "base n", "depth", "evaluations", "seconds", "volume", "interval",
        "error bound", "boundary cells", "volume - uniform 801",
    ]  # fmt: skip
    rows, records = [], []

    def record(label, result, base_n, bounds="paper"):
        last = result.levels[-1]
        rows.append(
            [
                label, base_n, result.depth, f"{result.evaluations:,}", f"{result.seconds:.3g}",
                sig(result.volume), f"[{sig(result.lower)}, {sig(result.upper)}]",
                f"{result.error_bound:.2g}", f"{last.boundary:,}",
                f"{result.volume - uniform_volume:+.1e}",
            ]
        )  # fmt: skip
        records.append(
            [
                "adaptive", label, bounds, base_n, result.depth, result.evaluations,
                f"{result.seconds:.4f}", repr(result.volume), repr(result.lower),
                repr(result.upper), repr(result.error_bound), last.boundary, "",
            ]
        )  # fmt: skip
        print(" | ".join(str(c) for c in rows[-1]), flush=True)

    for region in ("cells", "box"):
        for depth in DEPTHS:
            result = adaptive_volume(mech, base_n=BASE_N, depth=depth, region=region)
            record(region, result, BASE_N)
            if result.seconds > STOP_AFTER:
                break

    large = adaptive_volume(
        mech, bounds=LARGE_BOUNDS, base_n=LARGE_N, depth=CHECK_DEPTH, region="box"
    )
    record("box x, y in [-3.6, 3.6], z in [-1, 3]", large, "61, 61, 101", "large")
    alone = adaptive_volume(mech, base_n=BASE_N, depth=CHECK_DEPTH, leg_bounds=False)
    record("cells, neighbour rule only (leg_bounds=False)", alone, BASE_N, "paper")

    references = [
        ["uniform 801 (evaluate_box, this run)", uniform_cells, evaluated, uniform_seconds,
         uniform_volume],
        ["paper, Table 1, n = 801 (cluster)", PAPER_801[1], "", PAPER_801[2], PAPER_801[0]],
        ["paper, converged", "", "", "", PAPER_CONVERGED],
        ["Jiang and Gosselin (2008), no box", "", "", "", JIANG_GOSSELIN],
    ]  # fmt: skip
    for name, cells, nodes, seconds, volume in references:
        records.append(
            ["reference", name, "paper", 801 if "801" in name else "", "", nodes, seconds,
             repr(volume), "", "", "", "", cells]
        )  # fmt: skip

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    lines = [
        "## Adaptive refinement of boundary cells (fixed orientation 0, positive aspect)",
        "",
        measured_line(),
        "",
        "Paper's box x, y in [-3, 3], z in [0, 2] unless stated. `cells`: the union of the base "
        "cells (half a cell beyond the bounds, the paper's convention); `box`: exactly the "
        "bounds. The interval is [cells not split and in the aspect, + every finest boundary "
        "cell]; error bound = its width. Evaluations: `Mechanism.state`-identical state "
        "evaluations (cell centres and neighbour centres).",
        "",
        *markdown_table(header, rows),
        "",
        "| reference | positive cells | nodes in the leg limits | seconds | volume |",
        "|---|---|---|---|---|",
        *(
            f"| {name} | {cells if cells == '' else f'{cells:,}'} | "
            f"{nodes if nodes == '' else f'{nodes:,}'} | "
            f"{seconds if seconds == '' else f'{seconds:.3g}'} | {volume} |"
            for name, cells, nodes, seconds, volume in references
        ),
        "",
        f"Kernel compilation (or cache load) before the runs: {compile_seconds:.2f} s. "
        f"Peak RSS of the whole run: {peak:.0f} MB. A region stops after the first depth "
        f"over {STOP_AFTER:.0f} s.",
    ]
    print()
    write_result("adaptive", "\n".join(lines) + "\n")
    with open(RESULTS / "adaptive.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(
            ["method", "region", "bounds", "base_n", "depth", "evaluations", "seconds", "volume",
             "lower", "upper", "error_bound", "boundary_cells", "positive_cells"]
        )  # fmt: skip
        writer.writerows(records)
    return 0


if __name__ == "__main__":
    sys.exit(main())

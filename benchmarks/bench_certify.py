"""The certified motion check (docs/model.md 14) on one core, against the sampled check.

Run as ``python -m benchmarks.bench_certify [--n 400] [--repeat 20] [--seed 0]`` (or
``python benchmarks/bench_certify.py``). Prints markdown tables:

* by motion length (0.5, 1, 2, 4, 8 cells of the Eq. 17 grid, random directions in index
  space, starts random poses in ``paper.PATH_BOUNDS`` with legs inside and ``|det K|`` above
  1e-3 of Hadamard's bound): microseconds per motion of the serial kernel (median, p95; CPU
  time of this process, each motion repeated, the call overhead subtracted), boxes per motion,
  the shares certified / violation / undecided, and the same for the sampled check of the
  planner (``ceil(10 L) + 1`` samples, L the L-infinity length in cells, the state rule at
  each);
* the same for edges between two valid poses of one aspect (roadmap-like edges);
* boxes per certified motion for each box enclosure of docs/model.md 14.4;
* the compile time apart: a fresh process with an empty Numba cache.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sgpgrid import Mechanism, paper  # noqa: E402
from sgpgrid._jit import serial  # noqa: E402
from sgpgrid.model._kernels import certify as kc  # noqa: E402
from sgpgrid.model._kernels.kinematics import state_pose  # noqa: E402

CELL = np.array([0.3, 0.3, 0.1, math.pi / 20, math.pi / 20, math.pi / 20])  # Eq. 17, n = 21
LENGTHS = (0.5, 1.0, 2.0, 4.0, 8.0)
MAX_BOXES = 200
METHODS = {
    "Taylor": kc.TAYLOR,
    "naive": kc.NAIVE,
    "mean value": kc.MEAN_VALUE,
    "naive and mean value": kc.INTERSECTED,
    "Lipschitz": kc.LIPSCHITZ,
    "slope": kc.SLOPE,
    "Taylor, scaled": kc.PERRON,
    "default (Taylor, scaled + slope)": kc.DEFAULT_METHOD,
}
COMPILE_CODE = """
import time
import numpy as np
from sgpgrid import Mechanism, paper
from sgpgrid.model.certify import certify_motion, certify_motions
m = Mechanism.paper()
t = time.perf_counter()
certify_motion(m, paper.P1, paper.P2)
t1 = time.perf_counter()
certify_motions(m, np.array([paper.P1] * 4), np.array([paper.P2] * 4))
print(t1 - t, time.perf_counter() - t1)
"""


@serial
def sampled_check(a, b, per_cell, spacing, base, platform, leg_min, leg_max, aspect, repeat):
    """The planner's sampled check: the state rule at ``ceil(per_cell L) + 1`` poses."""
    ok = True
    for _ in range(repeat):
        longest = 0.0
        for i in range(6):
            longest = max(longest, abs(b[i] - a[i]) / spacing[i])
        n = max(int(math.ceil(per_cell * longest)) + 1, 2)
        pose = np.empty(6)
        ok = True
        for j in range(n):
            t = j / (n - 1)
            for i in range(6):
                pose[i] = a[i] + t * (b[i] - a[i])
            if state_pose(pose, base, platform, leg_min, leg_max) != aspect:
                ok = False
                break
    return ok


def valid_starts(mech, rng, n: int) -> np.ndarray:
    """Random poses in PATH_BOUNDS with legs inside and |det K| >= 1e-3 Hadamard's bound."""
    lo = np.array([b[0] for b in paper.PATH_BOUNDS])
    hi = np.array([b[1] for b in paper.PATH_BOUNDS])
    out: list[np.ndarray] = []
    while len(out) < n:
        poses = rng.uniform(lo, hi, (20000, 6))
        legs = mech.ik(poses)
        det, bound = mech.det_k(poses)
        inside = np.all((legs > mech.leg_min) & (legs < mech.leg_max), axis=1)
        out.extend(poses[inside & (np.abs(det) > 1e-3 * bound)])
    return np.array(out[:n])


def edges(mech, rng, n: int, cells: float, same_aspect: bool) -> tuple[np.ndarray, np.ndarray]:
    """Motions of ``cells`` cell widths (index space) in random directions from valid starts;
    with ``same_aspect``, only those whose end is valid and of the start's aspect."""
    starts, ends = [], []
    while len(starts) < n:
        a = valid_starts(mech, rng, n)
        d = rng.normal(size=(n, 6))
        d /= np.linalg.norm(d, axis=1)[:, None]
        b = a + d * cells * CELL
        keep = np.ones(n, bool)
        if same_aspect:
            keep = mech.state(b) == mech.state(a)
        starts.extend(a[keep])
        ends.extend(b[keep])
    return np.array(starts[:n]), np.array(ends[:n])


def time_certified(starts, ends, geo, lim, method, repeat):
    """Per motion: microseconds (CPU time, call overhead subtracted), outcome, boxes."""
    n = len(starts)
    out = np.zeros((1, 6))
    boxes = np.zeros(1, np.int64)
    kc.certify_serial(starts[:1], ends[:1], geo, lim, 0.0, MAX_BOXES, method, 1, out, boxes)
    args = (geo, lim, 0.0, MAX_BOXES, method)
    overhead = _overhead(lambda r: kc.certify_serial(starts[:1], ends[:1], *args, r, out, boxes))
    micro, outcome, count = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        s, e = starts[k : k + 1], ends[k : k + 1]
        t = time.process_time()
        kc.certify_serial(s, e, geo, lim, 0.0, MAX_BOXES, method, repeat, out, boxes)
        micro[k] = max((time.process_time() - t - overhead) / repeat * 1e6, 0.0)
        outcome[k], count[k] = out[0, 0], boxes[0]
    return micro, outcome, count


def time_sampled(mech, starts, ends, repeat):
    base, platform = mech.base, mech.platform
    n = len(starts)
    micro, accepted = np.empty(n), np.empty(n, bool)
    aspects = mech.state(starts)
    args = (10.0, CELL, base, platform, mech.leg_min, mech.leg_max)
    sampled_check(starts[0], ends[0], *args, int(aspects[0]), 1)
    overhead = _overhead(lambda r: sampled_check(starts[0], ends[0], *args, int(aspects[0]), r))
    for k in range(n):
        t = time.process_time()
        accepted[k] = sampled_check(starts[k], ends[k], *args, int(aspects[k]), repeat)
        micro[k] = max((time.process_time() - t - overhead) / repeat * 1e6, 0.0)
    return micro, accepted


def _overhead(call) -> float:
    """The CPU time of one kernel call that does no work (``repeat = 0``), median of 200."""
    times = []
    for _ in range(200):
        t = time.process_time()
        call(0)
        times.append(time.process_time() - t)
    return float(np.median(times))


def length_table(mech, rng, n, repeat, same_aspect) -> list[str]:
    geo, lim = kc.motion_data(mech.base, mech.platform, mech.leg_min, mech.leg_max)
    rows = [
        "| cells | us median | us p95 | us median, certified | boxes median / mean / p95 "
        "| certified | violation | undecided | sampled us median | sampled us p95 "
        "| sampled accepts |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cells in LENGTHS:
        starts, ends = edges(mech, rng, n, cells, same_aspect)
        micro, outcome, boxes = time_certified(starts, ends, geo, lim, kc.DEFAULT_METHOD, repeat)
        smicro, accepted = time_sampled(mech, starts, ends, repeat)
        cert = outcome == kc.CERTIFIED
        rows.append(
            f"| {cells:g} | {np.median(micro):.1f} | {np.percentile(micro, 95):.1f} "
            f"| {np.median(micro[cert]) if cert.any() else math.nan:.1f} "
            f"| {np.median(boxes):.0f} / {boxes.mean():.1f} / {np.percentile(boxes, 95):.0f} "
            f"| {cert.mean():.2f} | {(outcome == kc.VIOLATION).mean():.2f} "
            f"| {(outcome == kc.UNDECIDED).mean():.2f} | {np.median(smicro):.1f} "
            f"| {np.percentile(smicro, 95):.1f} | {accepted.mean():.2f} |"
        )
    return rows


def method_table(mech, rng, n) -> list[str]:
    """Boxes per certified motion (median / mean) and mean us per motion, by enclosure."""
    geo, lim = kc.motion_data(mech.base, mech.platform, mech.leg_min, mech.leg_max)
    motions = {cells: edges(mech, rng, n, cells, True) for cells in LENGTHS[:4]}
    rows = [
        "| enclosure | " + " | ".join(f"{c:g} cells: boxes, us" for c in motions) + " |",
        "|---|" + "---|" * len(motions),
    ]
    for name, method in METHODS.items():
        cols = []
        for starts, ends in motions.values():
            out = np.zeros((len(starts), 6))
            boxes = np.zeros(len(starts), np.int64)
            kc.certify_serial(starts[:1], ends[:1], geo, lim, 0.0, MAX_BOXES, method, 1,
                              out[:1], boxes[:1])  # fmt: skip
            t = time.process_time()
            kc.certify_serial(starts, ends, geo, lim, 0.0, MAX_BOXES, method, 3, out, boxes)
            micro = (time.process_time() - t) / len(starts) / 3 * 1e6
            cert = out[:, 0] == kc.CERTIFIED
            cols.append(f"{np.median(boxes[cert]):.0f} / {boxes[cert].mean():.1f}, {micro:.1f}")
        rows.append(f"| {name} | " + " | ".join(cols) + " |")
    return rows


def compile_seconds() -> tuple[float, float]:
    """First serial and first batch (parallel) call in a fresh process, empty Numba cache."""
    with tempfile.TemporaryDirectory(prefix="sgpgrid-certify-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        command = [sys.executable, "-c", COMPILE_CODE]
        root = Path(__file__).resolve().parents[1]
        out = subprocess.run(command, env=env, capture_output=True, text=True, check=True, cwd=root)
    first, batch = out.stdout.strip().splitlines()[-1].split()
    return float(first), float(batch)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=400, help="motions per length")
    parser.add_argument("--repeat", type=int, default=20, help="repetitions per motion")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-compile", action="store_true", help="skip the compile timing")
    args = parser.parse_args(argv)
    mech = Mechanism.paper()
    rng = np.random.default_rng(args.seed)
    print("## Certified motion check, one core (docs/model.md 14)\n")
    print(f"{args.n} motions per length, each repeated {args.repeat} times; CPU time.\n")
    print("### Random motions from valid starts\n")
    print("\n".join(length_table(mech, rng, args.n, args.repeat, same_aspect=False)))
    print("\n### Edges between valid poses of one aspect\n")
    print("\n".join(length_table(mech, rng, args.n, args.repeat, same_aspect=True)))
    print("\n### Boxes per certified edge (median / mean) and us per edge, by enclosure\n")
    print("\n".join(method_table(mech, rng, max(args.n // 2, 50))))
    if not args.no_compile:
        first, batch = compile_seconds()
        print(f"\nCompile (fresh process, empty cache): serial kernel {first:.1f} s, "
              f"then the parallel batch kernel {batch:.1f} s.")  # fmt: skip


if __name__ == "__main__":
    main()

"""Direct kinematics (DK) of the paper's 3-3 platform on one core, against a scipy multi-start.

Run as ``python -m benchmarks.bench_dk [--n 20000] [--n-scipy 200] [--starts 50]``. Prints a
markdown table and writes it to ``benchmarks/results/dk.md`` and ``dk.csv``:

* throughput of ``direct_kinematics`` (Nanua, Waldron & Murthy 1990; Innocenti &
  Parenti-Castelli 1990; docs/model.md section 10) on the legs of random poses, one core
  (``NUMBA_NUM_THREADS=1``), best of five batch calls by wall clock and by the process's CPU
  time (less sensitive to other load on a shared machine), and of single ``Mechanism.dk``
  calls;
* the compile time apart: a fresh process with an empty Numba cache, and the first call of
  this process (a cache load once the cache is warm);
* ``scipy.optimize.least_squares`` (Levenberg-Marquardt, analytic Jacobian) from random starts
  on the same legs: time per leg vector, and the solutions with z > 0 that each method finds
  and the other misses.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.optimize import least_squares

from benchmarks.common import ROOT, write_table

SAME_POSE = 1e-6  # two poses closer than this (max norm, angles mod 2 pi) are one solution
SOLVED = 1e-9  # a multi-start result is a solution if every leg is within this
# a fresh process, empty cache: the true compile time of the kernels one DK call needs
COMPILE_CODE = """
import time
from sgpgrid import Mechanism, paper
m = Mechanism.paper()
legs = m.ik(paper.PX1)
from sgpgrid.model.direct_kinematics import direct_kinematics
t = time.perf_counter()
direct_kinematics(m.base, m.platform, legs)
print(time.perf_counter() - t)
"""


def random_poses(rng, n: int) -> np.ndarray:
    """x, y in [-1.5, 1.5], z in [0.3, 1.8], angles within +-60 degrees."""
    return np.column_stack(
        [rng.uniform(-1.5, 1.5, (n, 2)), rng.uniform(0.3, 1.8, n), rng.uniform(-1.05, 1.05, (n, 3))]
    )


def pose_gap(a, b) -> float:
    d = np.abs(np.asarray(a) - np.asarray(b))
    d[3:] = np.minimum(d[3:], 2 * np.pi - d[3:])
    return float(d.max())


def compile_seconds() -> float:
    """The first DK call in a fresh process whose Numba cache directory is empty."""
    with tempfile.TemporaryDirectory(prefix="sgpgrid-dk-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "NUMBA_NUM_THREADS": "1"}
        command = [sys.executable, "-c", COMPILE_CODE]
        out = subprocess.run(command, env=env, capture_output=True, text=True, check=True, cwd=ROOT)
    return float(out.stdout.strip().splitlines()[-1])


def rotations(a, b, g):
    """R = Rz(a) Ry(b) Rx(g) and its partial derivatives (plain numpy, for scipy)."""
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    drz = np.array([[-sa, -ca, 0], [ca, -sa, 0], [0, 0, 0]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    dry = np.array([[-sb, 0, cb], [0, 0, 0], [-cb, 0, -sb]])
    rx = np.array([[1, 0, 0], [0, cg, -sg], [0, sg, cg]])
    drx = np.array([[0, 0, 0], [0, -sg, -cg], [0, cg, -sg]])
    return rz @ ry @ rx, (drz @ ry @ rx, rz @ dry @ rx, rz @ ry @ drx)


def multistart(mech, legs, rng, starts: int) -> list[np.ndarray]:
    """Distinct z > 0 solutions of least_squares (LM) from ``starts`` random poses."""
    base, plat = mech.base, mech.platform

    def fun(x):
        return np.linalg.norm(x[:3] + plat @ rotations(*x[3:])[0].T - base, axis=1) - legs

    def jac(x):
        rot, drs = rotations(*x[3:])
        v = x[:3] + plat @ rot.T - base
        u = v / np.linalg.norm(v, axis=1)[:, None]
        return np.column_stack([u] + [np.sum(u * (plat @ d.T), axis=1) for d in drs])

    lo = [-1.5, -1.5, 0.05, -np.pi, -np.pi / 2, -np.pi]
    hi = [1.5, 1.5, 2.0, np.pi, np.pi / 2, np.pi]
    found = []
    for x0 in rng.uniform(lo, hi, (starts, 6)):
        x = least_squares(fun, x0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15).x
        x[3:] = (x[3:] + np.pi) % (2 * np.pi) - np.pi
        if abs(x[4]) > np.pi / 2:  # the other Z-Y-X triple of the same rotation
            x[3:] = [x[3] + np.pi, np.pi - x[4], x[5] + np.pi]
            x[3:] = (x[3:] + np.pi) % (2 * np.pi) - np.pi
        if np.abs(fun(x)).max() < SOLVED and x[2] > 0:
            if not any(pose_gap(x, f) < SAME_POSE for f in found):
                found.append(x)
    return found


def measure_dk(mech, poses: np.ndarray, n_single: int) -> dict:
    """Throughput (best of 3 batch calls), single calls, counts, recovery and residuals."""
    from sgpgrid.model.direct_kinematics import direct_kinematics, octahedral_pattern

    legs = mech.ik(poses)
    pattern = octahedral_pattern(mech.base, mech.platform)
    started = time.perf_counter()
    direct_kinematics(mech.base, mech.platform, legs[:1], pattern=pattern)
    first = time.perf_counter() - started
    best = cpu = np.inf  # best of 5: the machine is shared, contention only slows a run down
    for _ in range(5):
        started, cpu0 = time.perf_counter(), time.process_time()
        sols = direct_kinematics(mech.base, mech.platform, legs, pattern=pattern)
        best = min(best, time.perf_counter() - started)
        cpu = min(cpu, time.process_time() - cpu0)
    mech.dk(legs[0])  # the cached pattern
    started = time.perf_counter()
    for leg in legs[:n_single]:
        mech.dk(leg)
    single = (time.perf_counter() - started) / n_single
    counts = np.array([len(s) for s in sols])
    every = np.concatenate(sols)
    residual = np.abs(mech.ik(every) - np.repeat(legs, counts, axis=0)).max()
    recovered = sum(
        min((pose_gap(x, y) for y in s), default=np.inf) < SAME_POSE
        for x, s in zip(poses, sols, strict=True)
    )
    return dict(legs=legs, sols=sols, seconds=best, cpu=cpu, first=first, single=single,
                counts=counts, residual=residual, recovered=int(recovered))  # fmt: skip


def compare_scipy(mech, dk: dict, n: int, starts: int, rng) -> dict:
    """Multi-start on the first ``n`` leg vectors: time, and solutions missed both ways."""
    started, cpu0 = time.perf_counter(), time.process_time()
    found = [multistart(mech, leg, rng, starts) for leg in dk["legs"][:n]]
    seconds = (time.perf_counter() - started) / n
    cpu = (time.process_time() - cpu0) / n
    missed = extra = 0
    for sols, ms in zip(dk["sols"][:n], found, strict=True):
        missed += sum(not any(pose_gap(y, f) < SAME_POSE for f in ms) for y in sols)
        extra += sum(not any(pose_gap(f, y) < SAME_POSE for y in sols) for f in ms)
    total = int(dk["counts"][:n].sum())
    per_vector = dk["cpu"] / len(dk["legs"])  # the DK's batch CPU time per leg vector
    return dict(seconds=seconds, cpu=cpu, total=total, missed=missed, extra=extra,
                found=sum(len(m) for m in found), speedup=cpu / per_vector)  # fmt: skip


def table(args, dk: dict, sp: dict, cold: float) -> list[list]:
    n = len(dk["legs"])
    hist = np.bincount(dk["counts"])
    spread = ", ".join(f"{k}: {c:,}" for k, c in enumerate(hist) if c)
    return [
        ["leg vectors (legs of random poses)", f"{n:,}"],
        ["DK throughput, one core (batch call, wall clock)",
         f"{n / dk['seconds']:,.0f} vectors/s ({1e6 * dk['seconds'] / n:.1f} us each)"],
        ["DK throughput, one core (batch call, CPU time)",
         f"{n / dk['cpu']:,.0f} vectors/s ({1e6 * dk['cpu'] / n:.1f} us each)"],
        ["DK, one vector per `Mechanism.dk` call", f"{1e6 * dk['single']:.1f} us per call"],
        ["compile, empty Numba cache (fresh process)", f"{cold:.1f} s"],
        ["first call of this process (cache load)", f"{dk['first']:.2f} s"],
        ["solutions with z > 0 per vector", f"mean {dk['counts'].mean():.2f} ({spread})"],
        ["generating pose among the solutions", f"{dk['recovered']:,} of {n:,}"],
        ["largest IK residual of a solution", f"{dk['residual']:.1e}"],
        [f"scipy least_squares (LM) from {args.starts} random starts",
         f"{1e3 * sp['seconds']:.1f} ms per vector, CPU {1e3 * sp['cpu']:.1f} ms "
         f"({args.n_scipy} vectors)"],
        ["DK speed-up on those vectors (CPU time)", f"{sp['speedup']:,.0f}x"],
        ["DK solutions (z > 0) on those vectors", f"{sp['total']:,}"],
        ["... missed by the multi-start",
         f"{sp['missed']} ({100 * sp['missed'] / max(sp['total'], 1):.1f} %)"],
        ["multi-start solutions the DK misses", f"{sp['extra']} (of {sp['found']:,})"],
    ]  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20000, help="leg vectors for the throughput")
    parser.add_argument("--n-scipy", type=int, default=200, help="leg vectors for scipy")
    parser.add_argument("--starts", type=int, default=50, help="scipy starts per leg vector")
    parser.add_argument("--n-single", type=int, default=2000, help="single Mechanism.dk calls")
    args = parser.parse_args(argv)
    os.environ["NUMBA_NUM_THREADS"] = "1"  # one core; Numba reads it when first imported
    from sgpgrid import Mechanism

    cold = compile_seconds()
    rng = np.random.default_rng(2024)
    mech = Mechanism.paper()
    dk = measure_dk(mech, random_poses(rng, args.n), min(args.n_single, args.n))
    sp = compare_scipy(mech, dk, min(args.n_scipy, args.n), args.starts, rng)
    load = os.getloadavg()[0]  # other work on the machine: wall clock above CPU time
    notes = (
        f"Load average at the end of the run: {load:.1f} on {os.cpu_count()} cores. "
        f"Poses: x, y in [-1.5, 1.5], z in [0.3, 1.8], angles within +-60 degrees (seed 2024). "
        f"Two poses are one solution within {SAME_POSE:g} (max norm, angles mod 2 pi); a "
        f"multi-start result counts if every leg is within {SOLVED:g} and z > 0. scipy: "
        "`least_squares(method='lm')` with the analytic Jacobian, plain numpy residuals, "
        "starts uniform in x, y in [-1.5, 1.5], z in [0.05, 2], all angles."
    )
    write_table(
        "dk",
        "Direct kinematics of the paper's 3-3 platform, one core, against scipy",
        ["quantity", "value"],
        table(args, dk, sp, cold),
        notes,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

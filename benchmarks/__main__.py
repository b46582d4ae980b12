"""``python -m benchmarks``: regenerate the benchmark tables and docs/benchmarks.md.

Every row is measured in a fresh process (peak RSS is that process's own) and printed beside
the paper's figure and time with the ratio. Tables: see :data:`TABLES`. ``--max-cells`` and
``--max-n`` bound the sizes (default: all rows).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks import bench_scale
from benchmarks.common import RESULTS, ROOT, run_task, write_table
from benchmarks.common import fmt_seconds as _fmt
from sgpgrid import paper

DOCS = ROOT / "docs" / "benchmarks.md"
NOTES = ROOT / "benchmarks" / "notes.md"  # hand-written, kept across runs
TABLES = (
    "evaluate", "engine", "label", "table1", "table2", "cluster", "estimate", "pathgrid",
    "adaptive", "plan", "certified", "clearance", "dk", "dk66", "assembly", "integrity", "read",
    "sweep", "red_team",
)  # fmt: skip


def bench_evaluate(args):
    compile_ = run_task("compile", {}, env={"NUMBA_CACHE_DIR": tempfile.mkdtemp()})
    rows = []
    for n in (21, 31, 41, 51):
        if n**6 > args.max_cells or n > args.max_n:
            continue
        r = run_task("evaluate", {"kind": "eq17", "n": n})
        ratio = f"{paper.EVALUATE_21_SECONDS / r['seconds']:.0f}x" if n == 21 else "-"
        rows.append(
            [
                f"{n}^6",
                f"{r['cells']:,}",
                _fmt(r["seconds"]),
                f"{r['cells_per_second'] / 1e6:.0f} M",
                r["peak_rss_mb"],
                f"{r['store_bytes'] / 1e6:.2f}",
                r["chunks"],
                r["chunks_skipped"],
                f"{r['nodes_in_leg_limits']:,}",
                "352 s" if n == 21 else "-",
                ratio,
            ]
        )
    write_table(
        "evaluate",
        "Evaluation of the Eq. 17 grid (angles +-90 degrees) into the store",
        [
            "grid",
            "cells",
            "seconds (warm)",
            "cells/s",
            "peak RSS MB",
            "store MB",
            "chunks",
            "skipped",
            "nodes in leg limits",
            "paper",
            "paper / ours",
        ],
        rows,
        f"First call with an empty Numba cache (compile of every kernel a run uses, "
        f"on a tiny grid): {compile_['compile_seconds']} s; warm runs load the cache "
        f"in about {r['warm_up_seconds'] if rows else '-'} s, not counted above.",
    )


def bench_label(args):
    rows, notes = [], []
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        for kind, title in (("eq17", "Eq. 17 (+-90 deg)"), ("table2", "Table 2 (+-30 deg)")):
            store = str(Path(tmp) / f"{kind}.zarr")
            run_task("prepare", {"kind": kind, "n": 21, "store": store})
            ours = run_task("label", {"store": store})
            scipy = run_task("scipy_label", {"store": store})
            dask = run_task("dask_label", {"store": store}, timeout=args.dask_timeout)
            dask_s = (
                f"> {args.dask_timeout:.0f} s (stopped)"
                if "timeout" in dask
                else f"{dask['seconds']:.1f} s"
            )
            rows.append(
                [
                    f"{title} 21^6",
                    f"{ours['seconds']:.2f} s",
                    ours["peak_rss_mb"],
                    f"{scipy['seconds']:.2f} s",
                    scipy["peak_rss_mb"],
                    dask_s,
                    f"{scipy['seconds'] / ours['seconds']:.1f}x",
                    f"{paper.FLOOD_FILL_21_SECONDS:.0f} s" if kind == "eq17" else "-",
                ]
            )
            for name in ("positive", "negative"):
                o = ours[name]
                assert o["components"] == scipy[name], "component counts differ from scipy"
                notes.append(
                    f"- {title} 21^6, {name} aspect: {o['cells']:,} cells in "
                    f"{o['components']} components, the two largest "
                    f"{', '.join(f'{c:,}' for c in o['two_largest'])} cells "
                    f"(scipy finds the same count)."
                )
        for n in (41, 51):
            if n**6 > args.max_cells or n > args.max_n:
                continue
            store = str(Path(tmp) / f"t2_{n}.zarr")
            run_task("prepare", {"kind": "table2", "n": n, "store": store})
            ours = run_task("label", {"store": store})
            rows.append(
                [
                    f"Table 2 (+-30 deg) {n}^6",
                    f"{ours['seconds']:.1f} s",
                    ours["peak_rss_mb"],
                    "(would need %.0f GB)" % (n**6 * 5 / 1e9),
                    "-",
                    "-",
                    "-",
                    "-",
                ]
            )
            shutil.rmtree(store, ignore_errors=True)
    write_table(
        "label",
        "Face-connected labelling (both aspects) against scipy and dask-image",
        [
            "grid",
            "sgpgrid",
            "peak RSS MB",
            "scipy.ndimage.label",
            "scipy peak RSS MB",
            "dask-image",
            "sgpgrid vs scipy",
            "paper (bwconncomp)",
        ],
        rows,
        "\n".join(notes),
    )


def bench_table1(args):
    rows = []
    for n, (_, pc, _, pfc, pt) in paper.TABLE1.items():
        if n**3 > args.max_cells or n > args.max_n:
            continue
        r = run_task("table1", {"n": n})
        exact = "yes" if (r["unfiltered_cells"], r["filtered_cells"]) == (pc, pfc) else "NO"
        rows.append(
            [
                n,
                r["unfiltered_cells"],
                f"{r['unfiltered_volume']:.6f}",
                r["filtered_cells"],
                f"{r['filtered_volume']:.6f}",
                exact,
                _fmt(r["seconds"]),
                r["peak_rss_mb"],
                _fmt(pt),
                f"{pt / r['seconds']:.0f}x",
            ]
        )
    if rows:
        from sgpgrid.analysis.figures import volume_convergence_figure

        points = [
            {
                "n": r[0],
                "volume": float(r[2]),
                "paper_volume": paper.TABLE1[r[0]][0],
                "reference": paper.JIANG_GOSSELIN,
                "reference_label": "Jiang and Gosselin (2008)",
            }
            for r in rows
        ]
        volume_convergence_figure(
            points,
            RESULTS / "table1.png",
            title="Table 1: position workspace volume at orientation 0",
        )
    write_table(
        "table1",
        "Table 1: fixed orientation (0, 0, 0), end to end (evaluate + label + count)",
        [
            "n",
            "cells",
            "volume",
            "filtered cells",
            "filtered volume",
            "= paper's counts",
            "seconds",
            "peak RSS MB",
            "paper",
            "paper / ours",
        ],
        rows,
        f"Jiang and Gosselin (2008): {paper.JIANG_GOSSELIN} unit^3.",
    )


# Table 2 beyond the paper's rows (n <= 51): one 2-core machine, bounded memory
TABLE2_BEYOND = (61, 71, 81)


def bench_table2(args):
    rows, points, raw = [], [], []
    for n in (*paper.TABLE2, *TABLE2_BEYOND):
        if n**6 > args.max_cells or n > args.max_n:
            continue
        nv, nc, pv, pc, pt = paper.TABLE2.get(n, (None,) * 5)
        r = run_task("table2", {"n": n})
        raw.append(r)
        pos, neg = r["positive"], r["negative"]
        passes = r["label_pass_seconds"]
        rows.append(
            [
                n,
                f"{r['cells']:,}",
                _versus(pos["position_cells"], pc, "d"),
                _versus(pos["volume"], pv, ".4f"),
                "-" if pv is None else f"{100 * (pos['volume'] / pv - 1):+.1f} %",
                _versus(neg["position_cells"], nc, "d"),
                _versus(neg["volume"], nv, ".4f"),
                "-" if nv is None else f"{100 * (neg['volume'] / nv - 1):+.1f} %",
                f"{pos['volume_largest']:.4f}",
                f"{neg['volume_largest']:.4f}",
                f"{_fmt(r['evaluate_seconds'])} + {_fmt(r['label_seconds'])} "
                f"({_fmt(passes['local'])} / {_fmt(passes['merge'])} / "
                f"{_fmt(passes['relabel'])}) + {_fmt(r['project_seconds'])}",
                _fmt(r["seconds"]),
                r["peak_rss_mb"],
                f"{r['store_bytes'] / 1e6:.0f}",
                _fmt(pt),
                "-" if pt is None else f"{pt / r['seconds']:.0f}x",
            ]
        )
        points.append(
            {
                "n": n,
                "positive": pos["volume"],
                "negative": neg["volume"],
                "positive_largest": pos["volume_largest"],
                "negative_largest": neg["volume_largest"],
                "paper_positive": pv,
                "paper_negative": nv,
            }
        )
    (RESULTS / "table2.json").write_text(json.dumps(raw, indent=1))
    if points:
        from sgpgrid.analysis.figures import aspect_convergence_figure

        aspect_convergence_figure(
            points, RESULTS / "table2.png", title="Table 2: position workspace volume, +-30 degrees"
        )
    write_table(
        "table2",
        "Table 2: bounded orientation (+-30 degrees), ours / paper",
        [
            "n",
            "6-D cells",
            "+ cells",
            "+ volume",
            "+ diff",
            "- cells",
            "- volume",
            "- diff",
            "+ largest comp. volume",
            "- largest comp. volume",
            "evaluate + label (local / merge / relabel) + project",
            "total",
            "peak RSS MB",
            "store MB",
            "paper",
            "paper / ours",
        ],
        rows,
        "A position cell counts for an aspect if any orientation cell above it is "
        "in that aspect (paper section 5.2); the relabel pass records that projection, so "
        "'project' only reads it. The model is not tuned to Table 2: the positive aspect "
        "agrees to about 1.5 %, the paper's negative aspect is larger (docs/model.md "
        f"section 7). Rows n = {', '.join(map(str, TABLE2_BEYOND))} are beyond the paper's "
        "table (its n = 51 row took 36 h on a cluster).",
    )


def _versus(ours, theirs, spec: str) -> str:
    """``ours / theirs`` (or just ``ours`` where the paper has no figure)."""
    return f"{ours:{spec}}" if theirs is None else f"{ours:{spec}} / {theirs:{spec}}"


def bench_pathgrid(args):
    with tempfile.TemporaryDirectory(prefix="sgpgrid-bench-") as tmp:
        store = str(Path(tmp) / "eq17.zarr")
        run_task("prepare", {"kind": "eq17", "n": 21, "store": store, "labelled": True})
        s = run_task("summary", {"store": store})
    rows = []
    for name in ("positive", "negative"):
        a = s[name]
        rows.append(
            [
                name,
                f"{a['cells']:,}",
                a["components"],
                f"{a['largest']:,}",
                f"{a['second_largest']:,}",
                f"{a['fragments']:,}",
                f"{100 * a['fragment_share']:.3f} %",
                f"{paper.TABLE3[name]:,}",
            ]
        )
    write_table(
        "pathgrid",
        "Table 3's purpose: the 21^6 path-planning grid (Eq. 17) by aspect",
        [
            "aspect",
            "cells",
            "components",
            "largest",
            "second",
            "in fragments",
            "fragment share",
            "paper Table 3 (as printed)",
        ],
        rows,
        f"{s['outside']:,} of {s['cells']:,} cells are outside the leg limits or "
        f"singular; the planner's roadmap lives in the two largest components "
        f"({s['planner_cells']:,} cells). The paper's Table 3 does not add up (its "
        f"positive count equals the whole grid), so only its intent is comparable: "
        f"one dominant component per aspect, a small share in fragments.",
    )


INTEGRITY_REPEATS = 7  # 3 were too few on a shared machine: single runs spread by +-15 %
# every integrity measure on; chunk digests off; digests, checksums and the lock all off
_INTEGRITY = {
    "with": {"SGPGRID_CHECKSUMS": "on", "SGPGRID_DIGESTS": "on"},
    "no digests": {"SGPGRID_CHECKSUMS": "on", "SGPGRID_DIGESTS": "off"},
    "neither": {"SGPGRID_CHECKSUMS": "off", "SGPGRID_LOCK": "off", "SGPGRID_DIGESTS": "off"},
}


def bench_integrity(args):
    """Table 2 at n = 31 with every integrity measure (chunk digests and metadata digests,
    checksums, the writer lock), without the chunk digests, and without any (same run,
    alternating, ``INTEGRITY_REPEATS`` each): their cost."""
    n = 31 if 31**6 <= args.max_cells and 31 <= args.max_n else 21
    runs = {kind: [] for kind in _INTEGRITY}
    for repeat in range(INTEGRITY_REPEATS):
        order = list(_INTEGRITY) if repeat % 2 == 0 else list(_INTEGRITY)[::-1]
        for kind in order:
            runs[kind].append(run_task("table2", {"n": n}, env=_INTEGRITY[kind]))
    counts = {kind: [r["positive"] for r in runs[kind]] for kind in runs}
    assert counts["with"] == counts["no digests"] == counts["neither"], "volumes differ"

    def median(kind, field):
        return sorted(r[field] for r in runs[kind])[INTEGRITY_REPEATS // 2]

    rows = []
    for field, title in (
        ("evaluate_seconds", "evaluate"),
        ("label_seconds", "label"),
        ("project_seconds", "projection"),
        ("seconds", "Table 2 row, in all"),
    ):
        a, d, b = (median(kind, field) for kind in _INTEGRITY)
        rows.append([
            title, f"{a:.2f} s", f"{d:.2f} s", f"{b:.2f} s",
            f"{100 * (a / d - 1):+.1f} %", f"{100 * (a / b - 1):+.1f} %",
        ])  # fmt: skip
    # as a share of the fastest 'all' row (the least disturbed by load): the larger share
    row = min(r["seconds"] for r in runs["with"])
    hashed, meta = (median("with", f) for f in ("digest_seconds", "metadata_digest_seconds"))
    chunks = runs["with"][0]["digest_chunks"]
    rows.append([
        f"chunk digests alone ({chunks} chunks)", f"{hashed * 1e3:.1f} ms", "-", "-",
        f"{100 * hashed / row:.2f} % of the row", "-",
    ])  # fmt: skip
    rows.append([
        "metadata digests alone", f"{meta * 1e3:.1f} ms", "-", "-",
        f"{100 * meta / row:.2f} % of the row", "-",
    ])  # fmt: skip
    rss = [max(r["peak_rss_mb"] for r in runs[k]) for k in _INTEGRITY]
    disk = [runs[k][0]["store_bytes"] / 1e6 for k in _INTEGRITY]
    rows.append(["peak RSS (largest run)", *(f"{v} MB" for v in rss), "-", "-"])
    rows.append(["store size", *(f"{v:.2f} MB" for v in disk), "-", "-"])
    every = ", ".join(f"{k}: " + " / ".join(f"{r['seconds']:.2f}" for r in runs[k]) for k in runs)
    write_table(
        "integrity",
        f"The cost of store integrity: Table 2 at n = {n} with and without digests, "
        "checksums and lock",
        ["stage", "all", "no chunk digests", "neither", "digests' cost", "all, cost"],
        rows,
        f"Medians of {INTEGRITY_REPEATS} runs each, alternating, each in a fresh process "
        f"(`task_table2`: evaluate, label, projection). 'all': chunk digests (recorded as each "
        "chunk is written) and metadata digests (in each stage record), crc32c checksums and "
        "the writer lock; 'no chunk digests' is `SGPGRID_DIGESTS=off`; 'neither' is "
        "`SGPGRID_DIGESTS=off SGPGRID_CHECKSUMS=off SGPGRID_LOCK=off`. Every run's seconds: "
        f"{every}. The digests' own work is also timed alone in each 'all' run (every stored "
        "chunk's stream of `state` and `labels` hashed once, its bytes read first; every "
        "array's metadata digest), as a share of the fastest 'all' row: load on a shared "
        "machine moves whole runs by more than the digests cost. Targets: the digests at most 3 %, "
        "everything under 5 % slower.",
    )


def _script(name: str, *arguments: str) -> None:
    """Run ``python -m benchmarks.bench_NAME`` (it writes its own tables under results/)."""
    command = [sys.executable, "-m", f"benchmarks.bench_{name}", *arguments]
    subprocess.run(command, check=True, cwd=ROOT)


bench_engine = bench_scale.bench_engine
bench_cluster = bench_scale.bench_cluster
bench_estimate = bench_scale.bench_estimate


def bench_adaptive(args):
    _script("adaptive")


def bench_plan(args):
    large = 41**6 > args.max_cells or 41 > args.max_n
    _script("plan", *(["--no-41"] if large else []))


def bench_clearance(args):
    n = 41 if 41**6 <= args.max_cells and 41 <= args.max_n else 21
    _script("clearance", "--max-n", str(n))


def bench_dk(args):
    _script("dk")


def bench_dk66(args):
    _script("dk66")


def bench_assembly(args):
    _script("assembly")


def bench_read(args):
    _script("read")


def bench_certified(args):
    _script("certified")


def bench_sweep(args):
    _script("sweep")


def bench_red_team(args):
    """The red team's cases (``python -m benchmarks.red_team``; its exit status says whether
    one failed, which a benchmark run reports but does not stop at)."""
    command = [sys.executable, "-m", "benchmarks.red_team"]
    subprocess.run(command, check=False, cwd=ROOT)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument(
        "--tables", default=",".join(TABLES), help=f"comma-separated, from {', '.join(TABLES)}"
    )
    parser.add_argument(
        "--max-cells", type=float, default=float("inf"), help="skip rows whose grid has more cells"
    )
    parser.add_argument("--max-n", type=int, default=10**9, help="skip rows with larger n")
    parser.add_argument(
        "--dask-timeout", type=float, default=120.0, help="seconds before dask-image is stopped"
    )
    args = parser.parse_args(argv)
    chosen = [t.strip() for t in args.tables.split(",") if t.strip()]
    for table in chosen:
        if table not in TABLES:
            parser.error(f"unknown table {table!r}; choose from {', '.join(TABLES)}")
    for table in chosen:
        globals()[f"bench_{table}"](args)
    assemble_docs()
    return 0


def assemble_docs() -> None:
    """Write docs/benchmarks.md from every table under results/ (the last run of each)."""
    parts = [
        "# Benchmarks",
        "",
        "Regenerated by `make bench` (`python -m benchmarks`); each table is also in "
        "`benchmarks/results/` as markdown and CSV. Every row runs in a fresh process; peak RSS "
        "is that process's own. The paper's figures are from an Intel i7-2600K at 4.5 GHz "
        "(MATLAB; some on a cluster).",
        "",
    ]
    for name in TABLES:
        path = RESULTS / f"{name}.md"
        if path.exists():
            parts += [path.read_text().rstrip(), ""]
        figure = RESULTS / f"{name}.png"
        if figure.exists():
            parts += [f"![{name}](../benchmarks/results/{name}.png)", ""]
    if NOTES.exists():
        parts += [NOTES.read_text().rstrip(), ""]
    DOCS.parent.mkdir(parents=True, exist_ok=True)
    DOCS.write_text("\n".join(parts) + "\n")


if __name__ == "__main__":
    sys.exit(main())

"""The tables of :mod:`benchmarks.bench_certified`: its children's figures, tabulated.

:func:`edge_summary` reduces part 1's per-edge figures (both aspects) to JSON-ready groups;
:func:`tabulate` writes ``results/certified.md`` and ``certified.csv`` and prints them.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks.certified_tasks import EDGE_BUDGET, LENGTH_BINS, OMPL_EXCLUDED
from benchmarks.common import fmt_short_seconds as fmt_time
from benchmarks.common import library_note, write_tables
from sgpgrid.model.certify import CERTIFIED, REASONS, UNDECIDED, VIOLATION

ASPECTS = {1: "positive", -1: "negative"}
MICRO = ("certificate", "edge_certified", "edge_sampled")
LEG, ASPECT = REASONS.index("leg"), REASONS.index("aspect")
TARGET_MICRO = 10.0  # us per roadmap edge, one core
TARGET_FIRST = 2.0  # certified first path / sampled, medians
TARGET_OMPL = 10.0  # OMPL's best / ours, medians
TARGET_MARGIN = 1.5  # margin paths' median smallest margin / length paths'
TARGET_LENGTH = 2.0  # margin paths' median length / length paths'


# -- formatting -----------------------------------------------------------------------------------


def fmt_us(x) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.1f}"


def times(x) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:,.0f}x" if x >= 1000 else f"{x:.3g}x"


def share(k: int, n: int) -> str:
    return "-" if not n else f"{100 * k / n:.1f} % ({k:,})"


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def median_p95(values) -> tuple[float, float]:
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], float)
    if x.size == 0:
        return math.nan, math.nan
    return float(np.median(x)), float(np.percentile(x, 95))


def quantiles(x) -> dict:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"n": 0, "median": math.nan, "mean": math.nan, "p95": math.nan}
    return {"n": int(x.size), "median": float(np.median(x)), "mean": float(x.mean()),
            "p95": float(np.percentile(x, 95))}  # fmt: skip


def load_text(load) -> str:
    return f"load {load[0]:.2f}, {load[1]:.2f}, {load[2]:.2f}"


def loads_of(out: dict, keys) -> str:
    """The 1-min load average before each child of a part."""
    loads = out["loads"]
    return "load average (1, 5, 15 min) before its processes: " + "; ".join(
        f"{k} {loads[k][0]:.2f}, {loads[k][1]:.2f}, {loads[k][2]:.2f}" for k in keys if k in loads
    )


def ok(run) -> bool:
    return isinstance(run, dict) and "error" not in run and run.get("solved", True)


# -- part 1: the certified check on roadmap edges -------------------------------------------------
def bin_labels() -> list[str]:
    edges = (0.0, *LENGTH_BINS)
    labels = [f"{lo:g}-{hi:g}" for lo, hi in zip(edges[:-1], edges[1:], strict=True)]
    return [*labels, f">= {LENGTH_BINS[-1]:g}"]


def edge_summary(figures: dict) -> dict:
    """Part 1's groups (each length bin over both aspects, each aspect, all) from the
    ``edges`` tasks' per-edge arrays, by aspect."""
    parts = {}
    for a, f in figures.items():
        n = f["lengths"].shape[0]
        micro = {}
        for key in MICRO:
            full = np.full(n, np.nan)
            full[f["timed"]] = f[f"micro_{key}"]
            micro[key] = full
        parts[a] = {**{k: v for k, v in f.items() if not k.startswith("micro_")}, **micro}
        parts[a]["aspect"] = np.full(n, a)
    keys = [k for k in parts[1] if k != "timed"]
    f = {k: np.concatenate([parts[a][k] for a in parts]) for k in keys}
    which = np.digitize(f["lengths"] + 1e-9, LENGTH_BINS)
    groups = [(label, which == b) for b, label in enumerate(bin_labels())]
    groups += [(f"all, {ASPECTS[a]}", f["aspect"] == a) for a in parts]
    groups.append(("all", np.ones(f["lengths"].shape[0], bool)))
    return {"groups": [[label, group_stats(f, mask)] for label, mask in groups if mask.any()]}


def group_stats(f: dict, mask) -> dict:
    """The figures of the edges in ``mask``."""
    outcome, walk = f["outcome"][mask], f["walk"][mask]
    cert, samp = f["accepted_certified"][mask], f["accepted_sampled"][mask]
    reason = f["reason"][mask]
    out = {
        "edges": int(mask.sum()),
        "length": quantiles(f["lengths"][mask]),
        "boxes": quantiles(f["boxes"][mask]),
        "boxes_certified": quantiles(f["boxes"][mask][outcome == CERTIFIED]),
        "micro": {key: quantiles(f[key][mask]) for key in MICRO},
        "micro_certified": quantiles(f["certificate"][mask][outcome == CERTIFIED]),
        "sampled_not_certified": int((samp & ~cert).sum()),
        "sampled_violation": int((samp & (outcome == VIOLATION)).sum()),
        "sampled_leg": int((samp & ~cert & (outcome == VIOLATION) & (reason == LEG)).sum()),
        "sampled_aspect": int((samp & ~cert & (outcome == VIOLATION) & (reason == ASPECT)).sum()),
        "sampled_undecided": int((samp & (outcome == UNDECIDED)).sum()),
        "certified_not_sampled": int((cert & ~samp).sum()),
        "accepted_certified": int(cert.sum()),
        "accepted_sampled": int(samp.sum()),
    }
    for name, subset in (("all", np.ones_like(walk)), ("walk", walk)):
        o = outcome[subset]
        out[name] = {
            "n": int(o.size),
            "certified": int((o == CERTIFIED).sum()),
            "violation": int((o == VIOLATION).sum()),
            "undecided": int((o == UNDECIDED).sum()),
            "leg": int(((o == VIOLATION) & (reason[subset] == LEG)).sum()),
            "aspect": int(((o == VIOLATION) & (reason[subset] == ASPECT)).sum()),
        }
    return out


def part1_blocks(out: dict, args):
    groups = out["part1"]["groups"]
    timing, outcomes = [], []
    for label, g in groups:
        m, mc = g["micro"], g["micro_certified"]
        b, bc = g["boxes"], g["boxes_certified"]
        timing.append([
            label, f"{g['edges']:,} ({m['certificate']['n']:,})",
            fmt_us(m["certificate"]["median"]), fmt_us(m["certificate"]["p95"]),
            fmt_us(mc["median"]),
            f"{b['median']:.0f} / {b['mean']:.1f} / {b['p95']:.0f}",
            f"{bc['median']:.0f} / {bc['p95']:.0f}" if bc["n"] else "-",
            f"{fmt_us(m['edge_certified']['median'])} / {fmt_us(m['edge_certified']['p95'])}",
            f"{fmt_us(m['edge_sampled']['median'])} / {fmt_us(m['edge_sampled']['p95'])}",
        ])  # fmt: skip
        a, w = g["all"], g["walk"]
        outcomes.append([
            label, f"{g['edges']:,}", share(a["certified"], a["n"]),
            f"{share(a['violation'], a['n'])}: {a['leg']:,} / {a['aspect']:,}",
            share(a["undecided"], a["n"]), share(w["n"], a["n"]),
            f"{share(w['certified'], w['n'])} / {share(w['violation'], w['n'])} / "
            f"{share(w['undecided'], w['n'])}",
            f"{g['accepted_certified']:,} / {g['accepted_sampled']:,}",
            f"{g['sampled_not_certified']:,} ({g['sampled_leg']:,} / {g['sampled_aspect']:,}; "
            f"{g['sampled_undecided']:,})",
        ])  # fmt: skip
    edges = {a: out[f"edges{a}"] for a in ASPECTS}
    title = (f"1a. The certified check on the roadmap edges of the {2 * args.pairs} pairs, one "
             f"core: microseconds per motion (CPU time; each timed motion run {args.repeat} "
             f"times) by length; {loads_of(out, ['edges1', 'edges-1'])}")  # fmt: skip
    header = [
        "edge length (cells)", "edges (timed)", "certificate us median", "us p95",
        "us median, certified edges", "boxes median / mean / p95",
        "boxes of certified edges median / p95",
        "planner's edge check, certified: us median / p95",
        "baseline: the same, sampled check: us median / p95",
    ]  # fmt: skip
    title_b = (f"1b. Outcomes on the same edges ({sum(e['edges'] for e in edges.values()):,}; "
               "`certify_motions`, the planner's limits)")  # fmt: skip
    header_b = [
        "edge length (cells)", "edges", "certified", "violation proven: leg / det K sign",
        "undecided", "cell walk in the component",
        "of those: certified / violation / undecided",
        "accepted: certified check / baseline sampled check",
        "accepted by the sampled check only (violation proven: leg / det K sign; undecided)",
    ]  # fmt: skip
    return [(title, header, timing), (title_b, header_b, outcomes)]


# -- part 2: first paths ----------------------------------------------------------------------
def first_runs(out: dict, aspects, mode: str) -> list:
    return [r[mode] for a in aspects for r in out[f"first{a}"]["records"]]


def part2_block(out: dict, args):
    rows = []
    groups = [((a,), ASPECTS[a]) for a in ASPECTS] + [(tuple(ASPECTS), "both")]
    for aspects, name in groups:
        medians = {}
        for mode in ("certified", "sampled"):
            runs = first_runs(out, aspects, mode)
            solved = [r for r in runs if ok(r)]
            first = median_p95([r["first_path_seconds"] for r in solved])
            wall = median_p95([r["wall"] for r in solved])
            medians[mode] = first[0]
            if mode == "certified":
                proof = f"{sum(r['certified'] for r in solved)}/{len(solved)} `Plan.certified`"
            else:
                proof = (f"{sum(r['steps_certify'] for r in solved)}/{len(solved)} certify on "
                         "re-check")  # fmt: skip
            rows.append([name, mode if mode == "certified" else "sampled (baseline)",
                         f"{len(solved)}/{len(runs)}", fmt_time(first[0]), fmt_time(first[1]),
                         fmt_time(wall[0]), fmt_time(wall[1]), proof, ""])  # fmt: skip
        ratio = medians["certified"] / medians["sampled"]
        rows[-2][-1] = f"{times(ratio)} ({verdict(ratio <= TARGET_FIRST)})"
    title = (f"2. First path (`time_limit=0`) on {2 * args.pairs} random pairs, certified "
             f"against the sampled check (`certify=False`), alternating; "
             f"{loads_of(out, ['first1', 'first-1'])}")  # fmt: skip
    header = ["aspect", "motion check", "solved", "first path median", "p95",
              "whole query median", "p95", "paths", "certified / sampled, medians "
              f"(target <= {TARGET_FIRST:g}x)"]  # fmt: skip
    return title, header, rows


def pair_ratio(out: dict) -> float:
    """The median over pairs of certified / sampled first-path time (both solved)."""
    ratios = [r["certified"]["first_path_seconds"] / r["sampled"]["first_path_seconds"]
              for a in ASPECTS for r in out[f"first{a}"]["records"]
              if ok(r["certified"]) and ok(r["sampled"])]  # fmt: skip
    return float(np.median(ratios)) if ratios else math.nan


# -- part 3: OMPL -----------------------------------------------------------------------------
def select_block(out: dict, args):
    rows = []
    chosen = out["ompl_planner"]
    for name in args.planners:
        row = [f"**{name}** (chosen)" if name == chosen else name]
        capped = []
        for a in ASPECTS:
            runs = out[f"select{a}"]["planners"][name]
            solved = [r["first_path_seconds"] for r in runs if ok(r)]
            capped += [r["first_path_seconds"] if ok(r) else args.select_cap for r in runs]
            row += [f"{len(solved)}/{len(runs)}", fmt_time(median_p95(solved)[0])]
        rows.append([*row, fmt_time(float(np.median(capped)))])
    title = (f"3a. Choosing OMPL's fastest planner: first solution on the first "
             f"{args.select_pairs} pairs per aspect, {args.select_cap:g} s each, the certified "
             f"checks; {loads_of(out, ['select1', 'select-1'])}")  # fmt: skip
    header = ["OMPL planner", "positive: solved", "median (solved)", "negative: solved",
              "median (solved)", f"both: median, unsolved as {args.select_cap:g} s"]  # fmt: skip
    return title, header, rows


def ompl_block(out: dict, args):
    rows, chosen = [], out["ompl_planner"]
    groups = [((a,), ASPECTS[a]) for a in ASPECTS] + [(tuple(ASPECTS), "both")]
    for aspects, name in groups:
        records = [r for a in aspects for r in out[f"ompl{a}"]["records"]]
        ours = [r["ours"] for r in records]
        theirs = [r["ompl"] for r in records]
        o_first = median_p95([r["first_path_seconds"] for r in ours if ok(r)])
        t_first = median_p95([r["first_path_seconds"] for r in theirs if ok(r)])
        capped = [r["first_path_seconds"] if ok(r) else args.ompl_cap for r in theirs]
        t_capped = float(np.median(capped))
        ratio, lower = t_first[0] / o_first[0], t_capped / o_first[0]
        certified = sum(bool(r.get("certified")) for r in theirs if ok(r))
        walls = [median_p95([r["wall"] for r in runs if ok(r)])[0] for runs in (ours, theirs)]
        rows.append([
            name, len(records), f"{sum(map(ok, ours))}/{len(ours)}", fmt_time(o_first[0]),
            fmt_time(o_first[1]), f"{sum(map(ok, theirs))}/{len(theirs)}",
            fmt_time(t_first[0]), fmt_time(t_capped), fmt_time(t_first[1]),
            f"{certified}/{sum(map(ok, theirs))}",
            f"{fmt_time(walls[0])} / {fmt_time(walls[1])}",
            f"{times(ratio)}; {times(lower)} ({verdict(ratio >= TARGET_OMPL)})",
        ])  # fmt: skip
    title = (f"3b. OMPL's {chosen} against sgpgrid, the same certified checks and pairs "
             f"(the first {args.ompl_pairs} per aspect), first solution within "
             f"{args.ompl_cap:g} s, ours first in each pair; "
             f"{loads_of(out, ['ompl1', 'ompl-1'])}")  # fmt: skip
    header = ["aspect", "pairs", "sgpgrid: solved", "first path median", "p95",
              f"OMPL {chosen}: solved", "first solution median (solved)",
              f"median, unsolved as {args.ompl_cap:g} s", "p95 (solved)",
              "OMPL paths certified (`Plan.certified`)",
              "whole call median: sgpgrid (with smoothing) / OMPL (solved)",
              "OMPL / sgpgrid, medians: solved; unsolved as cap "
              f"(target >= {TARGET_OMPL:g}x)"]  # fmt: skip
    return title, header, rows


# -- part 4: the margin objective against the length alone ------------------------------------
def objective_figures(out: dict, aspects) -> dict:
    """Medians of each objective's paths over the pairs both solved, and per-pair ratios."""
    records = [r for a in aspects for r in out[f"objectives{a}"]["records"]]
    both = [r for r in records if ok(r["margin"]) and ok(r["length"])]
    fig = {"pairs": len(records), "solved": {o: sum(ok(r[o]) for r in records)
                                             for o in ("margin", "length")}}  # fmt: skip
    for o in ("margin", "length"):
        runs = [r[o] for r in both]
        keys = ("margin", "min_margins", "end_margin", "length", "objective_value", "wall")
        fig[o] = {k: float(np.median([r[k] for r in runs])) if runs else math.nan for k in keys}
        fig[o]["at_end"] = sum(r["min_margins"] >= r["end_margin"] * (1 - 1e-12) for r in runs)
    fig["n"] = len(both)
    fig["pair_ratio"] = {
        key: float(np.median([r["margin"][key] / r["length"][key] for r in both]))
        if both else math.nan for key in ("margin", "min_margins", "length")
    }  # fmt: skip
    fig["above"] = sum(r["margin"]["margin"] > r["length"]["margin"] * (1 + 1e-9) for r in both)
    fig["below"] = sum(r["margin"]["margin"] < r["length"]["margin"] * (1 - 1e-9) for r in both)
    return fig


def part4_block(out: dict, args):
    rows = []
    groups = [((a,), ASPECTS[a]) for a in ASPECTS] + [(tuple(ASPECTS), "both")]
    for aspects, name in groups:
        f = objective_figures(out, aspects)
        for o in ("margin", "length"):
            g = f[o]
            rows.append([name, f'"{o}"' if o == "margin" else '"length" (baseline)',
                         f"{f['solved'][o]}/{f['pairs']}", f"{g['margin']:.4f}",
                         f"{g['min_margins']:.4f}", f"{g['end_margin']:.4f}",
                         f"{g['length']:.2f}", f"{g['at_end']}/{f['n']}",
                         fmt_time(g["wall"])])  # fmt: skip
        m, n = f["margin"], f["length"]
        r_margin, r_min, r_length = (m[k] / n[k] for k in ("margin", "min_margins", "length"))
        pr = f["pair_ratio"]
        rows.append([name, "margin / length: of the medians; median per-pair ratio", "",
                     f"{times(r_margin)}; {times(pr['margin'])}",
                     f"{times(r_min)}; {times(pr['min_margins'])}", "",
                     f"{times(r_length)}; {times(pr['length'])}",
                     f"higher {f['above']}, lower {f['below']}, equal "
                     f"{f['n'] - f['above'] - f['below']} (`Plan.margin`)", ""])  # fmt: skip
    title = (f'4. `objective="margin"` against `"length"` on {2 * args.margin_pairs} pairs '
             f"(the first {args.margin_pairs} per aspect; seed = pair index, "
             f"`time_limit={args.budget:g}`, alternating); medians over the pairs both solved; "
             f"{loads_of(out, ['objectives1', 'objectives-1'])}")  # fmt: skip
    header = ["aspect", "objective", "solved", "smallest margin: `Plan.margin` (certified)",
              "`min(Plan.margins)`", "the smaller end pose's margin (no path's smallest "
              "exceeds it)", "length (cells)",
              "paths whose smallest pose margin is an end pose's", "whole query"]  # fmt: skip
    return title, header, rows


# -- targets and notes --------------------------------------------------------------------------
def targets_block(out: dict, args):
    groups = dict(out["part1"]["groups"])
    total = groups["all"]
    cert_us = total["micro"]["certificate"]["median"]
    edge_us = total["micro"]["edge_certified"]["median"]
    samp_us = total["micro"]["edge_sampled"]["median"]
    first = {mode: median_p95([r["first_path_seconds"] for r in first_runs(out, ASPECTS, mode)
                               if ok(r)])[0] for mode in ("certified", "sampled")}  # fmt: skip
    records = [r for a in ASPECTS for r in out[f"ompl{a}"]["records"]]
    ours = median_p95([r["ours"]["first_path_seconds"] for r in records if ok(r["ours"])])[0]
    theirs = median_p95([r["ompl"]["first_path_seconds"] for r in records if ok(r["ompl"])])[0]
    capped = float(np.median([r["ompl"]["first_path_seconds"] if ok(r["ompl"]) else args.ompl_cap
                              for r in records]))  # fmt: skip
    f = objective_figures(out, tuple(ASPECTS))
    m, n = f["margin"], f["length"]
    rows = [
        ["certified check: median us per roadmap edge, one core (the planner's whole edge "
         "check, the target's figure; the certificate alone)", f"<= {TARGET_MICRO:g} us",
         f"{fmt_us(edge_us)} us; {fmt_us(cert_us)} us", f"sampled edge check {fmt_us(samp_us)} us",
         verdict(edge_us <= TARGET_MICRO)],
        ["first path, 200 pairs: certified median / sampled median", f"<= {TARGET_FIRST:g}x",
         f"{times(first['certified'] / first['sampled'])} ({fmt_time(first['certified'])}; "
         f"per pair {times(pair_ratio(out))})", f"sampled {fmt_time(first['sampled'])}",
         verdict(first["certified"] / first["sampled"] <= TARGET_FIRST)],
        [f"first path: OMPL's fastest ({out['ompl_planner']}) median / ours, same "
         f"{len(records)} pairs (solved; unsolved as {args.ompl_cap:g} s)",
         f">= {TARGET_OMPL:g}x", f"{times(theirs / ours)}; {times(capped / ours)}",
         f"OMPL {fmt_time(theirs)}, ours {fmt_time(ours)}", verdict(theirs / ours >= TARGET_OMPL)],
        ['"margin" paths\' median smallest margin / "length" paths\' (`Plan.margin`; '
         "`min(Plan.margins)`)", f">= {TARGET_MARGIN:g}x",
         f"{times(m['margin'] / n['margin'])}; {times(m['min_margins'] / n['min_margins'])}",
         f"length {n['margin']:.4f}; {n['min_margins']:.4f}",
         verdict(m["margin"] / n["margin"] >= TARGET_MARGIN)],
        ['"margin" paths\' median length / "length" paths\'', f"<= {TARGET_LENGTH:g}x",
         times(m["length"] / n["length"]), f"length {n['length']:.2f} cells",
         verdict(m["length"] / n["length"] <= TARGET_LENGTH)],
    ]  # fmt: skip
    return "Targets (issue 17), from the tables above", [
        "target", "bound", "measured", "baseline, same run", ""], rows  # fmt: skip


def problems(out: dict) -> list[str]:
    """Every planning error, as note lines (an unsolved OMPL query within its cap is not one)."""
    lines = []
    for key, value in out.items():
        if not isinstance(value, dict) or "records" not in value:
            continue
        for i, row in enumerate(value["records"]):
            for mode, run in row.items():
                if isinstance(run, dict) and run.get("error"):
                    lines.append(f"- {key} pair {i}, {mode}: {run['error']}")
    return lines


def notes(out: dict, args) -> str:
    from importlib import metadata

    groups = dict(out["part1"]["groups"])
    total = groups["all"]
    batch = {a: out[f"edges{a}"]["batch_us"] for a in ASPECTS}
    comp = out["compile"]
    warm = out["first-1"]
    firsts = {a: [r["certified"] for r in out[f"first{a}"]["records"] if ok(r["certified"])]
              for a in ASPECTS}  # fmt: skip
    zero = sum(r["first_path_samples"] == 0 for a in ASPECTS for r in firsts[a])
    n_first = sum(len(v) for v in firsts.values())
    lines = [
        f"- Command: `{out.get('command', 'python -m benchmarks.bench_certified')}`; script run "
        f"time {out['script_seconds'] / 60:.1f} min. One run of each query (a new planner "
        f"per query, seed = pair index); {args.pairs} pairs per aspect in the largest "
        f"component of each aspect ({out['first1']['component_cells']:,} and "
        f"{out['first-1']['component_cells']:,} cells), poses at the centres of uniformly "
        f"drawn cells, both `Validity.is_valid` (the pairs of the planning table).",
        f"- Load: {loads_of(out, list(out['loads']))}; at the end "
        f"{load_text(out['load_end'])}. 2 cores shared with other work: timings are noisy.",
        library_note(out["library_start"], out["library_end"]),
        f"- Compile: a process with an empty Numba cache took {comp['load_seconds']:.1f} s to "
        f"read a component and {comp['warm_up_seconds']:.1f} s for the warm-up (a query with "
        f"each check and objective, the batch checks, the certificate); with the cache warm, "
        f"{warm['load_seconds']:.1f} s and {warm['warm_up_seconds']:.1f} s (first-1). Not "
        "counted in any figure above.",
        f"- Part 1's edges: every motion the certified planner passed to `Validity.check_edges` "
        f"(PRM* edges and the start's and goal's edges) in one {EDGE_BUDGET:g} s query per "
        f"pair (the first paths of part 2 need few: {zero} of {n_first} came from the direct "
        f"motion or the lattice guide before any roadmap sample): "
        f"{out['first1']['edges']:,} and {out['first-1']['edges']:,} edges. Timed one by one "
        f"on {total['micro']['certificate']['n']:,} drawn at random (CPU time of a "
        f"one-thread process, the empty call's cost subtracted); every edge was certified "
        "for the outcomes. Whole-batch serial calls, mean us per edge (positive; negative): "
        + "; ".join(f"{k} {batch[1][k]:.1f}; {batch[-1][k]:.1f}" for k in batch[1])
        + ".",
        f"- Of the edges the planner's sampled check accepts, {total['sampled_not_certified']} "
        f"are not accepted by the certified one: {total['sampled_leg']} with a leg proven "
        f"beyond its limit and {total['sampled_aspect']} with det K proven of the other sign "
        f"between the samples, {total['sampled_undecided']} undecided. Edges the certified "
        f"check accepts and the sampled one rejects: {total['certified_not_sampled']} (a "
        "contradiction would show here).",
        f"- OMPL {metadata.version('ompl')}: candidates {', '.join(args.planners)}; not run: "
        + "; ".join(f"{k} {v}" for k, v in OMPL_EXCLUDED.items())
        + f". Each query `setup_for(validity, planner=..., seed=pair index, cost_threshold="
        f"FIRST_SOLUTION)` under the default objective, then `solve(..., time_limit=cap)`; "
        f"first-solution time is `Plan.first_path_seconds` (ours: from the start of the "
        f"search; OMPL's: the whole call). OMPL's loops took "
        f"{sum(out[f'ompl{a}']['queries_seconds'] for a in ASPECTS):.0f} s.",
    ]
    found = problems(out)
    lines.append("- Problems: " + ("none (no planning error)." if not found
                                   else f"{len(found)}:"))  # fmt: skip
    return "\n".join(lines + found)


def tabulate(out: dict, args) -> None:
    blocks = [*part1_blocks(out, args), part2_block(out, args), select_block(out, args),
              ompl_block(out, args), part4_block(out, args), targets_block(out, args)]  # fmt: skip
    write_tables("certified", "Certified motions in the planner (issue 17): the check, first "
                 "paths, OMPL, the margin objective", blocks, notes(out, args))  # fmt: skip

"""``sgpgrid`` command line: a thin shell over :mod:`sgpgrid.app.runner` and the API.

Exit status: 0 on success, 2 on bad input (config, store, pose) or a store another process is
writing, 1 from ``verify`` when the store is damaged, 130 when interrupted (finished chunks are
kept; run the same command again to resume).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sgpgrid.errors import SgpgridError

_POSE = {"nargs": 6, "type": float, "metavar": ("X", "Y", "Z", "ALPHA", "BETA", "GAMMA")}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sgpgrid", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True)
    _stage_commands(sub)
    _planning_commands(sub)
    p = sub.add_parser("info", help="describe a workspace store")
    p.add_argument("store", type=Path)
    _verify_command(sub)
    return parser


def _verify_command(sub) -> None:
    p = sub.add_parser(
        "verify",
        help="check a store's arrays, chunks and records; list the damage",
        description="Check every array, chunk and record of a workspace store: chunk files "
        "present where the records say data is, every chunk's checksum, cell counts against "
        "the records. Exit 0 if intact, 1 if damaged. With --repair, the damaged chunks and "
        "the stages depending on them are marked for recomputation: the next `sgpgrid run` "
        "redoes exactly those.",
    )
    p.add_argument("store", type=Path, help="a workspace store (directory)")
    p.add_argument("--repair", action="store_true", help="mark the damage for recomputation")
    p.add_argument(
        "--quick", action="store_true", help="records and chunk presence only (reads no chunk)"
    )
    p.add_argument("--workers", type=_positive, default=None, help="threads for reading")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _common(p) -> None:
    p.add_argument(
        "--workers",
        type=_positive,
        default=None,
        help="threads (default: NUMBA_NUM_THREADS or the cores)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        default=None,
        help="run chunks on the Dask scheduler at ADDRESS ('local' starts one)",
    )
    p.add_argument(
        "--wait",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="if another process is writing the store, wait up to SECONDS for it (default 0)",
    )


def _stage_commands(sub) -> None:
    p = sub.add_parser("run", help="run every stage of a config and write its results")
    p.add_argument("config", type=Path, help="a run configuration (YAML; see configs/)")
    _common(p)
    p = sub.add_parser("evaluate", help="stage 1: evaluate the cell states into the store")
    p.add_argument("config", type=Path, help="a run configuration (YAML; see configs/)")
    p.add_argument("--no-skip", action="store_true", help="do not skip chunks by leg bounds")
    _common(p)
    p = sub.add_parser("label", help="stage 2: label the face-connected components")
    p.add_argument("target", type=Path, help="a config file or a workspace store")
    _common(p)
    p = sub.add_parser(
        "clearance", help="stage 3: every cell's distance to its component's boundary"
    )
    p.add_argument("target", type=Path, help="a config file or a workspace store")
    _common(p)


def _planning_commands(sub) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a singularity-free path (runs the stages the store lacks)",
        description="Plan a smooth singularity-free path between two poses of one component "
        "and write plan.csv, plan.json and figures (paper Figs. 7 and 9) into the config's "
        "output directory. Evaluation, labelling and clearance run first if the store lacks them.",
    )
    p.add_argument("config", type=Path, help="a run configuration (YAML; see configs/)")
    p.add_argument("--start", help="start pose, angles in degrees (default: the config's)", **_POSE)
    p.add_argument("--goal", help="goal pose, angles in degrees (default: the config's)", **_POSE)
    p.add_argument("--seed", type=int, default=None, help="roadmap seed (default: the config's)")
    p.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="seconds to improve the path after the first one (0: the first path)",
    )
    p.add_argument("--no-cost", action="store_true", help="shortest path, no clearance penalty")
    _common(p)
    p = sub.add_parser(
        "assembly",
        help="move to another assembly mode of a pose's legs without a singularity",
        description="List the other direct-kinematics solutions of a pose's legs and plan a "
        "singularity-free motion to the nearest reachable one (or --target); writes "
        "assembly.csv, assembly.json, assembly_modes.json and a figure like the paper's Fig. 8.",
    )
    p.add_argument("config", type=Path, help="a run configuration (YAML; see configs/)")
    p.add_argument("--pose", help="the pose, angles in degrees (default: the config's)", **_POSE)
    p.add_argument("--target", help="the mode to reach, angles in degrees", **_POSE)
    _common(p)


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def _version() -> str:
    from sgpgrid._version import __version__

    return f"sgpgrid {__version__}"


def _client(address):
    if address is None:
        return None
    from distributed import Client

    try:
        return Client() if address == "local" else Client(address, timeout="10s")
    except OSError as exc:
        raise SgpgridError(f"cannot reach the Dask scheduler at {address}: {exc}") from None


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        return _dispatch(args)
    except SgpgridError as exc:
        print(f"sgpgrid: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a read-only or full disk, a name too long: the system's words
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"sgpgrid: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            "sgpgrid: interrupted; finished chunks are kept, run the same command to resume",
            file=sys.stderr,
        )
        return 130


def _dispatch(args) -> int:
    from sgpgrid.app import runner
    from sgpgrid.app.config import load_config
    from sgpgrid.store.lock import waiting
    from sgpgrid.workspace import open_workspace

    if args.command == "info":
        from sgpgrid.stages.verify import verify

        workspace = open_workspace(args.store)
        print(workspace)
        print(json.dumps(workspace.stages, indent=2))
        found = verify(workspace, checksums=False, progress=False)
        if found.intact:
            print("records and chunk files: consistent (`sgpgrid verify` reads every chunk)")
        else:
            print(found.report(limit=5))
            print(f"run `sgpgrid verify --repair {args.store}`, then the config again")
        return 0
    if args.command == "verify":
        return _verify(args)
    options = {"workers": args.workers, "progress": not args.quiet, "client": _client(args.dask)}
    target = args.target if args.command in ("label", "clearance") else args.config
    store = target if target.is_dir() else load_config(target).store_path
    with waiting(args.wait):  # every stage takes the store's writer lock, waiting this long
        runner.repair_damage(store, log=lambda line: print(f"sgpgrid: {line}", file=sys.stderr))
        return _write_command(args, options)


def _write_command(args, options) -> int:
    from sgpgrid.app import runner
    from sgpgrid.app.config import load_config
    from sgpgrid.stages.clearance import clearance
    from sgpgrid.stages.label import label_workspace
    from sgpgrid.workspace import open_workspace

    if args.command in ("label", "clearance") and args.target.is_dir():
        workspace = open_workspace(args.target)
        stage = label_workspace if args.command == "label" else clearance
        stage(workspace, **options)
        print(f"{args.command} of {workspace.path}: {workspace.stages[args.command]}")
        return 0
    if args.command == "plan":
        return _plan(args, options)
    if args.command == "assembly":
        return _assembly(args, options)
    config = load_config(args.config if args.command not in ("label", "clearance") else args.target)
    if args.command == "evaluate":
        workspace = runner.evaluate_config(config, skip=not args.no_skip, **options)
        print(f"evaluated {workspace.path}: {workspace.stages['evaluate']}")
    elif args.command == "label":
        workspace = runner.label_config(config, **options)
        print(f"labelled {workspace.path}: {workspace.stages['label']}")
    elif args.command == "clearance":
        workspace = runner.clearance_config(config, **options)
        print(f"clearance of {workspace.path}: {workspace.stages['clearance']}")
    else:
        result = runner.run_config(config, **options)
        print(f"results of {config.name!r} in {config.output}:")
        for path in result.files:
            print(f"  {path}")
    return 0


def _verify(args) -> int:
    """``sgpgrid verify``: exit 0 if intact, 1 if damaged (after repairing, with --repair)."""
    from sgpgrid.stages.verify import repair, verify
    from sgpgrid.workspace import open_workspace

    workspace = open_workspace(args.store)
    found = verify(
        workspace, checksums=not args.quick, workers=args.workers, progress=not args.quiet
    )
    print(found.report())
    if args.repair and not found.intact:
        for line in repair(workspace, found.damage):
            print(f"  repaired: {line}")
        print("run the store's config again (`sgpgrid run CONFIG`) to recompute")
    return 0 if found.intact else 1


def _poses(args, names) -> dict:
    """The poses given on the command line (degrees), in radians, by option name."""
    from sgpgrid.app.config import pose_from_degrees

    return {
        name: pose_from_degrees(list(value), f"--{name}", "command line")
        for name in names
        if (value := getattr(args, name)) is not None
    }


def _plan(args, options) -> int:
    """``sgpgrid plan``: the config's query, overridden by the command line."""
    from dataclasses import replace

    from sgpgrid.app import runner
    from sgpgrid.app.config import PlanConfig, load_config

    config = load_config(args.config)
    settings = config.plan or PlanConfig()
    changes = {"cost": False} if args.no_cost else {}
    changes.update(_poses(args, ("start", "goal")))
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.time_limit is not None:
        if not args.time_limit >= 0:
            raise SgpgridError(f"--time-limit must be >= 0 seconds, got {args.time_limit}")
        changes["time_limit"] = args.time_limit
    config = replace(config, plan=replace(settings, **changes))
    files = runner.plan_config(config, **options)
    print(f"plan of {config.name!r} in {config.output}:")
    for path in files:
        print(f"  {path}")
    return 0


def _assembly(args, options) -> int:
    """``sgpgrid assembly``: the config's (or the command line's) assembly-mode change."""
    from sgpgrid.app import runner
    from sgpgrid.app.config import load_config

    config = load_config(args.config)
    files = runner.assembly_config(config, **options, **_poses(args, ("pose", "target")))
    print(f"assembly-mode change of {config.name!r} in {config.output}:")
    for path in files:
        print(f"  {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

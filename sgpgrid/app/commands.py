"""The commands of ``sgpgrid`` (:mod:`sgpgrid.app.cli` parses them): each loads its input,
checks it, then repairs damage and writes, and prints what it did.

A command's whole input (its config, its options, its poses) is read and checked before
anything is written: no store, lock file or repair for input that is refused. The options
themselves are checked by the parser (:mod:`sgpgrid.app.cli`); a command then loads its
config (confined outputs: :func:`~sgpgrid.app.outputs.output_problem`), checks its query, and
refuses what the existing store would refuse (:func:`~sgpgrid.app.runner.preflight`) before
it takes the writer lock and repairs damage.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from sgpgrid.errors import SgpgridError

# what the stage commands print on success: "evaluated STORE: ..."
_DONE = {"evaluate": "evaluated", "label": "labelled", "clearance": "clearance computed for"}


def dispatch(args) -> int:
    """Run the parsed command ``args``; its exit status."""
    handlers = {
        "run": _run,
        "evaluate": _stage,
        "label": _stage,
        "clearance": _stage,
        "plan": _plan,
        "assembly": _assembly,
        "info": _info,
        "verify": _verify,
        "sweep": _sweep,
    }
    return handlers[args.command](args)


def _execution(args) -> dict:
    return {"workers": args.workers, "progress": not args.quiet, "client": _client(args.dask)}


def _client(address):
    if address is None:
        return None
    from distributed import Client

    try:
        return Client() if address == "local" else Client(address, timeout="10s")
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError is an OSError
        reason = " ".join(str(exc).split())[:200]
        raise SgpgridError(f"cannot reach the Dask scheduler at {address}: {reason}") from None


def _sweep(args) -> int:
    from sgpgrid.app.sweep.command import sweep_command

    return sweep_command(args, _client(args.dask))


def _load(args, path: Path | None = None):
    """The command's config (``path``, default its CONFIG), its output confined unless
    ``--allow-output-anywhere``."""
    from sgpgrid.app.config import load_config

    path = args.config if path is None else path
    return load_config(path, allow_output_anywhere=args.allow_output_anywhere)


@contextmanager
def _writing(args, store: Path):
    """The context of a writing command: wait ``--wait`` seconds for another writer, and
    mark damage found in an existing store for recomputation first."""
    from sgpgrid.app import runner
    from sgpgrid.store.lock import waiting

    with waiting(args.wait):  # every stage's writer lock waits this long
        runner.repair_damage(store, log=lambda line: print(f"sgpgrid: {line}", file=sys.stderr))
        yield


def _run(args) -> int:
    from sgpgrid.app import runner
    from sgpgrid.app.summaries import assembly_summary, plan_summary

    config = _load(args)
    runner.check_queries(config)  # a plan or assembly stage's poses, before any stage runs
    runner.preflight(config.store_path, config)
    execution = _execution(args)
    with _writing(args, config.store_path):
        result = runner.run_config(config, **execution)
    for stage, output in result.outputs.items():
        if stage == "plan":
            print(plan_summary(output.plan, output.files, title=config.name))
        elif stage == "assembly":
            print(assembly_summary(output.plan, output.modes, output.files, title=config.name))
    print(f"results of {config.name!r} in {config.output}:")
    for path in result.files:
        print(f"  {path}")
    return 0


def _stage(args) -> int:
    """``sgpgrid evaluate|label|clearance CONFIG|STORE``."""
    from sgpgrid.app import runner
    from sgpgrid.app.info import figures_text
    from sgpgrid.stages import registry

    options = {"skip": not args.no_skip} if args.command == "evaluate" else {}
    if args.target.is_dir():
        store, config = args.target, None
    else:
        config = _load(args, args.target)
        store = config.store_path
    runner.preflight(store, config, registry.get(args.command).depends)
    execution = _execution(args)
    with _writing(args, store):
        if config is None:
            workspace = runner.stage_store(store, args.command, **execution, **options)
        else:
            workspace = runner.stage_config(config, args.command, **execution, **options)
    record = workspace.stages.get(args.command, {})
    figures = {k: v for k, v in record.items() if k not in ("complete", "seconds_last_run")}
    print(f"{_DONE[args.command]} {workspace.location}: {figures_text(figures) or 'complete'}")
    return 0


def _plan(args) -> int:
    """``sgpgrid plan``: the config's query, overridden by the command line."""
    from sgpgrid.app import runner
    from sgpgrid.app.config import PlanConfig
    from sgpgrid.app.summaries import plan_summary

    config = _load(args)
    changes = _poses(args, ("start", "goal"))
    # --seed, --time-limit and --min-margin were checked by the parser as their keys are
    given = {"seed": args.seed, "time_limit": args.time_limit, "objective": args.objective}
    given["min_margin"] = args.min_margin
    changes.update({k: v for k, v in given.items() if v is not None})
    config = replace(config, plan=replace(config.plan or PlanConfig(), **changes))
    runner.plan_request(config)  # the poses checked before anything is written
    runner.preflight(config.store_path, config)
    execution = _execution(args)
    with _writing(args, config.store_path):
        output = runner.plan_config(config, **execution)
    print(plan_summary(output.plan, output.files, title=config.name))
    return 0


def _assembly(args) -> int:
    """``sgpgrid assembly``: the config's (or the command line's) assembly-mode change."""
    from sgpgrid.app import runner
    from sgpgrid.app.config import AssemblyConfig
    from sgpgrid.app.summaries import assembly_summary

    config = _load(args)
    if args.min_margin is not None:
        settings = replace(config.assembly or AssemblyConfig(), min_margin=args.min_margin)
        config = replace(config, assembly=settings)
    poses = _poses(args, ("pose", "target"))
    runner.assembly_request(config, **poses)  # checked before anything is written
    runner.preflight(config.store_path, config)
    execution = _execution(args)
    with _writing(args, config.store_path):
        output = runner.assembly_config(config, **execution, **poses)
    print(assembly_summary(output.plan, output.modes, output.files, title=config.name))
    return 0


def _poses(args, names) -> dict:
    """The poses given on the command line (degrees), in radians, by option name."""
    from sgpgrid.app.config import pose_from_degrees

    return {
        name: pose_from_degrees(list(value), f"--{name}", "command line")
        for name in names
        if (value := getattr(args, name)) is not None
    }


def _info(args) -> int:
    """``sgpgrid info STORE [--json]``: nothing is written."""
    from sgpgrid.app.info import info_record, info_text
    from sgpgrid.workspace import open_workspace

    record = info_record(open_workspace(args.store))
    if args.json:
        print(json.dumps(record, indent=2, default=_json_default))
    else:
        print(info_text(record))
    return 0


def _json_default(value):
    """numpy scalars and paths in a record, as JSON numbers and strings."""
    if hasattr(value, "item"):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON: {type(value).__name__}")


def _set_aside(store) -> str:
    """Move a store whose root cannot be read aside (it cannot be repaired in place)."""
    from sgpgrid.store.location import as_store, set_aside
    from sgpgrid.store.lock import writer_lock

    zarr_store, path = as_store(store)
    if path is None:
        return "not a directory: delete the store and run its config again"
    with writer_lock(zarr_store):
        return f"the unreadable store moved aside to {set_aside(path)}"


def _verify(args) -> int:
    """``sgpgrid verify``: exit 0 if intact, 1 if damaged (after repairing, with --repair)."""
    from sgpgrid.errors import StoreDamagedError
    from sgpgrid.stages.verify import repair, verify
    from sgpgrid.workspace import open_workspace

    try:
        workspace = open_workspace(args.store)
    except StoreDamagedError as exc:  # the root itself: nothing below it can be read
        print(f"damaged: {exc}")
        if args.repair:
            print(f"  repaired: {_set_aside(args.store)}")
            print("run the store's config again (`sgpgrid run CONFIG`) to recompute")
        return 1
    found = verify(
        workspace, checksums=not args.quick, workers=args.workers, progress=not args.quiet
    )
    print(found.report())
    if args.repair and not found.intact:
        for line in repair(workspace, found.damage):
            print(f"  repaired: {line}")
        print("run the store's config again (`sgpgrid run CONFIG`) to recompute")
    return 0 if found.intact else 1

"""The ``sgpgrid`` command line: the parser and its help texts, and :func:`main`.

The commands themselves are in :mod:`sgpgrid.app.commands`. Nothing here imports Numba,
SciPy, Zarr, Matplotlib or Dask, so ``sgpgrid --help`` (and a mistyped option) answers at
once; each command imports what it needs when it runs.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from argparse import SUPPRESS
from pathlib import Path

from sgpgrid.errors import SgpgridError

PROGRAM = "sgpgrid"
OBJECTIVES = ("margin", "clearance", "length")  # planning.objective.OBJECTIVES (tested to agree)
_MIN_MARGIN = {
    "type": lambda text: _number(text, "a margin"),
    "default": None,
    "metavar": "M",
    "help": "accept only motions whose certified singularity margin is at least M "
    "(a band kept clear of singularities; default: the config's, else 0)",
}

DESCRIPTION = """\
Map the singularity-free workspace of a Stewart-Gough platform on a grid of poses, measure
its volume (the paper's Tables 1-3) and plan motions that cross no singularity.

A run configuration, a YAML file (see configs/), names the mechanism, the grid and an
output directory. The cell data go into OUTPUT/workspace.zarr, the workspace store; the
reports (volume.json, figures, plan.csv ...) beside it. Every stage resumes where an
interrupted run stopped: run the same command again."""

EPILOG = """\
examples:
  sgpgrid run configs/quick.yaml                 every stage of a config
  sgpgrid info results/quick/workspace.zarr      what a store holds
  sgpgrid plan configs/path_planning.yaml --start -0.3 1.2 1.4 -27 9 -9 \\
               --goal -0.6 0.6 0.9 -9 -54 0      a path between two poses
  sgpgrid verify --repair results/quick/workspace.zarr

exit status:
  0    success
  1    `sgpgrid verify STORE` found damage
  2    bad input (config, store, pose, option), or another process is writing the store
  130  interrupted (finished chunks are kept: run the same command to resume)

`sgpgrid COMMAND --help` shows a command's arguments and an example."""

_POSE = {"nargs": 6, "type": float, "metavar": ("X", "Y", "Z", "ALPHA", "BETA", "GAMMA")}
MAX_WAIT = 365 * 24 * 3600.0  # --wait: a year is already "forever"; more overflows timeouts
# a Dask scheduler address: 'local', or [scheme://]host:port (host a name, IPv4 or [IPv6])
_DASK_ADDRESS = re.compile(
    r"(?:(?:tcp|tls|ws|wss|inproc|ucx)://)?(?:[A-Za-z0-9](?:[A-Za-z0-9.-]{0,252})|\[[0-9A-Fa-f:.]+\])"
    r":(\d{1,5})"
)
_CONFIG_HELP = "a run configuration (YAML file; see configs/)"
_TARGET_HELP = "a run configuration (YAML file), or a workspace store (directory)"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (exit status 2): the usage is one
    ``--help`` away, and a long usage block hides the one line that matters."""

    def error(self, message: str):
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see `{self.prog} --help`)\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples as written (line breaks kept); option help in a column
    wide enough for the longest command name."""

    def __init__(self, prog: str):
        super().__init__(prog, max_help_position=28)


def build_parser() -> argparse.ArgumentParser:
    """The ``sgpgrid`` argument parser, with every command and its help."""
    parser = _Parser(
        prog=PROGRAM,
        usage="%(prog)s [-h] [--version] COMMAND [ARGUMENTS]",
        description=DESCRIPTION,
        formatter_class=_Formatter,
    )
    parser.add_argument("--version", action="version", version=_version())
    # the commands are listed in the epilog (one line each), not as a positional argument
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", help=SUPPRESS)
    _run_command(sub)
    _stage_commands(sub)
    _plan_command(sub)
    _assembly_command(sub)
    _info_command(sub)
    _verify_command(sub)
    _sweep_command(sub)
    width = max(len(name) for name in sub.choices)
    listing = [f"  {c.dest:<{width}}  {c.help}" for c in sub._choices_actions]
    parser.epilog = "commands:\n" + "\n".join(listing) + "\n\n" + EPILOG
    return parser


def _command(sub, name: str, summary: str, description: str, example: str):
    return sub.add_parser(
        name,
        prog=f"{PROGRAM} {name}",  # not the top parser's usage line
        help=summary,
        description=f"{summary[0].upper()}{summary[1:]}.\n\n{description}",
        epilog=f"example:\n  {example}",
        formatter_class=_Formatter,
    )


def _execution_options(p) -> None:
    group = p.add_argument_group("execution")
    group.add_argument(
        "--workers",
        type=_positive,
        default=None,
        metavar="N",
        help="threads to compute with (default: NUMBA_NUM_THREADS, or every core)",
    )
    group.add_argument("--quiet", action="store_true", help="show no progress bars")
    group.add_argument(
        "--dask",
        metavar="ADDRESS",
        type=_dask_address,
        default=None,
        help="compute the chunks on the Dask scheduler at ADDRESS ('local' starts one here); "
        "the store must be reachable from its workers",
    )
    p.add_argument(
        "--allow-output-anywhere",
        action="store_true",
        help="let the config's output lie in a system directory (/etc, /usr, /var ...) or, "
        "if relative, outside the working directory (refused by default)",
    )
    group.add_argument(
        "--wait",
        type=_wait,
        default=0.0,
        metavar="SECONDS",
        help="if another process is writing the store, wait up to SECONDS for it to finish "
        "(default: 0, fail at once)",
    )


def _run_command(sub) -> None:
    p = _command(
        sub,
        "run",
        "run every stage of a config and write its results",
        "Runs the stages the config lists (by default evaluate, label, volume and figures; "
        "plan and\nassembly when it has those sections) and writes summary.json into its "
        "output directory.\nStages already complete are kept; damage found in the store is "
        "recomputed first.",
        "sgpgrid run configs/quick.yaml",
    )
    p.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP, type=Path)
    _execution_options(p)


def _stage_commands(sub) -> None:
    stages = (
        (
            "evaluate",
            "compute every cell's state into the store (stage 1)",
            "A cell's state is +1 or -1, the sign of det B at its node (the aspect), or 0 "
            "outside the\nleg limits (docs/model.md section 4.3). Given a config, creates its "
            "store; given a store,\nfinishes an interrupted evaluation.",
            "sgpgrid evaluate configs/quick.yaml",
        ),
        (
            "label",
            "find the connected components of each aspect (stage 2)",
            "Labels the face-connected components of the evaluated cells, largest first "
            "(docs/model.md\nsection 6.2); needs a complete evaluation.",
            "sgpgrid label results/quick/workspace.zarr",
        ),
        (
            "clearance",
            "compute every cell's distance to its component's boundary (stage 3)",
            "The clearance, in cell widths, is what the planner's objective penalises "
            "(docs/model.md\nsection 8); needs a complete evaluation.",
            "sgpgrid clearance results/quick/workspace.zarr",
        ),
    )
    for name, summary, description, example in stages:
        p = _command(sub, name, summary, description, example)
        p.add_argument("target", metavar="CONFIG|STORE", help=_TARGET_HELP, type=Path)
        if name == "evaluate":
            p.add_argument(
                "--no-skip",
                action="store_true",
                help="evaluate every chunk, also those interval bounds put wholly outside "
                "the leg limits (the result is the same, only slower)",
            )
        _execution_options(p)


def _plan_command(sub) -> None:
    p = _command(
        sub,
        "plan",
        "plan a singularity-free path between two poses",
        "Plans a smooth path between two poses of one connected component, every motion "
        "certified to\ncross no singularity, and prints what it found. Writes plan.csv, "
        "plan.json and figures (paper\nFigs. 7 and 9) into the config's output directory. "
        "Runs evaluate, label and clearance\nfirst if the store lacks them. Poses are "
        "X Y Z ALPHA BETA GAMMA, the angles in degrees.",
        "sgpgrid plan configs/path_planning.yaml --start -0.3 1.2 1.4 -27 9 -9 \\\n"
        "               --goal -0.6 0.6 0.9 -9 -54 0",
    )
    p.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP, type=Path)
    query = p.add_argument_group("query (default: the config's plan: section)")
    query.add_argument("--start", help="the start pose", **_POSE)
    query.add_argument("--goal", help="the goal pose", **_POSE)
    query.add_argument("--seed", type=_seed, default=None, help="seed of the roadmap's samples")
    query.add_argument(
        "--time-limit",
        type=lambda text: _number(text, "seconds"),
        default=None,
        metavar="SECONDS",
        help="seconds to improve the path after the first one (0: keep the first path)",
    )
    query.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default=None,
        help="what the path minimises: 'margin' (length plus a penalty near a singularity, "
        "the default), 'clearance' (length plus a penalty near the boundary, the paper's "
        "cost) or 'length' alone",
    )
    query.add_argument("--min-margin", **_MIN_MARGIN)
    _execution_options(p)


def _assembly_command(sub) -> None:
    p = _command(
        sub,
        "assembly",
        "move to another assembly mode without crossing a singularity",
        "Lists the other direct-kinematics solutions (assembly modes) of a pose's legs and "
        "plans a\nsingularity-free motion to the nearest reachable one, or to --target "
        "(paper Eq. 22).\nWrites assembly.csv, assembly.json, assembly_modes.json and a "
        "figure like the paper's\nFig. 8. Poses are X Y Z ALPHA BETA GAMMA, the angles in "
        "degrees.",
        "sgpgrid assembly configs/path_planning.yaml --pose 0.3 0.9 0.4 -90 -45 45",
    )
    p.add_argument("config", metavar="CONFIG", help=_CONFIG_HELP, type=Path)
    query = p.add_argument_group("query (default: the config's assembly: section)")
    query.add_argument("--pose", help="the pose whose legs are kept", **_POSE)
    query.add_argument("--target", help="the assembly mode to reach", **_POSE)
    query.add_argument("--min-margin", **_MIN_MARGIN)
    _execution_options(p)


def _info_command(sub) -> None:
    p = _command(
        sub,
        "info",
        "show what a workspace store holds",
        "Prints the store's mechanism, grid and chunks, a table of its stages (complete or "
        "not, their\nfigures and seconds) and one of its volumes per aspect, and checks its "
        "records against its\nchunk files (`sgpgrid verify STORE` also reads every chunk). "
        "Writes nothing.",
        "sgpgrid info results/quick/workspace.zarr",
    )
    p.add_argument("store", metavar="STORE", help="a workspace store (directory)", type=Path)
    p.add_argument("--json", action="store_true", help="print one JSON record, for programs")


def _verify_command(sub) -> None:
    p = _command(
        sub,
        "verify",
        "check a store for damage, and repair it",
        "Checks every array, chunk and record of a workspace store: the chunk files the "
        "records say\nhold data, every chunk's checksum, the cell counts against the "
        "records. Exits 0 if intact,\n1 if damaged. With --repair, the damaged chunks and "
        "the stages depending on them are\nmarked for recomputation: the next "
        "`sgpgrid run CONFIG` redoes exactly those.",
        "sgpgrid verify --repair results/quick/workspace.zarr",
    )
    p.add_argument("store", metavar="STORE", help="a workspace store (directory)", type=Path)
    p.add_argument("--repair", action="store_true", help="mark the damage for recomputation")
    p.add_argument(
        "--quick",
        action="store_true",
        help="check records and chunk presence only (reads no chunk)",
    )
    p.add_argument(
        "--workers", type=_positive, default=None, metavar="N", help="threads for reading"
    )
    p.add_argument("--quiet", action="store_true", help="show no progress bar")


def _sweep_command(sub) -> None:
    p = _command(
        sub,
        "sweep",
        "analyse every design of a parameter sweep, as a dataset with figures",
        "Runs the base config of SWEEP.yaml once per design, the swept parameters' values "
        "put in:\nTable 2 volumes of both aspects and of their largest components, the "
        "Table 1 volume, the\nshare of the grid in the largest component and the median "
        "singularity margin. Writes\nsweep.zarr (xarray.open_zarr reads it), sweep.csv, "
        "sweep.md and figures/ into the sweep's\noutput. A killed sweep resumes: run the "
        "same command again (docs/sweeps.md).",
        "sgpgrid sweep configs/sweep_semiregular.yaml",
    )
    p.add_argument("sweep", metavar="SWEEP", help="a sweep definition (YAML file)", type=Path)
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="discard another sweep's results in the output directory (refused by default)",
    )
    p.add_argument("--no-figures", action="store_true", help="write the dataset only")
    _execution_options(p)


def _seed(text: str) -> int:
    """``--seed``: a non-negative integer, as the config's ``plan.seed``."""
    if not re.fullmatch(r"\+?[0-9]{1,100}", text.strip()):
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {text!r:.40}")
    return int(text)


def _number(text: str, what: str) -> float:
    """A finite number >= 0 (``--time-limit``, ``--min-margin``), as their config keys."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0) or 0 < value < sys.float_info.min:
        raise argparse.ArgumentTypeError(
            f"must be a finite number >= 0, not denormal ({what}), got {text!r:.40}"
        )
    return value


def _wait(text: str) -> float:
    """``--wait``: seconds, finite, >= 0 and at most a year (NaN would wait forever)."""
    value = _number(text, "seconds")
    if value > MAX_WAIT:
        raise argparse.ArgumentTypeError(
            f"must be at most {MAX_WAIT:.0f} seconds, got {text!r:.40}"
        )
    return value


def _dask_address(text: str) -> str:
    """``--dask``: 'local', or a scheduler address such as tcp://host:8786."""
    match = _DASK_ADDRESS.fullmatch(text)
    if text != "local" and not (match and 0 < int(match.group(1)) < 65536):
        raise argparse.ArgumentTypeError(
            f"must be 'local' or a scheduler address such as tcp://host:8786, got {text!r:.60}"
        )
    return text


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r:.40}")
    return value


def _version() -> str:
    from sgpgrid._version import __version__

    return f"{PROGRAM} {__version__}"


def main(argv=None) -> int:
    """Run the command line ``argv`` (default: ``sys.argv[1:]``); the exit status."""
    args = build_parser().parse_args(argv)
    try:
        from sgpgrid.app.commands import dispatch

        return dispatch(args)
    except SgpgridError as exc:
        print(f"{PROGRAM}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a read-only or full disk, a name too long: the system's words
        where = f" ({exc.filename})" if exc.filename else ""
        print(f"{PROGRAM}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"{PROGRAM}: interrupted; finished work is kept, run the same command to resume",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

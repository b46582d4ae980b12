"""The command line: help written for people (and light to load), the stage commands on a
config or a store, refused input, and hints that name commands that work."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from app_helpers import run_cli
from helpers import table2_config
from scipy import ndimage

from sgpgrid import Workspace, load_config, open_workspace
from sgpgrid.app.cli import OBJECTIVES, build_parser, main
from sgpgrid.stages import registry
from sgpgrid.stages.evaluate import evaluate_box

SOURCE = Path(__file__).resolve().parents[2] / "sgpgrid"
HEAVY = ("numba", "scipy", "zarr", "matplotlib", "dask", "distributed")


def small_config(tmp_path, n=7, name="small"):
    data = table2_config(n, name=name, output=str(tmp_path / "out"))
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def commands() -> dict:
    """The parser's commands: name -> its subparser."""
    action = next(a for a in build_parser()._actions if a.dest == "command")
    return dict(action.choices)


# -- help for people ------------------------------------------------------------------------


def test_help_loads_none_of_the_heavy_dependencies():
    code = (
        "import sys\n"
        "from sgpgrid.app.cli import main\n"
        f"for argv in [['--help'], *[[c, '--help'] for c in {sorted(commands())!r}]]:\n"
        "    try:\n"
        "        main(argv)\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code == 0, argv\n"
        f"loaded = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "usage: sgpgrid" in done.stdout and "exit status:" in done.stdout


def test_python_dash_m_sgpgrid_help_loads_none_of_them_either():
    code = (
        "import runpy, sys\n"
        "sys.argv = ['sgpgrid', '--help']\n"
        "try:\n"
        "    runpy.run_module('sgpgrid', run_name='__main__')\n"
        "except SystemExit as exc:\n"
        "    assert exc.code == 0\n"
        f"loaded = sorted(m for m in {HEAVY!r} if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def test_the_top_help_lists_every_command_with_its_summary(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: sgpgrid [-h] [--version] COMMAND [ARGUMENTS]\n")
    assert "a thin shell" not in out and ":mod:" not in out
    listed = re.findall(r"^  ([a-z]+) +(\S.*)$", out.split("commands:\n")[1].split("\n\n")[0], re.M)
    assert [name for name, _ in listed] == list(commands())
    for name, summary in listed:
        assert commands()[name].description.startswith(f"{summary[0].upper()}{summary[1:]}.")


@pytest.mark.parametrize("name", list(commands()))
def test_every_command_has_a_description_and_an_example_that_parses(name):
    parser = commands()[name]
    text = parser.format_help()
    assert text.startswith(f"usage: sgpgrid {name} [-h]")
    assert ":mod:" not in text and "positional arguments:" in text
    assert len(parser.description.split("\n\n")[1]) > 80  # says what it does, not one line
    example = parser.epilog.split("example:\n", 1)[1].replace("\\\n", " ").split()
    assert example[:2] == ["sgpgrid", name]
    args = build_parser().parse_args(example[1:])  # the example is a command that parses
    assert args.command == name
    for action in parser._actions:
        if action.dest != "help":
            assert action.help, f"{name} {action.dest} has no help"


def test_the_objective_choices_are_the_planners():
    from sgpgrid.app.config import OBJECTIVES as CONFIG_OBJECTIVES
    from sgpgrid.planning.objective import OBJECTIVES as PLANNER_OBJECTIVES

    assert OBJECTIVES == CONFIG_OBJECTIVES == PLANNER_OBJECTIVES


# -- hints name commands that work -------------------------------------------------------------

# a backticked `sgpgrid ...` in a message (``sgpgrid ...`` in a docstring is prose, not a hint)
HINT = re.compile(r"(?<!`)`(sgpgrid [^`\"\n]*)`(?!`)")
PLACEHOLDER = re.compile(r"^(\{[^}]*\}|<[^>]*>|[A-Z][A-Z_|]*)$")


def hints() -> list[tuple[str, str]]:
    """Every hint in the package's source: (file:line, the command)."""
    found = []
    for path in sorted(SOURCE.rglob("*.py")):
        for number, line in enumerate(path.read_text().splitlines(), start=1):
            for match in HINT.finditer(line):
                found.append((f"{path.relative_to(SOURCE.parent)}:{number}", match.group(1)))
    return found


def kind(token: str) -> str | None:
    """What an argument of a hint stands for: "CONFIG", "STORE", or None for an option."""
    if token.startswith("-"):
        return None
    if PLACEHOLDER.match(token):
        return "CONFIG" if re.search("config|source", token, re.I) else "STORE"
    return "CONFIG" if token.endswith((".yaml", ".yml")) else "STORE"


def check_hint(command: str) -> None:
    """``command`` parses, and each argument is of a kind its command takes."""
    words = command.split()[1:]
    names = commands()
    if PLACEHOLDER.match(words[0]):  # `sgpgrid COMMAND --help`, `sgpgrid {stage} STORE`
        stage_like = [n for n in names if n in registry.names()]
        subcommands = list(names) if words[0] == "COMMAND" else stage_like
        assert subcommands, command
    else:
        subcommands = [words[0]]
    for name in subcommands:
        assert name in names, f"{command}: no command {name!r}"
        values = {"CONFIG": "hint-config.yaml", "STORE": "hint-store.zarr"}
        argv = [name] + [values.get(kind(w), w) if kind(w) else w for w in words[1:]]
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:
            if exc.code == 0 and "--help" in argv:
                continue  # `sgpgrid COMMAND --help` printed the help
            pytest.fail(f"`{command}` does not parse as `sgpgrid {' '.join(argv)}`")
        for action in names[name]._actions:
            if action.option_strings or action.dest == "help":
                continue
            given = str(getattr(args, action.dest))
            wanted = next((k for k, v in values.items() if v == given), None)
            if wanted is not None:
                assert wanted in action.metavar, f"`{command}`: {name} takes {action.metavar}"


def test_the_source_holds_hints_to_check():
    commands_hinted = {command.split()[1] for _, command in hints()}
    assert {
        "verify",
        "run",
        "evaluate",
        "COMMAND",
        "{stage}",
    } <= commands_hinted  # the extraction finds them


@pytest.mark.parametrize(("where", "command"), hints(), ids=lambda v: v)
def test_every_hint_in_the_source_names_a_command_that_works(where, command):
    check_hint(command)


@pytest.mark.parametrize("name", registry.names())
def test_every_stages_command_works(name):
    check_hint(registry.get(name).command)


def test_the_hint_check_refuses_commands_that_do_not_work():
    for bad in ("sgpgrid evaluate", "sgpgrid verify CONFIG", "sgpgrid plan STORE", "sgpgrid x"):
        with pytest.raises((AssertionError, pytest.fail.Exception)):
            check_hint(bad)


# -- the stage commands ---------------------------------------------------------------------


def test_evaluate_writes_the_state(tmp_path, capsys):
    path = small_config(tmp_path)
    assert main(["evaluate", str(path), "--quiet"]) == 0
    assert "evaluated" in capsys.readouterr().out
    config = load_config(path)
    ws = open_workspace(config.store_path)
    np.testing.assert_array_equal(ws.state[...], evaluate_box(config.mechanism, config.grid)[0])
    assert ws.meta["config"]["name"] == "small"


def test_the_stage_commands_take_a_store(tmp_path, paper):
    from sgpgrid import Grid

    grid = Grid([-3, -3, 0], [3, 3, 2], 11)
    store = tmp_path / "ws.zarr"
    Workspace.create(store, paper, grid)  # defined, not evaluated (as an interrupted run)
    status, out = run_cli("label", store, "--quiet")
    assert status == 2  # the evaluation first
    status, out = run_cli("evaluate", store, "--quiet", "--no-skip")
    state = evaluate_box(paper, grid)[0]
    assert status == 0
    assert out == (
        f"evaluated {store}: positive {(state == 1).sum():,}, negative {(state == -1).sum():,}, "
        + out.split(", ", 2)[2]
    )
    assert run_cli("label", store, "--quiet")[0] == 0
    status, out = run_cli("clearance", store, "--quiet")
    ws = open_workspace(store)
    assert status == 0 and out.startswith(f"clearance computed for {store}: max ")
    np.testing.assert_array_equal(ws.state[...], state)
    faces = ndimage.generate_binary_structure(3, 1)
    labels, count = ndimage.label(state == 1, structure=faces)  # an independent labelling
    assert (
        len(ws.components) == count
        and ws.components.cells[0] == np.bincount(labels.ravel())[1:].max()
    )
    assert ws.stage_complete("clearance")


def test_store_of_another_config_exits_2(tmp_path, capsys):
    assert main(["evaluate", str(small_config(tmp_path, 7)), "--quiet"]) == 0
    other = small_config(tmp_path, 9, name="other")
    assert main(["evaluate", str(other), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "another configuration" in err and "Traceback" not in err


def test_info_and_missing_store(tmp_path, capsys):
    path = small_config(tmp_path)
    main(["evaluate", str(path), "--quiet"])
    capsys.readouterr()
    assert main(["info", str(tmp_path / "out" / "workspace.zarr")]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^evaluate +complete ", out, re.M)
    assert "records and chunk files: consistent" in out
    assert main(["info", str(tmp_path / "nowhere")]) == 2
    assert "no workspace store" in capsys.readouterr().err


def test_bad_inputs_exit_2_without_a_traceback_or_a_store(tmp_path, capsys):
    path = small_config(tmp_path)
    for argv in (["label", str(path)], ["run", str(path), "--workers", "0"]):
        try:
            status = main([*argv, "--quiet"])
        except SystemExit as exc:  # argparse rejects the value itself
            status = exc.code
        assert status == 2
        err = capsys.readouterr().err
        assert "error" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing was written


def test_uncreatable_output_directory_is_a_store_error(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    data = table2_config(5, output=str(blocker / "sub"))
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["evaluate", str(path), "--quiet"]) == 2
    assert "cannot create" in capsys.readouterr().err

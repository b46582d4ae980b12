"""What every benchmark shares: the machine line, the table writers, the child runner and the
task entry point.

Every measurement runs in a fresh child process so that its peak RSS is its own:

* the parent calls :func:`run_task` (``python -m MODULE --task NAME JSON``) or
  :func:`run_command`, which waits for the child with ``wait4`` and returns the JSON of the
  child's last stdout line with ``peak_rss_mb`` and ``wall_seconds`` added;
* the child module collects its ``task_*`` functions with :func:`tasks_of` and hands its
  command line to :func:`task_main`, which runs one and prints its JSON.

Tables go to ``benchmarks/results/NAME.md`` and ``NAME.csv`` through :func:`write_table` (one
table) or :func:`write_tables` (several under one title); ``python -m benchmarks`` assembles
docs/benchmarks.md from them. This module imports nothing of sgpgrid's, and no other
benchmark module: every benchmark module may import it.
"""

from __future__ import annotations

import csv
import datetime
import json
import math
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"


# -- the machine line ---------------------------------------------------------------------------
def machine() -> str:
    """One line describing this machine, the Numba threads and the library versions."""
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    memory = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        memory = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    import numba
    import numpy
    import zarr

    return (
        f"{cpu}, {os.cpu_count()} cores{memory}, {numba.config.NUMBA_NUM_THREADS} Numba "
        f"threads; Python {platform.python_version()}, numpy {numpy.__version__}, "
        f"numba {numba.__version__}, zarr {zarr.__version__}"
    )


def measured_line() -> str:
    """``Measured <date> on <machine>.``: the line under every table's title."""
    return f"Measured {datetime.date.today().isoformat()} on {machine()}."


def load_note() -> str:
    """The load average now, in words."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f}, {five:.2f}, {fifteen:.2f} (1, 5, 15 min)"


def library_state() -> str:
    """The git commit of the working tree and any uncommitted change under sgpgrid/."""

    def git(*args) -> str:
        run = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return run.stdout.rstrip("\n") if run.returncode == 0 else "?"

    changed = git("status", "--porcelain", "--", "sgpgrid").splitlines()
    files = ", ".join(line[3:] for line in changed)
    return f"{git('rev-parse', '--short', 'HEAD')}" + (
        f" with uncommitted changes to {files}" if changed else ", sgpgrid/ clean"
    )


def library_note(start: str, end: str) -> str:
    """The library's version at the start and end of a run, and whether sgpgrid/ changed."""
    if start == end:
        return f"- Library: git {start}, the same at the start and the end of the run."
    a, b = start.split(",")[0].split()[0], end.split(",")[0].split()[0]
    same = "uncommitted" not in start + end and (
        subprocess.run(["git", "diff", "--quiet", a, b, "--", "sgpgrid"], cwd=ROOT).returncode == 0
    )
    change = "sgpgrid/ identical in both" if same else "the library changed during the run"
    return f"- Library: git {start} at the start, {end} at the end ({change})."


# -- tables -------------------------------------------------------------------------------------
def fmt_seconds(seconds) -> str:
    """Seconds for a table cell: ``-``, ``4.2 s``, ``3.1 min`` or ``1.5 h``."""
    if seconds is None:
        return "-"
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} h"
    if seconds >= 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds:.3g} s"


def fmt_short_seconds(seconds) -> str:
    """Short times for a table cell: ``-`` (None, not finite), ``50 us``, ``3.1 ms``, ``1.2 s``."""
    if seconds is None or not math.isfinite(seconds):
        return "-"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} us"
    if seconds < 1:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


def markdown_table(header: list, rows: list[list]) -> list[str]:
    """The lines of one markdown table."""
    lines = ["| " + " | ".join(str(c) for c in header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]


def write_result(name: str, text: str) -> str:
    """Write results/NAME.md and print it; return the text."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{name}.md").write_text(text)
    print(text)
    return text


def write_table(name: str, title: str, header: list, rows: list[list], notes: str = "") -> str:
    """Write results/NAME.md (title, machine line, table, notes) and NAME.csv; print it."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    with open(RESULTS / f"{name}.csv", "w", newline="") as f:
        csv.writer(f).writerows([header, *rows])
    lines = [f"## {title}", "", measured_line(), "", *markdown_table(header, rows)]
    if notes:
        lines += ["", notes]
    return write_result(name, "\n".join(lines) + "\n")


def write_tables(name: str, title: str, blocks, notes: str = "") -> str:
    """:func:`write_table` with several tables: ``blocks`` of (subtitle, header, rows).

    The CSV holds each block's header and rows, the block's subtitle in a first column.
    """
    RESULTS.mkdir(parents=True, exist_ok=True)
    lines = [f"## {title}", "", measured_line()]
    with open(RESULTS / f"{name}.csv", "w", newline="") as f:
        writer = csv.writer(f)
        for subtitle, header, rows in blocks:
            writer.writerows([["table", *header], *([subtitle, *r] for r in rows)])
            lines += ["", f"**{subtitle}**", ""] if subtitle else [""]
            lines += markdown_table(header, rows)
    if notes:
        lines += ["", notes]
    return write_result(name, "\n".join(lines) + "\n")


def store_bytes(path) -> int:
    """Bytes of every file under ``path`` (a local store)."""
    return sum(p.stat().st_size for p in Path(path).rglob("*") if p.is_file())


# -- the child runner ---------------------------------------------------------------------------
def run_task(
    task: str, args: dict, *, module: str = "benchmarks.tasks", timeout=None, env=None
) -> dict:
    """``python -m MODULE --task TASK ARGS`` in a fresh child; see :func:`run_command`."""
    command = [sys.executable, "-m", module, "--task", task, json.dumps(args)]
    return run_command(command, timeout=timeout, env=env)


def run_command(command: list[str], *, timeout: float | None = None, env=None) -> dict:
    """Run ``command`` in a child whose stdout's last line is JSON; return that result.

    Adds ``peak_rss_mb`` (the child's own peak, from wait4) and ``wall_seconds``; on timeout,
    returns ``{"timeout": seconds}``. The child's stdout goes to a file, not a pipe: output
    larger than the pipe's buffer would block the child while this process waits for it.
    The child runs in the repository's root with ``env`` added to this process's environment.
    """
    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as stdout:
        child = subprocess.Popen(
            command, stdout=stdout, text=True, env={**os.environ, **(env or {})}, cwd=ROOT
        )
        deadline = None if timeout is None else start + timeout
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if deadline is not None and time.perf_counter() > deadline:
                child.send_signal(signal.SIGKILL)
                os.wait4(child.pid, 0)
                return {"timeout": timeout}
            time.sleep(0.05)
        stdout.seek(0)
        output = stdout.read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"benchmark command {command[2:]} failed:\n{output}")
    result = json.loads(output.strip().splitlines()[-1])
    result["peak_rss_mb"] = round(usage.ru_maxrss / 1024, 1)
    result["wall_seconds"] = round(time.perf_counter() - start, 3)
    return result


# -- the task entry point -----------------------------------------------------------------------
def tasks_of(namespace: dict) -> dict[str, Callable[..., dict]]:
    """The ``task_NAME`` functions defined in a module (``globals()``), by NAME."""
    module = namespace["__name__"]
    return {
        name[5:]: fn
        for name, fn in namespace.items()
        if name.startswith("task_") and callable(fn) and getattr(fn, "__module__", "") == module
    }


def task_main(tasks: dict, argv: list[str]) -> int:
    """The child side of :func:`run_task`: ``[--task] NAME JSON`` runs ``tasks[NAME](**JSON)``
    and prints its result as one JSON line."""
    if argv[:1] == ["--task"]:
        argv = argv[1:]
    if len(argv) != 2 or argv[0] not in tasks:
        names = ", ".join(sorted(tasks))
        print(f"usage: [--task] NAME JSON_ARGS, NAME one of {names}", file=sys.stderr)
        return 2
    name, args = argv[0], json.loads(argv[1])
    print(json.dumps(tasks[name](**args), default=float))
    return 0

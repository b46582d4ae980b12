"""Run one measurement in a fresh process; collect its JSON result and its peak RSS."""

from __future__ import annotations

import json
import os
import platform
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def run_task(task: str, args: dict, *, timeout: float | None = None, env=None) -> dict:
    """``python -m benchmarks.tasks TASK ARGS`` in a child; see :func:`run_command`."""
    command = [sys.executable, "-m", "benchmarks.tasks", task, json.dumps(args)]
    return run_command(command, timeout=timeout, env=env)


def run_command(command: list[str], *, timeout: float | None = None, env=None) -> dict:
    """Run ``command`` in a child whose stdout's last line is JSON; return that result.

    Adds ``peak_rss_mb`` (the child's own peak, from wait4) and ``wall_seconds``; on timeout,
    returns ``{"timeout": seconds}``. The child's stdout goes to a file, not a pipe: output
    larger than the pipe's buffer would block the child while this process waits for it.
    """
    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as stdout:
        child = subprocess.Popen(
            command,
            stdout=stdout,
            text=True,
            env={**os.environ, **(env or {})},
            cwd=Path(__file__).resolve().parent.parent,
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


def machine() -> str:
    """One line describing this machine and the library versions."""
    cpu = "unknown CPU"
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
        f"{cpu}, {os.cpu_count()} cores{memory}; Python {platform.python_version()}, "
        f"numpy {numpy.__version__}, numba {numba.__version__}, zarr {zarr.__version__}"
    )

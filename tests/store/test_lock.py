"""The store's writer lock: one writer per store, across processes and threads.

A holder process signals "held" through a pipe once it has the lock and keeps it until the
test tells it to let go (a line on its stdin) or kills it, so no test depends on how long
anything takes.
"""

import os
import select
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest

from sgpgrid.errors import StoreLockedError
from sgpgrid.store import lock, writer_lock

SIGNAL_TIMEOUT = 120.0  # seconds; only a hung child comes near it

_HOLD = """
import sys
from sgpgrid.store import writer_lock
with writer_lock(sys.argv[1]):
    print("held", flush=True)
    sys.stdin.readline()  # until the test says "release" (or closes the pipe)
"""


def _holder(store: Path) -> subprocess.Popen:
    """A child process holding ``store``'s lock until :func:`_release` or a kill."""
    child = subprocess.Popen(
        [sys.executable, "-c", _HOLD, str(store)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    ready, _, _ = select.select([child.stdout], [], [], SIGNAL_TIMEOUT)
    if not ready:
        child.kill()
        pytest.fail(f"the holder did not report the lock within {SIGNAL_TIMEOUT} s")
    assert child.stdout.readline().strip() == "held"
    return child


def _release(child: subprocess.Popen) -> None:
    child.stdin.write("release\n")
    child.stdin.flush()


def _try_lock(store) -> str:
    try:
        with writer_lock(store):
            return "free"
    except StoreLockedError:
        return "locked"


def test_a_second_writer_is_told_who_holds_the_store(tmp_path):
    store = tmp_path / "w.zarr"
    child = _holder(store)
    try:
        with pytest.raises(StoreLockedError) as error, writer_lock(store):
            pass
        message = str(error.value)
        assert f"process {child.pid}" in message and "on host" in message and "since" in message
    finally:
        child.kill()
        child.wait()


def test_waiting_writer_gets_the_lock_when_the_holder_finishes(tmp_path, monkeypatch):
    store = tmp_path / "w.zarr"
    child = _holder(store)
    polls = []

    def sleep(seconds):  # the waiting writer's first poll tells the holder to let go
        if not polls:
            _release(child)
        polls.append(seconds)
        time.sleep(seconds)

    monkeypatch.setattr(lock, "time", types.SimpleNamespace(monotonic=time.monotonic, sleep=sleep))
    try:
        assert _try_lock(store) == "locked"  # the holder keeps it until told
        assert polls == []  # refused at once: no wait asked for
        with writer_lock(store, wait=SIGNAL_TIMEOUT):
            assert len(polls) >= 1  # it waited for the holder ...
            assert child.wait(timeout=SIGNAL_TIMEOUT) == 0  # ... which let go and ended
    finally:
        child.kill()
        child.wait()


def test_a_killed_writers_lock_is_taken_over(tmp_path):
    store = tmp_path / "w.zarr"
    child = _holder(store)
    os.kill(child.pid, signal.SIGKILL)
    child.wait()
    with writer_lock(store):  # at once: the kernel dropped the dead process's lock
        pass


def test_another_thread_is_refused_but_the_same_thread_reenters(tmp_path):
    store = tmp_path / "w.zarr"
    seen = []
    with writer_lock(store), writer_lock(store):  # re-entrant in one thread
        thread = threading.Thread(target=lambda: seen.append(_try_lock(store)))
        thread.start()
        thread.join()
    assert seen == ["locked"]
    assert _try_lock(store) == "free"

"""What a sweep has finished, kept on disk as it goes: the manifest and the design log.

``sweep.json`` (the manifest) holds the sweep's definition and its hash, written before any
design runs; a second sweep into the same output must have the same definition.
``designs.jsonl`` gets one line per finished design, appended and flushed the moment its
result arrives, so a killed sweep loses only designs still running. Each line carries a
CRC-32 of its text: a line cut short by a kill, or damaged since, fails it and is dropped
(that design runs again), never read as a result.
"""

from __future__ import annotations

import json
import os
import time
import zlib
from pathlib import Path

from sgpgrid._files import replace_file
from sgpgrid._version import __version__
from sgpgrid.errors import ConfigMismatchError, StoreDamagedError

MANIFEST = "sweep.json"
LOG = "designs.jsonl"
FORMAT = 1
_SYNC_SECONDS = 2.0  # the log is flushed per line, and synced to disk this often


def check_manifest(output: Path, definition: dict, digest: str, *, overwrite: bool) -> bool:
    """Write the manifest of a new sweep, or check an existing one's; whether results of an
    earlier run of this sweep may be reused (False when starting afresh)."""
    path = output / MANIFEST
    if path.exists() and not overwrite:
        try:
            held = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise StoreDamagedError(
                f"{path}: unreadable ({exc}); rerun with --overwrite to start the sweep afresh"
            ) from None
        if not isinstance(held, dict) or held.get("definition_hash") != digest:
            raise ConfigMismatchError(
                f"{output} holds another sweep's results (its {MANIFEST} has another definition); "
                f"give another output, or --overwrite to discard them"
            )
        if held.get("format") != FORMAT:
            raise ConfigMismatchError(
                f"{output}: written by sgpgrid {held.get('sgpgrid')} in sweep format "
                f"{held.get('format')}; this is format {FORMAT}: rerun with --overwrite"
            )
        return True
    output.mkdir(parents=True, exist_ok=True)
    (output / LOG).unlink(missing_ok=True)  # --overwrite: the old results go first
    manifest = {"sgpgrid": __version__, "format": FORMAT, "definition_hash": digest}
    replace_file(path, json.dumps({**manifest, "definition": definition}, indent=1) + "\n")
    return False


def read_log(output: Path) -> dict[int, dict]:
    """The finished designs' records by design index: every intact line (the last one
    wins for an index that appears twice)."""
    path = output / LOG
    records: dict[int, dict] = {}
    if not path.exists():
        return records
    with open(path, "rb") as stream:
        for line in stream:
            record = _parse(line)
            if record is not None:
                records[record["index"]] = record
    return records


def _parse(line: bytes) -> dict | None:
    crc, _, text = line.rstrip(b"\n").partition(b" ")
    try:
        if int(crc, 16) != zlib.crc32(text) or not line.endswith(b"\n"):
            return None
        record = json.loads(text)
    except ValueError:
        return None
    return record if isinstance(record, dict) and isinstance(record.get("index"), int) else None


class DesignLog:
    """The append-only log of finished designs (one writer: the sweep's coordinator)."""

    def __init__(self, output: Path):
        self.path = output / LOG
        _drop_torn_tail(self.path)
        self._file = open(self.path, "ab")  # noqa: SIM115 - kept open for the whole sweep
        self._synced = time.monotonic()

    def append(self, record: dict) -> None:
        text = json.dumps(record, separators=(",", ":"), allow_nan=True).encode()
        self._file.write(b"%08x %s\n" % (zlib.crc32(text), text))
        self._file.flush()  # in the OS now: a killed process loses nothing written
        if time.monotonic() - self._synced > _SYNC_SECONDS:
            self.sync()

    def sync(self) -> None:
        os.fsync(self._file.fileno())
        self._synced = time.monotonic()

    def close(self) -> None:
        if not self._file.closed:
            self.sync()
            self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _drop_torn_tail(path: Path) -> None:
    """Cut a last line that a kill left without its newline, so the next line starts on a
    line of its own (the torn one is dropped by :func:`read_log` anyway)."""
    if not path.exists():
        return
    with open(path, "r+b") as stream:
        size = stream.seek(0, os.SEEK_END)
        if size == 0:
            return
        stream.seek(max(0, size - (1 << 16)))
        tail = stream.read()
        if tail.endswith(b"\n"):
            return
        cut = tail.rfind(b"\n")
        stream.truncate(size - len(tail) + cut + 1 if cut >= 0 else max(0, size - len(tail)))

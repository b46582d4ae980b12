"""Helpers of the app tests (imported as ``app_helpers``): config files on disk, and the
command line run in-process."""

import contextlib
import io

import pytest
import yaml

from sgpgrid.app.cli import main
from sgpgrid.errors import ConfigError

GRID = """\
grid:
  x: [-3, 3]
  y: [-3, 3]
  z: [0, 2]
  alpha: [-30, 30]
  beta: [-30, 30]
  gamma: [-30, 30]
  n: 5
"""


def write(tmp_path, text, name="c.yaml"):
    """Write a config (YAML text, or a mapping dumped as YAML) into ``tmp_path``."""
    path = tmp_path / name
    path.write_text(text if isinstance(text, str) else yaml.safe_dump(text))
    return path


def refused(tmp_path, text, match):
    """The ConfigError of a YAML text, checked to be one line naming the file."""
    from sgpgrid.app.config import load_config

    path = write(tmp_path, text)
    with pytest.raises(ConfigError, match=match) as info:
        load_config(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def exits_2_writing_nothing(tmp_path, capsys, text, match, out=None):
    """`sgpgrid evaluate` and `run` of the config exit 2 with one line and write nothing."""
    out = out or tmp_path / "out"
    path = write(tmp_path, text)
    for command in ("evaluate", "run"):
        assert main([command, str(path), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("sgpgrid: error: ") and err.count("\n") == 1, err
        assert match in err
    assert not out.exists()


def run_cli(*argv) -> tuple[int, str]:
    """``sgpgrid *argv`` in this process: its exit status and what it printed."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main([str(a) for a in argv])
    return status, out.getvalue()

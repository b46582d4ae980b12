"""The CLI is a thin shell: evaluate, refuse a foreign store, info, exit codes."""

import json

import numpy as np
import yaml
from helpers import table2_config

from sgpgrid import evaluate_box, load_config, open_workspace
from sgpgrid.app.cli import main


def small_config(tmp_path, n=7, name="small"):
    data = table2_config(n, name=name, output=str(tmp_path / "out"))
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_evaluate_writes_the_state(tmp_path, capsys):
    path = small_config(tmp_path)
    assert main(["evaluate", str(path), "--quiet"]) == 0
    assert "evaluated" in capsys.readouterr().out
    config = load_config(path)
    ws = open_workspace(config.store_path)
    np.testing.assert_array_equal(ws.state[...], evaluate_box(config.mechanism, config.grid)[0])
    assert dict(ws.group.attrs)["sgpgrid"]["config"]["name"] == "small"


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
    stages = out[out.index("{") : out.rindex("}") + 1]
    assert "Workspace(" in out and json.loads(stages)["evaluate"]["complete"]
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

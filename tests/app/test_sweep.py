"""Design sweeps: definitions, values, the dataset against separate runs, resuming, writers."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from app_helpers import run_cli
from helpers import table2_config
from hypothesis import given, settings
from hypothesis import strategies as st

import sgpgrid
from sgpgrid.app.sweep import records
from sgpgrid.app.sweep.run import run_sweep
from sgpgrid.app.sweep.spec import load_sweep, sweep_from_dict
from sgpgrid.app.sweep.values import latin_hypercube, random_sample
from sgpgrid.errors import ConfigError, ConfigMismatchError

LIMITS = [0.917823, 2.134458]


def _base(n=5, **mechanism):
    data = table2_config(n)
    data["mechanism"] = {"preset": "paper33", "leg_limits": list(LIMITS), **mechanism}
    return data


def _sweep(tmp_path, parameters, n=5, **top):
    base = tmp_path / "base.yaml"
    base.write_text(yaml.safe_dump(_base(n)))
    path = tmp_path / "sweep.yaml"
    data = {"name": "s", "base": "base.yaml", "parameters": parameters,
            "output": str(tmp_path / "out"), **top}  # fmt: skip
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _measures(dataset) -> dict:
    return {k: v for k, v in dataset.measures.items() if k != "seconds"}


def _same(a, b) -> None:
    assert (a.status == b.status).all() and (a.reason == b.reason).all()
    for name, values in _measures(a).items():
        np.testing.assert_array_equal(values, b.measures[name], err_msg=name)


# -- definitions ---------------------------------------------------------------------------------
BAD = [
    ({"parameters": {"mechanism.nope": [1, 2]}}, r"parameters.mechanism.nope: 'nope' is not a key"),
    ({"parameters": {"grid.x[5]": [1, 2]}}, r"grid.x\[5\]: grid.x has no item \[5\]"),
    ({"parameters": {"mechanism.preset": [1, 2]}}, "not a number"),
    ({"parameters": {"grid.n": [5, 6.5]}}, "whole number"),
    ({"parameters": {"grid.n": []}}, "empty list"),
    ({"parameters": {"grid.n": {"from": 3, "to": 5}}}, "give a list of values"),
    ({"parameters": {"grid.n": {"from": 3, "to": 5, "count": 0}}}, "count: must be a positive"),
    ({"parameters": {"grid.n": [5, 6], "grid.z[1]": [1, 2, 3]}, "combine": "zip"}, "equally many"),
    ({"parameters": {"grid.n": [5], "grid.z[1]": {"bounds": [1, 2]}}}, "or none"),
    ({"parameters": {"grid.z[1]": {"bounds": [1, 2]}}}, "sample: give"),
    ({"parameters": {"grid.z[1]": {"bounds": [2, 1]}}, "sample": {"count": 3}}, "lower < upper"),
    (
        {
            "parameters": {"grid.z[1]": {"bounds": [1, 2]}},
            "sample": {"method": "sobol", "count": 3},
        },
        "sample.method",
    ),
    ({"parameters": {"grid.n": [5]}, "combine": "product"}, "combine: must be one of"),
    ({"parameters": {"grid.n": [5]}, "sample": {"count": 3}}, "only for parameters given as"),
    (
        {
            "parameters": {f"grid.{a}[1]": list(range(1, 12)) for a in "xyz"}
            | {"grid.n": list(range(5, 1005))}
        },
        "designs; at most",
    ),
    ({"parameters": {}}, "at least one parameter"),
    ({"parameters": {"grid.n": [5]}, "margin_samples": -1}, "margin_samples"),
    ({"parameters": {"grid.n": [5]}, "fixed_orientation": [0, 100, 0]}, "beta must lie"),
    ({"parameters": {"grid.n": [5]}, "extra": 1}, "extra: unknown key"),
    ({"parameters": {"grid.n": [5]}, "name": "../x"}, "name: must be a plain"),
]


@pytest.mark.parametrize(("change", "match"), BAD)
def test_bad_definitions_name_the_key(tmp_path, change, match):
    path = _sweep(tmp_path, {"grid.n": [5]})
    data = yaml.safe_load(path.read_text()) | change
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError, match=match) as info:
        load_sweep(path)
    assert "\n" not in str(info.value) and str(info.value).startswith(str(path))
    status, out = run_cli("sweep", path, "--quiet")
    assert status == 2 and not (tmp_path / "out").exists()


def test_base_config_errors_and_three_axis_grids(tmp_path):
    path = _sweep(tmp_path, {"grid.n": [5]})
    base = _base() | {"grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "n": 5}}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    with pytest.raises(ConfigError, match="base: a sweep needs a 6-D grid"):
        load_sweep(path)
    (tmp_path / "base.yaml").write_text("mechanism: [1\n")
    with pytest.raises(ConfigError, match="base.yaml: not valid YAML"):
        load_sweep(path)


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 60), st.integers(1, 4), st.integers(0, 2**32))
def test_latin_hypercube_strata(count, k, seed):
    """Every parameter's values fall one per stratum; the draw is the seed's."""
    bounds = np.array([[-1.0, 3.0]] * k) + np.arange(k)[:, None]
    points = latin_hypercube(bounds, count, seed)
    assert points.shape == (count, k)
    for j in range(k):
        unit = (points[:, j] - bounds[j, 0]) / (bounds[j, 1] - bounds[j, 0])
        assert sorted(np.floor(unit * count).astype(int).tolist()) == list(range(count))
    np.testing.assert_array_equal(points, latin_hypercube(bounds, count, seed))
    uniform = random_sample(bounds, count, seed)
    assert ((uniform >= bounds[:, 0]) & (uniform <= bounds[:, 1])).all()


def test_grid_zip_and_sample_layouts(tmp_path):
    grid = load_sweep(_sweep(tmp_path, {"grid.z[1]": {"from": 1.5, "to": 2.5, "count": 3},
                                        "grid.n": [4, 5]}))  # fmt: skip
    assert grid.dims == ("z_1", "n") and grid.shape == (3, 2)
    values = grid.values()
    assert values["z_1"][:, 0].tolist() == [1.5, 2.0, 2.5] and values["n"][0].tolist() == [4, 5]
    design = grid.design_mapping({"z_1": 2.0, "n": 5.0})
    assert design["grid"]["z"] == [0, 2.0] and design["grid"]["n"] == 5
    assert isinstance(design["grid"]["n"], int)
    zipped = load_sweep(_sweep(tmp_path, {"grid.z[1]": [1.5, 2], "grid.n": [4, 5]}, combine="zip"))
    assert zipped.dims == ("design",) and zipped.shape == (2,)
    bounds = {"grid.z[1]": {"bounds": [1, 2]}, "grid.n": {"bounds": [4, 6]}}
    sample = {"method": "random", "count": 7, "seed": 3}
    sampled = load_sweep(_sweep(tmp_path, bounds, sample=sample))
    values = sampled.values()
    assert sampled.shape == (7,) and set(values["n"].tolist()) <= {4.0, 5.0, 6.0}
    both = load_sweep(_sweep(tmp_path, {"grid.z[1]": [2], "grid.y[1]": [3]}))
    assert both.dims == ("z_1", "y_1")
    path = _sweep(tmp_path, {"plan.time_limit": [1], "assembly.time_limit": [2], "grid.y[1]": [3]})
    base = _base() | {"plan": {"time_limit": 0.5}, "assembly": {"time_limit": 0.5},
                      "stages": ["evaluate", "label"]}  # fmt: skip
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    assert load_sweep(path).dims == ("plan_time_limit", "assembly_time_limit", "y_1")


# -- the dataset -----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A 3 x 2 sweep at n = 6 with one degenerate design; the path and the run."""
    tmp_path = tmp_path_factory.mktemp("sweep")
    path = _sweep(
        tmp_path, {"mechanism.leg_limits[1]": [0.5, 2.0, 2.3], "grid.z[1]": [1.6, 2.0]}, n=6
    )
    return path, run_sweep(load_sweep(path), progress=False, figures=False)


def test_volumes_equal_separate_runs(swept, tmp_path):
    """Each design's figures equal `sgpgrid run` of that design's config (volume.json)."""
    path, run = swept
    spec = load_sweep(path)
    ds = run.dataset
    for index in [(1, 0), (2, 1)]:
        mapping = spec.design_mapping({p: ds.values[p][index] for p in ds.parameters})
        mapping |= {"name": "one", "output": str(tmp_path / f"run{index[0]}"),
                    "stages": ["evaluate", "label", "volume"]}  # fmt: skip
        config = tmp_path / f"one{index[0]}.yaml"
        config.write_text(yaml.safe_dump(mapping))
        status, _ = run_cli("run", config, "--quiet")
        assert status == 0
        report = json.loads((tmp_path / f"run{index[0]}" / "volume.json").read_text())
        for aspect in ("positive", "negative"):
            assert ds.measures[f"volume_{aspect}"][index] == report[aspect]["volume"]
            assert (
                ds.measures[f"volume_largest_{aspect}"][index] == report[aspect]["volume_largest"]
            )
            assert ds.measures[f"components_{aspect}"][index] == report[aspect]["components"]
        assert ds.status[index] == "ok"


def test_degenerate_designs_keep_their_reason(swept):
    ds = swept[1].dataset
    assert ds.status[0].tolist() == ["degenerate", "degenerate"]
    assert "leg_limits" in ds.reason[0, 0] and "leg_min < leg_max" in ds.reason[0, 0]
    assert np.isnan(ds.measures["volume_positive"][0]).all()
    assert (ds.status[1:] == "ok").all() and (ds.reason[1:] == "").all()


def test_writers_and_xarray(swept):
    path, run = swept
    xr = pytest.importorskip("xarray")
    out = path.parent / "out"
    stored = xr.open_zarr(out / "sweep.zarr")
    ds = run.dataset
    assert stored.sizes == dict(zip(ds.dims, ds.shape, strict=True))
    np.testing.assert_array_equal(stored["volume_positive"].values, ds.measures["volume_positive"])
    assert stored["status"].values.tolist() == ds.status.tolist()
    assert stored["z_1"].values.tolist() == [1.6, 2.0]
    rows = (out / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + ds.status.size
    header = rows[0].split(",")
    last = dict(zip(header, rows[-1].split(","), strict=True))
    assert float(last["volume_positive"]) == ds.measures["volume_positive"][-1, -1]
    assert "degenerate" in (out / "sweep.md").read_text()


def test_threads_store_designs_and_memory_agree(swept, tmp_path):
    """Two threads, and every design on its own store, give the same dataset."""
    path, run = swept
    spec = load_sweep(path)
    threaded = run_sweep(spec.__class__(**{**spec.__dict__, "output": None}), workers=2,
                         progress=False)  # fmt: skip
    _same(threaded.dataset, run.dataset)
    on_stores = spec.__class__(**{**spec.__dict__, "output": tmp_path / "o", "in_memory_cells": 1})
    stored = run_sweep(on_stores, progress=False, figures=False)
    _same(stored.dataset, run.dataset)
    assert len(list((tmp_path / "o" / "stores").glob("design-*.zarr"))) == 4  # the ok designs


def test_resume_skips_finished_designs_and_drops_a_torn_line(swept):
    path, run = swept
    log = path.parent / "out" / records.LOG
    lines = log.read_bytes().splitlines(keepends=True)
    log.write_bytes(b"".join(lines[:2]) + lines[2][:-20])  # a kill in the middle of a line
    again = run_sweep(load_sweep(path), progress=False, figures=False)
    assert (again.reused, again.computed) == (2, 4)
    _same(again.dataset, run.dataset)
    assert len(records.read_log(path.parent / "out")) == 6


def test_another_definition_is_refused(swept):
    path, _ = swept
    data = yaml.safe_load(path.read_text())
    data["parameters"]["grid.z[1]"] = [1.6, 1.8]
    other = path.with_name("other.yaml")
    other.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigMismatchError, match="another sweep"):
        run_sweep(load_sweep(other), progress=False)
    status, _ = run_cli("sweep", other, "--quiet", "--no-figures")
    assert status == 2


@pytest.mark.slow
def test_a_killed_sweep_resumes(tmp_path):
    """SIGKILL while designs run: the rerun reuses every logged design and ends with the
    dataset of an uninterrupted sweep."""
    values = [1.9 + 0.02 * k for k in range(24)]
    path = _sweep(tmp_path, {"mechanism.leg_limits[1]": values}, n=6, margin_samples=20_000)
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    process = subprocess.Popen([sys.executable, "-m", "sgpgrid", "sweep", str(path), "--quiet",
                                "--no-figures"], env=env, cwd=tmp_path)  # fmt: skip
    log = tmp_path / "out" / records.LOG
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if log.exists() and log.read_bytes().count(b"\n") >= 3:
            break
        time.sleep(0.005)
    process.send_signal(signal.SIGKILL)
    process.wait()
    logged = len(records.read_log(tmp_path / "out"))
    assert 3 <= logged < len(values)  # killed mid-sweep
    assert not (tmp_path / "out" / "sweep.zarr").exists()  # no dataset that looks whole
    resumed = run_sweep(load_sweep(path), progress=False, figures=False)
    assert (resumed.reused, resumed.computed) == (logged, len(values) - logged)
    fresh = sgpgrid.sweep(tmp_path / "base.yaml", {"mechanism.leg_limits[1]": values},
                          margin_samples=20_000, progress=False)  # fmt: skip
    _same(resumed.dataset, fresh)


def test_python_api(tmp_path):
    base = _base(5)
    ds = sgpgrid.sweep(base, {"grid.z[1]": {"bounds": [1.5, 2.5]}}, combine="lhs", samples=4,
                       seed=1, progress=False)  # fmt: skip
    assert ds.dims == ("design",) and ds.shape == (4,) and ds.ok.all()
    with pytest.raises(ConfigError, match="samples"):
        sgpgrid.sweep(base, {"grid.n": [5]}, samples=3)
    with pytest.raises(ConfigError, match="parameters"):
        sgpgrid.sweep(base, [("grid.n", [5])])
    spec = sweep_from_dict({"base": base, "parameters": {"grid.n": [5]}})
    assert spec.output is None and spec.name == "sweep"


def test_a_failed_design_runs_again(tmp_path):
    """Only ok and degenerate records are final: a design that failed (a store another
    process held, a full disk) is analysed again by the next run."""
    path = _sweep(tmp_path, {"grid.z[1]": [1.6, 2.0]})
    first = run_sweep(load_sweep(path), progress=False, figures=False)
    logged = records.read_log(tmp_path / "out")
    with records.DesignLog(tmp_path / "out") as log:
        log.append({**logged[1], "status": "failed", "reason": "disk full", "measures": {}})
    assert records.read_log(tmp_path / "out")[1]["status"] == "failed"
    again = run_sweep(load_sweep(path), progress=False, figures=False)
    assert (again.reused, again.computed) == (1, 1)
    _same(again.dataset, first.dataset)


def test_a_second_sweep_into_the_same_output_is_refused(tmp_path):
    """One process (or thread) writes a sweep's output at a time: the second gets the
    lock's one-line refusal and changes nothing."""
    import threading

    from sgpgrid.errors import StoreLockedError
    from sgpgrid.store import writer_lock

    path = _sweep(tmp_path, {"grid.z[1]": [1.6, 2.0]})
    spec = load_sweep(path)
    held, release = threading.Event(), threading.Event()

    def hold():
        with writer_lock(spec.output):
            held.set()
            release.wait(30)

    holder = threading.Thread(target=hold)
    holder.start()
    held.wait(30)
    try:
        with pytest.raises(StoreLockedError):
            run_sweep(spec, progress=False)
        assert not (tmp_path / "out" / records.MANIFEST).exists()
    finally:
        release.set()
        holder.join()
    status, out = run_cli("sweep", path, "--quiet", "--no-figures")
    assert status == 0 and "2 designs (2 analysed now" in out

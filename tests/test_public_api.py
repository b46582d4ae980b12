"""The top-level API (docs/design.md, issue 16): at most 30 names, lazily loaded, each with a
numpydoc Examples section whose doctests pass, and bad arguments answered by the errors of
:mod:`sgpgrid.errors` only."""

import dataclasses
import doctest
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import sgpgrid
from sgpgrid import errors

# CONVENTIONS.md: the agreed top level, exactly
PUBLIC = {
    "__version__", "Mechanism", "Grid", "Workspace", "open_workspace", "evaluate", "label",
    "clearance", "build_workspace", "verify", "plan", "Planner", "Plan", "Validity",
    "assembly_modes", "plan_assembly_change", "volume_fixed_orientation",
    "volume_bounded_orientation", "adaptive_volume", "position_masks", "grid_summary",
    "load_config", "run_config", "Config", "sweep", "SweepDataset", "SgpgridError", "errors",
    "paper",
}  # fmt: skip
HEAVY = ("numba", "scipy", "zarr", "matplotlib", "dask", "numcodecs", "yaml", "tqdm")
EXAMPLES = re.compile(r"^\s*Examples\n\s*-{8,}\s*$", re.MULTILINE)


def _loaded_after(code: str) -> list[str]:
    """The heavy modules a fresh interpreter has loaded after running ``code``."""
    probe = (
        f"{code}\nimport json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


# -- (a) the names ---------------------------------------------------------------------------
def test_the_top_level_holds_the_agreed_names_at_most_30():
    assert len(sgpgrid.__all__) <= 30
    assert set(sgpgrid.__all__) == PUBLIC
    assert set(dir(sgpgrid)) == PUBLIC


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_every_name_resolves_to_what_its_module_defines(name):
    value = getattr(sgpgrid, name)
    if name in ("errors", "paper"):
        assert value.__name__ == f"sgpgrid.{name}"
    elif name != "__version__":
        assert value.__module__.startswith("sgpgrid.") and value.__name__ == name


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="has no attribute 'aspect'"):
        sgpgrid.aspect  # noqa: B018  (gone: Mechanism.state and Mechanism.aspect replace it)


def test_importing_sgpgrid_loads_no_heavy_module():
    assert _loaded_after("import sgpgrid") == []
    # the probe can see them: using a name that needs them loads them
    assert {"numba", "zarr"} <= set(_loaded_after("import sgpgrid; sgpgrid.Workspace"))


def test_the_errors_the_paper_and_a_mechanism_load_no_heavy_module():
    code = "import sgpgrid; sgpgrid.errors.StoreError, sgpgrid.SgpgridError, sgpgrid.paper.P1"
    assert _loaded_after(code) == []
    assert _loaded_after("import sgpgrid; sgpgrid.Mechanism.paper()") == []


# -- (b) Examples, doctested -----------------------------------------------------------------
def _docstring(name):
    value = getattr(sgpgrid, name)
    return sgpgrid.__doc__ if name == "__version__" else value.__doc__


def _doctests(name):
    """The doctests of a top-level name and of its public methods (the package's own for
    ``__version__``, a plain string)."""
    value = sgpgrid if name == "__version__" else getattr(sgpgrid, name)
    recurse = isinstance(value, type) or name in ("errors", "paper")
    finder = doctest.DocTestFinder(recurse=recurse, exclude_empty=True)
    tests = finder.find(value, f"sgpgrid.{name}", globs={})
    if name == "__version__":
        tests = [t for t in tests if t.name == "sgpgrid.__version__"]
    return [t for t in tests if not any(p.startswith("_") for p in t.name.split(".")[2:])]


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_every_name_has_an_examples_section_whose_doctests_pass(name, tmp_path, monkeypatch):
    doc = _docstring(name) or ""
    assert EXAMPLES.search(doc), f"sgpgrid.{name}: no numpydoc Examples section"
    tests = _doctests(name)
    assert sum(len(t.examples) for t in tests) >= 2, f"sgpgrid.{name}: no doctest to run"
    monkeypatch.chdir(tmp_path)  # whatever an example writes lands here
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in tests:
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"sgpgrid.{name}: {result.failed} doctest(s) failed (see above)"


def test_a_missing_or_failing_example_is_seen(tmp_path):
    def without():
        """No examples."""

    def failing():
        """Examples
        --------
        >>> 1 + 1
        3
        """

    assert not EXAMPLES.search(without.__doc__) and EXAMPLES.search(failing.__doc__)
    runner = doctest.DocTestRunner()
    for test in doctest.DocTestFinder().find(failing, "failing", globs={}):
        runner.run(test, out=lambda _: None)
    assert runner.summarize(verbose=False).failed == 1


# -- (c) bad arguments raise the errors of sgpgrid.errors, and only those --------------------
NAN, INF = float("nan"), float("inf")
FOREIGN = ("zarr", "numba", "numcodecs", "yaml", "dask", "distributed", "matplotlib", "scipy")


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    """A labelled 6-D workspace with clearance (the planning grid at n = 5), an evaluated
    one, a directory that is not a workspace, a plain file and a path that does not exist."""
    from sgpgrid import Grid, Mechanism, build_workspace, evaluate, paper
    from sgpgrid.app import config as sg_config

    root = tmp_path_factory.mktemp("api")
    mech = Mechanism.paper()
    grid = Grid(*zip(*paper.PATH_BOUNDS, strict=True), 5)
    stages = ("evaluate", "label", "clearance")
    full = build_workspace(mech, grid, root / "full.zarr", stages=stages, progress=False)
    evaluated = evaluate(mech, grid, root / "evaluated.zarr", progress=False)
    (root / "plain").mkdir()
    (root / "plain" / "notes.txt").write_text("not a store")
    (root / "file.txt").write_text("not a store")
    yaml_text = "name: [unclosed\n"
    (root / "bad.yaml").write_text(yaml_text)
    os.mkfifo(root / "fifo.yaml")
    (root / "huge.yaml").write_text("#" * (1 << 21))
    direct = sg_config.Config("api", mech, grid, output=root / "run", stages=("evaluate",))
    return {
        "config": direct,
        "config_floats": dataclasses.replace(direct, chunks=(2.7,) * 6),
        "config_etc": dataclasses.replace(direct, output=Path("/proc/sgpgrid-api-test")),
        "fifo": root / "fifo.yaml",
        "huge": root / "huge.yaml",
        "mech": mech,
        "grid": grid,
        "ws": full,
        "evaluated": evaluated,
        "plain": root / "plain",
        "file": root / "file.txt",
        "missing": root / "missing.zarr",
        "bad_yaml": root / "bad.yaml",
        "new": root / "new.zarr",
        "P1": list(paper.P1),
        "P2": list(paper.P2),
        "PX1": list(paper.PX1),
    }


def _bad_calls():
    """(label, call) pairs: each call is wrong in one way, and must raise."""
    import numpy as np

    import sgpgrid as sg

    base, platform = sg.paper.anchors()
    hexagon = np.array([[np.cos(a), np.sin(a), 0.0] for a in np.arange(6) + 0.3])
    out_of_grid = [0.0, 0.0, 5.0, 0.0, 0.0, 0.0]
    bounds3 = sg.paper.POSITION_BOUNDS
    c = {
        # the mechanism
        "Mechanism anchors of strings": lambda p: sg.Mechanism("abc", platform),
        "Mechanism anchors (5, 3)": lambda p: sg.Mechanism(base[:5], platform),
        "Mechanism NaN anchor": lambda p: sg.Mechanism(np.full((6, 3), NAN), platform),
        "Mechanism negative leg_min": lambda p: sg.Mechanism(base, platform, -1.0, 2.0),
        "Mechanism leg_max inf": lambda p: sg.Mechanism(base, platform, 1.0, INF),
        "Mechanism name not a string": lambda p: sg.Mechanism(base, platform, name=3),
        "Mechanism.from_dict of a list": lambda p: sg.Mechanism.from_dict([1, 2]),
        "Mechanism.paper negative base_size": lambda p: sg.Mechanism.paper(base_size=-1.0),
        "Mechanism.paper platform_size of a string": lambda p: sg.Mechanism.paper(
            platform_size="big"
        ),
        "Mechanism.paper leg_limits of a number": lambda p: sg.Mechanism.paper(leg_limits=2.0),
        "Mechanism.semi_regular NaN radius": lambda p: sg.Mechanism.semi_regular(
            NAN, 0.5, 0.1, 0.2, (1.0, 2.0)
        ),
        "Mechanism.semi_regular zero radius": lambda p: sg.Mechanism.semi_regular(
            1.0, 0.0, 0.1, 0.2, (1.0, 2.0)
        ),
        "Mechanism.semi_regular half angle pi/3": lambda p: sg.Mechanism.semi_regular(
            1.0, 0.5, np.pi / 3, 0.2, (1.0, 2.0)
        ),
        "Mechanism.semi_regular leg_limits None": lambda p: sg.Mechanism.semi_regular(
            1.0, 0.5, 0.1, 0.2, None
        ),
        "Mechanism.from_dict missing keys": lambda p: sg.Mechanism.from_dict({"base": base}),
        "ik of a string": lambda p: p["mech"].ik("pose"),
        "ik shape (5,)": lambda p: p["mech"].ik(np.zeros(5)),
        "state NaN pose": lambda p: p["mech"].state([NAN] * 6),
        "aspect inf pose": lambda p: p["mech"].aspect([0, 0, INF, 0, 0, 0]),
        "det_k shape (2, 7)": lambda p: p["mech"].det_k(np.zeros((2, 7))),
        "det_b of None": lambda p: p["mech"].det_b(None),
        "dk negative legs": lambda p: p["mech"].dk([-1.0] * 6),
        "dk legs of strings": lambda p: p["mech"].dk(["a"] * 6),
        "dk of a 6-6, 5 legs": lambda p: sg.Mechanism(hexagon, 0.5 * hexagon).dk([1.0] * 5),
        "dk complex=True of a 3-3": lambda p: p["mech"].dk([1.0] * 6, complex=True),
        "dk above_base not a bool": lambda p: p["mech"].dk([1.0] * 6, above_base="yes"),
        "dk_track NaN legs": lambda p: p["mech"].dk_track([[NAN] * 6], p["P1"]),
        "dk_track 1-D legs": lambda p: p["mech"].dk_track([1.0] * 6, p["P1"]),
        "dk_track pose of 5": lambda p: p["mech"].dk_track([[1.0] * 6], [0.0] * 5),
        "dk_near max_iter -1": lambda p: p["mech"].dk_near([1.0] * 6, p["P1"], max_iter=-1),
        "dk_near NaN guess": lambda p: p["mech"].dk_near([1.0] * 6, [NAN] * 6),
        # the grid
        "Grid bounds of strings": lambda p: sg.Grid("abc", "def", 5),
        "Grid negative n": lambda p: sg.Grid([0, 0, 0], [1, 1, 1], -3),
        "Grid fractional n": lambda p: sg.Grid([0, 0, 0], [1, 1, 1], 2.5),
        "Grid 4 axes": lambda p: sg.Grid([0] * 4, [1] * 4, 3),
        "Grid inf bound": lambda p: sg.Grid([0, 0, 0], [1, 1, INF], 3),
        "Grid NaN orientation": lambda p: sg.Grid([0] * 3, [1] * 3, 3, orientation=(NAN, 0, 0)),
        "Grid.from_dict of a list": lambda p: sg.Grid.from_dict([0, 1, 3]),
        "verify checksums of a string": lambda p: sg.verify(p["ws"], checksums="yes"),
        "Grid.from_dict without n": lambda p: sg.Grid.from_dict({"lower": [0], "upper": [1]}),
        "Grid.from_dict orientation 3": lambda p: sg.Grid.from_dict(
            {"lower": [0] * 3, "upper": [1] * 3, "n": 3, "orientation": 3}
        ),
        "Grid.pose out of grid": lambda p: p["grid"].pose((9, 0, 0, 0, 0, 0)),
        "Grid.nearest_node out of grid": lambda p: p["grid"].nearest_node(out_of_grid),
        "Grid.nearest_node of a string": lambda p: p["grid"].nearest_node("pose"),
        "Grid.nodes axis 9": lambda p: p["grid"].nodes(9),
        # the workspace
        "open_workspace missing": lambda p: sg.open_workspace(p["missing"]),
        "open_workspace plain directory": lambda p: sg.open_workspace(p["plain"]),
        "open_workspace a file": lambda p: sg.open_workspace(p["file"]),
        "open_workspace of an int": lambda p: sg.open_workspace(42),
        "Workspace.component_of NaN": lambda p: p["ws"].component_of([NAN] * 6),
        "Workspace.component_of out of grid": lambda p: p["ws"].component_of(out_of_grid),
        "Workspace.array unknown": lambda p: p["ws"].array("no such array"),
        "Workspace.state index of a string": lambda p: p["ws"].state["a"],
        "Workspace.state index out of range": lambda p: p["ws"].state[9, 0, 0, 0, 0, 0],
        "Workspace.labels before label": lambda p: p["evaluated"].labels,
        "Workspace.clearance before clearance": lambda p: p["evaluated"].clearance,
        # the stages
        "evaluate mechanism of a string": lambda p: sg.evaluate("paper33", p["grid"], p["new"]),
        "evaluate grid of a string": lambda p: sg.evaluate(p["mech"], "grid", p["new"]),
        "evaluate chunks of zeros": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], chunks=(0,) * 6
        ),
        "evaluate chunks of a string": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], chunks="big"
        ),
        "evaluate chunks of 3 axes": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], chunks=(2, 2, 2)
        ),
        "evaluate negative workers": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], workers=-1, progress=False
        ),
        "evaluate workers of a string": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], workers="two", progress=False
        ),
        "evaluate into another definition": lambda p: sg.evaluate(
            p["mech"],
            sg.Grid(*zip(*sg.paper.PATH_BOUNDS, strict=True), 6),
            p["ws"].path,
            progress=False,
        ),
        "evaluate chunks of floats": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], chunks=(2.7,) * 6, progress=False
        ),
        "evaluate chunks of bools": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], chunks=(True,) * 6, progress=False
        ),
        "evaluate skip of a string": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], skip="no", progress=False
        ),
        "evaluate progress of a string": lambda p: sg.evaluate(
            p["mech"], p["grid"], p["new"], progress="no"
        ),
        "build_workspace workers -2": lambda p: sg.build_workspace(
            p["mech"], p["grid"], p["new"], workers=-2, progress=False
        ),
        "build_workspace stages of a string": lambda p: sg.build_workspace(
            p["mech"], p["grid"], p["new"], stages="evaluate", progress=False
        ),
        "label negative workers on a labelled store": lambda p: sg.label(
            p["ws"], workers=-2, progress=False
        ),
        "clearance workers 0 on a store with clearance": lambda p: sg.clearance(
            p["ws"], workers=0, progress=False
        ),
        "position_masks negative workers": lambda p: sg.position_masks(
            p["ws"], workers=-2, progress=False
        ),
        "Grid denormal spacing": lambda p: sg.Grid([0, 0, 0], [1e-320, 1, 1], 3),
        "Grid indistinct nodes": lambda p: sg.Grid([1e6, 0, 0], [1e6 + 1e-12, 1, 1], 5),
        "Grid cell volume underflows": lambda p: sg.Grid([0] * 3, [1e-110] * 3, 3),
        "plan fractional seed": lambda p: sg.plan(p["ws"], p["P1"], p["P2"], seed=1.5),
        "plan negative seed": lambda p: sg.plan(p["ws"], p["P1"], p["P2"], seed=-1),
        "plan_assembly_change negative seed": lambda p: sg.plan_assembly_change(
            p["ws"], p["PX1"], seed=-1, progress=False
        ),
        "run_config negative workers": lambda p: sg.run_config(p["config"], workers=-2),
        "run_config chunks of floats": lambda p: sg.run_config(p["config_floats"]),
        "run_config output in a system directory": lambda p: sg.run_config(p["config_etc"]),
        "load_config of a FIFO": lambda p: sg.load_config(p["fifo"]),
        "load_config of a device": lambda p: sg.load_config("/dev/null"),
        "load_config oversized": lambda p: sg.load_config(p["huge"]),
        "label plain directory": lambda p: sg.label(p["plain"], progress=False),
        "label missing store": lambda p: sg.label(p["missing"], progress=False),
        "label of an int": lambda p: sg.label(42, progress=False),
        "clearance missing store": lambda p: sg.clearance(p["missing"], progress=False),
        "clearance plain directory": lambda p: sg.clearance(p["plain"], progress=False),
        "build_workspace unknown stage": lambda p: sg.build_workspace(
            p["mech"], p["grid"], p["new"], stages=("bogus",), progress=False
        ),
        "build_workspace grid of a list": lambda p: sg.build_workspace(
            p["mech"], [1, 2, 3], p["new"], progress=False
        ),
        "verify plain directory": lambda p: sg.verify(p["plain"], progress=False),
        "verify a file": lambda p: sg.verify(p["file"], progress=False),
        # planning
        "plan NaN start": lambda p: sg.plan(p["ws"], [NAN] * 6, p["P2"], progress=False),
        "plan goal out of grid": lambda p: sg.plan(p["ws"], p["P1"], out_of_grid, progress=False),
        "plan start shape (5,)": lambda p: sg.plan(p["ws"], p["P1"][:5], p["P2"], progress=False),
        "plan start of a string": lambda p: sg.plan(p["ws"], "start", p["P2"], progress=False),
        "plan unknown objective": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], objective="shortest", progress=False
        ),
        "plan negative time_limit": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], time_limit=-1.0, progress=False
        ),
        "plan NaN time_limit": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], time_limit=NAN, progress=False
        ),
        "plan negative max_samples": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], max_samples=-5, progress=False
        ),
        "plan fractional max_samples": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], max_samples=2.5, progress=False
        ),
        "plan NaN clearance_weight": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], clearance_weight=NAN, progress=False
        ),
        "plan plain directory": lambda p: sg.plan(p["plain"], p["P1"], p["P2"], progress=False),
        "plan before label": lambda p: sg.plan(p["evaluated"], p["P1"], p["P2"], progress=False),
        "Planner negative component": lambda p: sg.Planner(p["ws"], -3, progress=False),
        "Planner component of a string": lambda p: sg.Planner(p["ws"], "one", progress=False),
        "Planner unknown objective": lambda p: sg.Planner(p["ws"], objective="x", progress=False),
        "Planner plain directory": lambda p: sg.Planner(p["plain"], progress=False),
        "Planner zero max_edge": lambda p: sg.Planner(p["ws"], max_edge=0, progress=False),
        "plan NaN max_edge": lambda p: sg.plan(
            p["ws"], p["P1"], p["P2"], max_edge=NAN, progress=False
        ),
        "Validity component 0": lambda p: sg.Validity(p["ws"], 0, progress=False),
        "Validity missing store": lambda p: sg.Validity(p["missing"], 1, progress=False),
        "assembly_modes NaN pose": lambda p: sg.assembly_modes(p["ws"], [NAN] * 6),
        "assembly_modes pose out of grid": lambda p: sg.assembly_modes(p["ws"], out_of_grid),
        "assembly_modes pose of a string": lambda p: sg.assembly_modes(p["ws"], "px1"),
        "plan_assembly_change negative time_limit": lambda p: sg.plan_assembly_change(
            p["ws"], p["PX1"], time_limit=-1.0, progress=False
        ),
        "plan_assembly_change NaN pose": lambda p: sg.plan_assembly_change(
            p["ws"], [NAN] * 6, progress=False
        ),
        "plan_assembly_change plain directory": lambda p: sg.plan_assembly_change(
            p["plain"], p["PX1"], progress=False
        ),
        # analysis
        "volume_fixed mechanism of a string": lambda p: sg.volume_fixed_orientation("m", 11),
        "volume_fixed negative n": lambda p: sg.volume_fixed_orientation(p["mech"], -3),
        "volume_fixed NaN orientation": lambda p: sg.volume_fixed_orientation(
            p["mech"], 11, orientation=(NAN, 0, 0)
        ),
        "volume_fixed bounds of a string": lambda p: sg.volume_fixed_orientation(
            p["mech"], 11, bounds="box"
        ),
        "volume_fixed bounds shape (2, 2)": lambda p: sg.volume_fixed_orientation(
            p["mech"], 11, bounds=bounds3[:2]
        ),
        "volume_fixed aspect 0": lambda p: sg.volume_fixed_orientation(p["mech"], 11, aspect=0),
        "volume_fixed negative workers": lambda p: sg.volume_fixed_orientation(
            p["mech"], 5, workers=-2, progress=False
        ),
        "volume_bounded n 0": lambda p: sg.volume_bounded_orientation(p["mech"], 0),
        "volume_bounded empty angle bounds": lambda p: sg.volume_bounded_orientation(
            p["mech"], 5, angle_bounds=((0, 0),) * 3
        ),
        "volume_bounded inf bounds": lambda p: sg.volume_bounded_orientation(
            p["mech"], 5, bounds=((0, INF),) * 3
        ),
        "adaptive_volume negative base_n": lambda p: sg.adaptive_volume(p["mech"], base_n=-1),
        "adaptive_volume negative depth": lambda p: sg.adaptive_volume(p["mech"], depth=-1),
        "adaptive_volume orientation of a string": lambda p: sg.adaptive_volume(
            p["mech"], orientation="abc"
        ),
        "adaptive_volume mechanism None": lambda p: sg.adaptive_volume(None),
        "adaptive_volume negative workers": lambda p: sg.adaptive_volume(
            p["mech"], base_n=5, depth=1, workers=-1, progress=False
        ),
        "position_masks plain directory": lambda p: sg.position_masks(p["plain"]),
        "position_masks of an int": lambda p: sg.position_masks(42),
        "position_masks missing store": lambda p: sg.position_masks(p["missing"]),
        "grid_summary before label": lambda p: sg.grid_summary(p["evaluated"]),
        "grid_summary a file": lambda p: sg.grid_summary(p["file"]),
        # configurations
        "load_config missing file": lambda p: sg.load_config(p["missing"]),
        "load_config a directory": lambda p: sg.load_config(p["plain"]),
        "load_config bad YAML": lambda p: sg.load_config(p["bad_yaml"]),
        "load_config of an int": lambda p: sg.load_config(42),
        "run_config of a path": lambda p: sg.run_config(p["bad_yaml"]),
        "run_config of None": lambda p: sg.run_config(None),
    }
    return sorted(c.items())


BAD_CALLS = _bad_calls()


def _problems(error: BaseException) -> list[str]:
    """What is wrong with ``error`` as the answer of a public function (empty: nothing)."""
    kind = type(error)
    name = f"{kind.__module__}.{kind.__qualname__}"
    problems = []
    if not isinstance(error, errors.SgpgridError):
        problems.append(f"{name} is not an SgpgridError")
    elif kind.__module__ != "sgpgrid.errors" or getattr(errors, kind.__name__, None) is not kind:
        problems.append(f"{name} is not defined in sgpgrid.errors")
    elif kind.__name__ not in errors.__all__:
        problems.append(f"{name} is not in sgpgrid.errors.__all__")
    foreign = [c.__qualname__ for c in kind.__mro__ if c.__module__.split(".")[0] in FOREIGN]
    if foreign:
        problems.append(f"{name} derives from {foreign}")
    if not str(error).strip():
        problems.append(f"{name} has no message")
    return problems


@pytest.mark.parametrize(("label", "call"), BAD_CALLS, ids=[label for label, _ in BAD_CALLS])
def test_bad_arguments_raise_an_exported_sgpgrid_error(places, label, call):
    with pytest.raises(Exception) as info:  # noqa: B017, PT011  (what it is, is checked below)
        call(places)
    assert not _problems(info.value), f"{label}: {_problems(info.value)} ({info.value})"


CREATING = [label for label, _ in BAD_CALLS if label.startswith(("evaluate ", "build_workspace "))]
CREATING += ["run_config negative workers", "run_config chunks of floats"]


@pytest.mark.parametrize("label", CREATING)
def test_a_refused_call_creates_no_file(places, label):
    """Arguments are checked before any store, lock file or output directory is made."""
    call = dict(BAD_CALLS)[label]
    made = [places["new"], places["new"].with_name("new.zarr.lock"), places["config"].output]
    for path in made:  # what an earlier call (or older code) may have left
        shutil.rmtree(path, ignore_errors=True) if path.is_dir() else path.unlink(missing_ok=True)
    with pytest.raises(errors.SgpgridError):
        call(places)
    assert not [p for p in made if p.exists()], label


def test_a_store_is_a_path_not_any_object(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # str(42) would have been the directory "42" here
    with pytest.raises(errors.StoreError, match="a store is a path"):
        sgpgrid.evaluate(sgpgrid.Mechanism.paper(), sgpgrid.Grid([0] * 3, [1] * 3, 3), 42)
    assert os.listdir(tmp_path) == []


def test_the_walk_sees_a_plain_a_foreign_or_an_unexported_error():
    import zarr.errors

    class Local(errors.SgpgridError):
        pass

    assert _problems(ValueError("x")) == ["builtins.ValueError is not an SgpgridError"]
    assert "derives from" in _problems(zarr.errors.ContainsArrayError("x"))[-1]
    assert "not defined in sgpgrid.errors" in _problems(Local("x"))[0]
    assert _problems(errors.GridError("")) == ["sgpgrid.errors.GridError has no message"]
    assert _problems(errors.GridError("pose outside the grid")) == []

"""A sweep's Pareto front (against a brute-force reference), its named designs, and its figures:
PNGs of the right size that decode, the heat map's array against numpy, non-ok designs never
drawn, bad arguments refused (issue 19)."""

import dataclasses
import re
import warnings

import matplotlib.image as mpimg
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.figure import Figure

from sgpgrid._png import DPI
from sgpgrid.app.sweep import figures as F
from sgpgrid.app.sweep import heatmap as H
from sgpgrid.app.sweep._checks import not_shown
from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.app.sweep.measures import MEASURES
from sgpgrid.app.sweep.pareto import best_designs, design_label, pareto_front, spread_along
from sgpgrid.errors import InputError

NAN, INF = float("nan"), float("inf")
A = np.array([0.8, 1.0, 1.2, 1.5])  # base_radius
B = np.array([0.4, 0.5, 0.6])  # platform_radius


def _status(shape, bad):
    status = np.full(shape, "ok", dtype="<U10")
    for index, kind in bad.items():
        status[index] = kind
    return status


def grid_dataset(bad=None, **measures) -> SweepDataset:
    """A (4, 3) grid over base_radius and platform_radius; measure k is a^2 b + k a - b,
    volume_positive a b and volume_negative (1 - b)^2 / a unless given; NaN where not ok."""
    aa, bb = np.meshgrid(A, B, indexing="ij")
    status = _status(aa.shape, bad or {})
    formulas = {m: aa**2 * bb + k * aa - bb for k, m in enumerate(MEASURES)}
    formulas |= {"volume_positive": aa * bb, "volume_negative": (1 - bb) ** 2 / aa} | measures
    return SweepDataset(
        dims=("base_radius", "platform_radius"),
        parameters=("base_radius", "platform_radius"),
        paths={"base_radius": "mechanism.base_radius", "platform_radius": "mechanism.pr"},
        values={"base_radius": aa, "platform_radius": bb},
        coords={"base_radius": A, "platform_radius": B},
        measures={m: np.where(status == "ok", v, NAN) for m, v in formulas.items()},
        status=status,
        reason=np.where(status == "ok", "", "legs cross"),
    )


def grid3_dataset() -> SweepDataset:
    """A (3, 4, 2) grid over p, q, r with two degenerate designs and one all-degenerate
    (p, r) slice: measures p + q r (volume_positive) and p q - r."""
    coords = {"p": np.array([1.0, 2.0, 3.0]), "q": np.array([0.1, 0.2, 0.4, 0.3]), "r": [5.0, 7]}
    grids = np.meshgrid(*(np.asarray(c, float) for c in coords.values()), indexing="ij")
    values = dict(zip(coords, grids, strict=True))
    status = _status(grids[0].shape, {(0, 1, 0): "degenerate", (2, 3, 1): "failed"})
    status[1, :, 1] = "degenerate"
    p, q, r = grids
    formulas = {m: p * q - r for m in MEASURES} | {"volume_positive": p + q * r}
    return SweepDataset(
        ("p", "q", "r"),
        ("p", "q", "r"),
        {k: f"x.{k}" for k in coords},
        values,
        {k: np.asarray(v, float) for k, v in coords.items()},
        {m: np.where(status == "ok", v, NAN) for m, v in formulas.items()},
        status,
        np.where(status == "ok", "", "bad"),
    )


def design_dataset(n=40, bad=3, seed=1) -> SweepDataset:
    """``n`` random designs of three parameters, the last ``bad`` degenerate."""
    rng = np.random.default_rng(seed)
    values = {
        "base_radius": rng.uniform(0.8, 1.6, n),
        "platform_radius": rng.uniform(0.3, 0.7, n),
        "stroke": rng.uniform(0.2, 0.5, n),
    }
    status = np.array(["ok"] * (n - bad) + ["degenerate"] * bad)
    base, platform, stroke = values.values()
    formulas = {m: base * (k + 1) - platform for k, m in enumerate(MEASURES)}
    formulas |= {"volume_positive": base * stroke, "volume_negative": platform / base}
    return SweepDataset(
        ("design",),
        tuple(values),
        {p: f"mechanism.{p}" for p in values},
        values,
        {"design": np.arange(n)},
        {m: np.where(status == "ok", v, NAN) for m, v in formulas.items()},
        status,
        np.where(status == "ok", "", "degenerate"),
    )


def _png(path, figsize):
    image = mpimg.imread(path)
    width, height = figsize
    assert image.shape[:2] == (round(height * DPI), round(width * DPI))
    assert float(image[..., :3].var()) > 0
    return image


# -- the Pareto front ------------------------------------------------------------------------
def _front_brute_force(x, y, ok):
    """O(n^2): the usable designs no usable design dominates, by x then index."""
    x, y, ok = np.ravel(x), np.ravel(y), np.ravel(ok)
    usable = [i for i in range(x.size) if ok[i] and np.isfinite(x[i]) and np.isfinite(y[i])]
    front = [
        i
        for i in usable
        if not any(x[j] >= x[i] and y[j] >= y[i] and (x[j] > x[i] or y[j] > y[i]) for j in usable)
    ]
    return sorted(front, key=lambda i: (x[i], i))


VALUE = st.one_of(
    st.integers(0, 4).map(float),  # ties
    st.sampled_from([NAN, INF, -INF, -0.0]),
    st.floats(-10, 10),
)


@given(st.lists(st.tuples(VALUE, VALUE, st.booleans()), max_size=40))
def test_pareto_front_matches_brute_force(points):
    x = np.array([p[0] for p in points], dtype=float)
    y = np.array([p[1] for p in points], dtype=float)
    ok = np.array([p[2] for p in points], dtype=bool)
    got = pareto_front(x, y, ok)
    assert got.dtype == np.int64
    assert got.tolist() == _front_brute_force(x, y, ok)
    assert pareto_front(x, y).tolist() == _front_brute_force(x, y, np.ones(x.size, bool))


def test_pareto_front_indexes_the_flattened_shape_and_keeps_equal_points():
    x = np.array([[1.0, 2.0, 2.0], [3.0, NAN, 0.5]])
    y = np.array([[3.0, 2.0, 2.0], [1.0, 9.0, 0.5]])
    assert pareto_front(x, y).tolist() == [0, 1, 2, 3]  # both (2, 2) designs, index order
    assert pareto_front(x, y, x < 3).tolist() == [0, 1, 2]
    assert pareto_front(np.full(5, NAN), np.ones(5)).tolist() == []


def test_pareto_front_refuses_mismatched_or_non_numeric_input():
    with pytest.raises(InputError, match="one shape"):
        pareto_front(np.zeros(3), np.zeros(4))
    with pytest.raises(InputError, match="boolean"):
        pareto_front(np.zeros(3), np.zeros(3), [1, 0, 1])
    with pytest.raises(InputError, match="numbers"):
        pareto_front(["a", "b"], [1.0, 2.0])


# -- naming the best designs -------------------------------------------------------------------
def _parse(label):
    return {k: float(v) for k, v in re.findall(r"(\w+)=([-\d.e+]+)", label)}


def test_design_labels_come_from_the_parameter_values():
    grid = grid_dataset()
    index = np.ravel_multi_index((2, 1), grid.shape)
    assert design_label(grid, int(index)) == "base_radius=1.2, platform_radius=0.5"
    designs = design_dataset()
    label = design_label(designs, 17)
    assert label.startswith("design 17: ")
    expected = {p: designs.values[p][17] for p in designs.parameters}
    assert _parse(label).keys() == expected.keys()
    for p, v in _parse(label).items():
        assert v == pytest.approx(expected[p], rel=1e-3)
    for bad in (12, -1, 1.5, True):
        with pytest.raises(InputError):
            design_label(grid, bad)


def test_best_designs_are_the_front_never_a_design_that_is_not_ok():
    # design (3, 2) has the largest of both measures but is degenerate: its values are kept
    # in the arrays here to show that status, not NaN, keeps it off the front
    ds = grid_dataset(bad={(3, 2): "degenerate"})
    ds.measures["volume_positive"][3, 2] = ds.measures["volume_negative"][3, 2] = 99.0
    best = best_designs(ds, count=100)
    xs, ys = (ds.measures[m].copy() for m in ("volume_positive", "volume_negative"))
    expected = _front_brute_force(xs, ys, ds.ok)
    assert [d.index for d in best] == expected and np.ravel_multi_index((3, 2), (4, 3)) not in [
        d.index for d in best
    ]
    for design in best:
        i, j = np.unravel_index(design.index, ds.shape)
        assert _parse(design.label) == pytest.approx({"base_radius": A[i], "platform_radius": B[j]})
        assert (design.x, design.y) == (xs[i, j], ys[i, j])


def test_best_designs_are_spread_along_the_front_ends_included():
    t = np.arange(21.0)
    assert spread_along(t, 20 - t, 5).tolist() == [0, 5, 10, 15, 20]
    assert spread_along(t, 20 - t, 2).tolist() == [0, 20]
    assert spread_along(t[:3], t[:3], 8).tolist() == [0, 1, 2]
    # a design dataset's front, cut to 3: its ends and one between
    ds = design_dataset()
    full = best_designs(ds, count=100)
    three = best_designs(ds, count=3)
    assert len(full) > 3 and len(three) == 3
    assert three[0] == full[0] and three[-1] == full[-1] and three[1] in full[1:-1]
    with pytest.raises(InputError, match="count"):
        best_designs(ds, count=0)
    with pytest.raises(InputError, match="unknown measure"):
        best_designs(ds, "volume")


# -- the heat map's array ----------------------------------------------------------------------
def test_heat_map_data_of_a_grid_is_the_measure_array():
    ds = grid_dataset(bad={(0, 1): "degenerate"})
    data = H.heat_map_data(ds, measure="volume_negative")
    aa, bb = np.meshgrid(A, B, indexing="ij")
    expected = np.where(ds.ok, (1 - bb) ** 2 / aa, NAN)
    assert data.kind == "grid" and data.reduced == ()
    np.testing.assert_array_equal(data.values, expected)
    np.testing.assert_array_equal(data.x, A)
    swapped = H.heat_map_data(ds, "platform_radius", "base_radius", "volume_negative")
    np.testing.assert_array_equal(swapped.values, expected.T)


@pytest.mark.parametrize("pair", [("p", "q"), ("r", "p"), ("q", "r")])
def test_heat_map_data_of_a_grid_is_the_median_over_the_other_parameters(pair):
    ds = grid3_dataset()
    data = H.heat_map_data(ds, *pair)
    axes = [ds.dims.index(p) for p in pair]
    (other,) = {0, 1, 2} - set(axes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the all-NaN slice
        reference = np.nanmedian(np.where(ds.ok, ds.measures["volume_positive"], NAN), axis=other)
    if axes[0] > axes[1]:
        reference = reference.T
    assert data.reduced == (ds.dims[other],)
    np.testing.assert_array_equal(data.values, reference)
    if set(pair) == {"p", "r"}:  # the p = 2, r = 7 designs are all degenerate
        assert np.isnan(data.values).sum() == 1


def _lattice_dataset():
    """design_dataset with stroke and base_radius on a lattice of the bins' edges (0, 1/4 ..
    1: 37 ok designs make 4 x 4 bins), so that designs sit on the edges."""
    ds = design_dataset()
    rng = np.random.default_rng(5)
    values = dict(ds.values)
    for name in ("stroke", "base_radius"):
        values[name] = np.r_[0.0, 1.0, rng.integers(0, 5, 38) / 4]
    return dataclasses.replace(ds, values=values)


@pytest.mark.parametrize("lattice", [False, True])
def test_heat_map_data_of_a_sample_is_the_median_per_bin(lattice):
    ds = _lattice_dataset() if lattice else design_dataset()
    data = H.heat_map_data(ds, "stroke", "base_radius", "volume_negative")
    ok = ds.ok
    x, y, v = (
        ds.values["stroke"][ok],
        ds.values["base_radius"][ok],
        ds.measures["volume_negative"][ok],
    )
    bins = int(np.sqrt(ok.sum() / 2))
    ex, ey = (np.linspace(c.min(), c.max(), bins + 1) for c in (x, y))
    reference = np.full((bins, bins), NAN)
    for i in range(bins):
        for j in range(bins):
            inside_x = (x >= ex[i]) & ((x < ex[i + 1]) | (i == bins - 1))
            inside_y = (y >= ey[j]) & ((y < ey[j + 1]) | (j == bins - 1))
            if (inside_x & inside_y).any():
                reference[i, j] = np.median(v[inside_x & inside_y])
    assert data.kind == "bins" and data.values.shape == (bins, bins)
    np.testing.assert_array_equal(data.x, ex)
    np.testing.assert_allclose(data.values, reference, rtol=0, atol=0)


def test_heat_map_data_of_few_designs_is_the_designs_themselves():
    ds = design_dataset(n=10, bad=2)
    data = H.heat_map_data(ds, measure="volume_positive")
    assert data.kind == "points"
    np.testing.assert_array_equal(data.x, ds.values["base_radius"][:8])
    np.testing.assert_array_equal(data.values, (ds.values["base_radius"] * ds.values["stroke"])[:8])


# -- what the panels draw ----------------------------------------------------------------------
def test_grid_panels_draw_a_line_per_value_or_the_median_and_band():
    ds = grid_dataset(bad={(1, 2): "failed"})
    ax = Figure().add_subplot()
    F._measure_panel(ax, ds, "base_radius", "volume_positive", legend=True)
    lines = [line.get_ydata() for line in ax.get_lines()]
    assert len(lines) == len(B)  # platform_radius has 3 values: one line each
    np.testing.assert_array_equal(lines[2], np.where(np.arange(4) == 1, NAN, A * B[2]))
    ds3 = grid3_dataset()
    ax = Figure().add_subplot()
    F._measure_panel(ax, ds3, "q", "volume_positive", legend=False)
    (median,) = ax.get_lines()
    order = np.argsort(ds3.coords["q"])
    values = np.where(ds3.ok, ds3.measures["volume_positive"], NAN)
    reference = np.nanmedian(np.moveaxis(values, 1, 0).reshape(4, -1), axis=1)[order]
    np.testing.assert_array_equal(median.get_xdata(), np.sort(ds3.coords["q"]))
    np.testing.assert_array_equal(median.get_ydata(), reference)
    assert len(ax.collections) == 1  # the min-max band


def test_sample_panels_draw_the_ok_designs_only():
    ds = design_dataset()
    ax = Figure().add_subplot()
    F._measure_panel(ax, ds, "stroke", "volume_positive", legend=False)
    points = ax.collections[0].get_offsets()
    ok = ds.ok
    np.testing.assert_array_equal(points[:, 0], ds.values["stroke"][ok])
    np.testing.assert_array_equal(points[:, 1], ds.measures["volume_positive"][ok])
    (running,) = ax.get_lines()
    assert np.all(np.diff(running.get_xdata()) >= 0)


def test_the_panels_are_the_measures_seconds_last():
    names = F._measure_names(grid_dataset(), None)
    assert names == [m for m in MEASURES if m != "seconds"] + ["seconds"]
    assert F._measure_names(_only(grid_dataset(), ("seconds", "volume_negative")), None) == [
        "volume_negative",
        "seconds",
    ]
    assert F.measures_figsize(5)[1] == pytest.approx(2 * F.measures_figsize(4)[1] - 0.7)


def test_the_titles_count_the_designs_not_shown():
    assert not_shown(grid_dataset()) == ""
    assert not_shown(grid_dataset(bad={(0, 0): "degenerate"})) == "1 degenerate design not shown"
    two = grid_dataset(bad={(0, 0): "degenerate", (1, 1): "degenerate", (2, 2): "failed"})
    assert not_shown(two) == "2 degenerate, 1 failed designs not shown"


# -- the PNGs ----------------------------------------------------------------------------------
def _one_parameter(dataset, name):
    return dataclasses.replace(dataset, parameters=(name,), values={name: dataset.values[name]})


def test_each_figure_writes_a_png_of_its_size(tmp_path):
    sample = design_dataset()
    few = ["volume_positive", "seconds", "components_negative"]
    (path,) = F.measure_figures(_one_parameter(sample, "stroke"), tmp_path, few)
    assert path == tmp_path / "measures_vs_stroke.png"
    _png(path, F.measures_figsize(3))
    for data, name in ((sample, "bins"), (design_dataset(n=9), "points")):
        path = H.heat_map(data, None, None, "volume_negative", tmp_path / f"heat_{name}.png")
        assert path == tmp_path / f"heat_{name}.png"
        _png(path, H.HEAT_MAP_FIGSIZE)
    path = F.pareto_figure(sample, tmp_path / "p.png", "volume_positive", "volume_largest_negative")
    _png(path, F.PARETO_FIGSIZE)


def test_a_design_that_is_not_ok_changes_no_pixel(tmp_path):
    """The same sweep with and without a degenerate design's (stale) values: equal images;
    and with the ok designs' values scaled: different images (the comparison can fail)."""
    full = design_dataset(n=20, bad=2)
    names = ("base_radius", "stroke")
    clean = dataclasses.replace(full, parameters=names, values={p: full.values[p] for p in names})

    def changed(rows, scale):
        measures = {m: v.copy() for m, v in clean.measures.items()}
        for v in measures.values():
            v[rows] = np.where(np.isnan(v[rows]), 1e3, v[rows] * scale)
        return dataclasses.replace(clean, measures=measures)

    # stale: the degenerate designs' measures far outside (drawn, they would move every
    # axis); moved: the ok designs' measures 1.5 times larger
    stale, moved = changed(slice(18, None), 1.0), changed(slice(0, 18), 1.5)
    draws = {
        "pareto": lambda d, p: F.pareto_figure(d, p / "pareto.png"),
        "heat": lambda d, p: H.heat_map(d, None, None, "volume_positive", p / "heat.png"),
        "measures": lambda d, p: F.measure_figures(
            _one_parameter(d, "stroke"), p, ["volume_positive"]
        )[0],
    }
    for name, draw in draws.items():
        images = [
            mpimg.imread(draw(d, tmp_path / f"{name}{k}"))
            for k, d in enumerate((clean, stale, moved))
        ]
        np.testing.assert_array_equal(images[0], images[1], err_msg=name)
        assert not np.array_equal(images[0], images[2]), name


VOLUMES = (
    "volume_positive",
    "volume_negative",
    "volume_largest_positive",
    "volume_largest_negative",
)


def _only(dataset, names=VOLUMES):
    """The dataset with only some of its measures (fewer panels: a faster test)."""
    return dataclasses.replace(dataset, measures={m: dataset.measures[m] for m in names})


def _edge_cases():
    grid, two = grid_dataset(), VOLUMES[:2]
    nan_measures = {m: np.full(grid.shape, NAN) for m in two}
    sample = design_dataset()
    return {
        "grid": _only(grid),
        "one parameter": _one_parameter(_only(sample, two), "stroke"),
        "single design": _one_parameter(_only(design_dataset(n=1, bad=0), two), "stroke"),
        "single grid design": dataclasses.replace(
            grid,
            values={p: v[:1, :1] for p, v in grid.values.items()},
            coords={p: v[:1] for p, v in grid.coords.items()},
            measures={m: grid.measures[m][:1, :1] for m in two},
            status=grid.status[:1, :1],
            reason=grid.reason[:1, :1],
        ),
        "all degenerate": dataclasses.replace(
            grid, status=np.full(grid.shape, "degenerate"), measures=nan_measures
        ),
        "NaN measures": dataclasses.replace(
            grid_dataset(bad={(0, 0): "failed"}), measures=nan_measures
        ),
    }


@pytest.mark.parametrize("case", list(_edge_cases()))
def test_sweep_figures_draw_every_sweep(case, tmp_path):
    ds = _edge_cases()[case]
    paths = F.sweep_figures(ds, tmp_path / "figures")
    names = [f"measures_vs_{p}.png" for p in ds.parameters]
    sizes = [F.measures_figsize(len(ds.measures))] * len(names)
    if len(ds.parameters) >= 2:
        names += ["heat_map_volume_positive.png", "heat_map_volume_negative.png"]
        sizes += [H.HEAT_MAP_FIGSIZE] * 2
    pairs = [("pareto_volume.png", VOLUMES[:2]), ("pareto_largest.png", VOLUMES[2:])]
    for name, pair in pairs:
        if set(pair) <= set(ds.measures):
            names.append(name)
            sizes.append(F.PARETO_FIGSIZE)
    assert paths == [tmp_path / "figures" / name for name in names]
    for path, size in zip(paths, sizes, strict=True):
        _png(path, size)


# -- bad arguments -----------------------------------------------------------------------------
def test_bad_arguments_are_input_errors(tmp_path):
    ds = grid_dataset()
    (tmp_path / "file").write_text("not a directory")
    calls = {
        "unknown measure": lambda: F.measure_figures(ds, tmp_path, ["volume"]),
        "unknown parameter": lambda: H.heat_map(ds, "radius", None, "seconds", tmp_path / "h"),
        "same parameter twice": lambda: H.heat_map_data(ds, "base_radius", "base_radius"),
        "one parameter": lambda: H.heat_map_data(
            dataclasses.replace(ds, parameters=("base_radius",))
        ),
        "no path": lambda: H.heat_map(ds, None, None, "seconds"),
        "unknown pareto measure": lambda: F.pareto_figure(ds, tmp_path / "p.png", "x"),
        "directory under a file": lambda: F.sweep_figures(ds, tmp_path / "file" / "figures"),
        "png under a file": lambda: F.pareto_figure(ds, tmp_path / "file" / "p.png"),
        "path of None": lambda: F.measure_figures(ds, None),
        "not a dataset": lambda: F.sweep_figures({"dims": ()}, tmp_path),
        "separator not a str": lambda: design_label(ds, 0, separator=3),
        "count of a string": lambda: F.pareto_figure(ds, tmp_path / "p.png", count="8"),
        "measure not a str": lambda: H.heat_map_data(ds, measure=["seconds"]),
    }
    for name, call in calls.items():
        with pytest.raises(InputError):
            call()
        assert not list(tmp_path.glob("*.png")), name

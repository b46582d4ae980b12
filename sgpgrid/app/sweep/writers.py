"""A sweep's dataset on disk: Zarr that ``xarray.open_zarr`` reads, CSV and a markdown table.

Each is written beside its final name and renamed over it when complete, so a reader finds
the previous result or the new one, never a half-written one (docs/sweeps.md, "Output").
"""

from __future__ import annotations

import csv
import io
import json
import math
import shutil
import warnings
from pathlib import Path

import numpy as np
import zarr

from sgpgrid._files import replace_file
from sgpgrid._version import __version__
from sgpgrid.app.sweep.dataset import SweepDataset
from sgpgrid.app.sweep.measures import MEASURES

_MARKDOWN_ROWS = 50  # the markdown table's designs: the best by positive volume
_SHOWN = (  # the markdown table's measures (the CSV has all)
    "volume_positive", "volume_negative", "volume_largest_positive", "volume_largest_negative",
    "fixed_volume_positive", "fixed_volume_negative", "singularity_free_share",
    "margin_median_positive", "margin_median_negative",
)  # fmt: skip


def write_zarr(dataset: SweepDataset, path: Path) -> Path:
    """The dataset as a Zarr group: one array per measure, parameter, status and reason, with
    xarray's dimension names and coordinates, metadata consolidated."""
    path = Path(path)
    building = path.with_name(f".{path.name}.building")
    shutil.rmtree(building, ignore_errors=True)
    group = zarr.open_group(str(building), mode="w")
    group.attrs.update({"sgpgrid": __version__, **_json(dataset.attrs)})
    dims = list(dataset.dims)
    for dim in dims:
        _array(group, dim, dataset.coords[dim], [dim], {"long_name": dataset.label(dim)})
    coordinates = [p for p in dataset.parameters if p not in dims]
    for name in coordinates:
        _array(group, name, dataset.values[name], dims, {"config_key": dataset.paths[name]})
    extra = {"coordinates": " ".join(coordinates)} if coordinates else {}
    for name, (label, unit) in MEASURES.items():
        attrs = {"long_name": label, "units": unit, **extra}
        _array(group, name, dataset.measures[name], dims, attrs, fill=math.nan)
    for name in ("status", "reason"):
        _array(group, name, getattr(dataset, name), dims, extra)
    with warnings.catch_warnings():  # zarr warns that consolidation is not in the v3 spec
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(building))
    old = path.with_name(f".{path.name}.old")
    shutil.rmtree(old, ignore_errors=True)
    if path.exists():
        path.rename(old)
    building.rename(path)
    shutil.rmtree(old, ignore_errors=True)
    return path


def _array(group, name, values, dims, attrs, fill=None):
    values = np.asarray(values)
    dtype = str if values.dtype.kind in "UO" else values.dtype
    kwargs = {} if fill is None else {"fill_value": fill}
    array = group.create_array(name, shape=values.shape, dtype=dtype, dimension_names=dims,
                               chunks=values.shape or None, **kwargs)  # fmt: skip
    array[...] = values
    array.attrs.update(attrs)


def _json(value):
    return json.loads(json.dumps(value, default=str))


def table_rows(dataset: SweepDataset) -> tuple[list[str], list[list]]:
    """The dataset as one row per design: parameters, status, reason, measures."""
    header = ["design", *dataset.parameters, "status", "reason", *MEASURES]
    flat = {name: v.reshape(-1) for name, v in dataset.values.items()}
    measures = {name: v.reshape(-1) for name, v in dataset.measures.items()}
    status, reason = dataset.status.reshape(-1), dataset.reason.reshape(-1)
    rows = []
    for i in range(status.size):
        row = [i, *(_number(flat[p][i]) for p in dataset.parameters), status[i], reason[i]]
        rows.append(row + [_number(measures[m][i]) for m in MEASURES])
    return header, rows


def write_csv(dataset: SweepDataset, path: Path) -> Path:
    header, rows = table_rows(dataset)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(["" if isinstance(v, float) and math.isnan(v) else v for v in row]
                     for row in rows)  # fmt: skip
    return replace_file(path, text.getvalue())


def write_markdown(dataset: SweepDataset, path: Path) -> Path:
    """A markdown summary: counts by status, then the best designs by positive volume."""
    header, rows = table_rows(dataset)
    ok = [r for r in rows if r[header.index("status")] == "ok"]
    key = header.index("volume_positive")
    ok.sort(key=lambda r: -r[key])
    shown = ["design", *dataset.parameters, *_SHOWN]
    counts = {s: int(np.count_nonzero(dataset.status == s)) for s in np.unique(dataset.status)}
    lines = [f"# Sweep {dataset.attrs.get('name', '')}", "",
             f"{dataset.status.size} designs: " + ", ".join(f"{n} {s}" for s, n in counts.items()),
             "", f"The {min(len(ok), _MARKDOWN_ROWS)} designs of largest positive volume:", "",
             "| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]  # fmt: skip
    for row in ok[:_MARKDOWN_ROWS]:
        lines.append("| " + " | ".join(_cell(row[header.index(c)]) for c in shown) + " |")
    bad = [r for r in rows if r[header.index("status")] != "ok"]
    if bad:
        lines += ["", "Designs not analysed:", ""]
        lines += [f"- design {r[0]}: {r[header.index('status')]}: {r[header.index('reason')]}"
                  for r in bad[:_MARKDOWN_ROWS]]  # fmt: skip
    return replace_file(path, "\n".join(lines) + "\n")


def _number(value):
    value = float(value)
    return int(value) if value.is_integer() and abs(value) < 2**53 else value


def _cell(value) -> str:
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.6g}"
    return str(value)

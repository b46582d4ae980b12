"""A workspace as a labelled xarray Dataset, read lazily through the checked path.

xarray's backend protocol (``xarray.backends.BackendArray``, the interface its own Zarr and
netCDF backends implement) wraps each :class:`~sgpgrid.workspace.checked.CheckedArray`: the
Dataset holds no values until they are asked for, and then reads the basic selection xarray
asks for (the bounding box of an outer or vectorised one, which xarray narrows in memory)
through the checked path, chunk by chunk. xarray is an optional dependency, imported here
only.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from xarray.backends import BackendArray
from xarray.core import indexing

from sgpgrid.workspace.checked import CheckedArray
from sgpgrid.workspace.metadata import GRID_ARRAYS

_DESCRIPTIONS = {
    "state": "cell state: +1 or -1 (the aspect, sign of det K), 0 outside (docs/model.md 4)",
    "labels": "face-connected component id, 1 the largest; 0 for state-0 cells",
    "clearance": "distance to the nearest cell outside the component (docs/model.md 8)",
}
_UNITS = {"clearance": "cell widths"}


class _LazyChecked(BackendArray):
    """A CheckedArray as an xarray backend array (basic indexing only)."""

    def __init__(self, array: CheckedArray):
        self.array = array
        self.shape = array.shape
        self.dtype = array.dtype

    def __getitem__(self, key: indexing.ExplicitIndexer) -> np.ndarray:
        return indexing.explicit_indexing_adapter(
            key, self.shape, indexing.IndexingSupport.BASIC, self._raw
        )

    def _raw(self, key: tuple) -> np.ndarray:
        return np.asarray(self.array[key])


def dataset(workspace) -> xr.Dataset:
    """The Dataset of :meth:`~sgpgrid.workspace.workspace.Workspace.to_xarray`."""
    dims = workspace.dimension_names
    names = ["state"] + [
        name for name in ("labels", "clearance") if workspace.stage_complete(GRID_ARRAYS[name][0])
    ]
    variables = {}
    for name in names:
        checked = getattr(workspace, name)
        attrs = {"description": _DESCRIPTIONS[name]}
        if name in _UNITS:
            attrs["units"] = _UNITS[name]
        data = indexing.LazilyIndexedArray(_LazyChecked(checked))
        variables[name] = xr.Variable(dims, data, attrs)
    coords = {}
    for name in dims:
        stored = workspace.array(name)
        coords[name] = xr.Variable((name,), stored[...], dict(stored.zarr.attrs))
    attrs = {"store": workspace.location, "mechanism": workspace.mechanism.name}
    if workspace.grid.ndim == 3:
        attrs["orientation"] = list(workspace.grid.orientation)  # alpha, beta, gamma (rad)
    return xr.Dataset(variables, coords=coords, attrs=attrs)

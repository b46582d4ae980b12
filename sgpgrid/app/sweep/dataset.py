"""A sweep's results as a labelled dataset: one dimension per swept parameter, or ``design``.

The in-memory form (:class:`SweepDataset`) is what figures and writers read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sgpgrid.app.sweep.measures import MEASURES, OK
from sgpgrid.errors import InputError


@dataclass(frozen=True)
class SweepDataset:
    """The results of a sweep.

    Attributes
    ----------
    dims : tuple of str
        The dataset's dimensions: the swept parameters' names for a full grid over them, or
        ``("design",)`` for a zip or a random / Latin-hypercube sample.
    parameters : tuple of str
        The swept parameters' names, in the sweep's order.
    paths : dict of str to str
        Each parameter's config key (``"mechanism.base_radius"``).
    values : dict of str to ndarray
        Each parameter's value at every design, float64 arrays of :attr:`shape`.
    coords : dict of str to ndarray
        One 1-D coordinate per dimension: a grid parameter's values, or ``0 .. N-1`` for
        ``design``.
    measures : dict of str to ndarray
        Every name of :data:`~sgpgrid.app.sweep.measures.MEASURES`: float64 arrays of
        :attr:`shape`, NaN where the design is not ``ok``.
    status : ndarray of str
        ``"ok"``, ``"degenerate"`` (the design is not a valid mechanism or grid) or
        ``"failed"``, per design.
    reason : ndarray of str
        Why a design is not ``ok`` ("" where it is).
    attrs : dict
        The sweep's definition and provenance (JSON types).

    Examples
    --------
    What :func:`sgpgrid.sweep` returns; here a sweep over the paper's longest leg:

    >>> import sgpgrid
    >>> base = {"mechanism": {"preset": "paper33", "leg_limits": [0.917823, 2.134458]},
    ...         "grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "alpha": [-30, 30],
    ...                  "beta": [-30, 30], "gamma": [-30, 30], "n": 5}}
    >>> ds = sgpgrid.sweep(base, {"mechanism.leg_limits[1]": [0.5, 2.1]}, progress=False)
    >>> ds.status.tolist()
    ['degenerate', 'ok']
    >>> str(ds.reason[0])
    'mechanism.leg_limits: need 0 < leg_min < leg_max, got [0.917823, 0.5]'
    >>> ds.label("volume_positive")
    'position volume, positive aspect (Table 2) (unit^3)'
    """

    dims: tuple[str, ...]
    parameters: tuple[str, ...]
    paths: dict[str, str]
    values: dict[str, np.ndarray]
    coords: dict[str, np.ndarray]
    measures: dict[str, np.ndarray]
    status: np.ndarray
    reason: np.ndarray
    attrs: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(self.coords[d]) for d in self.dims)

    @property
    def is_grid(self) -> bool:
        """Whether the dimensions are the parameters themselves (a full grid over them)."""
        return self.dims != ("design",)

    @property
    def ok(self) -> np.ndarray:
        """Boolean array of :attr:`shape`: the designs analysed."""
        return self.status == OK

    def to_xarray(self):
        """The dataset as an ``xarray.Dataset`` (xarray must be installed): the measures,
        ``status`` and ``reason`` as variables, the parameters as coordinates."""
        try:
            import xarray as xr
        except ImportError:
            raise InputError("to_xarray needs xarray: pip install xarray") from None
        coords = {d: (d, self.coords[d]) for d in self.dims}
        coords |= {p: (self.dims, self.values[p]) for p in self.parameters if p not in self.dims}
        data = {name: (self.dims, values) for name, values in self.measures.items()}
        data |= {"status": (self.dims, self.status), "reason": (self.dims, self.reason)}
        return xr.Dataset(data, coords=coords, attrs={"name": self.attrs.get("name", "")})

    def label(self, name: str) -> str:
        """A person's label for a measure or parameter, with its unit."""
        if name in MEASURES:
            text, unit = MEASURES[name]
            return text if unit in ("1", "count") else f"{text} ({unit})"
        return self.paths.get(name, name)


def dataset_from_records(spec, design_records: list[dict]) -> SweepDataset:
    """The dataset of a finished sweep: ``design_records[i]`` is design ``i``'s record
    (:func:`~sgpgrid.app.sweep.task.run_design`), designs in C order over the shape."""
    shape = spec.shape
    measures = {name: np.full(len(design_records), np.nan) for name in MEASURES}
    status = np.array([r["status"] for r in design_records], dtype=object)
    reason = np.array([r.get("reason", "") for r in design_records], dtype=object)
    for i, record in enumerate(design_records):
        for name, value in record.get("measures", {}).items():
            if name in measures and value is not None:
                measures[name][i] = value
    values = spec.values()
    if spec.combine == "grid":
        coords = {p.name: np.asarray(p.values, float) for p in spec.parameters}
    else:
        coords = {"design": np.arange(spec.count)}
    return SweepDataset(
        dims=spec.dims,
        parameters=tuple(p.name for p in spec.parameters),
        paths={p.name: p.path for p in spec.parameters},
        values={name: np.asarray(v, float).reshape(shape) for name, v in values.items()},
        coords=coords,
        measures={name: m.reshape(shape) for name, m in measures.items()},
        status=status.astype(str).reshape(shape),
        reason=reason.astype(str).reshape(shape),
        attrs={
            "name": spec.name,
            "definition": spec.definition(),
            "definition_hash": spec.definition_hash(),
        },  # fmt: skip
    )

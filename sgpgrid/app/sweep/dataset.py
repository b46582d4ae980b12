"""A sweep's results as a labelled dataset: one dimension per swept parameter, or ``design``.

The in-memory form (:class:`SweepDataset`) is what figures and writers read.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sgpgrid.app.sweep.measures import MEASURES, OK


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

    def label(self, name: str) -> str:
        """A person's label for a measure or parameter, with its unit."""
        if name in MEASURES:
            text, unit = MEASURES[name]
            return text if unit in ("1", "count") else f"{text} ({unit})"
        return self.paths.get(name, name)

"""What a planner minimises, chosen by name: ``"clearance"`` (the paper's cost) or ``"length"``.

An objective here is a weight per component cell; a motion's value is the integral of the
weight of the cells it crosses, ``integral w(s) ds`` with ``s`` the arc length in cell widths
(index space, the paper's metric), and a path's value is the sum over its motions
(docs/model.md section 9). The motion check integrates it as it walks the cells, so checking
and costing a motion is one pass.

* ``"clearance"``: ``w = 1 + k / c``, ``c`` the cell's clearance (at least 1 inside a
  component) and ``k`` the clearance weight: the paper's cost, length plus a penalty for
  passing near the component's boundary.
* ``"length"``: ``w = 1``, the length alone, whose shortest paths hug the singularities
  (paper Fig. 9).

A planner takes an objective's name or an :class:`Objective` instance; any object with a
``name`` and a ``cell_weights(validity)`` method serves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import InputError

DEFAULT_CLEARANCE_WEIGHT = 2.0
OBJECTIVES = ("clearance", "length")


class Objective:
    """Base of the objectives: a name and a weight per component cell.

    Attributes
    ----------
    name : str
        The name a :class:`~sgpgrid.planning.Plan` records (``Plan.objective``).
    """

    name = "objective"

    def cell_weights(self, validity) -> np.ndarray:
        """The weight (float32, at least 1) of each cell of ``validity.component``."""
        raise NotImplementedError

    @property
    def key(self) -> str:
        """A short name with the parameters (two objectives with one key weigh every cell
        alike): names stored roadmaps and the weights a validity keeps."""
        return self.name


@dataclass(frozen=True)
class ClearanceObjective(Objective):
    """Length plus a penalty for low clearance: ``integral (1 + k / clearance) ds``.

    Parameters
    ----------
    weight : float
        ``k``, at least 0 (0 is the length alone).
    """

    weight: float = DEFAULT_CLEARANCE_WEIGHT
    name = "clearance"

    def __post_init__(self):
        weight = self.weight
        if isinstance(weight, bool) or not isinstance(weight, (int, float, np.number)):
            raise InputError(f"clearance_weight must be a number, got {weight!r}")
        if not (math.isfinite(weight) and weight >= 0):
            raise InputError(f"clearance_weight must be finite and >= 0, got {weight!r}")
        object.__setattr__(self, "weight", float(weight))

    def cell_weights(self, validity) -> np.ndarray:
        clearance = validity.component.clearance
        # float32, like the clearance: a component of a 41^6 grid has 24 M cells
        return (1.0 + self.weight / np.maximum(clearance, 1.0)).astype(np.float32)

    @property
    def key(self) -> str:
        return f"clearance_w{self.weight:g}"


@dataclass(frozen=True)
class LengthObjective(Objective):
    """The length alone, in cell widths: ``integral 1 ds``."""

    name = "length"

    def cell_weights(self, validity) -> np.ndarray:
        return validity.unit_weights


def as_objective(objective, clearance_weight: float = DEFAULT_CLEARANCE_WEIGHT) -> Objective:
    """The objective ``objective`` names (``clearance_weight`` is the clearance one's ``k``),
    or ``objective`` itself if it is an objective object.

    Raises
    ------
    InputError
        If ``objective`` is neither a known name nor an objective, or the weight is invalid.
    """
    if isinstance(objective, str):
        if objective == "clearance":
            return ClearanceObjective(clearance_weight)
        if objective == "length":
            return LengthObjective()
        raise InputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if callable(getattr(objective, "cell_weights", None)) and hasattr(objective, "name"):
        return objective
    raise InputError(
        f"objective must be one of {', '.join(OBJECTIVES)} or an Objective, got {objective!r}"
    )

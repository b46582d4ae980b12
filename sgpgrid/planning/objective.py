"""What a planner minimises, chosen by name: ``"margin"`` (the default), ``"clearance"`` (the
paper's cost) or ``"length"``.

An objective here is a weight per component cell; a motion's value is the integral of the
weight of the cells it crosses, ``integral w(s) ds`` with ``s`` the arc length in cell widths
(index space, the paper's metric), and a path's value is the sum over its motions
(docs/model.md section 9). The motion check integrates it as it walks the cells, so checking
and costing a motion is one pass.

* ``"margin"``: ``w = 1 + k / m``, ``m`` the singularity margin ``1 / ||K_n^-1||`` at the
  cell's node (docs/model.md 14.1) and ``k`` the margin weight: length plus a penalty for
  passing near a singularity, ``integral (1 + k / margin) ds``. The margin is unit-free and
  does not depend on the grid, so the penalty means the same at any resolution (a cell's
  clearance, counted in cell widths, is 1 for most cells at the paper's resolution). The
  node margins are computed once per validity, in floats: they guide the search, and the
  certificate of each motion, not the weight, is the claim.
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
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import InputError

DEFAULT_CLEARANCE_WEIGHT = 2.0
DEFAULT_MARGIN_WEIGHT = 0.3  # tuned on the Eq. 17 grid (docs/benchmarks.md, path planning)
MARGIN_FLOOR = 1e-6  # node margins below this (singular to rounding) weigh as this
OBJECTIVES = ("margin", "clearance", "length")
DEFAULT_OBJECTIVE = "margin"


class Objective(ABC):
    """Base of the objectives: a name and a weight per component cell.

    Attributes
    ----------
    name : str
        The name a :class:`~sgpgrid.planning.Plan` records (``Plan.objective``).
    """

    name = "objective"

    @abstractmethod
    def cell_weights(self, validity) -> np.ndarray:
        """The weight (float32, at least 1) of each cell of ``validity.component``."""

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
        object.__setattr__(self, "weight", _weight(self.weight, "clearance_weight"))

    def cell_weights(self, validity) -> np.ndarray:
        clearance = validity.component.clearance
        # float32, like the clearance: a component of a 41^6 grid has 24 M cells
        return (1.0 + self.weight / np.maximum(clearance, 1.0)).astype(np.float32)

    @property
    def key(self) -> str:
        return f"clearance_w{self.weight:g}"


@dataclass(frozen=True)
class MarginObjective(Objective):
    """Length plus a penalty for a low singularity margin: ``integral (1 + k / margin) ds``,
    the margin taken at each cell's node.

    Parameters
    ----------
    weight : float
        ``k``, at least 0 (0 is the length alone). The margin of the paper's mechanism is
        at most about 0.5: with ``k = 0.3`` a cell of margin 0.3 costs 2 per cell width
        and one of margin 0.03 costs 11.
    """

    weight: float = DEFAULT_MARGIN_WEIGHT
    name = "margin"

    def __post_init__(self):
        object.__setattr__(self, "weight", _weight(self.weight, "margin_weight"))

    def cell_weights(self, validity) -> np.ndarray:
        margins = np.maximum(validity.cell_margins, MARGIN_FLOOR)
        return (1.0 + self.weight / margins).astype(np.float32)

    @property
    def key(self) -> str:
        return f"margin_w{self.weight:g}"


@dataclass(frozen=True)
class LengthObjective(Objective):
    """The length alone, in cell widths: ``integral 1 ds``."""

    name = "length"

    def cell_weights(self, validity) -> np.ndarray:
        return validity.unit_weights


def as_objective(
    objective,
    clearance_weight: float = DEFAULT_CLEARANCE_WEIGHT,
    margin_weight: float = DEFAULT_MARGIN_WEIGHT,
) -> Objective:
    """The objective ``objective`` names (``clearance_weight`` and ``margin_weight`` are the
    clearance and margin objectives' ``k``), or ``objective`` itself if it is an objective
    object.

    Raises
    ------
    InputError
        If ``objective`` is neither a known name nor an objective, or a weight is invalid
        (both are checked, whichever objective is named).
    """
    clearance_weight = _weight(clearance_weight, "clearance_weight")
    margin_weight = _weight(margin_weight, "margin_weight")
    if isinstance(objective, str):
        if objective == "margin":
            return MarginObjective(margin_weight)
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


def _weight(weight, name: str) -> float:
    if isinstance(weight, bool) or not isinstance(weight, (int, float, np.number)):
        raise InputError(f"{name} must be a number, got {weight!r}")
    if not (math.isfinite(weight) and weight >= 0):
        raise InputError(f"{name} must be finite and >= 0, got {weight!r}")
    return float(weight)

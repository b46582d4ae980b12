"""The planning space: a validity checker and motion validator joined to an objective.

This is the whole interface the search consumes (the roadmap, the lattice guide, smoothing
and the anytime loop of :mod:`sgpgrid.planning.search`), as OMPL's planners consume a
``SpaceInformation`` and an ``OptimizationObjective``: none of them knows the store. A
:class:`~sgpgrid.planning.Planner` builds one from a workspace; another validity (any object
with :class:`~sgpgrid.planning.Validity`'s interface) or another objective (see
:mod:`sgpgrid.planning.objective`) is swapped in here.
"""

from __future__ import annotations

import numpy as np


class PlanningSpace:
    """A :class:`~sgpgrid.planning.Validity` and an objective, as one interface.

    Parameters
    ----------
    validity : Validity
        State validity, motion validity, sampling and metric of one component.
    objective : Objective
        What a path costs (:func:`~sgpgrid.planning.objective.as_objective`).

    Attributes
    ----------
    weights : float32 ndarray
        The objective's weight of each component cell.
    """

    def __init__(self, validity, objective):
        self.validity = validity
        self.objective = objective
        own = getattr(validity, "cell_weights", None)  # a Validity keeps them per objective
        weights = own(objective) if own is not None else objective.cell_weights(validity)
        self.weights = np.ascontiguousarray(weights, np.float32)

    # the validity's answers, unchanged --------------------------------------------------------
    @property
    def component(self):
        return self.validity.component

    @property
    def aspect(self) -> int:
        return self.validity.aspect

    @property
    def samples_per_cell(self) -> float:
        return self.validity.samples_per_cell

    @property
    def certified(self) -> bool:
        return self.validity.certified

    @property
    def min_margin(self) -> float:
        return self.validity.min_margin

    @property
    def motion_rule(self) -> tuple:
        return self.validity.motion_rule

    @property
    def geometry(self) -> tuple:
        return self.validity.geometry

    def is_valid(self, pose) -> bool:
        return self.validity.is_valid(pose)

    def is_valid_batch(self, poses) -> np.ndarray:
        return self.validity.is_valid_batch(poses)

    def motion_valid(self, a, b) -> bool:
        return self.validity.motion_valid(a, b)

    def margin_batch(self, poses) -> np.ndarray:
        return self.validity.margin_batch(poses)

    def cell_poses(self, positions) -> np.ndarray:
        return self.validity.cell_poses(positions)

    def to_index(self, poses) -> np.ndarray:
        return self.validity.to_index(poses)

    # motions under the objective ---------------------------------------------------------------
    def cost(self, a, b) -> float:
        """The objective's value of the motion ``a -> b``; inf if it is invalid."""
        return self.validity.cost(a, b, self.weights)

    def check_edges(self, nodes, first, second) -> np.ndarray:
        """:meth:`cost` of every motion ``nodes[first[e]] -> nodes[second[e]]`` (one batch)."""
        return self.validity.check_edges(nodes, first, second, self.weights)

    def check_path(self, path):
        """The cost (under the objective) and the margin's proven lower bound of each step
        ``path[i] -> path[i + 1]``: ``(costs, margins)``."""
        return self.validity.check_path(path, self.weights)

    def motion_check_arguments(self) -> tuple:
        """The motion check's kernel arguments after the two poses (with these weights)."""
        return self.validity.motion_check_arguments(self.weights)

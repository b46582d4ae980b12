"""The result of an OMPL solve as sgpgrid's :class:`~sgpgrid.planning.result.Plan`, its steps
certified again under sgpgrid's validity for their margin bound."""

from __future__ import annotations

import math

import numpy as np

from sgpgrid.planning.result import Plan


def plan_of(setup, path: np.ndarray, cost: float, budget, history) -> Plan:
    """The outcome of an OMPL solve as a :class:`Plan` (see :func:`sgpgrid.planning.ompl.solve`
    for what OMPL lacks); ``budget`` gives the elapsed seconds and the samples."""
    space = setup.space
    k = path.shape[0]
    certified, margin, margins = False, math.nan, np.full(k, np.nan)
    if space is not None:
        validity = space.validity
        legs, det_b = validity.mechanism.ik(path), validity.mechanism.det_b(path)
        clearance = validity.clearance(path)
        steps = np.diff(validity.to_index(path), axis=0)
        component, aspect = int(validity.component.id), int(validity.aspect)
        certified, margin, margins = _certificate(validity, path)
    else:
        legs, det_b, clearance = np.full((k, 6), np.nan), np.full(k, np.nan), np.full(k, np.nan)
        steps = np.diff(path, axis=0)
        component = aspect = 0
    first, best = history[0], history[-1]
    return Plan(
        path=path,
        legs=legs,
        det_b=det_b,
        clearance=clearance,
        waypoints=path.copy(),
        length=float(np.linalg.norm(steps, axis=1).sum()),
        objective=setup.objective_name,
        objective_value=cost,
        first_path_seconds=float(first[0]),
        seconds=budget.elapsed(),
        samples=budget.samples(),
        first_path_samples=int(first[1]),
        best_samples=int(best[1]),
        smoothed=False,
        component=component,
        aspect=aspect,
        seed=setup.seed,
        planner=f"ompl:{setup.planner_name}",
        history=history,
        certified=certified,
        margin=margin,
        margins=margins,
        min_margin=float(getattr(space.validity, "min_margin", 0.0)) if space else 0.0,
    )


def _certificate(validity, path: np.ndarray):
    """``(certified, margin, margins)`` of OMPL's path under sgpgrid's validity: each step was
    passed by its motion validator, and is certified again here for its margin bound."""
    margins = validity.margin_batch(path)
    if not getattr(validity, "certified", False):
        return False, math.nan, margins
    if path.shape[0] < 2:
        bound = validity.motion_margin(path[0], path[0])
        return bool(bound > 0), float(bound), margins
    costs, bounds = validity.check_path(path)
    certified = bool(np.all(np.isfinite(costs)))
    return certified, float(np.min(bounds)) if certified else math.nan, margins

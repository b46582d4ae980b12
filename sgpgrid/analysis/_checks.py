"""Argument checks shared by the analyses: each raises an :class:`~sgpgrid.errors.InputError`
naming the argument, so a bad call never surfaces as a bare ``TypeError`` from numpy."""

from __future__ import annotations

import numpy as np

from sgpgrid.errors import InputError
from sgpgrid.model.mechanism import Mechanism
from sgpgrid.workspace.workspace import Workspace, open_workspace


def check_mechanism(mechanism) -> Mechanism:
    """``mechanism`` itself, if it is a :class:`~sgpgrid.Mechanism`."""
    if not isinstance(mechanism, Mechanism):
        raise InputError(f"mechanism must be a sgpgrid.Mechanism, got {type(mechanism).__name__}")
    return mechanism


def check_aspect(aspect) -> int:
    """``aspect`` as an int, if it is +1 or -1 (an integer, not a bool)."""
    if (
        isinstance(aspect, bool)
        or not isinstance(aspect, int | np.integer)
        or aspect not in (1, -1)
    ):
        raise InputError(f"aspect must be +1 or -1, got {aspect!r}")
    return int(aspect)


def as_workspace(workspace) -> Workspace:
    """A :class:`~sgpgrid.Workspace`, or the one at a store location (``open_workspace``)."""
    if isinstance(workspace, Workspace):
        return workspace
    return open_workspace(workspace)


def bounds_pairs(bounds, count: int, name: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``count`` finite ``(lower, upper)`` pairs as the tuples of lowers and of uppers."""
    try:
        box = np.asarray(bounds)
        if box.dtype.kind not in "iuf":
            raise TypeError
        box = box.astype(float)
    except (TypeError, ValueError):
        box = None
    if box is None or box.shape != (count, 2):
        raise InputError(f"{name} must be {count} (lower, upper) pairs of numbers, got {bounds!r}")
    if not np.all(np.isfinite(box)):
        raise InputError(f"{name} must be finite, got {bounds!r}")
    if np.any(box[:, 0] >= box[:, 1]):
        raise InputError(f"{name}: each lower bound must be below its upper bound, got {bounds!r}")
    return tuple(float(v) for v in box[:, 0]), tuple(float(v) for v in box[:, 1])

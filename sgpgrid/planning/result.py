"""The result of a planning query, with its trajectory in task and joint space."""

from __future__ import annotations

import csv
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from sgpgrid.errors import SgpgridError

_AXES = ("x", "y", "z", "alpha", "beta", "gamma")


@dataclass(frozen=True, eq=False)
class Plan:
    """A singularity-free trajectory from start to goal: one result type for every planner.

    Attributes
    ----------
    path : (k, 6) ndarray
        Poses (radians) from the start to the goal, both exact. sgpgrid's planner returns
        it densely validated (at least 10 poses per cell width, each step a valid motion);
        the OMPL adapter returns OMPL's waypoints, each step a motion its validator passed.
    legs : (k, 6) ndarray
        Leg lengths along the path (joint space).
    det_b : (k,) ndarray
        det B (paper Eq. 11) along the path; one sign throughout.
    clearance : (k,) ndarray
        Clearance (cell widths) of the cell holding each pose.
    waypoints : (w, 6) ndarray
        Start, the roadmap nodes used, goal.
    length : float
        Length of ``path`` in cell widths (index space).
    objective : str
        The objective's name: ``"clearance"`` (length plus the clearance penalty, the
        paper's cost) or ``"length"``.
    objective_value : float
        The objective's value of ``path`` (for ``"length"``, ``length``).
    first_path_seconds, seconds : float
        When the first path was found and when the search ended, in seconds from its start
        (smoothing comes after; for the OMPL adapter, the whole call).
    samples, first_path_samples, best_samples : int
        Samples drawn by the query in total, when the first path was found, when the best
        was (0: the direct motion or the lattice guide gave it).
    smoothed : bool
        True if ``path`` is the cubic spline; False if the piecewise-linear path.
    component, aspect : int
        The component planned in and its aspect.
    seed : int
        The seed of the sampler: the same seed and budget give the same path.
    planner : str
        ``"sgpgrid"``, or ``"ompl:<planner>"`` for the OMPL adapter.
    history : list of (seconds, samples, objective value)
        Every improvement of the best waypoint path during the search (``path`` is the last
        one smoothed, so its value may differ slightly from the last entry's).

    Examples
    --------
    >>> import tempfile, numpy as np, sgpgrid
    >>> from sgpgrid import paper
    >>> grid = sgpgrid.Grid(*zip(*paper.PATH_BOUNDS), 7)
    >>> ws = sgpgrid.build_workspace(
    ...     sgpgrid.Mechanism.paper(), grid, tempfile.mkdtemp() + "/ws.zarr",
    ...     stages=("label", "clearance"), progress=False)
    >>> planner = sgpgrid.Planner(ws, ws.largest_component(1), seed=0, progress=False)
    >>> start, goal = planner.validity.cell_poses([0, len(planner.validity.component) - 1])
    >>> result = planner.solve(start, goal, time_limit=0)
    >>> result.objective, result.planner, result.path.shape[1]
    ('clearance', 'sgpgrid', 6)
    >>> bool(np.array_equal(result.path[0], start) and np.array_equal(result.path[-1], goal))
    True
    >>> bool(result.objective_value >= result.length > 0)
    True
    >>> sorted(result.summary())[:4]
    ['aspect', 'best_samples', 'component', 'first_path_samples']
    """

    path: np.ndarray
    legs: np.ndarray
    det_b: np.ndarray
    clearance: np.ndarray
    waypoints: np.ndarray
    length: float
    objective: str
    objective_value: float
    first_path_seconds: float
    seconds: float
    samples: int
    first_path_samples: int
    best_samples: int
    smoothed: bool
    component: int
    aspect: int
    seed: int
    planner: str = "sgpgrid"
    history: list = field(default_factory=list)

    @property
    def min_clearance(self) -> float:
        """The smallest clearance along the path (NaN if none is known)."""
        known = self.clearance[np.isfinite(self.clearance)]
        return float(known.min()) if known.size else float("nan")

    def summary(self) -> dict:
        """The scalar figures, as a JSON-ready dict."""
        fields = asdict(self)
        for name in ("path", "legs", "det_b", "clearance", "waypoints", "history"):
            fields.pop(name)
        fields["min_clearance"] = self.min_clearance
        fields["points"] = int(self.path.shape[0])
        fields["via_points"] = int(self.waypoints.shape[0] - 2)
        return fields

    def to_json(self, path) -> Path:
        """Write the figures and every array as JSON; return the path."""
        data = self.summary()
        data.update(
            path=self.path.tolist(),
            legs=self.legs.tolist(),
            det_b=self.det_b.tolist(),
            clearance=self.clearance.tolist(),
            waypoints=self.waypoints.tolist(),
            history=[list(h) for h in self.history],
        )
        return _write(path, json.dumps(data, indent=1) + "\n")

    def to_csv(self, path) -> Path:
        """Write one row per pose: step, pose (radians), legs, det B, clearance."""
        path = Path(path)
        header = ["step", *_AXES, *(f"leg{i}" for i in range(1, 7)), "det_b", "clearance"]
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(path, "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(header)
                for i in range(self.path.shape[0]):
                    row = [i, *self.path[i], *self.legs[i], self.det_b[i], self.clearance[i]]
                    writer.writerow([repr(float(v)) if j else v for j, v in enumerate(row)])
        except OSError as exc:
            raise SgpgridError(f"cannot write {path}: {exc.strerror}") from None
        return path


def _write(path, text: str) -> Path:
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    except OSError as exc:
        raise SgpgridError(f"cannot write {path}: {exc.strerror}") from None
    return path

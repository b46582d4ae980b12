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
    """A singularity-free trajectory from start to goal.

    Attributes
    ----------
    path : (k, 6) ndarray
        Poses (radians) from the start to the goal, both exact; densely validated.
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
    cost : float
        Roadmap cost of the waypoint path (length plus the clearance penalty).
    first_path_seconds, seconds : float
        When the first path was found; total time of the query.
    iterations, first_path_iteration, best_iteration : int
        Samples drawn in total, when the first path was found, when the best was.
    smoothed : bool
        True if ``path`` is the cubic spline; False if the piecewise-linear path.
    component, aspect : int
        The component planned in and its aspect.
    history : list of (seconds, iteration, cost)
        Every improvement of the best cost.
    """

    path: np.ndarray
    legs: np.ndarray
    det_b: np.ndarray
    clearance: np.ndarray
    waypoints: np.ndarray
    length: float
    cost: float
    first_path_seconds: float
    seconds: float
    iterations: int
    first_path_iteration: int
    best_iteration: int
    smoothed: bool
    component: int
    aspect: int
    history: list = field(default_factory=list)

    @property
    def min_clearance(self) -> float:
        return float(np.nanmin(self.clearance)) if self.clearance.size else float("nan")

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

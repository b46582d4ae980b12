"""Uniform grids over pose space (docs/model.md section 6): nodes, cells, lookup, volumes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import GridError

AXES = ("x", "y", "z", "alpha", "beta", "gamma")


@dataclass(frozen=True, eq=False)
class Grid:
    """A uniform grid of nodes; each node is the centre of its cell (docs/model.md 6).

    Parameters
    ----------
    lower, upper : sequence of float
        Bounds per axis: 6 for a full pose grid (x, y, z, alpha, beta, gamma; angles in
        radians), or 3 for a fixed-orientation position grid.
    n : int or sequence of int
        Nodes per axis (>= 2), one for all axes or one per axis.
    orientation : sequence of 3 floats, optional
        The fixed orientation (radians) of a 3-axis grid; default ``(0, 0, 0)``.

    Notes
    -----
    Node ``k`` of an axis is at ``lo + k (hi - lo) / (n - 1)``; a cell is the box of that width
    centred on its node, so cells at the bounds stick out by half a width, as in the paper.
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    n: tuple[int, ...]
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        lower = tuple(float(v) for v in np.atleast_1d(self.lower))
        upper = tuple(float(v) for v in np.atleast_1d(self.upper))
        if len(lower) not in (3, 6) or len(upper) != len(lower):
            raise GridError(
                f"a grid has 3 or 6 axes; got bounds of lengths {len(lower)}, {len(upper)}"
            )
        counts = np.atleast_1d(np.asarray(self.n))
        if counts.size == 1:
            counts = np.repeat(counts, len(lower))
        if counts.size != len(lower) or not np.all(counts == np.round(counts)):
            raise GridError(f"n must be one integer or {len(lower)} integers, got {self.n!r}")
        n = tuple(int(v) for v in counts)
        for axis, lo, hi, k in zip(AXES, lower, upper, n, strict=False):
            if not (np.isfinite(lo) and np.isfinite(hi)):
                raise GridError(f"axis {axis}: bounds must be finite")
            if lo >= hi:
                raise GridError(f"axis {axis}: lower bound {lo} must be below upper bound {hi}")
            if not np.isfinite(hi - lo):
                raise GridError(f"axis {axis}: the range {hi - lo} is not a finite number")
            if k < 2:
                raise GridError(f"axis {axis}: n must be at least 2, got {k}")
        orientation = tuple(float(v) for v in self.orientation)
        if len(orientation) != 3:
            raise GridError("orientation must have three angles")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "n", n)
        object.__setattr__(self, "orientation", orientation)

    # -- shape ------------------------------------------------------------------------------
    @property
    def ndim(self) -> int:
        return len(self.n)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.n

    @property
    def size(self) -> int:
        return int(np.prod(self.n, dtype=np.int64))

    @property
    def axes(self) -> tuple[str, ...]:
        return AXES[: self.ndim]

    @property
    def spacing(self) -> np.ndarray:
        """Cell width per axis."""
        return (np.array(self.upper) - np.array(self.lower)) / (np.array(self.n) - 1)

    @property
    def cell_volume(self) -> float:
        """Volume of one cell in position space (x, y, z widths only)."""
        return float(np.prod(self.spacing[:3]))

    def nodes(self, axis: int) -> np.ndarray:
        """Coordinates of every node along ``axis`` (the values the kernels evaluate)."""
        lo, hi, k = self.lower[axis], self.upper[axis], self.n[axis]
        return lo + np.arange(k) * ((hi - lo) / (k - 1))

    # -- node <-> pose ----------------------------------------------------------------------
    def pose(self, index) -> np.ndarray:
        """The 6-D pose(s) at node index(es) ``(..., ndim)``."""
        idx = np.asarray(index, dtype=np.int64)
        if idx.shape[-1:] != (self.ndim,):
            raise GridError(f"a node index has {self.ndim} components, got shape {idx.shape}")
        if np.any(idx < 0) or np.any(idx >= np.array(self.n)):
            raise GridError(f"node index {idx.tolist()} is outside the grid of shape {self.n}")
        coords = np.stack([self.nodes(a)[idx[..., a]] for a in range(self.ndim)], axis=-1)
        if self.ndim == 3:
            fixed = np.broadcast_to(np.array(self.orientation), coords.shape[:-1] + (3,))
            coords = np.concatenate([coords, fixed], axis=-1)
        return coords

    def nearest_node(self, pose) -> tuple[int, ...]:
        """Index of the cell containing ``pose`` (6-D; a 3-D grid also accepts 3 values).

        Raises
        ------
        GridError
            If the pose lies outside the grid's cells (bounds plus half a cell).
        """
        p = np.asarray(pose, dtype=float).ravel()
        if p.size not in (self.ndim, 6):
            raise GridError(f"a pose has 6 components (or {self.ndim}), got {p.size}")
        coords = p[: self.ndim]
        if self.ndim == 3 and p.size == 6 and not np.allclose(p[3:], self.orientation, atol=1e-9):
            raise GridError(
                f"pose orientation {p[3:].tolist()} differs from the grid's fixed "
                f"orientation {list(self.orientation)}"
            )
        k = np.rint((coords - np.array(self.lower)) / self.spacing).astype(np.int64)
        if np.any(k < 0) or np.any(k >= np.array(self.n)) or not np.all(np.isfinite(coords)):
            outside = [
                f"{AXES[a]}={coords[a]:.6g} not in [{self.lower[a]:.6g}, {self.upper[a]:.6g}]"
                for a in range(self.ndim)
                if not 0 <= k[a] < self.n[a]
            ]
            raise GridError("pose outside the grid: " + ", ".join(outside))
        return tuple(int(v) for v in k)

    # -- serialisation ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "lower": list(self.lower),
            "upper": list(self.upper),
            "n": list(self.n),
            "orientation": list(self.orientation),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Grid:
        return cls(
            data["lower"], data["upper"], data["n"], tuple(data.get("orientation", (0,) * 3))
        )

    def __eq__(self, other) -> bool:
        return isinstance(other, Grid) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.lower, self.upper, self.n, self.orientation))

"""The Stewart-Gough mechanism (docs/model.md, sections 1-4) and its typed public layer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid import paper
from sgpgrid.model import direct_kinematics as _dk
from sgpgrid.model._kernels import kinematics as _k
from sgpgrid.model.octahedral import Octahedral, detect_octahedral

_FLOAT = np.float64


@dataclass(frozen=True, eq=False)
class Mechanism:
    """A 6-DOF Stewart-Gough platform: six base anchors, six platform anchors, leg limits.

    Parameters
    ----------
    base : array_like, shape (6, 3)
        Base anchor of each leg in frame {O}, in leg order.
    platform : array_like, shape (6, 3)
        Platform anchor of each leg in frame {M}, in leg order.
    leg_min, leg_max : float
        Open interval of admissible leg lengths (paper Eq. 16).
    name : str, optional
        A label stored with workspaces.

    Notes
    -----
    Any 6-6, 6-3 or 3-3 geometry is accepted. When three distinct platform and three distinct
    base anchors are each shared by two legs in the octahedral pattern, a closed form of det K
    (docs/model.md, section 5) is used in the grid kernels; its scale is calibrated against the
    general 6 x 6 determinant at construction, so both give the same states.
    """

    base: np.ndarray
    platform: np.ndarray
    leg_min: float = paper.LEG_LIMITS[0]
    leg_max: float = paper.LEG_LIMITS[1]
    name: str = "custom"

    def __post_init__(self):
        base = np.ascontiguousarray(self.base, dtype=_FLOAT)
        platform = np.ascontiguousarray(self.platform, dtype=_FLOAT)
        for label, arr in (("base", base), ("platform", platform)):
            if arr.shape != (6, 3):
                raise ValueError(f"{label} anchors must have shape (6, 3), got {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{label} anchors must be finite")
        leg_min, leg_max = float(self.leg_min), float(self.leg_max)
        if not (0.0 <= leg_min < leg_max and np.isfinite(leg_max)):
            raise ValueError(f"need 0 <= leg_min < leg_max, got {leg_min} and {leg_max}")
        base.setflags(write=False)
        platform.setflags(write=False)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "platform", platform)
        object.__setattr__(self, "leg_min", leg_min)
        object.__setattr__(self, "leg_max", leg_max)

    @property
    def octahedral(self) -> Octahedral | None:
        """Closed-form data if this is a 3-3 (octahedral) mechanism, else None (lazy)."""
        if "_octahedral" not in self.__dict__:
            object.__setattr__(self, "_octahedral", detect_octahedral(self.base, self.platform))
        return self.__dict__["_octahedral"]

    @classmethod
    def paper(cls) -> Mechanism:
        """The paper's symmetric 3-3 platform (Eq. 15) with the leg limits of Eq. 16."""
        base, platform = paper.anchors()
        return cls(base, platform, *paper.LEG_LIMITS, name="paper33")

    # -- kinematics -------------------------------------------------------------------------
    def ik(self, poses) -> np.ndarray:
        """Leg lengths of pose(s) ``(..., 6)`` (radians) -> ``(..., 6)``."""
        flat, shape = _as_pose_batch(poses)
        out = np.empty((flat.shape[0], 6))
        _k.ik_batch(flat, self.base, self.platform, out)
        return out.reshape(shape + (6,))

    def det_b(self, poses) -> np.ndarray:
        """det B, the parallel Jacobian with respect to the Euler angles (paper Eq. 11)."""
        flat, shape = _as_pose_batch(poses)
        out = np.empty(flat.shape[0])
        _k.det_b_batch(flat, self.base, self.platform, out)
        return out.reshape(shape)

    def det_k(self, poses) -> tuple[np.ndarray, np.ndarray]:
        """det K (twist Jacobian, docs/model.md 3) and its Hadamard bound, for poses (..., 6)."""
        flat, shape = _as_pose_batch(poses)
        det = np.empty(flat.shape[0])
        bound = np.empty(flat.shape[0])
        _k.det_k_batch(flat, self.base, self.platform, det, bound)
        return det.reshape(shape), bound.reshape(shape)

    def state(self, poses) -> np.ndarray:
        """int8 cell state of pose(s): +1 / -1 aspect inside the leg limits, 0 otherwise."""
        flat, shape = _as_pose_batch(poses)
        out = np.empty(flat.shape[0], dtype=np.int8)
        _k.state_batch(flat, self.base, self.platform, self.leg_min, self.leg_max, out)
        return out.reshape(shape)

    # -- direct kinematics (docs/model.md section 10) ---------------------------------------
    def dk(self, legs) -> np.ndarray | list[np.ndarray]:
        """Every real direct-kinematics solution with z > 0 (3-3 mechanisms only).

        Parameters
        ----------
        legs : array_like, shape (6,) or (m, 6)
            Leg lengths (positive, finite); a 2-D array is a batch.

        Returns
        -------
        ndarray, shape (k, 6), or a list of m of them
            Poses ``(x, y, z, alpha, beta, gamma)`` (radians) with the platform origin above
            the plane of the base points (z > 0 for a base in z = 0), sorted by z; ``(0, 6)``
            when the legs admit no assembly. Leg limits are not applied.

        Raises
        ------
        NotOctahedralError
            If the mechanism is not a 3-3 (octahedral) one.
        LegsError
            Bad shape, NaN or inf, or non-positive legs.

        See Also
        --------
        sgpgrid.model.direct_kinematics.direct_kinematics : both sides of the plane, counts.
        """
        if "_dk_pattern" not in self.__dict__:  # cached like `octahedral` (frozen dataclass)
            pattern = _dk.octahedral_pattern(self.base, self.platform)
            object.__setattr__(self, "_dk_pattern", pattern)
        pattern = self.__dict__["_dk_pattern"]
        return _dk.direct_kinematics(self.base, self.platform, legs, pattern=pattern)

    def dk_near(self, legs, guess, *, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
        """The direct-kinematics solution near ``guess``, by damped Newton (any geometry).

        Parameters
        ----------
        legs : array_like, shape (6,)
            Leg lengths.
        guess : array_like, shape (6,)
            Starting pose ``(x, y, z, alpha, beta, gamma)``, radians.
        tol : float
            Converged when every leg is within ``tol`` of ``legs``.
        max_iter : int
            Newton iterations at most.

        Returns
        -------
        ndarray, shape (6,)
            The pose, beta in [-pi/2, pi/2], alpha and gamma in (-pi, pi].

        Raises
        ------
        DKConvergenceError
            If Newton does not converge from ``guess``.
        LegsError
            Bad shapes, NaN or inf, non-positive legs or tolerances.
        """
        return _dk.dk_near(self.base, self.platform, legs, guess, tol=tol, max_iter=max_iter)

    # -- serialisation ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "base": self.base.tolist(),
            "platform": self.platform.tolist(),
            "leg_min": self.leg_min,
            "leg_max": self.leg_max,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Mechanism:
        return cls(data["base"], data["platform"], data["leg_min"], data["leg_max"], data["name"])

    def __eq__(self, other) -> bool:
        return isinstance(other, Mechanism) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.base.tobytes(), self.platform.tobytes(), self.leg_min, self.leg_max))


def aspect(mechanism: Mechanism, poses) -> np.ndarray:
    """int8 state of pose(s) (docs/model.md 4): sign of det K, 0 if singular or a leg is out.

    The sign of det K, not det B, so that poses at beta = +-90 degrees (gimbal lock of the
    Euler angles) get a defined state; ``|det K| <= 1e-9 * prod |K_i|`` counts as singular.
    """
    return mechanism.state(poses)


def _as_pose_batch(poses) -> tuple[np.ndarray, tuple[int, ...]]:
    arr = np.asarray(poses, dtype=_FLOAT)
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise ValueError(f"poses must have shape (6,) or (..., 6), got {arr.shape}")
    shape = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, 6)), shape

"""The Stewart-Gough mechanism (docs/model.md, sections 1-4) and its typed public layer.

Importing this module loads numpy only: the Numba kernels are imported on the first
kinematic call, so configurations, workspaces and the command line can name a mechanism
without paying for the compiler.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid import paper
from sgpgrid.errors import InputError, MechanismError
from sgpgrid.model import families
from sgpgrid.model.geometry import checked_anchors, checked_leg_limits, degeneracy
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

    Raises
    ------
    MechanismError
        For anchors that are not a finite ``(6, 3)`` array, leg limits that are not
        ``0 < leg_min < leg_max < inf``, or a geometry singular at every pose (see
        :func:`degeneracy`).

    Notes
    -----
    Any 6-6, 6-3 or 3-3 geometry that is not singular at every pose is accepted. When three
    distinct platform and three distinct base anchors are each shared by two legs in the
    octahedral pattern, a closed form of det K (docs/model.md, section 5) is used in the grid
    kernels; its scale is calibrated against the general 6 x 6 determinant on first use, so
    both give the same states.

    Poses are ``(x, y, z, alpha, beta, gamma)`` with the angles in radians,
    ``R = Rz(alpha) Ry(beta) Rx(gamma)`` (paper Eq. 2). The kinematic methods take one pose
    ``(6,)`` or a batch ``(..., 6)`` and keep the batch's leading shape.

    Examples
    --------
    The paper's platform at its pose px1 (paper Eqs. 23-24): leg lengths, the aspect (the
    sign of det K) and the cell state (the aspect where every leg is inside its limits):

    >>> import numpy as np
    >>> from sgpgrid import Mechanism, paper
    >>> mech = Mechanism.paper()
    >>> mech.ik(paper.PX1).round(2)
    array([2.  , 1.21, 1.03, 1.12, 1.56, 1.17])
    >>> int(mech.aspect(paper.PX1)), int(mech.state(paper.PX1))
    (-1, -1)

    A batch keeps its shape; the state is 0 where a leg leaves its limits, whatever the
    aspect:

    >>> poses = np.array([paper.P1, paper.PX1, [0.0, 0.0, 3.0, 0.0, 0.0, 0.0]])
    >>> mech.aspect(poses), mech.state(poses)
    (array([ 1, -1,  1], dtype=int8), array([ 1, -1,  0], dtype=int8))

    Any geometry that is not singular at every pose is accepted, and its limits are kept:

    >>> base = [[np.cos(a), np.sin(a), 0.0] for a in np.arange(6) + 0.3]
    >>> hexapod = Mechanism(base, 0.5 * np.array(base)[::-1], 0.5, 2.0, name="hexapod")
    >>> hexapod.leg_min, hexapod.leg_max, hexapod.octahedral is None
    (0.5, 2.0, True)
    >>> Mechanism.from_dict(hexapod.to_dict()) == hexapod
    True
    """

    base: np.ndarray
    platform: np.ndarray
    leg_min: float = paper.LEG_LIMITS[0]
    leg_max: float = paper.LEG_LIMITS[1]
    name: str = "custom"

    def __post_init__(self):
        base, platform = (
            checked_anchors(self.base, "base"),
            checked_anchors(self.platform, "platform"),
        )
        leg_min, leg_max = checked_leg_limits(self.leg_min, self.leg_max)
        if not isinstance(self.name, str):
            raise MechanismError(f"name must be a string, got {type(self.name).__name__}")
        problem = degeneracy(base, platform)
        if problem:
            raise MechanismError(problem)
        base.setflags(write=False)
        platform.setflags(write=False)
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "platform", platform)
        object.__setattr__(self, "leg_min", leg_min)
        object.__setattr__(self, "leg_max", leg_max)

    @property
    def octahedral(self) -> Octahedral | None:
        """Closed-form data if this is a 3-3 (octahedral) mechanism, else None (lazy).

        Examples
        --------
        >>> from sgpgrid import Mechanism
        >>> round(Mechanism.paper().octahedral.scale, 9)
        1.0
        """
        if "_octahedral" not in self.__dict__:
            object.__setattr__(self, "_octahedral", detect_octahedral(self.base, self.platform))
        return self.__dict__["_octahedral"]

    @classmethod
    def paper(cls, *, base_size=None, platform_size=None, leg_limits=paper.LEG_LIMITS):
        """The paper's 3-3 platform (Eq. 15), optionally scaled (docs/model.md, section 16.1).

        ``base_size`` and ``platform_size`` are the equilateral triangles' sides (None: the
        paper's, 2 / 3**0.25 and 0.6 of it), ``leg_limits`` is ``(leg_min, leg_max)``; with no
        arguments, exactly the paper's platform and leg limits (Eq. 16). MechanismError for a
        size that is not a positive finite number or bad limits
        (:func:`sgpgrid.model.families.paper33_anchors`).

        Examples
        --------
        >>> from sgpgrid import Mechanism
        >>> mech = Mechanism.paper()
        >>> mech.name, mech.leg_min, mech.leg_max
        ('paper33', 0.917823, 2.134458)
        >>> big = Mechanism.paper(base_size=3.0, leg_limits=(1.0, 3.0))
        >>> float(abs(big.base[0, 0]) * 2), big.leg_max, big.octahedral is not None
        (3.0, 3.0, True)
        """
        base, platform = families.paper33_anchors(base_size, platform_size)
        return cls(base, platform, *families.leg_limits_pair(leg_limits), name="paper33")

    @classmethod
    def semi_regular(
        cls,
        base_radius,
        platform_radius,
        base_half_angle,
        platform_half_angle,
        leg_limits,
        *,
        name="semi_regular",
    ) -> Mechanism:
        """The semi-regular 6-6 hexapod: anchor pairs on two circles (docs/model.md, section 16.2).

        Base pairs centred at 0, 120 and 240 degrees, platform pairs at 60, 180 and 300, on
        circles of ``base_radius`` and ``platform_radius`` about the origins of {O} and {M};
        the half angles (radians, in [0, pi/3)) are half each pair's angular separation, and
        each platform anchor is joined to the nearer base anchor of the neighbouring pair
        (the formula: :func:`sgpgrid.model.families.semi_regular_anchors`). ``leg_limits`` is
        ``(leg_min, leg_max)``, ``name`` the label a workspace records. MechanismError for
        bad parameters or limits, or a geometry singular at every pose.

        Examples
        --------
        >>> import math
        >>> from sgpgrid import Mechanism
        >>> mech = Mechanism.semi_regular(1.0, 0.6, math.radians(10), math.radians(20), (0.8, 1.6))
        >>> mech.name, mech.octahedral is None, mech.base.shape
        ('semi_regular', True, (6, 3))
        >>> mech.ik([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).round(6)  # the home pose: all legs equal
        array([1.149247, 1.149247, 1.149247, 1.149247, 1.149247, 1.149247])
        """
        base, platform = families.semi_regular_anchors(
            base_radius, platform_radius, base_half_angle, platform_half_angle
        )
        return cls(base, platform, *families.leg_limits_pair(leg_limits), name=name)

    # -- kinematics -------------------------------------------------------------------------
    # ik, det_b, det_k, aspect and state raise InputError for poses that are not a finite
    # (..., 6) array of numbers; the message names the argument and the first bad entry.
    def ik(self, poses) -> np.ndarray:
        """Leg lengths of pose(s) ``(..., 6)`` (radians) -> ``(..., 6)`` (paper Eqs. 3-8).

        Examples
        --------
        >>> from sgpgrid import Mechanism
        >>> Mechanism.paper().ik([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).round(4)
        array([1.6599, 1.8192, 1.    , 1.3533, 1.6599, 1.1703])
        """
        flat, shape = _as_pose_batch(poses)
        out = np.empty((flat.shape[0], 6))
        _batch_kernel("ik", flat)(flat, self.base, self.platform, out)
        return out.reshape(shape + (6,))

    def det_b(self, poses) -> np.ndarray:
        """det B, the parallel Jacobian with respect to the Euler angles (paper Eq. 11).

        ``det B = 64 cos(beta) det K`` (docs/model.md 3.3), so it vanishes at gimbal lock.

        Examples
        --------
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> bool(mech.det_b(paper.P1) > 0), bool(mech.det_b(paper.PX1) < 0)
        (True, True)
        """
        flat, shape = _as_pose_batch(poses)
        out = np.empty(flat.shape[0])
        _batch_kernel("det_b", flat)(flat, self.base, self.platform, out)
        return out.reshape(shape)

    def det_k(self, poses) -> tuple[np.ndarray, np.ndarray]:
        """det K (twist Jacobian, docs/model.md 3) and its Hadamard bound, for poses (..., 6).

        Examples
        --------
        By Hadamard's inequality ``|det K|`` never exceeds the bound (docs/model.md 4.2):

        >>> from sgpgrid import Mechanism, paper
        >>> det, bound = Mechanism.paper().det_k(paper.PX1)
        >>> bool(det < 0), bool(abs(det) <= bound)
        (True, True)
        """
        flat, shape = _as_pose_batch(poses)
        det = np.empty(flat.shape[0])
        bound = np.empty(flat.shape[0])
        _batch_kernel("det_k", flat)(flat, self.base, self.platform, det, bound)
        return det.reshape(shape), bound.reshape(shape)

    def aspect(self, poses) -> np.ndarray:
        """int8 aspect of pose(s): the sign of det K, 0 where it is singular (docs/model.md 4).

        The sign of det K, not det B, so that poses at beta = +-90 degrees (gimbal lock of
        the Euler angles) get an aspect; ``|det K| <= 1e-9 prod |K_i|`` counts as singular
        (docs/model.md 4.2). Leg limits are not applied: see :meth:`state`.

        Examples
        --------
        Fichter's singularity (alpha = 90 degrees, beta = gamma = 0) is singular everywhere:

        >>> import math
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> mech.aspect([[*paper.P1], [0.1, 0.2, 1.0, math.pi / 2, 0.0, 0.0]])
        array([1, 0], dtype=int8)
        """
        det, bound = self.det_k(poses)
        singular = np.abs(det) <= _kinematics().SINGULAR_RTOL * bound
        return np.where(singular, 0, np.sign(det)).astype(np.int8)

    def state(self, poses) -> np.ndarray:
        """int8 cell state of pose(s) (docs/model.md 4.3): the aspect if every leg is inside.

        +1 / -1 (:meth:`aspect`) where every leg is strictly inside ``(leg_min, leg_max)``,
        0 where a leg is outside or the pose is singular: the value a workspace stores.

        Examples
        --------
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> mech.state([paper.P1, paper.PX1, [0.0, 0.0, 2.5, 0.0, 0.0, 0.0]])
        array([ 1, -1,  0], dtype=int8)
        """
        flat, shape = _as_pose_batch(poses)
        out = np.empty(flat.shape[0], dtype=np.int8)
        _batch_kernel("state", flat)(
            flat, self.base, self.platform, self.leg_min, self.leg_max, out
        )
        return out.reshape(shape)

    # -- direct kinematics (docs/model.md section 10) ---------------------------------------
    def dk(self, legs, *, above_base: bool = True, complex: bool = False):  # noqa: A002
        """Every real direct-kinematics solution (docs/model.md 10 and 15).

        A 3-3 (octahedral) mechanism uses the closed form (docs/model.md 10.1); any other the
        homotopy of :func:`sgpgrid.model.dk66.direct_kinematics_66` (docs/model.md 15).

        Parameters
        ----------
        legs : array_like, shape (6,) or (m, 6)
            Leg lengths (positive, finite); a 2-D array is a batch.
        above_base : bool
            Only the poses whose platform origin lies above the plane of the base points
            (z > 0 for a base in z = 0); for a base that is not planar, every pose.
        complex : bool
            Every finite complex solution found instead, as complex rows ``(x, y, z, q0,
            q1, q2, q3)`` (``q . q = 1``): 40 for generic legs (not for 3-3 mechanisms).

        Returns
        -------
        ndarray, shape (k, 6), or a list of m of them
            Poses ``(x, y, z, alpha, beta, gamma)`` (radians), sorted by z; ``(0, 6)``
            when the legs admit no assembly. Leg limits are not applied.

        Raises
        ------
        LegsError
            Bad shape, NaN or inf, non-positive legs; ``complex=True`` for a 3-3 mechanism.

        Examples
        --------
        The legs of px1 admit four assembly modes above the base, px1 among them
        (docs/model.md 10):

        >>> import numpy as np
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> poses = mech.dk(mech.ik(paper.PX1))
        >>> poses.shape, mech.dk(mech.ik(paper.PX1), above_base=False).shape
        ((4, 6), (8, 6))
        >>> bool(np.abs(poses - paper.PX1).max(axis=1).min() < 1e-9)
        True
        """
        from sgpgrid.errors import LegsError
        from sgpgrid.model import direct_kinematics as dk  # numba, on first use
        from sgpgrid.model import dk66

        if self.octahedral is None:
            return dk66.direct_kinematics_66(
                self.base, self.platform, legs, above_base=above_base, complex=complex
            )
        if complex is not False or not isinstance(above_base, bool):
            raise LegsError("complex=True is for 6-6 mechanisms; above_base must be a bool")
        if "_dk_pattern" not in self.__dict__:  # cached like `octahedral` (frozen dataclass)
            pattern = dk.octahedral_pattern(self.base, self.platform)
            object.__setattr__(self, "_dk_pattern", pattern)
        pattern = self.__dict__["_dk_pattern"]
        return dk.direct_kinematics(
            self.base, self.platform, legs, pattern=pattern, include_lower=not above_base
        )

    def dk_track(self, legs_path, start_pose) -> np.ndarray:
        """One assembly mode followed along a leg path, every step certified (docs/model.md 15.4).

        Each step is Newton from the previous pose; Kantorovich's theorem proves that it
        stays on the same branch. Between samples the squared legs move linearly.

        Parameters
        ----------
        legs_path : array_like, shape (n, 6)
            Leg lengths along the path.
        start_pose : array_like, shape (6,)
            A pose of the branch to follow (step 0 goes from its legs to ``legs_path[0]``).

        Returns
        -------
        ndarray, shape (n, 6)
            The poses, beta in [-pi/2, pi/2], alpha and gamma in (-pi, pi].

        Raises
        ------
        DKTrackError
            At a singularity or a branch switch; ``error.step`` is the sample.
        LegsError
            Bad shapes, NaN or inf, non-positive legs.

        Examples
        --------
        >>> import numpy as np
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> poses = np.linspace(paper.P1, np.add(paper.P1, 0.05), 20)
        >>> bool(np.abs(mech.dk_track(mech.ik(poses), paper.P1) - poses).max() < 1e-9)
        True
        """
        from sgpgrid.model import dk66  # numba, on first use

        return dk66.dk_track(self.base, self.platform, legs_path, start_pose)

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

        Examples
        --------
        >>> import numpy as np
        >>> from sgpgrid import Mechanism, paper
        >>> mech = Mechanism.paper()
        >>> pose = mech.dk_near(mech.ik(paper.P1), np.add(paper.P1, 0.01))
        >>> bool(np.allclose(pose, paper.P1, atol=1e-9))
        True
        """
        from sgpgrid.model import direct_kinematics as dk  # numba, on first use

        return dk.dk_near(self.base, self.platform, legs, guess, tol=tol, max_iter=max_iter)

    # -- serialisation ----------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The mechanism as plain JSON types (how a workspace store records it).

        Examples
        --------
        >>> from sgpgrid import Mechanism
        >>> sorted(Mechanism.paper().to_dict())
        ['base', 'leg_max', 'leg_min', 'name', 'platform']
        """
        return {
            "name": self.name,
            "base": self.base.tolist(),
            "platform": self.platform.tolist(),
            "leg_min": self.leg_min,
            "leg_max": self.leg_max,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Mechanism:
        """The mechanism of a :meth:`to_dict` mapping.

        Raises
        ------
        MechanismError
            If ``data`` is not a mapping with the keys of :meth:`to_dict`, or describes an
            invalid mechanism.

        Examples
        --------
        >>> from sgpgrid import Mechanism
        >>> Mechanism.from_dict(Mechanism.paper().to_dict()).name
        'paper33'
        """
        keys = ("base", "platform", "leg_min", "leg_max", "name")
        if not isinstance(data, dict) or any(key not in data for key in keys):
            got = sorted(data) if isinstance(data, dict) else type(data).__name__
            raise MechanismError(f"a mechanism mapping needs the keys {list(keys)}, got {got}")
        return cls(*(data[key] for key in keys))

    def __eq__(self, other) -> bool:
        return isinstance(other, Mechanism) and self.to_dict() == other.to_dict()

    def __hash__(self) -> int:
        return hash((self.base.tobytes(), self.platform.tobytes(), self.leg_min, self.leg_max))


# Below this many poses the kinematics run on the calling thread (see _kernels/kinematics.py).
_SERIAL_BELOW = 256


def _batch_kernel(name: str, flat: np.ndarray):
    """The batch kernel ``name`` of the kinematics, serial for small batches."""
    suffix = "serial" if flat.shape[0] < _SERIAL_BELOW else "batch"
    return getattr(_kinematics(), f"{name}_{suffix}")


def _kinematics():
    """The Numba kinematics kernels, imported on first use (not with the model)."""
    from sgpgrid.model._kernels import kinematics

    return kinematics


def _as_pose_batch(poses) -> tuple[np.ndarray, tuple[int, ...]]:
    """Finite poses ``(..., 6)`` as a contiguous ``(N, 6)`` batch and the leading shape.

    Checked here, not in the kernels: a NaN pose would otherwise come out as state 0.
    """
    try:
        arr = np.asarray(poses)
        if arr.dtype.kind not in "iufO":
            raise TypeError
        arr = arr.astype(_FLOAT, copy=False)
    except (TypeError, ValueError):
        raise InputError(
            f"poses must be numbers, an array of shape (6,) or (..., 6), got {type(poses).__name__}"
        ) from None
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise InputError(f"poses must have shape (6,) or (..., 6), got {arr.shape}")
    finite = np.isfinite(arr)
    if not finite.all():
        where = [int(v) for v in np.unravel_index(np.argmin(finite), arr.shape)]
        raise InputError(f"poses must be finite, got {arr[tuple(where)]} at index {where}")
    shape = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, 6)), shape

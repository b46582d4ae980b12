"""Direct kinematics (DK) of Stewart-Gough platforms: exact for 3-3 (octahedral), Newton for 6-6.

docs/model.md, section 10. ``direct_kinematics`` finds every real assembly mode of an
octahedral mechanism from one univariate polynomial (Nanua, Waldron & Murthy 1990; Innocenti &
Parenti-Castelli 1990; the kernels are in :mod:`sgpgrid.model._kernels.dk`); ``dk_near``
follows one assembly mode from a guess for any geometry. :class:`~sgpgrid.model.Mechanism`
offers both as the methods ``dk`` and ``dk_near``.

Poses are ``(x, y, z, alpha, beta, gamma)``, ``R = Rz(alpha) Ry(beta) Rx(gamma)``, leg ``i``
from ``base[i]`` to ``p + R platform[i]``. Solutions come in mirror pairs about the plane of
the three base points; by default only the "upper" ones are returned: the platform-frame
origin strictly on the side of the plane's normal ``n`` (oriented ``n_z > 0``; for a base in
``z = 0`` this is ``z > 0``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sgpgrid.errors import DKConvergenceError, LegsError, NotOctahedralError
from sgpgrid.model._kernels import dk as _k


class OctahedralPattern(NamedTuple):
    """Index data of a 3-3 mechanism for the DK kernel (``base_local`` etc. in ``frame``)."""

    vertex_legs: np.ndarray  # (3, 2) int64: the two legs meeting at platform vertex j
    vertex_base: np.ndarray  # (3, 2) int64: base point (0..2) of each of those legs
    vertices: np.ndarray  # (3, 3): platform vertex j in {M}
    base_points: np.ndarray  # (3, 3): the distinct base points (world)
    base_local: np.ndarray  # (3, 3): base points in the base-plane frame / scale (z = 0)
    frame: np.ndarray  # (4, 3): base-plane x axis, y axis, normal n (n_z >= 0), origin
    scale: float  # length unit of the kernel's local geometry


def _floats(value, name: str) -> np.ndarray:
    """``value`` as a float64 array, else LegsError (strings, objects, complex numbers)."""
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "biuf":
            raise TypeError
        return arr.astype(np.float64, copy=False)
    except (TypeError, ValueError):
        raise LegsError(f"{name} must be an array of numbers, got {type(value).__name__}") from None


def _as_anchors(a, name: str) -> np.ndarray:
    """A finite (6, 3) float64 C array, else LegsError."""
    a = _floats(a, name)
    if a.shape != (6, 3):
        raise LegsError(f"{name} must have shape (6, 3), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise LegsError(f"{name} contains NaN or inf")
    return np.ascontiguousarray(a)


def _cluster(points: np.ndarray, tol: float) -> np.ndarray:
    """Label equal points (within ``tol``) by order of first appearance."""
    ids, reps = np.empty(len(points), dtype=np.int64), []
    for i, pt in enumerate(points):
        for k, rep in enumerate(reps):
            if np.max(np.abs(pt - rep)) <= tol:
                ids[i] = k
                break
        else:
            ids[i] = len(reps)
            reps.append(pt)
    return ids


def _plane_frame(pts: np.ndarray, size: float) -> np.ndarray:
    """Frame of the base plane: x toward the 2nd point, normal with n_z > 0 (else last nonzero)."""
    ex = pts[1] - pts[0]
    ex /= np.linalg.norm(ex)
    n = np.cross(pts[1] - pts[0], pts[2] - pts[0])
    if np.linalg.norm(n) <= 1e-9 * size**2:
        raise NotOctahedralError("base points are collinear: architecturally singular")
    n /= np.linalg.norm(n)
    lead = n[np.flatnonzero(np.abs(n) > 1e-12)[-1]]  # orient n: z first (deterministic)
    n = n if lead > 0 else -n
    return np.array([ex, np.cross(n, ex), n, pts[0]])


def octahedral_pattern(
    base: ArrayLike, platform: ArrayLike, *, tol: float = 1e-9
) -> OctahedralPattern:
    """Detect the 3-3 (octahedral) pattern of a mechanism.

    Parameters
    ----------
    base, platform : array_like, shape (6, 3)
        Base anchors and platform anchors (in {M}), in leg order.
    tol : float
        Anchors closer than ``tol`` times the mechanism's size are the same point.

    Returns
    -------
    OctahedralPattern
        Which legs meet at which platform vertex and base point, and the base-plane frame.

    Raises
    ------
    NotOctahedralError
        (a ``ValueError``) unless there are exactly three distinct base points and three
        distinct platform vertices, each used by two legs, each vertex joined to two distinct
        base points; or if either triangle is degenerate (collinear).
    LegsError
        (a ``ValueError``) if an anchor array is not (6, 3) or not finite.
    """
    base, platform = _as_anchors(base, "base"), _as_anchors(platform, "platform")
    if not (_is_real(tol) and 0 <= tol < 1):
        raise LegsError(f"tol must be a number in [0, 1), got {tol!r}")
    size = max(np.ptp(base, axis=0).max(), np.ptp(platform, axis=0).max(), 1e-300)
    bid, pid = _cluster(base, tol * size), _cluster(platform, tol * size)
    if bid.max() != 2 or pid.max() != 2:
        raise NotOctahedralError(
            f"not 3-3: {bid.max() + 1} distinct base points and {pid.max() + 1} distinct "
            "platform points (need 3 and 3)"
        )
    if np.any(np.bincount(bid) != 2) or np.any(np.bincount(pid) != 2):
        raise NotOctahedralError("not 3-3: every base and platform point must carry two legs")
    vlegs = np.array([np.flatnonzero(pid == j) for j in range(3)], dtype=np.int64)
    vbase = bid[vlegs]
    if np.any(vbase[:, 0] == vbase[:, 1]):
        raise NotOctahedralError("not octahedral: a platform vertex joins one base point twice")
    # with no double edge, a 2-regular bipartite graph on 3 + 3 nodes is the 6-cycle
    bpts = np.array([base[np.flatnonzero(bid == k)[0]] for k in range(3)])
    verts = platform[vlegs[:, 0]].copy()
    if np.linalg.norm(np.cross(verts[1] - verts[0], verts[2] - verts[0])) <= 1e-9 * size**2:
        raise NotOctahedralError("platform vertices are collinear: architecturally singular")
    frame = _plane_frame(bpts, size)
    local = (bpts - frame[3]) @ frame[:3].T / size
    local[:, 2] = 0.0  # three points are coplanar: remove the rounding
    return OctahedralPattern(vlegs, vbase, verts, bpts, local, frame, float(size))


def _as_legs(legs) -> np.ndarray:
    """Positive finite legs of shape (6,) or (m, 6), else LegsError."""
    legs = _floats(legs, "legs")
    if legs.ndim not in (1, 2) or legs.shape[-1] != 6:
        raise LegsError(f"legs must have shape (6,) or (m, 6), got {legs.shape}")
    if not np.all(np.isfinite(legs)):
        raise LegsError("legs contain NaN or inf")
    if np.any(legs <= 0):
        raise LegsError("leg lengths must be positive")
    return np.ascontiguousarray(legs)


def _sorted(poses: np.ndarray) -> np.ndarray:
    """Rows sorted by z, then x, y, alpha, beta, gamma (the kernel's order)."""
    keys = poses[:, [5, 4, 3, 1, 0, 2]].T  # lexsort's last key is the primary one: z, x, y, ...
    return poses[np.lexsort(keys)]


def _split(out: np.ndarray, counts: np.ndarray, include_lower: bool) -> list[np.ndarray]:
    """The kernel's padded ``(m, MAX_SOL, 6)`` output as m arrays (upper ones, or all sorted)."""
    if include_lower:
        return [_sorted(o[: nu + nl]) for o, (nu, nl) in zip(out, counts.tolist(), strict=True)]
    return [o[:nu].copy() for o, nu in zip(out, counts[:, 0].tolist(), strict=True)]


def direct_kinematics(
    base: ArrayLike,
    platform: ArrayLike,
    legs: ArrayLike,
    *,
    include_lower: bool = False,
    return_counts: bool = False,
    pattern: OctahedralPattern | None = None,
) -> NDArray[np.float64] | list[NDArray[np.float64]] | tuple:
    """All real assembly modes of a 3-3 (octahedral) mechanism for given leg lengths.

    Parameters
    ----------
    base, platform : array_like, shape (6, 3)
        Anchors in leg order (platform in {M}); must form an octahedral pattern.
    legs : array_like, shape (6,) or (m, 6)
        Leg lengths (positive, finite); a 2-D array is a batch.
    include_lower : bool
        Also return the mirror solutions (platform origin not above the base plane).
    return_counts : bool
        Also return ``(n_upper, n_lower)``, the numbers of solutions above / not above the
        base plane (an ``(m, 2)`` array for a batch).
    pattern : OctahedralPattern, optional
        From ``octahedral_pattern(base, platform)``, to skip the detection.

    Returns
    -------
    ndarray, shape (k, 6), or list of them for a batch
        Poses sorted by z, then x, y, alpha, beta, gamma (beta in [-pi/2, pi/2], alpha and
        gamma in (-pi, pi]); ``(0, 6)`` when the legs admit no assembly. Every pose is
        Newton-polished: max |ik(pose) - legs| <= 1e-12 (1 + max(legs)).
        With ``return_counts``, the tuple ``(poses, counts)``.

    Raises
    ------
    LegsError
        (a ``ValueError``) bad shapes, NaN or inf, non-positive legs.
    NotOctahedralError
        (a ``ValueError``) if the mechanism is not 3-3.
    DKConvergenceError
        If the eigenvalue iteration of the kernel fails (not seen in testing; please report
        the legs).
    """
    base, platform = _as_anchors(base, "base"), _as_anchors(platform, "platform")
    pat = octahedral_pattern(base, platform) if pattern is None else pattern
    lg = _as_legs(legs)
    batch = lg.reshape(-1, 6)
    m = batch.shape[0]
    out = np.empty((m, _k.MAX_SOL, 6))
    counts = np.zeros((m, 2), dtype=np.int64)
    _k.dk_batch(batch, base, platform, pat.base_local, pat.vertex_legs, pat.vertex_base,
                pat.vertices, pat.frame, pat.scale, out, counts)  # fmt: skip
    if np.any(counts[:, 0] < 0):
        bad = batch[np.flatnonzero(counts[:, 0] < 0)[0]].tolist()
        raise DKConvergenceError(f"eigenvalue iteration did not converge for legs {bad}")
    sols = _split(out, counts, include_lower)
    if lg.ndim == 1:
        sols, counts = sols[0], (int(counts[0, 0]), int(counts[0, 1]))
    return (sols, counts) if return_counts else sols


def dk_near(
    base: ArrayLike,
    platform: ArrayLike,
    legs: ArrayLike,
    guess: ArrayLike,
    *,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> NDArray[np.float64]:
    """The assembly mode near ``guess``, by damped Newton (any 6-6 geometry).

    Parameters
    ----------
    base, platform : array_like, shape (6, 3)
        Anchors in leg order (platform in {M}).
    legs : array_like, shape (6,)
        Leg lengths.
    guess : array_like, shape (6,)
        Starting pose (x, y, z, alpha, beta, gamma).
    tol : float
        Convergence when max |rho_i - legs_i| <= tol (leg-length units).
    max_iter : int
        Newton iterations at most.

    Returns
    -------
    ndarray, shape (6,)
        The converged pose, beta in [-pi/2, pi/2], alpha and gamma in (-pi, pi].

    Raises
    ------
    DKConvergenceError
        (a ``RuntimeError``) if Newton does not reach ``tol`` (singular Jacobian, no descent,
        or ``max_iter``).
    LegsError
        (a ``ValueError``) bad shapes, NaN or inf, non-positive legs or tolerances.
    """
    base, platform = _as_anchors(base, "base"), _as_anchors(platform, "platform")
    lg = _as_legs(legs)
    g = _floats(guess, "guess")
    if lg.shape != (6,) or g.shape != (6,) or not np.all(np.isfinite(g)):
        raise LegsError("legs and guess must be finite arrays of shape (6,)")
    if not (_is_real(tol) and tol > 0 and _is_int(max_iter) and max_iter >= 1):
        raise LegsError(
            f"tol must be a positive number and max_iter an integer >= 1, got {tol!r}, {max_iter!r}"
        )
    out = np.empty(6)
    if not _k.dk_near_kernel(lg, base, platform, g, float(tol), int(max_iter), out):
        raise DKConvergenceError(f"Newton did not converge to tol={tol} from {g.tolist()}")
    return out


def _is_real(value) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


def _is_int(value) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)

"""Certified motions and the singularity margin (docs/model.md 14): the typed public layer.

A *motion* is the straight segment ``p(t) = a + t (b - a)``, ``t`` in [0, 1], in pose coordinates
``(x, y, z, alpha, beta, gamma)`` (radians). :func:`certify_motion` decides, with a proof that
holds in floating point, one of

* **certified**: for every t each leg is strictly inside ``(leg_min, leg_max)``, det K is
  nonzero with the sign of det K(a), and the margin is at least ``min_margin``;
* **violation**: a witness t where a leg is at or beyond a limit, det K has the other sign,
  or the margin is below ``min_margin``, each proven by a rigorous point enclosure;
* **undecided**: neither within ``max_boxes`` boxes (or at the resolution of floats). This
  counts as invalid.

The *margin* of a pose is ``1 / ||K_n^-1||_inf`` for the normalised Jacobian K_n (rows: the unit
leg directions and their moments about the platform centre divided by a characteristic
length): unit-free, continuous, zero exactly at singularities, and the distance in the induced
inf-norm from K_n to the nearest singular matrix.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import InputError
from sgpgrid.model._kernels import certify as _k
from sgpgrid.model.mechanism import Mechanism

__all__ = [
    "CERTIFIED",
    "DEFAULT_MAX_BOXES",
    "UNDECIDED",
    "VIOLATION",
    "MotionCertificate",
    "MotionCertificates",
    "certify_motion",
    "certify_motions",
    "margin",
    "margin_bounds",
    "motion_arrays",
]

CERTIFIED, VIOLATION, UNDECIDED = _k.CERTIFIED, _k.VIOLATION, _k.UNDECIDED
# The subdivision limit: boxes examined per motion before it is undecided (docs/model.md 14.5).
# Certified roadmap edges of 1-4 cells take 1-10 boxes; the limit bounds the time a motion
# that touches a singularity without crossing it (which no finite test can decide) may take.
DEFAULT_MAX_BOXES = 200
REASONS = ("certified", "leg", "aspect", "margin", "box_limit", "singular_start", "resolution")


@dataclass(frozen=True)
class MotionCertificate:
    """The outcome of :func:`certify_motion`.

    Attributes
    ----------
    outcome : int
        ``CERTIFIED`` (1), ``VIOLATION`` (-1) or ``UNDECIDED`` (0).
    sign : int
        The proven sign of det K at the start (+1 or -1; 0 if it could not be proven, which
        happens only at a start singular to within rounding).
    witness : float
        For a violation, a ``t`` in [0, 1] where it is proven; NaN otherwise.
    margin : float
        For a certified motion, a proven lower bound of the margin over the whole motion
        (the smallest over its boxes, at least ``min_margin``); 0.0 otherwise.
    boxes : int
        Boxes (sub-intervals of t) examined.
    reason : str
        ``"certified"``, or why not: ``"leg"``, ``"aspect"`` (det K of the other sign),
        ``"margin"`` (below ``min_margin``), ``"box_limit"``, ``"singular_start"`` or
        ``"resolution"`` (a box narrower than floats can split).
    witness_margin : float
        A proven upper bound of the margin at the witness (NaN if none or not proven).
    """

    outcome: int
    sign: int
    witness: float
    margin: float
    boxes: int
    reason: str
    witness_margin: float

    @property
    def certified(self) -> bool:
        """Whether the motion is certified (a violation or undecided motion is invalid)."""
        return self.outcome == CERTIFIED


@dataclass(frozen=True, eq=False)
class MotionCertificates:
    """The outcomes of :func:`certify_motions`, one entry per motion (see
    :class:`MotionCertificate` for each field); ``reason`` holds indices into ``REASONS``."""

    outcome: np.ndarray
    sign: np.ndarray
    witness: np.ndarray
    margin: np.ndarray
    boxes: np.ndarray
    reason: np.ndarray
    witness_margin: np.ndarray

    def __len__(self) -> int:
        return len(self.outcome)

    def __getitem__(self, index: int) -> MotionCertificate:
        return MotionCertificate(
            int(self.outcome[index]),
            int(self.sign[index]),
            float(self.witness[index]),
            float(self.margin[index]),
            int(self.boxes[index]),
            REASONS[int(self.reason[index])],
            float(self.witness_margin[index]),
        )

    @property
    def certified(self) -> np.ndarray:
        """Boolean mask of the certified motions."""
        return self.outcome == CERTIFIED


def certify_motion(
    mechanism: Mechanism, a, b, *, min_margin: float = 0.0, max_boxes: int = DEFAULT_MAX_BOXES
) -> MotionCertificate:
    """Certify the straight motion from pose ``a`` to pose ``b`` (docs/model.md 14).

    Parameters
    ----------
    mechanism : Mechanism
        Any 6-6 mechanism.
    a, b : array_like, shape (6,)
        Start and end poses ``(x, y, z, alpha, beta, gamma)``, radians; the motion is
        ``a + t (b - a)`` for ``t`` in [0, 1].
    min_margin : float
        Certify only if the margin is proven at least this everywhere (0: regular suffices).
    max_boxes : int
        The subdivision limit: boxes examined before the motion is undecided.

    Returns
    -------
    MotionCertificate

    Raises
    ------
    InputError
        If ``mechanism`` is not a Mechanism, a pose is not 6 finite numbers, ``min_margin``
        is not finite and >= 0, or ``max_boxes`` is not an integer >= 1.

    Examples
    --------
    >>> from sgpgrid import Mechanism, paper
    >>> from sgpgrid.model.certify import certify_motion
    >>> m = Mechanism.paper()
    >>> certify_motion(m, paper.P1, paper.P2).reason
    'certified'
    >>> certify_motion(m, paper.PX1, paper.PC2).reason  # crosses det K = 0
    'aspect'
    """
    starts = _poses(a, "a").reshape(1, 6)
    ends = _poses(b, "b").reshape(1, 6)
    return certify_motions(
        mechanism, starts, ends, min_margin=min_margin, max_boxes=max_boxes, parallel=False
    )[0]


def certify_motions(
    mechanism: Mechanism,
    starts,
    ends,
    *,
    min_margin: float = 0.0,
    max_boxes: int = DEFAULT_MAX_BOXES,
    parallel: bool = True,
) -> MotionCertificates:
    """Certify a batch of straight motions ``starts[i] -> ends[i]`` (:func:`certify_motion`).

    Parameters
    ----------
    starts, ends : array_like, shape (n, 6)
        Start and end poses, radians.
    parallel : bool
        Spread the motions over ``NUMBA_NUM_THREADS`` threads (False: one thread).

    Returns
    -------
    MotionCertificates
        Arrays of length n.

    Raises
    ------
    InputError
        As :func:`certify_motion`, or for batches of different shapes.
    """
    geo, lim = motion_arrays(mechanism)
    starts = _poses(starts, "starts").reshape(-1, 6)
    ends = _poses(ends, "ends").reshape(-1, 6)
    if starts.shape != ends.shape:
        raise InputError(
            f"starts and ends must have the same shape, got {starts.shape} and {ends.shape}"
        )
    min_margin, max_boxes = _limits(min_margin, max_boxes)
    n = starts.shape[0]
    out = np.empty((n, 6))
    boxes = np.zeros(n, dtype=np.int64)
    method = _k.DEFAULT_METHOD
    if parallel and n > 1:
        _k.certify_batch(starts, ends, geo, lim, min_margin, max_boxes, method, out, boxes)
    elif n:
        _k.certify_serial(starts, ends, geo, lim, min_margin, max_boxes, method, 1, out, boxes)
    return MotionCertificates(
        outcome=out[:, 0].astype(np.int8),
        sign=out[:, 1].astype(np.int8),
        witness=out[:, 3].copy(),
        margin=out[:, 4].copy(),
        boxes=boxes,
        reason=out[:, 2].astype(np.int8),
        witness_margin=out[:, 5].copy(),
    )


def margin(mechanism: Mechanism, poses, *, parallel: bool = True) -> np.ndarray:
    """The margin ``1 / ||K_n^-1||_inf`` at pose(s) ``(..., 6)`` (docs/model.md 14.1), in floats.

    0 where K_n is singular to within rounding (or a leg has length zero). The value is
    computed in floating point; :func:`margin_bounds` gives proven bounds. ``parallel=False``
    computes on the calling thread only, so that several threads may call it at once (Numba's
    default thread pool takes one parallel call at a time).

    Raises
    ------
    InputError
        If ``mechanism`` is not a Mechanism or ``poses`` is not a finite ``(..., 6)`` array.

    Examples
    --------
    >>> from sgpgrid import Mechanism, paper
    >>> from sgpgrid.model.certify import margin
    >>> round(float(margin(Mechanism.paper(), paper.P1)), 4)
    0.3617
    """
    if not isinstance(parallel, bool):
        raise InputError(f"parallel must be True or False, got {parallel!r}")
    return _margin_table(mechanism, poses, parallel)[..., 0]


def margin_bounds(mechanism: Mechanism, poses) -> tuple[np.ndarray, np.ndarray]:
    """Proven ``(lower, upper)`` bounds of the margin at pose(s) ``(..., 6)``.

    ``(0, inf)`` where the regularity test cannot separate the pose from a singularity.

    Raises
    ------
    InputError
        As :func:`margin`.
    """
    table = _margin_table(mechanism, poses)
    return table[..., 1], table[..., 2]


def motion_arrays(mechanism: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """The kernel data ``(geo, lim)`` of a mechanism, for jitted callers of
    ``sgpgrid.model._kernels.certify.certify_segment`` (cached, read-only)."""
    if not isinstance(mechanism, Mechanism):
        raise InputError(f"mechanism must be a Mechanism, got {type(mechanism).__name__}")
    return _arrays(mechanism)


@functools.lru_cache(maxsize=32)
def _arrays(mechanism: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    geo, lim = _k.motion_data(
        mechanism.base, mechanism.platform, mechanism.leg_min, mechanism.leg_max
    )
    geo.setflags(write=False)
    lim.setflags(write=False)
    return geo, lim


def _margin_table(mechanism, poses, parallel: bool = True) -> np.ndarray:
    geo, lim = motion_arrays(mechanism)
    arr = _poses(poses, "poses")
    flat = np.ascontiguousarray(arr.reshape(-1, 6))
    out = np.empty((flat.shape[0], 4))
    if flat.shape[0] > 1 and parallel:
        _k.margin_batch(flat, geo, lim, out)
    elif flat.shape[0]:
        _k.margin_serial(flat, geo, lim, out)
    return out.reshape(arr.shape[:-1] + (4,))


def _poses(value, name: str) -> np.ndarray:
    """A finite float64 array of shape ``(6,)`` or ``(..., 6)``."""
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError
        arr = np.ascontiguousarray(arr, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be numbers, an array of shape (6,) or (..., 6), "
            f"got {type(value).__name__}"
        ) from None
    if arr.ndim == 0 or arr.shape[-1] != 6:
        raise InputError(f"{name} must have shape (6,) or (..., 6), got {arr.shape}")
    if not np.isfinite(arr).all():
        where = [int(v) for v in np.unravel_index(np.argmin(np.isfinite(arr)), arr.shape)]
        raise InputError(f"{name} must be finite, got {arr[tuple(where)]} at index {where}")
    return arr


def _limits(min_margin, max_boxes) -> tuple[float, int]:
    try:
        low = float(min_margin)
    except (TypeError, ValueError):
        raise InputError(f"min_margin must be a number, got {type(min_margin).__name__}") from None
    if not (math.isfinite(low) and low >= 0.0):
        raise InputError(f"min_margin must be finite and >= 0, got {low}")
    if isinstance(max_boxes, bool) or not isinstance(max_boxes, (int, np.integer)):
        raise InputError(f"max_boxes must be an integer, got {type(max_boxes).__name__}")
    if not 1 <= max_boxes <= 10**6:
        raise InputError(f"max_boxes must be in [1, 1000000], got {max_boxes}")
    return low, int(max_boxes)

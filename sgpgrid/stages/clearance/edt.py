"""Exact Euclidean clearance of an int8 grid of cell states (+1, -1, 0), any d in 1..6.

``clearance[x]`` for a cell of state ``s != 0`` is the Euclidean distance, in cell widths,
from ``x`` to the nearest node whose state differs from ``s``; nodes beyond the array's
faces count as state 0. State-0 cells get 0. Equivalently, per aspect ``s``: the EDT of
the mask ``state == s`` padded by one layer of False, restricted to that mask.

The transform is separable (Felzenszwalb & Huttenlocher 2012, "Distance transforms of
sampled functions"): one 1-D pass per axis on squared distances, the first from the
indicator, the last followed by ``sqrt`` (runs of at most ``WINDOW_RUN`` (in the kernels) cells
use an exact search that stops at the clearance instead of FH's envelope, which is faster
there). :func:`transform_axis` runs one pass on a block
that spans the grid's full extent along the processed axis, so an out-of-core driver can
feed it a column of chunks per axis; :func:`clearance_array` does the whole thing in
memory.

Exactness. Squared distances are integers. The intermediate is float32, exact for
integers up to 2**24. Every stored value is at most the first pass's value, because a
later pass never increases a value (site ``j = i`` bounds the minimum), and the first
pass's value is at most ``((n0 + 1) // 2)**2`` where ``n0`` is the extent along the first
processed axis (the padding is that close). So storage is exact for ``n0 <= 8192``,
whatever ``d``; the cruder bound ``d * n**2 < 2**24`` (6 * 1000**2 = 6e6 < 1.68e7) also
holds for the intended grids. Inside a line the kernels use float64 and an exact,
division-free intersection test (products below 2**53 for lines up to ~10**5 cells). The
final sqrt is taken in float64 and rounded once to float32, exactly as a float64 EDT cast
to float32 would be. Extents are limited to :data:`MAX_EXTENT`.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sgpgrid.stages.clearance._kernels import edt as _k

MAX_EXTENT = 8192  # ((8192 + 1) // 2) ** 2 == 2**24: float32 storage stays exact
MAX_DIMS = 6


def _check_state(state: np.ndarray, check_values: bool) -> None:
    if not isinstance(state, np.ndarray) or state.dtype != np.int8:
        raise TypeError(f"state must be an int8 numpy array, got {_describe(state)}")
    if not 1 <= state.ndim <= MAX_DIMS:
        raise ValueError(f"state must have 1..{MAX_DIMS} dimensions, got {state.ndim}")
    if state.size == 0:
        raise ValueError(f"state must not be empty, got shape {state.shape}")
    if max(state.shape) > MAX_EXTENT:
        raise ValueError(f"extents above {MAX_EXTENT} lose float32 exactness: {state.shape}")
    if check_values and (state.min() < -1 or state.max() > 1):
        raise ValueError("state values must be -1, 0 or +1")


def _check_g(name: str, g: np.ndarray, shape: tuple[int, ...], writeable: bool) -> None:
    if not isinstance(g, np.ndarray) or g.dtype != np.float32:
        raise TypeError(f"{name} must be a float32 numpy array, got {_describe(g)}")
    if g.shape != shape:
        raise ValueError(f"{name} has shape {g.shape}, state has {shape}")
    if not g.flags.c_contiguous:
        raise ValueError(f"{name} must be C-contiguous")
    if writeable and not g.flags.writeable:
        raise ValueError(f"{name} must be writeable")


def _describe(x: object) -> str:
    return f"{type(x).__name__} of dtype {x.dtype}" if hasattr(x, "dtype") else type(x).__name__


def transform_axis(
    state_block: npt.NDArray[np.int8],
    g_in_block: npt.NDArray[np.float32] | None,
    axis: int,
    first: bool,
    g_out_block: npt.NDArray[np.float32],
    *,
    finish: bool = False,
    check_values: bool = True,
) -> npt.NDArray[np.float32]:
    """Run one separable pass of the clearance transform along ``axis`` of a block.

    The block must span the grid's full extent along ``axis`` (its two faces along
    ``axis`` are the grid's faces, where the zero padding is); along the other axes it may
    be any part of the grid, since lines along ``axis`` are independent.

    Parameters
    ----------
    state_block : ndarray of int8, C-contiguous, 1 to 6 dimensions
        Cell states (+1, -1, 0) of the block.
    g_in_block : ndarray of float32 or None
        Same shape, C-contiguous: at each cell of nonzero state, the squared distance of
        its own aspect after the previous passes (values at state-0 cells are never
        read). Ignored, and may be None, when ``first`` is true.
    axis : int
        Axis to process (negative values count from the end).
    first : bool
        True for the first pass of the pipeline: transform the indicator of each aspect
        (0 off the aspect, +inf on it) instead of reading ``g_in_block``.
    g_out_block : ndarray of float32, C-contiguous, writeable
        Same shape. Receives the squared distances after this pass (or the clearance if
        ``finish``), 0 at state-0 cells. May be the very array ``g_in_block`` (in place).
    finish : bool, optional
        True for the last pass: write ``sqrt`` of the result, i.e. the clearance.
    check_values : bool, optional
        Verify that all states are in {-1, 0, 1} (two reductions over the block).
        Other nonzero values would be treated as further labels (untested).

    Returns
    -------
    ndarray of float32
        ``g_out_block``.

    Raises
    ------
    TypeError
        On a wrong dtype.
    ValueError
        On a wrong shape, layout, axis, extent or state value.
    """
    axis = _check_block(state_block, g_in_block, axis, first, g_out_block, check_values)
    if first:
        g_in_block = g_out_block  # never read; any float32 array of the layout will do
    shape = state_block.shape
    n_outer, stride = math.prod(shape[:axis]), math.prod(shape[axis + 1 :])
    flat = (state_block.reshape(-1), g_in_block.reshape(-1), g_out_block.reshape(-1))
    _k.axis_pass(*flat, n_outer, shape[axis], stride, bool(first), bool(finish), _k.WINDOW_RUN)
    return g_out_block


def _check_block(state_block, g_in_block, axis, first, g_out_block, check_values) -> int:
    """Validate the arguments of :func:`transform_axis`; return the non-negative axis."""
    _check_state(state_block, check_values)
    if not state_block.flags.c_contiguous:
        raise ValueError("state_block must be C-contiguous")
    shape = state_block.shape
    if not -len(shape) <= axis < len(shape):
        raise ValueError(f"axis {axis} out of range for {len(shape)} dimensions")
    _check_g("g_out_block", g_out_block, shape, writeable=True)
    if not first:
        if g_in_block is None:
            raise ValueError("g_in_block is required unless first=True")
        _check_g("g_in_block", g_in_block, shape, writeable=False)
    return axis % len(shape)


def clearance_array(
    state: npt.NDArray[np.int8], out: npt.NDArray[np.float32] | None = None
) -> npt.NDArray[np.float32]:
    """Exact Euclidean clearance of a whole in-memory state array.

    Parameters
    ----------
    state : ndarray of int8, 1 to 6 dimensions
        Cell states, each -1, 0 or +1 (any layout; copied if not C-contiguous).
    out : ndarray of float32, optional
        C-contiguous array of the same shape to write into (saves the allocation and the
        first-touch page faults of a fresh output, which cost as much as a pass).

    Returns
    -------
    ndarray of float32
        Same shape: for a cell of state ``s != 0`` the distance in cell widths to the
        nearest node of another state, nodes beyond the faces counting as state 0; 0 at
        state-0 cells. This is ``out`` if given.

    Notes
    -----
    Passes go along axes 0, 1, ..., d-1, in place in one float32 array, so the memory is
    the input plus 4 bytes per cell (plus per-tile scratch).
    """
    _check_state(state, check_values=True)
    state = np.ascontiguousarray(state)
    if out is None:
        g = np.empty(state.shape, np.float32)
    else:
        _check_g("out", out, state.shape, writeable=True)
        g = out
    last = state.ndim - 1
    for axis in range(state.ndim):
        transform_axis(state, g, axis, axis == 0, g, finish=axis == last, check_values=False)
    return g


def clearance_reference(state: npt.NDArray[np.int8]) -> npt.NDArray[np.float32]:
    """Slow reference: ``scipy.ndimage.distance_transform_edt`` of each padded mask.

    Parameters
    ----------
    state : ndarray of int8
        Cell states, each -1, 0 or +1.

    Returns
    -------
    ndarray of float32
        The clearance, as :func:`clearance_array` defines it.
    """
    from scipy.ndimage import distance_transform_edt

    out = np.zeros(state.shape, np.float32)
    inner = (slice(1, -1),) * state.ndim
    for s in (1, -1):
        mask = state == s
        if mask.any():
            dist = distance_transform_edt(np.pad(mask, 1, constant_values=False))
            out[mask] = dist[inner][mask]
    return out

"""Plain-Python/numpy reference oracles for the walk tests (slow, exact or brute force)."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np


def float_cell(u: np.ndarray) -> np.ndarray:
    """The convention's cell rule, ``floor(u + 0.5)`` in float64, as int64."""
    return np.floor(np.asarray(u, dtype=np.float64) + 0.5).astype(np.int64)


# The only in-grid float whose float-rule cell differs from its exact cell: 0.5 - 2**-54
# (0.5 - 2**-54 + 0.5 rounds to 1.0). The kernel treats such an endpoint as lying on the
# boundary 0.5 (its walk starts in cell 1); the exact oracles do the same.
ROUNDS_UP = float(np.nextafter(0.5, 0.0))


def _model(p: np.ndarray) -> list:
    """Exact coordinates of an endpoint as the walk models it (see ROUNDS_UP)."""
    return [Fraction(0.5) if x == ROUNDS_UP else Fraction(float(x)) for x in p]


def exact_walk(a: np.ndarray, b: np.ndarray):
    """Walk in exact rational arithmetic on the float inputs (kernel tie order).

    Endpoint cells use the float rule (as the kernel must); see :func:`walk_fractions`.
    """
    fa = [Fraction(float(x)) for x in a]
    fb = [Fraction(float(x)) for x in b]
    return walk_fractions(fa, fb, float_cell(a), float_cell(b))


def walk_fractions(fa: list, fb: list, ca=None, cb=None):
    """Walk of the exact segment ``fa -> fb`` (Fractions); cells default to the exact rule.

    Every boundary crossing ``t = (c + 0.5 * step - a_i) / (b_i - a_i)`` is exact; events
    are sorted by ``(t, downward, axis)``: exact ties step upward axes first, then downward
    ones, lowest axis first in each group (the kernel's documented order).

    Returns
    -------
    cells : list of tuple of int
        The N-D cells in order.
    times : list of Fraction
        Crossing parameter into ``cells[j + 1]`` (unclamped).
    min_gap : Fraction or None
        Smallest *non-zero* gap between crossing times of different axes (None if there is
        none): a tiny gap is a near-tie, where float ordering is legitimately ambiguous.
    """
    half = Fraction(1, 2)
    ca = [int(np.floor(x + half)) for x in fa] if ca is None else [int(c) for c in ca]
    cb = [int(np.floor(x + half)) for x in fb] if cb is None else [int(c) for c in cb]
    events = []
    for i, (a_i, b_i) in enumerate(zip(fa, fb, strict=True)):
        step = int(np.sign(cb[i] - ca[i]))
        for c in range(ca[i], cb[i], step or 1):
            events.append(((Fraction(2 * c + step, 2) - a_i) / (b_i - a_i), i, step))
    events.sort(key=lambda e: (e[0], e[2] < 0, e[1]))  # ties: upward steps first
    cur = list(ca)
    cells, times = [tuple(cur)], []
    for t, i, step in events:
        cur[i] += step
        cells.append(tuple(cur))
        times.append(t)
    gaps = [
        abs(e[0] - f[0]) for e, f in itertools.pairwise(events) if e[1] != f[1] and e[0] != f[0]
    ]
    return cells, times, (min(gaps) if gaps else None)


def exact_touched_cells(a: np.ndarray, b: np.ndarray) -> set:
    """Every cell that some point of the exact segment lies in.

    The segment's cell is piecewise constant between crossing times, so evaluating the
    exact point at every crossing time and between consecutive ones finds them all.
    """
    _, times, _ = exact_walk(a, b)
    fa = _model(a)
    fd = [y - x for x, y in zip(fa, _model(b), strict=True)]
    ts = sorted({t for t in times if 0 < t < 1})
    probe = set(ts) | {
        (s + t) / 2 for s, t in zip([Fraction(0)] + ts, ts + [Fraction(1)], strict=True)
    }
    cells = {tuple(float_cell(a)), tuple(float_cell(b))}
    for t in probe:
        cells.add(
            tuple(int(np.floor(x + t * d + Fraction(1, 2))) for x, d in zip(fa, fd, strict=True))
        )
    return cells


def sampled_cells(a: np.ndarray, b: np.ndarray, intervals: int = 2003) -> np.ndarray:
    """Cells of the points ``a + s (b - a)``, ``s = k / intervals``, plus the exact endpoints.

    Only interior ``s`` are evaluated by the formula: at ``s = 1`` it may round past ``b``
    (even out of the grid). ``intervals`` is prime, so no sample lands on a tie at a
    small-denominator ``t`` (where the formula's rounding would pick a side arbitrarily).
    """
    s = (np.arange(1, intervals) / intervals)[:, None]
    pts = np.vstack([a[None, :], a[None, :] + s * (b - a)[None, :], b[None, :]])
    return float_cell(pts)


def integrate_midpoint(a, b, shape, values_of, n: int = 200_000) -> float:
    """Midpoint-rule integral of the per-cell weight along ``a -> b`` (n intervals)."""
    s = (np.arange(n) + 0.5)[:, None] / n
    cells = float_cell(a[None, :] + s * (b - a)[None, :])
    flat = np.ravel_multi_index(tuple(cells.T), tuple(shape))
    return float(np.sum(values_of(flat)) * np.linalg.norm(b - a) / n)

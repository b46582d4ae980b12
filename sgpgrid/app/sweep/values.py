"""A sweep's parameter values: lists, ranges with a count, seeded random and Latin-hypercube
samples over bounds (docs/sweeps.md, "Parameters")."""

from __future__ import annotations

import numpy as np

MAX_DESIGNS = 1_000_000  # far beyond a day of designs; a typo's product of counts is not


def value_range(start: float, stop: float, count: int) -> np.ndarray:
    """``count`` evenly spaced values from ``start`` to ``stop``, both included."""
    return np.linspace(start, stop, count)


def random_sample(bounds: np.ndarray, count: int, seed: int) -> np.ndarray:
    """``count`` points uniformly distributed in the box ``bounds`` (``(k, 2)``), ``(count, k)``."""
    rng = np.random.default_rng(seed)
    unit = rng.random((count, bounds.shape[0]))
    return bounds[:, 0] + unit * (bounds[:, 1] - bounds[:, 0])


def latin_hypercube(bounds: np.ndarray, count: int, seed: int) -> np.ndarray:
    """A Latin-hypercube sample of ``count`` points in ``bounds`` (``(k, 2)``): along every
    parameter each of ``count`` equal strata holds exactly one point, placed uniformly in
    it; the strata are paired across parameters by independent random permutations."""
    rng = np.random.default_rng(seed)
    k = bounds.shape[0]
    strata = np.stack([rng.permutation(count) for _ in range(k)], axis=1)
    unit = (strata + rng.random((count, k))) / count
    return bounds[:, 0] + unit * (bounds[:, 1] - bounds[:, 0])


SAMPLERS = {"random": random_sample, "lhs": latin_hypercube}

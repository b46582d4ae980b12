"""Helpers shared by the tests (imported as ``helpers``; fixtures live in conftest.py)."""

import numpy as np

DEG = np.pi / 180


def pose_deg(x, y, z, a, b, g):
    """A pose with its angles given in degrees."""
    return np.array([x, y, z, a * DEG, b * DEG, g * DEG])


def table2_config(n=5, **top) -> dict:
    """A config mapping as YAML would give it: the paper's mechanism, Table 2's bounds."""
    grid = {
        "x": [-3, 3],
        "y": [-3, 3],
        "z": [0, 2],
        "alpha": [-30, 30],
        "beta": [-30, 30],
        "gamma": [-30, 30],
        "n": n,
    }
    return {"name": "t", "mechanism": {"preset": "paper33"}, "grid": grid, **top}

import os

import numpy as np
import pytest
from hypothesis import settings

# Numba-compiled code is called through hypothesis: no deadline (the first call compiles).
settings.register_profile("sgpgrid", deadline=None, max_examples=40)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "sgpgrid"))

DEG = np.pi / 180


@pytest.fixture(scope="session")
def paper():
    from sgpgrid import Mechanism

    return Mechanism.paper()


def pose_deg(x, y, z, a, b, g):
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

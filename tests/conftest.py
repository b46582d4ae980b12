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

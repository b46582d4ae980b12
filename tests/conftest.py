import os

import pytest
from hypothesis import settings

# Numba-compiled code is called through hypothesis: no deadline (the first call compiles).
settings.register_profile("sgpgrid", deadline=None, max_examples=40)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "sgpgrid"))


@pytest.fixture(scope="session")
def paper():
    from sgpgrid import Mechanism

    return Mechanism.paper()

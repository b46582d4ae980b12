import os

import pytest
from hypothesis import settings

# Numba-compiled code is called through hypothesis: no deadline (the first call compiles).
settings.register_profile("sgpgrid", deadline=None, max_examples=40)
# for `make coverage`: kernels run interpreted (NUMBA_DISABLE_JIT=1), so fewer examples
settings.register_profile("coverage", deadline=None, max_examples=5)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "sgpgrid"))


@pytest.fixture(scope="session")
def paper():
    from sgpgrid import Mechanism

    return Mechanism.paper()

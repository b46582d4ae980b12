"""The mechanism model: geometry, inverse and direct kinematics, det B / det K and aspects.

docs/model.md, sections 1-5 and 10. Nothing here knows of grids or stores.
"""

from sgpgrid.model.direct_kinematics import DKConvergenceError, LegsError, NotOctahedralError
from sgpgrid.model.mechanism import Mechanism, aspect
from sgpgrid.model.octahedral import Octahedral

__all__ = [
    "DKConvergenceError",
    "LegsError",
    "Mechanism",
    "NotOctahedralError",
    "Octahedral",
    "aspect",
]

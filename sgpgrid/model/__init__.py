"""The mechanism model: geometry, inverse kinematics, det B / det K and aspects.

docs/model.md, sections 1-5. Nothing here knows of grids or stores.
"""

from sgpgrid.model.mechanism import Mechanism, aspect
from sgpgrid.model.octahedral import Octahedral

__all__ = ["Mechanism", "Octahedral", "aspect"]

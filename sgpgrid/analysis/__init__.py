"""Analyses of a finished workspace: volumes (paper Tables 1-3), adaptive refinement, figures.

Depends on :mod:`sgpgrid.workspace` and :mod:`sgpgrid.model`; never on planning.
"""

from sgpgrid.analysis.adaptive import AdaptiveVolume, adaptive_volume
from sgpgrid.analysis.projection import PositionMasks, position_masks
from sgpgrid.analysis.summary import grid_summary
from sgpgrid.analysis.tables import (
    AspectVolume,
    BoundedOrientationVolume,
    FixedOrientationVolume,
    bounded_volume_of,
    volume_bounded_orientation,
    volume_fixed_orientation,
)

__all__ = [
    "AdaptiveVolume",
    "AspectVolume",
    "BoundedOrientationVolume",
    "FixedOrientationVolume",
    "PositionMasks",
    "adaptive_volume",
    "bounded_volume_of",
    "grid_summary",
    "position_masks",
    "volume_bounded_orientation",
    "volume_fixed_orientation",
]

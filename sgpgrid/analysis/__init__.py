"""Analyses of a finished workspace: volumes (paper Tables 1-3), adaptive refinement, figures.

Depends on :mod:`sgpgrid.stages`, :mod:`sgpgrid.workspace` and :mod:`sgpgrid.model`; never on
planning. Names load on first use (:mod:`sgpgrid._lazy`).
"""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "AdaptiveVolume": "sgpgrid.analysis.adaptive",
        "AspectVolume": "sgpgrid.analysis.tables",
        "BoundedOrientationVolume": "sgpgrid.analysis.tables",
        "FixedOrientationVolume": "sgpgrid.analysis.tables",
        "PositionMasks": "sgpgrid.analysis.projection",
        "adaptive_volume": "sgpgrid.analysis.adaptive",
        "bounded_volume_of": "sgpgrid.analysis.tables",
        "grid_summary": "sgpgrid.analysis.summary",
        "position_masks": "sgpgrid.analysis.projection",
        "volume_bounded_orientation": "sgpgrid.analysis.tables",
        "volume_fixed_orientation": "sgpgrid.analysis.tables",
    },
)

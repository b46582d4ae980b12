"""Stage ``clearance``: every cell's distance to the nearest cell outside its component."""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "clearance": "sgpgrid.stages.clearance.stage",
    },
)

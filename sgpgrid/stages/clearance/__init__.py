"""Stage ``clearance``: every cell's distance to the nearest cell outside its component."""

from sgpgrid.stages.clearance.stage import clearance

__all__ = ["clearance"]

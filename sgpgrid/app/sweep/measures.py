"""The figures a sweep records per design: their names, labels and units, in one place.

docs/sweeps.md defines each. The names are the dataset's variables and the CSV's columns.
"""

from __future__ import annotations

# name -> (label for a person, unit)
MEASURES = {
    "volume_positive": ("position volume, positive aspect (Table 2)", "unit^3"),
    "volume_negative": ("position volume, negative aspect (Table 2)", "unit^3"),
    "volume_largest_positive": ("largest positive component's position volume", "unit^3"),
    "volume_largest_negative": ("largest negative component's position volume", "unit^3"),
    "components_positive": ("components of the positive aspect", "count"),
    "components_negative": ("components of the negative aspect", "count"),
    "fixed_volume_positive": ("fixed-orientation volume, positive aspect (Table 1)", "unit^3"),
    "fixed_volume_negative": ("fixed-orientation volume, negative aspect (Table 1)", "unit^3"),
    "fixed_volume_largest_positive": ("fixed orientation, largest positive component", "unit^3"),
    "fixed_volume_largest_negative": ("fixed orientation, largest negative component", "unit^3"),
    "singularity_free_share": ("share of the 6-D grid in the largest component", "1"),
    "margin_median_positive": ("median margin over the largest positive component", "1"),
    "margin_median_negative": ("median margin over the largest negative component", "1"),
    "seconds": ("time to analyse the design", "s"),
}
# the status of a design in the dataset
OK, DEGENERATE, FAILED = "ok", "degenerate", "failed"
STATUSES = (OK, DEGENERATE, FAILED)

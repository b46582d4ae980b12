"""Stage ``label``: the face-connected components of a workspace, out of core."""

from sgpgrid.stages.label.stage import label, label_array, label_store, label_workspace

__all__ = ["label", "label_array", "label_store", "label_workspace"]

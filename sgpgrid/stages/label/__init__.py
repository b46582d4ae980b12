"""Stage ``label``: the face-connected components of a workspace, out of core."""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "label": "sgpgrid.stages.label.stage",
        "label_array": "sgpgrid.stages.label.stage",
    },
)

"""Stage ``evaluate``: the state of every cell (paper section 3, docs/model.md)."""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "evaluate": "sgpgrid.stages.evaluate.stage",
        "evaluate_box": "sgpgrid.stages.evaluate.stage",
    },
)

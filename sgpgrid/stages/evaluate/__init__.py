"""Stage ``evaluate``: the state of every cell (paper section 3, docs/model.md)."""

from sgpgrid.stages.evaluate.stage import evaluate, evaluate_box

__all__ = ["evaluate", "evaluate_box"]

"""The evaluation's per-chunk record: which chunks of the grid hold a cell of either aspect.

An all-fill chunk is never written, so a missing chunk file alone cannot tell "empty" from
"lost". This record can: ``state``, ``labels`` and ``clearance`` hold data exactly in the
chunks with a cell of either aspect. It is store metadata, read by every stage and by
verification, and written by the evaluation stage alone.
"""

from __future__ import annotations

import numpy as np

from sgpgrid.store.checkpoint import Checkpoint

STAGE = "evaluate"
# The figures recorded per chunk: cells of each aspect, nodes whose legs were inside the
# limits (det K evaluations), and whether interval bounds skipped the chunk (0/1).
COUNT_FIELDS = ("positive", "negative", "evaluated", "skipped")


def occupied_chunks(group, chunk_grid) -> np.ndarray | None:
    """Per chunk, whether the evaluation recorded a cell of either aspect in it: exactly
    the chunks of ``state``, ``labels`` and ``clearance`` that hold data (None if the group
    has no evaluation record, as for :func:`~sgpgrid.stages.label.stage.label_array`)."""
    if f"checkpoint/{STAGE}_data" not in group and f"progress/{STAGE}_data" not in group:
        return None
    return occupied(Checkpoint(group, STAGE, chunk_grid, fields=COUNT_FIELDS))


def occupied(counts: Checkpoint) -> np.ndarray:
    """Per chunk of the evaluation record ``counts``, whether it has a cell of either aspect."""
    return (counts.figures("positive") + counts.figures("negative")) > 0


def chunk_counts(workspace) -> Checkpoint:
    """The evaluation's per-chunk figures (:data:`COUNT_FIELDS`) of a workspace."""
    workspace.require_complete(STAGE, "run `sgpgrid evaluate` first")
    return workspace.checkpoint(STAGE, COUNT_FIELDS)

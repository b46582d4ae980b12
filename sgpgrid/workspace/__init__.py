"""The chunked workspace store and its stages: grid, store, evaluation, labelling.

Depends on :mod:`sgpgrid.model` only. A Zarr chunk is the unit of parallel and distributed
work; every stage resumes from its checkpoint.
"""

from sgpgrid.workspace.chunking import default_chunks
from sgpgrid.workspace.clearance_stage import clearance
from sgpgrid.workspace.evaluation import evaluate, evaluate_box
from sgpgrid.workspace.executor import Execution, map_chunks
from sgpgrid.workspace.grid import AXES, Grid
from sgpgrid.workspace.labelling import (
    ComponentTable,
    label,
    label_array,
    label_store,
    label_workspace,
)
from sgpgrid.workspace.lock import writer_lock
from sgpgrid.workspace.pipeline import build_workspace
from sgpgrid.workspace.store import Workspace, open_workspace

__all__ = [
    "AXES",
    "ComponentTable",
    "Execution",
    "Grid",
    "Workspace",
    "build_workspace",
    "clearance",
    "default_chunks",
    "evaluate",
    "evaluate_box",
    "label",
    "label_array",
    "label_store",
    "label_workspace",
    "map_chunks",
    "open_workspace",
    "writer_lock",
]

"""sgpgrid: workspace analysis and singularity-free path planning of Stewart-Gough platforms.

The public API, re-exported from the subpackages (``model`` <- ``workspace`` <- ``analysis``
and ``planning`` <- ``app``). Importing sgpgrid compiles nothing: kernels compile (or load
from Numba's cache) on first use.
"""

from sgpgrid._version import __version__
from sgpgrid.analysis import (
    AdaptiveVolume,
    adaptive_volume,
    grid_summary,
    position_masks,
    volume_bounded_orientation,
    volume_fixed_orientation,
)
from sgpgrid.app.config import Config, config_from_dict, load_config
from sgpgrid.app.runner import run_config
from sgpgrid.errors import (
    ConfigError,
    ConfigMismatchError,
    DisconnectedError,
    GridError,
    InvalidPoseError,
    NoAssemblyModeError,
    NoPathFoundError,
    PlanningError,
    SgpgridError,
    StageMissingError,
    StoreError,
)
from sgpgrid.model import Mechanism, aspect
from sgpgrid.planning import Plan, Validity, assembly_modes, plan, plan_assembly_change
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.evaluate import evaluate, evaluate_box
from sgpgrid.stages.label import label, label_array, label_store, label_workspace
from sgpgrid.stages.pipeline import build_workspace
from sgpgrid.store import Execution
from sgpgrid.workspace import ComponentTable, Grid, Workspace, open_workspace

__all__ = [
    "AdaptiveVolume",
    "ComponentTable",
    "Config",
    "ConfigError",
    "ConfigMismatchError",
    "DisconnectedError",
    "Execution",
    "Grid",
    "GridError",
    "InvalidPoseError",
    "Mechanism",
    "NoAssemblyModeError",
    "NoPathFoundError",
    "Plan",
    "PlanningError",
    "SgpgridError",
    "StageMissingError",
    "StoreError",
    "Validity",
    "Workspace",
    "__version__",
    "adaptive_volume",
    "aspect",
    "assembly_modes",
    "build_workspace",
    "clearance",
    "config_from_dict",
    "evaluate",
    "evaluate_box",
    "grid_summary",
    "label",
    "label_array",
    "label_store",
    "label_workspace",
    "load_config",
    "open_workspace",
    "plan",
    "plan_assembly_change",
    "position_masks",
    "run_config",
    "volume_bounded_orientation",
    "volume_fixed_orientation",
]

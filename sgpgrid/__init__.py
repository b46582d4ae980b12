"""sgpgrid: workspace analysis and singularity-free path planning of Stewart-Gough platforms.

The public API, re-exported. Importing sgpgrid compiles nothing: kernels compile (or load
from Numba's cache) on first use.
"""

__version__ = "0.1.0"

from sgpgrid.adaptive import AdaptiveVolume, adaptive_volume  # noqa: E402
from sgpgrid.config import Config, config_from_dict, load_config  # noqa: E402
from sgpgrid.errors import (  # noqa: E402
    ConfigError,
    ConfigMismatchError,
    GridError,
    SgpgridError,
    StoreError,
)
from sgpgrid.evaluate import evaluate, evaluate_box  # noqa: E402
from sgpgrid.grid import Grid  # noqa: E402
from sgpgrid.label import ComponentTable, label_array, label_store, label_workspace  # noqa: E402
from sgpgrid.mechanism import Mechanism, aspect  # noqa: E402
from sgpgrid.store import Workspace, open_workspace  # noqa: E402
from sgpgrid.volume import (  # noqa: E402
    grid_summary,
    position_masks,
    volume_bounded_orientation,
    volume_fixed_orientation,
)

__all__ = [
    "AdaptiveVolume",
    "ComponentTable",
    "Config",
    "ConfigError",
    "ConfigMismatchError",
    "Grid",
    "GridError",
    "Mechanism",
    "SgpgridError",
    "StoreError",
    "Workspace",
    "adaptive_volume",
    "aspect",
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
    "position_masks",
    "volume_bounded_orientation",
    "volume_fixed_orientation",
]


def label(workspace, **options) -> ComponentTable:
    """Label the face-connected components of a workspace (stage 2); see :func:`label_workspace`.

    ``workspace`` is a :class:`Workspace` or the path of a store.
    """
    if not isinstance(workspace, Workspace):
        workspace = open_workspace(workspace)
    return label_workspace(workspace, **options)

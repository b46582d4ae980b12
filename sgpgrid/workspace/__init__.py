"""The workspace: a grid over pose space and its store, read through checked accessors."""

from sgpgrid._lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "AXES": "sgpgrid.workspace.grid",
        "CheckedArray": "sgpgrid.workspace.checked",
        "ComponentTable": "sgpgrid.workspace.components",
        "Grid": "sgpgrid.workspace.grid",
        "Workspace": "sgpgrid.workspace.workspace",
        "open_workspace": "sgpgrid.workspace.workspace",
    },
)

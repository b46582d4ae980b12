"""The workspace: a grid over pose space and its store, read through checked accessors."""

from sgpgrid.workspace.components import ComponentTable
from sgpgrid.workspace.grid import AXES, Grid
from sgpgrid.workspace.workspace import Workspace, open_workspace

__all__ = ["AXES", "ComponentTable", "Grid", "Workspace", "open_workspace"]

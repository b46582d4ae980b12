"""The one orchestrator of the store's stages: evaluate, then label, each resumable.

The app layer's runner and the analysis drivers (paper Tables 1 and 2) build workspaces
through :func:`build_workspace`; nothing else chains stages.
"""

from __future__ import annotations

from sgpgrid.model import Mechanism
from sgpgrid.stages.evaluate.stage import evaluate
from sgpgrid.stages.label.stage import label_workspace
from sgpgrid.store.executor import Execution
from sgpgrid.workspace.grid import Grid
from sgpgrid.workspace.workspace import Workspace

STORE_STAGES = ("evaluate", "label")


def build_workspace(
    mechanism: Mechanism,
    grid: Grid,
    target,
    *,
    stages: tuple[str, ...] = STORE_STAGES,
    chunks=None,
    execution: Execution | None = None,
    config: dict | None = None,
    skip: bool = True,
) -> Workspace:
    """Run the store stages ``stages`` (in order) for a workspace definition.

    Parameters
    ----------
    mechanism, grid
        The workspace definition.
    target : str, Path or zarr.abc.store.Store
        Where the store lives (created if missing; refused if of another definition).
    stages : tuple of str
        A prefix of :data:`STORE_STAGES`.
    chunks : tuple of int, optional
        Chunk shape (default: :func:`~sgpgrid.store.chunking.default_chunks`).
    execution : Execution, optional
        Workers, progress bars and Dask client.
    config : dict, optional
        The run configuration, recorded in the store.
    skip : bool
        Let evaluation skip chunks that interval bounds put outside the leg limits.

    Returns
    -------
    Workspace
    """
    if tuple(stages) != STORE_STAGES[: len(stages)]:
        raise ValueError(f"stages must be a prefix of {STORE_STAGES}, got {stages!r}")
    execution = execution or Execution()
    options = {"workers": execution.workers, "progress": execution.progress}
    workspace = evaluate(
        mechanism,
        grid,
        target,
        chunks=chunks,
        skip=skip,
        client=execution.client,
        config=config,
        **options,
    )
    if "label" in stages:
        label_workspace(workspace, client=execution.client, **options)
    return workspace

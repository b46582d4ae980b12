"""Cell counts of a labelled workspace by aspect (the purpose of paper Table 3)."""

from __future__ import annotations

import numpy as np

from sgpgrid.analysis._checks import as_workspace


def grid_summary(workspace) -> dict:
    """Cell counts of a labelled workspace by aspect (the purpose of paper Table 3).

    For each aspect: its cells, the cells of its largest component, the cells in other
    components (fragments the planner cannot reach from the main one) and their share.

    Parameters
    ----------
    workspace : Workspace or store location
        A labelled workspace, or where its store is (opened with
        :func:`~sgpgrid.open_workspace`).

    Returns
    -------
    dict
        ``grid`` (its shape), ``cells`` (all of them), ``positive`` and ``negative`` (each
        ``cells``, ``components``, ``largest``, ``second_largest``, ``fragments`` and
        ``fragment_share``), ``planner_cells`` (the two largest components) and ``outside``
        (cells of state 0). JSON types only.

    Raises
    ------
    StageMissingError
        If the workspace is not labelled.
    StoreError
        If ``workspace`` is not a workspace or the location of one.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from sgpgrid import Grid, Mechanism, build_workspace, grid_summary, paper
    >>> grid = Grid(*zip(*paper.TABLE2_BOUNDS), 5)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     ws = build_workspace(Mechanism.paper(), grid, pathlib.Path(tmp) / "ws", progress=False)
    ...     summary = grid_summary(ws)
    >>> summary["cells"], summary["positive"]["cells"], summary["negative"]["cells"]
    (15625, 179, 6)
    >>> positive = summary["positive"]
    >>> positive["largest"] + positive["fragments"] == positive["cells"]
    True
    """
    workspace = as_workspace(workspace)
    table = workspace.components
    size = workspace.grid.size
    summary = {"grid": list(workspace.grid.shape), "cells": size}
    for aspect, name in ((1, "positive"), (-1, "negative")):
        of_aspect = table.aspect == aspect
        cells = int(table.cells[of_aspect].sum())
        ordered = np.sort(table.cells[of_aspect])[::-1]
        largest = int(ordered[0]) if ordered.size else 0
        summary[name] = {
            "cells": cells,
            "components": int(of_aspect.sum()),
            "largest": largest,
            "second_largest": int(ordered[1]) if ordered.size > 1 else 0,
            "fragments": cells - largest,
            "fragment_share": (cells - largest) / cells if cells else 0.0,
        }
    reachable = summary["positive"]["largest"] + summary["negative"]["largest"]
    summary["planner_cells"] = reachable
    summary["outside"] = size - summary["positive"]["cells"] - summary["negative"]["cells"]
    return summary

"""Cell counts of a labelled workspace by aspect (the purpose of paper Table 3)."""

from __future__ import annotations

import numpy as np

from sgpgrid.workspace import Workspace


def grid_summary(workspace: Workspace) -> dict:
    """Cell counts of a labelled workspace by aspect (the purpose of paper Table 3).

    For each aspect: its cells, the cells of its largest component, the cells in other
    components (fragments the planner cannot reach from the main one) and their share.
    """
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

"""The small 6-D workspace the workspace tests share: its grid, chunks and build."""

GRID = ((-1, -1, 0.6, -0.3, -0.3, -0.3), (1, 1, 1.8, 0.3, 0.3, 0.3), (7, 6, 5, 4, 5, 6))
CHUNKS = (4, 3, 2, 4, 3, 6)  # 2 x 2 x 3 x 1 x 2 x 1 chunks, edge chunks included


def build(store, mechanism):
    """Every stage of the small workspace into ``store``; the Workspace."""
    import sgpgrid
    from sgpgrid.workspace import Grid, open_workspace

    ws = sgpgrid.evaluate(mechanism, Grid(*GRID), store, chunks=CHUNKS, progress=False)
    sgpgrid.label(ws, progress=False)
    sgpgrid.clearance(ws, progress=False)
    del ws
    return open_workspace(store)  # reopened: what a later process sees

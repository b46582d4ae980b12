"""Figures of the reachable position workspace (paper Figs. 5 and 6) and of volume convergence.

Every function draws on its own :class:`matplotlib.figure.Figure` with an Agg canvas (never
``pyplot``), so nothing touches matplotlib's global state or needs a display. Each writes one
PNG at :data:`DPI` dots per inch, creating parent directories, and returns its path. The PNG is
exactly ``figsize * DPI`` pixels (no tight bounding box).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from scipy import ndimage

from sgpgrid._png import DPI, save_png
from sgpgrid.errors import InputError
from sgpgrid.workspace.grid import Grid

MAX_POINTS = 40_000
_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
_FACES = ndimage.generate_binary_structure(3, 1)


# -- helpers ---------------------------------------------------------------------------------
def surface_voxels(mask: np.ndarray) -> np.ndarray:
    """Indices of the surface cells of a 3-D mask.

    A surface cell is in the mask and has at least one of its six face neighbours outside the
    mask or off the grid.

    Parameters
    ----------
    mask : ndarray of bool, shape (nx, ny, nz)

    Returns
    -------
    ndarray of int64, shape (k, 3)
        Node indices of the surface cells, in C order.
    """
    mask = np.asarray(mask)
    if mask.dtype != np.bool_ or mask.ndim != 3:
        raise InputError(f"mask must be a 3-D boolean array, got {mask.ndim}-D {mask.dtype}")
    interior = ndimage.binary_erosion(mask, structure=_FACES, border_value=0)
    return np.argwhere(mask & ~interior).astype(np.int64)


def _check_masks(masks, grid: Grid) -> dict[str, np.ndarray]:
    if not isinstance(masks, dict) or not masks:
        raise InputError("masks must be a non-empty dict mapping a label to a boolean array")
    shape = tuple(grid.shape[:3])
    checked = {}
    for label, mask in masks.items():
        arr = np.asarray(mask)
        if arr.dtype != np.bool_:
            raise InputError(f"mask {label!r} must be boolean, got dtype {arr.dtype}")
        if arr.shape != shape:
            raise InputError(
                f"mask {label!r} has shape {arr.shape}, but the grid's position nodes have "
                f"shape {shape}"
            )
        checked[str(label)] = arr
    return checked


def _cell_bounds(grid: Grid, axis: int) -> tuple[float, float]:
    """Outer edges of the cells along ``axis`` (node bounds plus or minus half a cell)."""
    half = grid.spacing[axis] / 2
    return grid.lower[axis] - half, grid.upper[axis] + half


def _occupied_bounds(union: np.ndarray, grid: Grid) -> list[tuple[float, float]]:
    """Per position axis, the cell edges of the occupied region (the grid's if it is empty)."""
    bounds = []
    for axis in range(3):
        other = tuple(a for a in range(3) if a != axis)
        hit = np.flatnonzero(union.any(axis=other))
        if hit.size == 0:
            return [_cell_bounds(grid, a) for a in range(3)]
        nodes, half = grid.nodes(axis), grid.spacing[axis] / 2
        bounds.append((nodes[hit[0]] - half, nodes[hit[-1]] + half))
    return bounds


def _volume_text(mask: np.ndarray, grid: Grid) -> str:
    count = int(np.count_nonzero(mask))
    return f"{count * grid.cell_volume:.4f} unit³ ({count} cells)"


def workspace_figsize(n_panels: int) -> tuple[float, float]:
    """Size in inches of :func:`position_workspace_figure` with ``n_panels`` masks."""
    return (5.6 * n_panels + 1.0, 5.6)


def slices_figsize(n_slices: int) -> tuple[float, float]:
    """Size in inches of :func:`position_slices_figure` with ``n_slices`` z levels."""
    rows = -(-(n_slices + 1) // 3)
    return (13.5, 4.2 * rows + 0.9)


CONVERGENCE_FIGSIZE = (7.0, 4.8)


# -- figures ---------------------------------------------------------------------------------
def position_workspace_figure(
    masks: dict[str, np.ndarray],
    grid: Grid,
    path,
    *,
    title: str,
    elev: float = -28.0,
    azim: float = -60.0,
) -> Path:
    """3-D point clouds of the surface cells of position workspaces (paper Figs. 5, 6).

    Parameters
    ----------
    masks : dict of str to ndarray of bool
        Label to mask over the grid's position nodes, shape ``grid.shape[:3]``; one panel each.
    grid : Grid
        A 3-axis grid, or a 6-axis grid whose first three axes are the masks' axes.
    path : str or Path
        The PNG to write; parent directories are created.
    title : str
        Figure title.
    elev, azim : float
        Viewing angles in degrees. The default looks from below, where the paper's tapered
        recesses are.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        For an empty ``masks``, or a mask that is not boolean or not of the position shape.

    Notes
    -----
    Each panel shows the surface cells (:func:`surface_voxels`), at most :data:`MAX_POINTS`
    of them (a fixed random subsample), coloured by z, in an equal-aspect box around the
    occupied cells of all masks. The panel title gives the mask's volume, cells times
    ``grid.cell_volume``.
    """
    masks = _check_masks(masks, grid)
    union = np.logical_or.reduce(list(masks.values()))
    bounds = _occupied_bounds(union, grid)
    # a marker about one cell wide: the box's largest side spans ~55% of a panel's width
    cell_pt = 0.55 * 72 * workspace_figsize(1)[1] * max(grid.spacing[:3])
    size = (1.5 * cell_pt / max(hi - lo for lo, hi in bounds)) ** 2
    coords = [grid.nodes(a) for a in range(3)]
    rng = np.random.default_rng(0)
    fig = Figure(figsize=workspace_figsize(len(masks)), dpi=DPI, layout="constrained")
    scatter = None
    for i, (label, mask) in enumerate(masks.items()):
        ax = fig.add_subplot(1, len(masks), i + 1, projection="3d")
        idx = surface_voxels(mask)
        thinning = max(1.0, len(idx) / MAX_POINTS)
        if len(idx) > MAX_POINTS:
            idx = idx[np.sort(rng.choice(len(idx), MAX_POINTS, replace=False))]
        xyz = [coords[a][idx[:, a]] for a in range(3)]
        if len(idx):
            scatter = ax.scatter(
                *xyz,
                c=xyz[2],
                cmap="viridis",
                vmin=bounds[2][0],
                vmax=bounds[2][1],
                s=size * thinning,
                marker="s",
                linewidths=0,
                depthshade=False,
            )
        else:
            ax.text2D(0.5, 0.5, "empty", transform=ax.transAxes, ha="center", color="grey")
        ax.set_xlim(*bounds[0])
        ax.set_ylim(*bounds[1])
        ax.set_zlim(*bounds[2])
        ax.set_box_aspect([hi - lo for lo, hi in bounds], zoom=0.85)
        ax.view_init(elev=elev, azim=azim)
        ax.set_xlabel("x (unit)")
        ax.set_ylabel("y (unit)")
        ax.set_zlabel("z (unit)")
        ax.tick_params(labelsize=7)
        ax.set_title(f"{label}\nvolume {_volume_text(mask, grid)}", fontsize=10)
    if scatter is not None:
        fig.colorbar(scatter, ax=fig.axes, shrink=0.6, pad=0.02, label="z (unit)")
    fig.suptitle(title)
    return save_png(fig, path)


def _combination_table(labels: list[str]) -> tuple[np.ndarray, list[str]]:
    """RGB per bit code (bit i set: in mask i) and its legend label; code 0 is 'none'."""
    base = [np.array(to_rgb(_COLOURS[i % len(_COLOURS)])) for i in range(len(labels))]
    table = np.ones((2 ** len(labels), 3))
    names = ["none"] * len(table)
    for code in range(1, len(table)):
        bits = [i for i in range(len(labels)) if code >> i & 1]
        mix = np.mean([base[i] for i in bits], axis=0)
        table[code] = mix * (0.85 ** (len(bits) - 1))  # overlaps a little darker
        names[code] = " & ".join(labels[i] for i in bits) + (" only" * (len(labels) > 1))
        if len(bits) == len(labels) and len(labels) > 1:
            names[code] = "all masks" if len(labels) > 2 else " & ".join(labels)
    return table, names


def position_slices_figure(
    masks: dict[str, np.ndarray],
    grid: Grid,
    path,
    *,
    title: str,
    z_values=None,
) -> Path:
    """x-y sections of position workspaces at several z, and one x-z section.

    Parameters
    ----------
    masks, grid, path, title
        As for :func:`position_workspace_figure` (at most 6 masks).
    z_values : sequence of float, optional
        The z of the x-y sections (1 to 11 values, each snapped to the nearest node). Default:
        5 levels spread evenly inside the z range where any mask is nonempty.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        For bad masks (see :func:`position_workspace_figure`), more than 6 masks, or z values
        outside the grid's cells.

    Notes
    -----
    Each cell is coloured by which masks contain it (a categorical image; overlaps in a darker
    mixed colour); the legend lists the combinations that occur. The last panel is the x-z
    section at the y node with the largest cross-section of all masks together; dashed lines
    mark the z of the x-y sections.
    """
    masks = _check_masks(masks, grid)
    if len(masks) > len(_COLOURS):
        raise InputError(f"at most {len(_COLOURS)} masks can be overlaid, got {len(masks)}")
    labels = list(masks)
    codes = np.zeros(grid.shape[:3], dtype=np.int64)
    for i, mask in enumerate(masks.values()):
        codes |= mask.astype(np.int64) << i
    table, names = _combination_table(labels)
    z_nodes = grid.nodes(2)
    zlo, zhi = _cell_bounds(grid, 2)
    if z_values is None:
        filled = np.flatnonzero((codes > 0).any(axis=(0, 1)))
        first, last = (filled[0], filled[-1]) if filled.size else (0, len(z_nodes) - 1)
        z_values = np.linspace(z_nodes[first], z_nodes[last], 7)[1:-1]
    z_values = np.atleast_1d(np.asarray(z_values, dtype=float))
    if not 1 <= z_values.size <= 11 or z_values.ndim != 1:
        raise InputError(f"give 1 to 11 z values, got {z_values.size}")
    if np.any(~np.isfinite(z_values)) or np.any((z_values < zlo) | (z_values > zhi)):
        raise InputError(f"z values {z_values.tolist()} must lie in [{zlo:.6g}, {zhi:.6g}]")
    z_index = np.clip(np.rint((z_values - grid.lower[2]) / grid.spacing[2]), 0, len(z_nodes) - 1)
    z_index = z_index.astype(np.int64)
    j = int(np.argmax((codes > 0).sum(axis=(0, 2))))
    bounds = _occupied_bounds(codes > 0, grid)
    fig = Figure(figsize=slices_figsize(len(z_index)), dpi=DPI, layout="constrained")
    rows = -(-(len(z_index) + 1) // 3)
    present = set()

    def section(p, image, v, name):  # x horizontal, axis v vertical
        ax = fig.add_subplot(rows, 3, p + 1)
        present.update(np.unique(image).tolist())
        (xlo, xhi), (vlo, vhi) = _cell_bounds(grid, 0), _cell_bounds(grid, v)
        ax.imshow(
            table[image.T], extent=(xlo, xhi, vlo, vhi), origin="lower", interpolation="nearest"
        )
        for a, (lo, hi), setter in ((0, (xlo, xhi), ax.set_xlim), (v, (vlo, vhi), ax.set_ylim)):
            pad = 3 * grid.spacing[a]
            setter(max(lo, bounds[a][0] - pad), min(hi, bounds[a][1] + pad))
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("x (unit)")
        ax.set_ylabel(f"{'xyz'[v]} (unit)")
        return ax

    for p, k in enumerate(z_index):
        section(p, codes[:, :, k], 1, f"x-y section at z = {z_nodes[k]:.3f} unit")
    name = f"x-z section at y = {grid.nodes(1)[j]:.3f} unit (largest)"
    ax = section(len(z_index), codes[:, j, :], 2, name)
    for k in z_index:
        ax.axhline(z_nodes[k], color="0.4", lw=0.7, ls="--")
    handles = [
        Patch(facecolor=table[c], edgecolor="0.3", label=names[c])
        for c in sorted(present - {0}) or range(1, len(table))
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 4))
    fig.suptitle(title)
    return save_png(fig, path)


def volume_convergence_figure(rows, path, *, title: str) -> Path:
    """Workspace volume against cells per axis, ours and the paper's (Table 1).

    Parameters
    ----------
    rows : list of dict
        Each with ``n`` (cells per axis) and ``volume`` (unit³), and optionally
        ``paper_volume`` and ``reference`` (a volume drawn as a dashed horizontal line,
        labelled by the row's ``reference_label``, default "reference"). ``None`` means absent.
    path : str or Path
        The PNG to write; parent directories are created.
    title : str
        Figure title.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        If ``rows`` is empty or a row lacks ``n`` or ``volume``.
    """
    rows = _convergence_rows(rows, ("volume",))
    fig = Figure(figsize=CONVERGENCE_FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    _draw_convergence(ax, rows, [("volume", "sgpgrid", "o-")], "paper_volume")
    references = {}
    for r in rows:
        if r.get("reference") is not None:
            references[float(r["reference"])] = r.get("reference_label", "reference")
    for value, name in references.items():
        ax.axhline(value, color="0.35", ls="--", lw=1, label=f"{name} ({value:.6g} unit³)")
    ax.legend()
    ax.set_title(title)
    return save_png(fig, path)


def aspect_convergence_figure(rows, path, *, title: str) -> Path:
    """Both aspects' volumes against cells per axis, ours and the paper's (Table 2).

    One panel per aspect: every cell of the aspect, its largest component, and the paper's
    figure where it has one.

    Parameters
    ----------
    rows : list of dict
        Each with ``n`` and, per aspect ``a`` in ``positive`` and ``negative``, ``a``
        (volume, unit³), ``a_largest`` and optionally ``paper_a`` (``None``: absent).
    path : str or Path
        The PNG to write; parent directories are created.
    title : str
        Figure title.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        If ``rows`` is empty or a row lacks a key it needs.
    """
    aspects = ("positive", "negative")
    keys = aspects + tuple(f"{a}_largest" for a in aspects)
    rows = _convergence_rows(rows, keys)
    width, height = CONVERGENCE_FIGSIZE
    fig = Figure(figsize=(2 * width, height), dpi=DPI, layout="constrained")
    for i, aspect in enumerate(aspects):
        ax = fig.add_subplot(1, 2, i + 1)
        series = [(aspect, "sgpgrid", "o-"), (f"{aspect}_largest", "sgpgrid, largest comp.", "^:")]
        _draw_convergence(ax, rows, series, f"paper_{aspect}")
        ax.legend()
        ax.set_title(f"{aspect} aspect")
    fig.suptitle(title)
    return save_png(fig, path)


def _convergence_rows(rows, keys) -> list[dict]:
    rows = list(rows)
    if not rows:
        raise InputError("rows must hold at least one row")
    for row in rows:
        if not isinstance(row, dict) or any(k not in row for k in ("n", *keys)):
            raise InputError(
                f"each row needs the keys 'n' and {', '.join(map(repr, keys))}, got {row!r}"
            )
    return sorted(rows, key=lambda r: float(r["n"]))


def _draw_convergence(ax, rows, series, paper_key) -> None:
    n = np.array([float(r["n"]) for r in rows])
    for key, name, style in series:
        ax.plot(n, [float(r[key]) for r in rows], style, label=name)
    paper = [(float(r["n"]), float(r[paper_key])) for r in rows if r.get(paper_key) is not None]
    if paper:
        ax.plot(*zip(*paper, strict=True), "s--", mfc="none", label="paper")
    ax.set_xscale("log")
    ax.set_xticks(n, [f"{v:g}" for v in n])
    ax.minorticks_off()
    ax.set_xlabel("cells per axis n")
    ax.set_ylabel("volume (unit³)")
    ax.grid(True, alpha=0.3)

"""Writing a matplotlib figure as PNG without pyplot (no global state, no display)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 150


def save_png(fig: Figure, path) -> Path:
    """Write ``fig`` to ``path`` (exactly ``figsize * DPI`` pixels), release it, return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        FigureCanvasAgg(fig).print_png(path)  # print_png uses fig.dpi: exactly figsize * DPI
    finally:
        fig.clear()
    return path

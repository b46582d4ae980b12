"""What the sweep's figures share: writing a PNG, a panel without data, a quiet NaN median."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from sgpgrid._png import save_png
from sgpgrid.app.sweep._checks import output_path
from sgpgrid.errors import InputError


def write_png(fig: Figure, path) -> Path:
    """:func:`sgpgrid._png.save_png` to ``path`` (its directory created), an OSError (a
    read-only directory ...) raised as InputError."""
    path = output_path(path)
    try:
        return save_png(fig, path)
    except OSError as error:
        raise InputError(f"cannot write the figure {str(path)!r}: {error}") from error


def no_data(ax, text: str) -> None:
    """Say in the middle of an empty panel why it is empty."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.4")


def nan_reduce(function, values: np.ndarray, axis) -> np.ndarray:
    """``np.nanmedian`` (``np.nanmin`` ...) over ``axis``, NaN for an all-NaN slice without
    the RuntimeWarning numpy gives for it."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return function(values, axis=axis)


def safe_name(name: str) -> str:
    """``name`` with every character but letters, digits, ``-`` and ``_`` as ``_``: a file
    name part."""
    return "".join(c if c.isascii() and (c.isalnum() or c in "-_") else "_" for c in name)

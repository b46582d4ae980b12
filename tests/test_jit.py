"""sgpgrid._jit.borrowed: the same memory, shape and strides, without an owner."""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import borrowed, serial


@serial
def _fill_rows(x):
    """Row i of ``x`` (through a borrowed view of each row) set to i; the borrowed array's
    shape and strides as a tuple."""
    y = borrowed(x)
    for i in range(y.shape[0]):
        row = y[i]
        for j in range(row.shape[0]):
            row[j] = i
    return y.shape, y.strides


@serial
def _sum_borrowed(x):
    y = borrowed(x)
    total = 0.0
    for i in range(y.shape[0]):
        total += y[i]
    return total


def test_a_borrowed_array_is_the_same_memory_shape_and_strides():
    base = np.zeros((4, 10))
    view = base[:, ::3]  # not contiguous: strides (80, 24)
    shape, strides = _fill_rows(view)
    assert shape == view.shape and strides == view.strides
    expected = np.zeros((4, 10))
    expected[:, ::3] = np.arange(4.0)[:, None]
    np.testing.assert_array_equal(base, expected)  # written through the borrowed views only


def test_a_borrowed_array_reads_what_the_owner_holds():
    x = np.random.default_rng(0).standard_normal(1001)[::2]
    assert _sum_borrowed(x) == sum(x.tolist())  # the same order of additions

"""The one place that holds sgpgrid's Numba options.

Kernels are decorated with :func:`serial`, :func:`inlined` or :func:`parallel`. All are
lazy: nothing compiles at import, a kernel compiles on its first call.

* ``serial`` kernels are cached on disk and release the GIL, so the chunk executor can run
  one per thread (a Zarr chunk is the unit of parallel work).
* ``parallel`` kernels (``prange`` over a batch) are not cached: caching ``parallel=True``
  functions has crashed elsewhere (docs/design.md), and they are only used for in-memory
  batch calls such as ``Mechanism.ik``.

The thread count for both is ``NUMBA_NUM_THREADS`` (Numba reads the environment variable;
the chunk executor uses the same number of threads).
"""

from __future__ import annotations

import numba
from numba.core import types
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

SERIAL_OPTIONS = {"nogil": True, "cache": True, "error_model": "numpy"}
PARALLEL_OPTIONS = {"nogil": True, "cache": False, "parallel": True}


def serial(function):
    """Compile ``function`` lazily as a cached, GIL-free serial kernel."""
    return numba.njit(**SERIAL_OPTIONS)(function)


def inlined(function):
    """:func:`serial`, and inlined into every kernel that calls it (Numba IR inlining).

    For the small helpers called per cell: an ordinary call of a compiled function that
    takes arrays is not free (docs/design.md, on kernel calls).
    """
    return numba.njit(inline="always", **SERIAL_OPTIONS)(function)


def parallel(function):
    """Compile ``function`` lazily as a multi-threaded (``prange``) kernel."""
    return numba.njit(**PARALLEL_OPTIONS)(function)


@intrinsic
def borrowed(typingctx, array):
    """The same array (data, shape, strides) without its memory's owner, in jitted code: no
    reference count is kept of it or of its views (each counted reference is an atomic
    increment and decrement at every call that passes an array and at every view;
    docs/design.md, Numba).

    For kernels that pass scratch arrays to many small kernels per item. The caller keeps
    ``array`` alive for as long as the borrowed one is used, and nothing may store the
    borrowed array or a view of it beyond that (nor return it to Python).
    """
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, args):
        source = make_array(array)(context, builder, value=args[0])
        out = make_array(array)(context, builder)
        populate_array(out, data=source.data, shape=source.shape, strides=source.strides,
                       itemsize=source.itemsize, meminfo=None, parent=None)  # fmt: skip
        return out._getvalue()

    return array(array), codegen


def num_threads() -> int:
    """Threads to use: ``NUMBA_NUM_THREADS`` if set, else the machine's cores."""
    return int(numba.config.NUMBA_NUM_THREADS)

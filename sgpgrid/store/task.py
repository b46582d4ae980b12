"""The base of chunk tasks: picklable, reaching their arrays through the Zarr store object.

A task is built once by the coordinating process and sent to threads or Dask workers. It
carries the store object (which pickles; a path would tie it to one file system), and opens
its arrays on first use in whichever process runs it; open handles are never pickled.
"""

from __future__ import annotations

import zarr


class ChunkTask:
    """Holds ``store`` and opens arrays lazily, once per process.

    Subclasses call :meth:`array` (``mode`` ``"r"`` or ``"r+"``) where they need one.
    """

    def __init__(self, store):
        self.store = store
        self._opened: dict = {}

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_opened"] = {}
        return state

    def array(self, path: str, mode: str = "r") -> zarr.Array:
        """The array at ``path`` in the store, opened on first use."""
        key = (path, mode)
        if key not in self._opened:
            self._opened[key] = zarr.open_array(self.store, path=path, mode=mode)
        return self._opened[key]

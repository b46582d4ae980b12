"""Store mechanics: chunk I/O, checked block reads, codecs, checkpoints, the writer lock,
the occupancy record and the executor that runs chunk tasks.

Knows no stage and no workspace definition: every stage and the workspace build on it.
"""

from sgpgrid.store.chunking import default_chunks
from sgpgrid.store.executor import Execution, map_chunks
from sgpgrid.store.lock import writer_lock

__all__ = ["Execution", "default_chunks", "map_chunks", "writer_lock"]

"""The one stage loop: run a chunk task over the chunks a checkpoint still lacks.

Every chunk pass of every stage (evaluation, the labeller's local and relabel passes) is this
loop: pending chunks -> executor -> mark each finished chunk -> flush the checkpoint, also
when a task raises or the user interrupts, so that a rerun redoes only what was not finished.
Stage status lives in the group's ``stages`` attribute, written here and only here.
"""

from __future__ import annotations

import zarr

from sgpgrid.store.checkpoint import Checkpoint
from sgpgrid.store.executor import Execution


def run_pending(checkpoint: Checkpoint, task, execution: Execution, description: str) -> None:
    """Run ``task`` on every chunk ``checkpoint`` has not recorded as finished.

    The task's result for a chunk is recorded as that chunk's figures (in the checkpoint's
    field order) when the checkpoint has fields.
    """
    pending = checkpoint.pending()
    if not pending:
        return
    try:
        for index, figures in execution.map(task, pending, description):
            checkpoint.mark(index, figures)
    finally:
        # on an error or Ctrl-C too: every chunk finished so far is kept for the resume
        checkpoint.flush()


def stages_of(group: zarr.Group) -> dict:
    """The ``stages`` attribute of a workspace group: stage name -> its record."""
    return dict(group.attrs.get("stages", {}))


def set_stage(group: zarr.Group, name: str, record: dict | None) -> None:
    """Set (or with ``None`` remove) one stage's record, keeping the other stages'."""
    stages = stages_of(group)
    if record is None:
        stages.pop(name, None)
    else:
        stages[name] = record
    group.attrs["stages"] = stages


def stage_complete(group: zarr.Group, name: str) -> bool:
    """Whether stage ``name`` is recorded as complete in ``group``."""
    return bool(stages_of(group).get(name, {}).get("complete", False))

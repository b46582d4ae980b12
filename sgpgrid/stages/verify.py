"""Verify a workspace store, and repair it by marking what is damaged for recomputation.

:func:`verify` checks, without writing anything:

* the attributes: the definition's hash matches the definition;
* the records: every stage marked complete has its arrays and records, the evaluation's
  per-chunk figures are readable and agree with its stage record, and the component
  table agrees with the stage record and the evaluation;
* presence: ``state``, ``labels`` and ``clearance`` hold a chunk exactly where the
  evaluation recorded a cell of either aspect (:mod:`sgpgrid.store.blocks`), so a
  lost chunk file is found, not read as zeros;
* content (``checksums=True``): every chunk decodes and passes its crc32c checksum, the
  state chunk's cell counts equal its record, and labels and clearance are nonzero exactly
  at the cells of nonzero state; every other array (records, tables, roadmaps) decodes.

:func:`repair` deletes the damaged chunks and records and resets the stages that wrote
them and every stage that depends on them (labels and clearance depend on the whole
state), so the next run recomputes exactly that: a damaged state chunk is re-evaluated
alone, the labelling and the clearance are redone.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import zarr

from sgpgrid.errors import StoreDamagedError
from sgpgrid.stages.label import passes as label_passes
from sgpgrid.store import keyvalue
from sgpgrid.store.blocks import chunk_key, read_block, read_whole
from sgpgrid.store.checkpoint import Checkpoint, remove_checkpoint
from sgpgrid.store.executor import Execution
from sgpgrid.store.lock import writer_lock
from sgpgrid.store.occupancy import COUNT_FIELDS
from sgpgrid.store.occupancy import STAGE as EVALUATE
from sgpgrid.store.occupancy import occupied as occupied_chunks_of
from sgpgrid.store.stage import set_stage
from sgpgrid.workspace.components import ComponentTable
from sgpgrid.workspace.grid import AXES
from sgpgrid.workspace.workspace import Workspace, definition_hash

GRID_ARRAYS = {"state": EVALUATE, "labels": "label", "clearance": "clearance"}
STAGE_MEMBERS = {
    EVALUATE: ("state",),
    "label": ("labels", "components"),
    "clearance": ("clearance",),
}
DEPENDENTS = {EVALUATE: ("label", "clearance"), "label": (), "clearance": ()}
WORK_MEMBERS = ("checkpoint", "progress", "_label_work", "_clearance_work")


@dataclass(frozen=True)
class Damage:
    """One damaged item: an array (and chunk), or a record, and the stage that wrote it."""

    array: str
    chunk: tuple[int, ...] | None
    problem: str
    stage: str  # "evaluate", "label", "clearance", or "derived" (projections, roadmaps)

    def __str__(self) -> str:
        where = self.array if self.chunk is None else f"{self.array} chunk {self.chunk}"
        return f"{where}: {self.problem} (stage {self.stage})"


@dataclass
class Verification:
    """What :func:`verify` found."""

    location: str
    damage: list[Damage] = field(default_factory=list)
    chunks_read: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def intact(self) -> bool:
        return not self.damage

    def report(self, limit: int = 20) -> str:
        """A human-readable summary (at most ``limit`` damage lines)."""
        head = "intact" if self.intact else f"DAMAGED: {len(self.damage)} problem(s)"
        lines = [f"{self.location}: {head} ({self.chunks_read} chunks read)"]
        lines += [f"  {d}" for d in self.damage[:limit]]
        if len(self.damage) > limit:
            lines.append(f"  ... and {len(self.damage) - limit} more")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def verify(workspace: Workspace, *, checksums: bool = True, workers=None, progress=True):
    """Check a workspace store's arrays, chunks and records; nothing is written.

    Parameters
    ----------
    workspace : Workspace
    checksums : bool
        Also read every chunk (checksums, decoding, cell counts); False checks the
        attributes, records and chunk presence only (fast: no chunk is read).
    workers, progress
        Threads and progress bar for reading the chunks.

    Returns
    -------
    Verification
    """
    result = Verification(workspace.location)
    meta = workspace.meta
    if definition_hash(meta["workspace"]) != meta["hash"]:
        result.damage.append(Damage("attributes", None, "definition hash mismatch", EVALUATE))
    counts = _evaluation_record(workspace, result)
    _check_stage_members(workspace, result)
    if counts is not None:
        occupied = occupied_chunks_of(counts)
        _check_presence(workspace, occupied, counts.done, result)
        if checksums:
            _check_content(workspace, counts, occupied, result, Execution(workers, progress))
    if workspace.stage_complete("label"):
        _check_table(workspace, result)
    if checksums:
        _check_other_arrays(workspace, result)
    _note_checksums(workspace, result)
    return result


def _evaluation_record(workspace: Workspace, result: Verification):
    """The evaluation's per-chunk record, or None if there is none or it is unusable."""
    stage = workspace.stages.get(EVALUATE)
    if stage is None and "state" not in workspace.group:
        return None
    try:
        counts = Checkpoint(workspace.group, EVALUATE, workspace.chunk_grid, fields=COUNT_FIELDS)
    except StoreDamagedError as exc:
        result.damage.append(Damage("checkpoint/evaluate", None, _short(exc), EVALUATE))
        return None
    data_key = f"{counts.key}_data"
    if stage and stage.get("complete"):
        problem = None
        if data_key not in workspace.group:
            problem = "the per-chunk figures are missing"
        elif not counts.complete:
            problem = "the stage is marked complete but chunks are not"
        elif counts.totals()["positive"] != stage.get("positive") or counts.totals()[
            "negative"
        ] != stage.get("negative"):
            problem = "the per-chunk figures disagree with the stage record"
        if problem:
            result.damage.append(Damage(counts.key, None, problem, EVALUATE))
            return None
    return counts


def _check_stage_members(workspace: Workspace, result: Verification) -> None:
    for stage, members in STAGE_MEMBERS.items():
        if workspace.stage_complete(stage):
            for name in members:
                if name not in workspace.group:
                    result.damage.append(Damage(name, None, "missing", stage))


def _present_chunks(array: zarr.Array) -> set[tuple[int, ...]]:
    prefix = f"{array.path}/c"
    found = set()
    for key in keyvalue.list_prefix(array.store, prefix):
        parts = key[len(prefix) + 1 :].split("/")
        if len(parts) == array.ndim and all(p.isdigit() for p in parts):
            found.add(tuple(int(p) for p in parts))
    return found


def _grid_arrays(workspace: Workspace):
    """(name, array, stage) of the grid arrays whose stage is complete (state: any)."""
    for name, stage in GRID_ARRAYS.items():
        if name in workspace.group and (stage == EVALUATE or workspace.stage_complete(stage)):
            yield name, workspace.group[name], stage


def _check_presence(workspace, occupied, done, result: Verification) -> None:
    for name, array, stage in _grid_arrays(workspace):
        present = _present_chunks(array)
        for index in map(tuple, np.argwhere(done & occupied).tolist()):
            if index not in present:
                result.damage.append(Damage(name, index, "chunk file missing", stage))
        for index in sorted(present):
            if done[index] and not occupied[index]:
                problem = "holds data where the record says the chunk is empty"
                result.damage.append(Damage(name, index, problem, stage))


class _ContentTask:
    """Read one chunk of every grid array; the problems found in it (local threads)."""

    def __init__(self, workspace: Workspace, counts: Checkpoint):
        self.arrays = list(_grid_arrays(workspace))
        self.counts = counts

    def __call__(self, index) -> list[Damage]:
        blocks, problems = {}, []
        for name, array, stage in self.arrays:
            try:
                blocks[name] = read_block(array, index)
            except StoreDamagedError as exc:
                problems.append(Damage(name, index, _short(exc), stage))
        state = blocks.get("state")
        if state is None:
            return problems
        positive = int(np.count_nonzero(state == 1))
        negative = int(np.count_nonzero(state == -1))
        recorded = (int(self.counts.figures(f)[index]) for f in ("positive", "negative"))
        if (positive, negative) != tuple(recorded) or positive + negative != np.count_nonzero(
            state
        ):
            problem = "cell counts differ from the record"
            return [*problems, Damage("state", index, problem, EVALUATE)]  # the rest follows
        for name in ("labels", "clearance"):
            if name in blocks and not np.array_equal(blocks[name] != 0, state != 0):
                problems.append(
                    Damage(name, index, "nonzero cells differ from the state's", GRID_ARRAYS[name])
                )
        return problems


def _check_content(workspace, counts, occupied, result: Verification, execution) -> None:
    chunks = [tuple(i) for i in np.argwhere(counts.done & occupied).tolist()]
    task = _ContentTask(workspace, counts)
    for _, problems in execution.map(task, chunks, "verify: chunks"):
        result.damage.extend(problems)
    result.chunks_read += len(chunks) * len(task.arrays)


def _check_table(workspace: Workspace, result: Verification) -> None:
    try:
        table = ComponentTable.load(workspace.group)
    except StoreDamagedError as exc:
        result.damage.append(Damage("components", None, _short(exc), "label"))
        return
    stage = workspace.stages.get(EVALUATE, {})
    expected = (stage.get("positive", 0) or 0) + (stage.get("negative", 0) or 0)
    if len(table) != workspace.stages["label"].get("components"):
        problem = "the table's length differs from the stage record"
    elif int(table.cells.sum()) != expected:
        problem = "the components' cells do not add up to the evaluated cells"
    else:
        return
    result.damage.append(Damage("components", None, problem, "label"))


def _members_of(group: zarr.Group):
    with warnings.catch_warnings():  # the work records are raw keys, not Zarr members
        warnings.simplefilter("ignore")
        return list(group.members())


def _members(group: zarr.Group, prefix: str = ""):
    for name, member in _members_of(group):
        path = f"{prefix}{name}"
        if isinstance(member, zarr.Group):
            yield from _members(member, f"{path}/")
        else:
            yield path, member


def _check_other_arrays(workspace: Workspace, result: Verification) -> None:
    """Every array but the grid arrays: records, tables, projections, roadmaps."""
    for path, array in _members(workspace.group):
        if path in GRID_ARRAYS:
            continue
        try:
            read_whole(array)
            result.chunks_read += array.nchunks
        except StoreDamagedError as exc:
            result.damage.append(Damage(path, None, _short(exc), _stage_of(path)))


def _stage_of(path: str) -> str:
    if path.startswith("components/"):
        return "label"
    if path.startswith(("checkpoint/evaluate", "progress/evaluate")):
        return EVALUATE
    return "derived"


def _note_checksums(workspace: Workspace, result: Verification) -> None:
    unchecked = [
        path
        for path, array in _members(workspace.group)
        if not any(type(c).__name__ == "Crc32cCodec" for c in array.metadata.codecs)
    ]
    if unchecked:
        shown = ", ".join(unchecked[:5]) + (" ..." if len(unchecked) > 5 else "")
        result.notes.append(
            f"{len(unchecked)} array(s) carry no checksum (written by an older sgpgrid or with "
            f"SGPGRID_CHECKSUMS=off): {shown}; their chunks are checked by counts only"
        )


def _short(exc: Exception) -> str:
    text = str(exc)
    return text.split("; `sgpgrid verify")[0].split(": ", 1)[-1][:160]


def repair(workspace: Workspace, damage: list[Damage]) -> list[str]:
    """Delete what is damaged and reset the stages to recompute; what was done, as lines.

    A damaged chunk of ``state`` (with an intact evaluation record) is deleted and its
    record cleared, so the evaluation redoes that chunk alone; any other damage of a stage
    resets that stage whole. Every stage depending on a reset one is reset too, and derived
    results (projections, roadmaps) are deleted.
    """
    if not damage:
        return []
    done: list[str] = []
    with writer_lock(workspace.store):
        reset = {d.stage for d in damage if d.stage != "derived"}
        chunks = {d.chunk for d in damage if d.stage == EVALUATE and d.chunk is not None}
        whole = any(d.stage == EVALUATE and d.chunk is None for d in damage)
        if chunks and not whole:
            _clear_state_chunks(workspace, sorted(chunks))
            done.append(f"evaluate: {len(chunks)} chunk(s) cleared for re-evaluation")
        for stage in _closure(reset):
            if stage == EVALUATE and not whole:
                set_stage(workspace.group, EVALUATE, None)
                continue
            _reset_stage(workspace, stage)
            done.append(f"{stage}: reset, to be recomputed")
        derived = {d.array for d in damage if d.stage == "derived"}
        for path in sorted(derived | (_derived(workspace) if reset else set())):
            if path in workspace.group:
                del workspace.group[path]
                done.append(f"{path}: deleted (derived)")
    return done


def _closure(stages: set[str]) -> list[str]:
    out = set(stages)
    for stage in stages:
        out.update(DEPENDENTS.get(stage, ()))
    return [s for s in (EVALUATE, "label", "clearance") if s in out]


def _clear_state_chunks(workspace: Workspace, chunks) -> None:
    counts = Checkpoint(workspace.group, EVALUATE, workspace.chunk_grid, fields=COUNT_FIELDS)
    state = workspace.group["state"]
    counts.clear(chunks)  # first: a chunk is never recorded as done without its data
    for index in chunks:
        keyvalue.delete(workspace.store, chunk_key(state, index))


def _reset_stage(workspace: Workspace, stage: str) -> None:
    set_stage(workspace.group, stage, None)  # first: never complete without its data
    for name in STAGE_MEMBERS[stage]:
        if name in workspace.group:
            del workspace.group[name]
    if stage == EVALUATE:
        remove_checkpoint(workspace.group, EVALUATE)
    elif stage == "label":
        label_passes.remove_work(workspace.group)
    else:
        keyvalue.delete_prefix(workspace.store, "_clearance_work")
        for key in [k for k in _checkpoint_names(workspace) if k.startswith("clearance_pass")]:
            remove_checkpoint(workspace.group, key)


def _checkpoint_names(workspace: Workspace) -> list[str]:
    names = []
    for prefix in ("checkpoint", "progress"):
        if prefix in workspace.group:
            names += [n for n, _ in _members_of(workspace.group[prefix])]
    return [n.removesuffix("_data") for n in names]


def _derived(workspace: Workspace) -> set[str]:
    """Members that are neither a stage's arrays nor work records: projections, roadmaps."""
    known = set(GRID_ARRAYS) | {"components"} | set(WORK_MEMBERS) | set(AXES)  # AXES: coords
    return {name for name, _ in _members_of(workspace.group) if name not in known}

"""Run configurations: YAML -> frozen dataclasses, validated here and only here.

Every error names the file, the key and what is wrong, and is raised before anything is
written. Angles are degrees in YAML and radians everywhere else.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sgpgrid import paper
from sgpgrid.errors import ConfigError, GridError
from sgpgrid.model import Mechanism
from sgpgrid.workspace import AXES, Grid

PRESETS = {"paper33": Mechanism.paper}
STAGES = ("evaluate", "label", "clearance", "volume", "figures", "plan", "assembly")
DEFAULT_STAGES = ("evaluate", "label", "volume", "figures")  # `stages` omitted
MAX_NODES = 100_000  # per axis; far beyond any grid that fits a disk, and safe from overflow
_TOP_KEYS = {"name", "mechanism", "grid", "chunks", "output", "stages", "plan", "assembly"}
_ASSEMBLY_KEYS = {"pose", "target", "seed", "time_limit", "cost"}
_PLAN_KEYS = {"start", "goal", "seed", "time_limit", "cost", "clearance_weight"}
_MECH_KEYS = {"preset", "base", "platform", "leg_limits", "name"}
_GRID_KEYS = set(AXES) | {"n", "orientation"}


@dataclass(frozen=True)
class PlanConfig:
    """The ``plan:`` section: a query and its budget (angles in radians here).

    Attributes
    ----------
    start, goal : tuple of 6 float or None
        Poses (x, y, z, alpha, beta, gamma); None when the command line gives them.
    seed : int
    time_limit : float
        Seconds of improvement after the first path (0 = the first path).
    cost : bool
        Penalise low clearance (the paper's costing) or plan by length alone.
    clearance_weight : float
    """

    start: tuple[float, ...] | None = None
    goal: tuple[float, ...] | None = None
    seed: int = 0
    time_limit: float = 1.0
    cost: bool = True
    clearance_weight: float = 2.0


@dataclass(frozen=True)
class AssemblyConfig:
    """The ``assembly:`` section: an assembly-mode change from ``pose`` (radians here).

    ``target`` None means the nearest reachable mode (paper Eq. 22).
    """

    pose: tuple[float, ...] | None = None
    target: tuple[float, ...] | None = None
    seed: int = 0
    time_limit: float = 1.0
    cost: bool = True


@dataclass(frozen=True)
class Config:
    """A resolved run configuration.

    Attributes
    ----------
    name : str
        Run name (used in reports).
    mechanism : Mechanism
    grid : Grid
    chunks : tuple of int or None
        Zarr chunk shape of the state array; None = chosen automatically.
    output : Path
        Directory for the workspace store and results.
    stages : tuple of str
        Stages ``sgpgrid run`` executes, in order.
    source : str
        Where the config came from (file path or ``"<api>"``), for messages.
    """

    name: str
    mechanism: Mechanism
    grid: Grid
    chunks: tuple[int, ...] | None = None
    output: Path = Path("results")
    stages: tuple[str, ...] = DEFAULT_STAGES
    source: str = "<api>"
    plan: PlanConfig | None = None
    assembly: AssemblyConfig | None = None

    @property
    def store_path(self) -> Path:
        return self.output / "workspace.zarr"


def load_config(path: str | Path) -> Config:
    """Load and validate a YAML run configuration.

    Raises
    ------
    ConfigError
        With the file, the key and what is wrong.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    return config_from_dict(data, source=str(path))


def config_from_dict(data: Any, *, source: str = "<api>") -> Config:
    """Validate a config mapping (as loaded from YAML) into a :class:`Config`."""
    err = _Errors(source)
    if not isinstance(data, dict):
        raise err("", f"the config must be a mapping, got {type(data).__name__}")
    err.unknown_keys("", data, _TOP_KEYS)
    name = data.get("name", Path(source).stem if source != "<api>" else "run")
    if not isinstance(name, str) or not name:
        raise err("name", "must be a non-empty string")
    mechanism = _mechanism(data.get("mechanism", {"preset": "paper33"}), err)
    grid = _grid(data.get("grid"), err)
    chunks = _chunks(data.get("chunks", "auto"), grid, err)
    output = data.get("output", f"results/{name}")
    if not isinstance(output, str) or not output:
        raise err("output", "must be a directory path (a string)")
    output_path = Path(output)  # relative paths are relative to where the user runs
    plan = _plan(data["plan"], err) if "plan" in data else None
    assembly = _assembly(data["assembly"], err) if "assembly" in data else None
    default = [*DEFAULT_STAGES, *(["plan"] if plan else []), *(["assembly"] if assembly else [])]
    stages = data.get("stages", default)
    if not isinstance(stages, list) or not all(isinstance(s, str) for s in stages):
        raise err("stages", f"must be a list of stage names from {list(STAGES)}")
    for s in stages:
        if s not in STAGES:
            raise err("stages", f"unknown stage {s!r}; choose from {list(STAGES)}")
    if len(set(stages)) != len(stages) or stages != sorted(stages, key=STAGES.index):
        raise err("stages", f"each stage at most once, in the order {list(STAGES)}")
    if "plan" in stages and (plan is None or plan.start is None or plan.goal is None):
        raise err("plan", "the plan stage needs a plan: section with start and goal")
    if "assembly" in stages and (assembly is None or assembly.pose is None):
        raise err("assembly", "the assembly stage needs an assembly: section with a pose")
    if ("plan" in stages or "assembly" in stages) and grid.ndim != 6:
        raise err("grid", "planning needs a 6-axis grid (give alpha, beta and gamma)")
    return Config(name, mechanism, grid, chunks, output_path, tuple(stages), source, plan, assembly)


def pose_from_degrees(value, key: str, source: str = "<api>") -> tuple[float, ...]:
    """A pose given as YAML or on the command line (angles in degrees), in radians."""
    x = _vector(value, 6, key, _Errors(source))
    return tuple(x[:3]) + tuple(math.radians(a) for a in x[3:])


def _assembly(data, err: _Errors) -> AssemblyConfig:
    if not isinstance(data, dict):
        raise err("assembly", "must be a mapping with a pose (angles in degrees)")
    err.unknown_keys("assembly", data, _ASSEMBLY_KEYS)
    poses = {
        key: pose_from_degrees(data[key], f"assembly.{key}", err.source)
        for key in ("pose", "target")
        if key in data
    }
    query = _plan({k: data[k] for k in ("seed", "time_limit", "cost") if k in data}, err)
    return AssemblyConfig(
        poses.get("pose"), poses.get("target"), query.seed, query.time_limit, query.cost
    )


def _plan(data, err: _Errors) -> PlanConfig:
    if not isinstance(data, dict):
        raise err("plan", "must be a mapping with start and goal (angles in degrees)")
    err.unknown_keys("plan", data, _PLAN_KEYS)
    poses = {}
    for key in ("start", "goal"):
        if key in data:
            poses[key] = pose_from_degrees(data[key], f"plan.{key}", err.source)
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise err("plan.seed", f"must be a non-negative integer, got {seed!r}")
    time_limit = _number(data.get("time_limit", 1.0), "plan.time_limit", err)
    if time_limit < 0:
        raise err("plan.time_limit", f"must be >= 0 seconds, got {time_limit}")
    cost = data.get("cost", True)
    if not isinstance(cost, bool):
        raise err("plan.cost", f"must be true or false, got {cost!r}")
    weight = _number(data.get("clearance_weight", 2.0), "plan.clearance_weight", err)
    if weight < 0:
        raise err("plan.clearance_weight", f"must be >= 0, got {weight}")
    return PlanConfig(poses.get("start"), poses.get("goal"), seed, time_limit, cost, weight)


class _Errors:
    def __init__(self, source: str):
        self.source = source

    def __call__(self, key: str, message: str) -> ConfigError:
        where = f"{self.source}: {key}" if key else self.source
        return ConfigError(f"{where}: {message}")

    def unknown_keys(self, key: str, mapping: dict, allowed: set[str]) -> None:
        for k in mapping:
            if k not in allowed:
                prefix = f"{key}." if key else ""
                raise self(f"{prefix}{k}", f"unknown key; allowed here: {sorted(allowed)}")


def _number(value, key: str, err: _Errors) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise err(key, f"must be a finite number, got {value!r}")
    return float(value)


def _vector(value, length: int, key: str, err: _Errors) -> list[float]:
    if not isinstance(value, list | tuple) or len(value) != length:
        raise err(key, f"must be a list of {length} numbers, got {value!r}")
    return [_number(v, f"{key}[{i}]", err) for i, v in enumerate(value)]


def _mechanism(data, err: _Errors) -> Mechanism:
    if not isinstance(data, dict):
        raise err("mechanism", "must be a mapping with 'preset' or 'base' and 'platform'")
    err.unknown_keys("mechanism", data, _MECH_KEYS)
    limits = data.get("leg_limits", list(paper.LEG_LIMITS))
    leg_min, leg_max = _vector(limits, 2, "mechanism.leg_limits", err)
    if not 0 <= leg_min < leg_max:
        raise err("mechanism.leg_limits", f"need 0 <= leg_min < leg_max, got {limits}")
    if "preset" in data:
        if "base" in data or "platform" in data:
            raise err("mechanism", "give either 'preset' or 'base' and 'platform', not both")
        preset = data["preset"]
        if not isinstance(preset, str) or preset not in PRESETS:
            raise err("mechanism.preset", f"unknown preset {preset!r}; choose from {list(PRESETS)}")
        m = PRESETS[preset]()
        return Mechanism(m.base, m.platform, leg_min, leg_max, name=preset)
    if "base" not in data or "platform" not in data:
        raise err("mechanism", "needs 'preset', or both 'base' and 'platform' (6 points each)")
    anchors = {}
    for part in ("base", "platform"):
        rows = data[part]
        if not isinstance(rows, list) or len(rows) != 6:
            raise err(f"mechanism.{part}", "must be a list of 6 points [x, y, z], one per leg")
        anchors[part] = [_vector(r, 3, f"mechanism.{part}[{i}]", err) for i, r in enumerate(rows)]
    name = data.get("name", "custom")
    if not isinstance(name, str):
        raise err("mechanism.name", "must be a string")
    return Mechanism(anchors["base"], anchors["platform"], leg_min, leg_max, name=name)


def _grid(data, err: _Errors) -> Grid:
    if not isinstance(data, dict):
        raise err("grid", "must be a mapping with x, y, z (and alpha, beta, gamma) and n")
    err.unknown_keys("grid", data, _GRID_KEYS)
    angles = [a for a in AXES[3:] if a in data]
    if angles and len(angles) != 3:
        raise err("grid", "give all three of alpha, beta, gamma, or none (fixed orientation)")
    axes = AXES if angles else AXES[:3]
    for a in axes:
        if a not in data:
            raise err(f"grid.{a}", "missing: give [lower, upper]")
    lower, upper = [], []
    for a in axes:
        lo, hi = _vector(data[a], 2, f"grid.{a}", err)
        if lo >= hi:
            raise err(f"grid.{a}", f"lower bound {lo} must be below upper bound {hi}")
        if not math.isfinite(hi - lo):
            raise err(f"grid.{a}", f"the range {hi - lo} is not a finite number")
        scale = math.pi / 180 if a in AXES[3:] else 1.0  # degrees in YAML, radians in the API
        lower.append(lo * scale)
        upper.append(hi * scale)
    if "n" not in data:
        raise err("grid.n", "missing: nodes per axis (one integer, or one per axis)")
    n = data["n"]
    counts = n if isinstance(n, list) else [n]
    for i, k in enumerate(counts):
        if isinstance(k, bool) or not isinstance(k, int):
            raise err("grid.n", f"must be integers, got {k!r}")
        if k < 2:
            raise err("grid.n", f"must be at least 2 on every axis, got {k} (axis {i})")
        if k > MAX_NODES:
            raise err("grid.n", f"at most {MAX_NODES} nodes per axis, got {k} (axis {i})")
    if isinstance(n, list) and len(n) != len(axes):
        raise err("grid.n", f"give one integer or {len(axes)}, got {len(n)}")
    orientation = (0.0, 0.0, 0.0)
    if "orientation" in data:
        if angles:
            raise err("grid.orientation", "only for a fixed-orientation (x, y, z) grid")
        orientation = tuple(np.deg2rad(_vector(data["orientation"], 3, "grid.orientation", err)))
    try:
        return Grid(lower, upper, counts if len(counts) > 1 else counts[0], orientation)
    except GridError as exc:  # pragma: no cover - the checks above cover Grid's own
        raise err("grid", str(exc)) from None


def _chunks(value, grid: Grid, err: _Errors) -> tuple[int, ...] | None:
    if value == "auto" or value is None:
        return None
    if not isinstance(value, list) or len(value) != grid.ndim:
        raise err("chunks", f"must be 'auto' or a list of {grid.ndim} positive integers")
    for c in value:
        if isinstance(c, bool) or not isinstance(c, int) or c < 1:
            raise err("chunks", f"must be positive integers, got {c!r}")
    return tuple(min(c, n) for c, n in zip(value, grid.n, strict=True))

"""Run configurations: YAML -> frozen dataclasses, validated here and only here.

Every error is one line naming the file, the key and what is wrong, shows at most a short
prefix of a value, and is raised before anything is written. Angles are degrees in YAML and
radians everywhere else.
"""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from sgpgrid.app.config_sections import (
    ConfigErrors,
    check_degrees,
    chunks_section,
    grid_section,
    mechanism_section,
    number,
    vector,
)
from sgpgrid.app.outputs import output_problem
from sgpgrid.app.yaml_loader import Refused, parse_yaml, yaml_message
from sgpgrid.errors import ConfigError
from sgpgrid.model import Mechanism
from sgpgrid.planning.objective import DEFAULT_MARGIN_WEIGHT, DEFAULT_OBJECTIVE, OBJECTIVES
from sgpgrid.workspace import AXES, Grid
from sgpgrid.workspace.grid import short_repr

# the stages of a run besides the store's own (those come from the stage registry), and the
# stages each needs earlier in the list when both are listed
REPORT_STAGES = {"volume": ("label",), "figures": ("evaluate",), "plan": (), "assembly": ()}
DEFAULT_STAGES = ("evaluate", "label", "volume", "figures")  # `stages` omitted
_TOP_KEYS = {"name", "mechanism", "grid", "chunks", "output", "stages", "plan", "assembly"}
_ASSEMBLY_KEYS = {"pose", "target", "seed", "time_limit", "objective", "min_margin"}
_PLAN_KEYS = {"start", "goal", "seed", "time_limit", "objective", "clearance_weight"}
_PLAN_KEYS |= {"margin_weight", "min_margin"}
MAX_NAME = 200  # characters of `name`, a directory name under results/
MAX_CONFIG_BYTES = 1 << 20  # a config is a few hundred bytes; anything near 1 MB is not one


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
    objective : {"margin", "clearance", "length"}
        What the planner minimises: length plus a penalty for a low singularity margin
        (the default), length plus a penalty for low clearance (the paper's cost,
        docs/model.md section 9.2) or length alone.
    clearance_weight : float
        The clearance penalty's weight ``w`` (docs/model.md section 9.2).
    margin_weight : float
        The margin penalty's weight (sgpgrid.planning.objective).
    min_margin : float
        Only motions whose certified margin is at least this (docs/model.md 14).
    """

    start: tuple[float, ...] | None = None
    goal: tuple[float, ...] | None = None
    seed: int = 0
    time_limit: float = 1.0
    objective: str = DEFAULT_OBJECTIVE
    clearance_weight: float = 2.0
    margin_weight: float = DEFAULT_MARGIN_WEIGHT
    min_margin: float = 0.0


@dataclass(frozen=True)
class AssemblyConfig:
    """The ``assembly:`` section: an assembly-mode change from ``pose`` (radians here).

    ``target`` None means the nearest reachable mode (paper Eq. 22).
    """

    pose: tuple[float, ...] | None = None
    target: tuple[float, ...] | None = None
    seed: int = 0
    time_limit: float = 1.0
    objective: str = DEFAULT_OBJECTIVE
    min_margin: float = 0.0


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
    plan : PlanConfig or None
        The ``plan:`` section (the ``plan`` stage's query).
    assembly : AssemblyConfig or None
        The ``assembly:`` section (the ``assembly`` stage's query).
    allow_output_anywhere : bool
        Let ``output`` lie in a system directory or, if relative, leave the working
        directory (:func:`output_problem`); the CLI's ``--allow-output-anywhere``.

    Examples
    --------
    Usually read from YAML by :func:`load_config`; built directly it takes the model's own
    types (angles in radians here, degrees only in YAML):

    >>> from pathlib import Path
    >>> from sgpgrid import Config, Grid, Mechanism, paper
    >>> grid = Grid(*zip(*paper.TABLE2_BOUNDS), 5)
    >>> config = Config("demo", Mechanism.paper(), grid, output=Path("out"), stages=("evaluate",))
    >>> config.store_path
    PosixPath('out/workspace.zarr')
    >>> config.grid.shape, config.stages
    ((5, 5, 5, 5, 5, 5), ('evaluate',))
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
    allow_output_anywhere: bool = False

    @property
    def store_path(self) -> Path:
        return self.output / "workspace.zarr"


def load_config(path: str | Path, *, allow_output_anywhere: bool = False) -> Config:
    """Load and validate a YAML run configuration.

    The file must be a regular file of at most ``MAX_CONFIG_BYTES`` (1 MB): a device, a
    FIFO or a directory is refused without reading it. The YAML is read strictly
    (:class:`~sgpgrid.app.yaml_loader.ConfigLoader`): duplicate keys, aliases that expand
    beyond ``MAX_EXPANDED`` nodes and deep nesting are refused, and numbers such as ``1e5``
    are numbers. ``allow_output_anywhere`` lifts the confinement of ``output``
    (:func:`output_problem`).

    Raises
    ------
    ConfigError
        With the file, the key (or line) and what is wrong, on one line.

    Examples
    --------
    Angles are degrees in YAML and radians in the resolved :class:`Config`:

    >>> import tempfile
    >>> from pathlib import Path
    >>> from sgpgrid import load_config
    >>> text = '''
    ... name: quick
    ... mechanism: {preset: paper33}
    ... grid: {x: [-3, 3], y: [-3, 3], z: [0, 2], alpha: [-30, 30], beta: [-30, 30],
    ...        gamma: [-30, 30], n: 5}
    ... stages: [evaluate, label, volume]
    ... '''
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "quick.yaml").write_text(text)
    ...     config = load_config(Path(tmp) / "quick.yaml")
    >>> config.name, config.grid.shape, config.stages
    ('quick', (5, 5, 5, 5, 5, 5), ('evaluate', 'label', 'volume'))
    >>> round(config.grid.upper[3], 6)
    0.523599

    A mistake names the key:

    >>> from sgpgrid import SgpgridError
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     _ = (Path(tmp) / "bad.yaml").write_text(text.replace("n: 5", "n: 1"))
    ...     try:
    ...         load_config(Path(tmp) / "bad.yaml")
    ...     except SgpgridError as error:
    ...         print(type(error).__name__, "grid.n" in str(error))
    ConfigError True
    """
    if not isinstance(allow_output_anywhere, bool):
        raise ConfigError("allow_output_anywhere must be True or False")
    data = load_yaml(path)
    return config_from_dict(data, source=str(path), allow_output_anywhere=allow_output_anywhere)


def load_yaml(path) -> Any:
    """The parsed content of a YAML file read as a config is (:func:`read_config_text`,
    :func:`~sgpgrid.app.yaml_loader.parse_yaml`); a ConfigError naming the file if it is
    not one."""
    if not isinstance(path, str | os.PathLike):
        raise ConfigError(f"a config path must be a str or Path, got {type(path).__name__}")
    path = Path(path)
    try:
        text = read_config_text(path).decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    try:
        data = parse_yaml(text)
    except Refused as exc:
        raise ConfigError(f"{path}: {yaml_message(exc)}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {yaml_message(exc)}") from None
    return data


def read_config_text(path: Path) -> bytes:
    """The bytes of a config file: a regular file of at most ``MAX_CONFIG_BYTES``, checked
    before a byte is read (``/dev/zero`` would be read until memory ran out, and a FIFO
    would block) and again on the open file (it may have been swapped meanwhile)."""
    try:
        _check_config_file(path, os.stat(path))
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config: {exc.strerror}") from None
    try:
        _check_config_file(path, os.fstat(fd))
        chunks, size = [], 0
        while size <= MAX_CONFIG_BYTES and (chunk := os.read(fd, 1 << 16)):
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read the config: {exc.strerror}") from None
    finally:
        os.close(fd)
    if size > MAX_CONFIG_BYTES:  # it grew after the check
        raise ConfigError(f"{path}: larger than {MAX_CONFIG_BYTES:,} bytes; not a config")
    return b"".join(chunks)


def _check_config_file(path: Path, info: os.stat_result) -> None:
    if not stat.S_ISREG(info.st_mode):
        kind = {
            stat.S_ISDIR: "a directory",
            stat.S_ISFIFO: "a FIFO",
            stat.S_ISCHR: "a character device",
            stat.S_ISBLK: "a block device",
            stat.S_ISSOCK: "a socket",
        }
        what = next((name for test, name in kind.items() if test(info.st_mode)), "special")
        raise ConfigError(f"{path}: is {what}, not a regular file; a config is a YAML file")
    if info.st_size > MAX_CONFIG_BYTES:
        raise ConfigError(
            f"{path}: {info.st_size:,} bytes, larger than {MAX_CONFIG_BYTES:,}; not a config"
        )


def config_from_dict(
    data: Any, *, source: str = "<api>", allow_output_anywhere: bool = False
) -> Config:
    """Validate a config mapping (as loaded from YAML) into a :class:`Config`.

    Raises
    ------
    ConfigError
        Naming ``source`` and the key: unknown keys, wrong types, angles beyond +-180 degrees
        (beta +-90), grids beyond :data:`~sgpgrid.workspace.grid.MAX_CELLS` cells, degenerate
        mechanisms, names that are not plain file names, outputs in or below a system
        directory or (relative ones) outside the working directory, unless
        ``allow_output_anywhere`` (:func:`output_problem`).
    """
    err = ConfigErrors(source)
    if not isinstance(allow_output_anywhere, bool):
        raise err("", "allow_output_anywhere must be True or False")
    if not isinstance(data, dict):
        raise err("", f"the config must be a mapping, got {type(data).__name__}")
    err.unknown_keys("", data, _TOP_KEYS)
    name = _name(data, err)
    mechanism = mechanism_section(data.get("mechanism", {"preset": "paper33"}), err)
    grid = grid_section(data.get("grid"), err)
    chunks = chunks_section(data.get("chunks", "auto"), grid, err)
    output_path = _output(data.get("output", f"results/{name}"), err, allow_output_anywhere)
    plan = _plan(data["plan"], err) if "plan" in data else None
    assembly = _assembly(data["assembly"], err) if "assembly" in data else None
    stages = _stages(data, plan, assembly, err)
    if ("plan" in stages or "assembly" in stages) and grid.ndim != 6:
        raise err("grid", "planning needs a 6-axis grid (give alpha, beta and gamma)")
    return Config(
        name, mechanism, grid, chunks, output_path, tuple(stages), source, plan, assembly,
        allow_output_anywhere,
    )  # fmt: skip


def pose_from_degrees(value, key: str, source: str = "<api>") -> tuple[float, ...]:
    """A pose given as YAML or on the command line (angles in degrees), in radians.

    Raises
    ------
    ConfigError
        Unless ``value`` is 6 finite numbers with alpha and gamma within +-180 degrees and
        beta within +-90.
    """
    err = ConfigErrors(source)
    x = vector(value, 6, key, err)
    for i, axis in enumerate(AXES[3:], start=3):
        check_degrees(x[i], axis, f"{key}[{i}]", err)
    return tuple(x[:3]) + tuple(math.radians(a) for a in x[3:])


def _name(data: dict, err: ConfigErrors) -> str:
    """``name``, or the file's stem: a plain file name, since it names the output directory."""
    given = "name" in data
    name = data["name"] if given else (Path(err.source).stem if err.source != "<api>" else "run")
    hint = "" if given else " (taken from the file name; give a name: key)"
    if not isinstance(name, str) or not name:
        raise err("name", f"must be a non-empty string, got {short_repr(name)}{hint}")
    control = any(ord(c) < 32 or ord(c) == 127 for c in name)  # NUL, newlines, escapes
    if name == "." or "/" in name or ".." in name or len(name) > MAX_NAME or control:
        raise err(
            "name",
            f"must be a plain file name (no '/', '..', NUL or control characters, not '.', "
            f"at most {MAX_NAME} characters), got {short_repr(name)}{hint}",
        )
    return name


def _output(output, err: ConfigErrors, anywhere: bool) -> Path:
    """The output directory, confined unless ``anywhere`` (:func:`output_problem`)."""
    if not isinstance(output, str) or not output:
        raise err("output", f"must be a directory path (a string), got {short_repr(output)}")
    if "\0" in output or len(output) > 4096:
        raise err("output", "must be a path without NUL bytes, at most 4096 characters")
    problem = output_problem(output, allow_anywhere=anywhere)
    if problem:
        raise err("output", problem)
    return Path(output)


def stage_needs() -> dict[str, tuple[str, ...]]:
    """Every stage a run can list, with the stages it needs before it: the store's stages
    (from the stage registry, in its order) and the report stages."""
    from sgpgrid.stages import registry

    return {**{s.name: s.depends for s in registry.specs()}, **REPORT_STAGES}


def _stages(data: dict, plan, assembly, err: ConfigErrors) -> list[str]:
    default = [*DEFAULT_STAGES, *(["plan"] if plan else []), *(["assembly"] if assembly else [])]
    stages = data.get("stages", default)
    needs = stage_needs()
    if not isinstance(stages, list) or not all(isinstance(s, str) for s in stages):
        raise err("stages", f"must be a list of stage names from {list(needs)}")
    for s in stages:
        if s not in needs:
            raise err("stages", f"unknown stage {short_repr(s)}; choose from {list(needs)}")
    for i, s in enumerate(stages):
        late = [d for d in needs[s] if d in stages[i:]]
        if s in stages[:i] or late:
            why = f"{s!r} is listed twice" if s in stages[:i] else f"{s!r} needs {late[0]!r}"
            raise err("stages", f"each stage at most once, in the order of their needs ({why})")
    if "plan" in stages and (plan is None or plan.start is None or plan.goal is None):
        raise err("plan", "the plan stage needs a plan: section with start and goal")
    if "assembly" in stages and (assembly is None or assembly.pose is None):
        raise err("assembly", "the assembly stage needs an assembly: section with a pose")
    return stages


def _assembly(data, err: ConfigErrors) -> AssemblyConfig:
    if not isinstance(data, dict):
        raise err("assembly", "must be a mapping with a pose (angles in degrees)")
    err.unknown_keys("assembly", data, _ASSEMBLY_KEYS)
    poses = {
        key: pose_from_degrees(data[key], f"assembly.{key}", err.source)
        for key in ("pose", "target")
        if key in data
    }
    query = _plan({k: data[k] for k in ("seed", "time_limit", "objective") if k in data}, err)
    low = _min_margin(data, "assembly", err)
    return AssemblyConfig(
        poses.get("pose"), poses.get("target"), query.seed, query.time_limit, query.objective, low
    )


def _plan(data, err: ConfigErrors) -> PlanConfig:
    if not isinstance(data, dict):
        raise err("plan", "must be a mapping with start and goal (angles in degrees)")
    err.unknown_keys("plan", data, _PLAN_KEYS)
    poses = {}
    for key in ("start", "goal"):
        if key in data:
            poses[key] = pose_from_degrees(data[key], f"plan.{key}", err.source)
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise err("plan.seed", f"must be a non-negative integer, got {short_repr(seed)}")
    time_limit = number(data.get("time_limit", 1.0), "plan.time_limit", err)
    if time_limit < 0:
        raise err("plan.time_limit", f"must be >= 0 seconds, got {time_limit}")
    objective = data.get("objective", DEFAULT_OBJECTIVE)
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise err(
            "plan.objective", f"must be one of {list(OBJECTIVES)}, got {short_repr(objective)}"
        )
    weight = number(data.get("clearance_weight", 2.0), "plan.clearance_weight", err)
    if weight < 0:
        raise err("plan.clearance_weight", f"must be >= 0, got {weight}")
    margin_weight = number(
        data.get("margin_weight", DEFAULT_MARGIN_WEIGHT), "plan.margin_weight", err
    )
    if margin_weight < 0:
        raise err("plan.margin_weight", f"must be >= 0, got {margin_weight}")
    low = _min_margin(data, "plan", err)
    return PlanConfig(
        poses.get("start"), poses.get("goal"), seed, time_limit, objective, weight,
        margin_weight, low,
    )  # fmt: skip


def _min_margin(data: dict, section: str, err: ConfigErrors) -> float:
    """``min_margin`` of a ``plan:`` or ``assembly:`` section: a finite number >= 0."""
    low = number(data.get("min_margin", 0.0), f"{section}.min_margin", err)
    if low < 0:
        raise err(f"{section}.min_margin", f"must be >= 0, got {low}")
    return low

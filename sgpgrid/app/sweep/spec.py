"""A sweep's definition: a base run config, the swept parameters and how they combine.

Read from ``SWEEP.yaml`` (:func:`load_sweep`) or given in Python (:func:`sweep_from_dict`),
validated here and only here; every error is one line naming the file and the key
(docs/sweeps.md has the format).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sgpgrid.app.config import config_from_dict, load_yaml
from sgpgrid.app.config_sections import ConfigErrors, check_degrees, number, vector
from sgpgrid.app.outputs import output_problem
from sgpgrid.app.sweep.measures import MEASURES
from sgpgrid.app.sweep.values import MAX_DESIGNS, SAMPLERS, value_range
from sgpgrid.workspace.grid import short_repr

COMBINE = ("grid", "zip")
DEFAULT_IN_MEMORY_CELLS = 100_000_000  # about 0.5 GB of working memory per design at most
_TOP_KEYS = {"name", "base", "parameters", "combine", "sample", "output", "fixed_orientation"}
_TOP_KEYS |= {"margin_samples", "in_memory_cells"}
_RESERVED = set(MEASURES) | {"design", "status", "reason"}
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


@dataclass(frozen=True)
class Parameter:
    """One swept config value.

    Attributes
    ----------
    name : str
        Its name in the dataset (the key's last part, ``leg_limits_1`` for
        ``mechanism.leg_limits[1]``).
    path : str
        The config key, as written (``mechanism.base_radius``).
    keys : tuple
        The path's steps: mapping keys (str) and list indices (int).
    values : tuple of float, or None
        The values of a list or range; None when sampled from ``bounds``.
    bounds : (float, float) or None
        The interval a random or Latin-hypercube sample draws from.
    integer : bool
        The value counts something (``grid.n``): values are whole numbers.
    """

    name: str
    path: str
    keys: tuple
    values: tuple | None
    bounds: tuple | None
    integer: bool


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep definition (docs/sweeps.md).

    Attributes
    ----------
    name, source : str
        The sweep's name and where it was read from.
    base : dict
        The base run config mapping (YAML units: degrees), each design a copy of it with
        the parameters' values put in.
    parameters : tuple of Parameter
    combine : {"grid", "zip", "random", "lhs"}
        A full grid over the parameters' values, their zip, or a sample over their bounds.
    count, seed : int
        A sample's size and seed (``count`` is the design count for every combine).
    output : Path or None
        Where the sweep's records, stores, dataset and figures go; None: in memory only.
    fixed_orientation : tuple of 3 floats
        The Table 1 volume's orientation, radians.
    margin_samples : int
        Cells per largest component whose margin is evaluated (about).
    in_memory_cells : int
        Designs whose grid has more cells are built on a store each.
    """

    name: str
    source: str
    base: dict
    parameters: tuple
    combine: str
    count: int
    seed: int
    output: Path | None
    fixed_orientation: tuple
    margin_samples: int
    in_memory_cells: int

    @property
    def dims(self) -> tuple[str, ...]:
        """The dataset's dimensions: the parameters for a grid, else ``("design",)``."""
        return tuple(p.name for p in self.parameters) if self.combine == "grid" else ("design",)

    @property
    def shape(self) -> tuple[int, ...]:
        if self.combine == "grid":
            return tuple(len(p.values) for p in self.parameters)
        return (self.count,)

    def values(self) -> dict[str, np.ndarray]:
        """Every parameter's value at every design (arrays of :attr:`shape`)."""
        if self.combine == "grid":
            axes = [np.asarray(p.values, float) for p in self.parameters]
            mesh = np.meshgrid(*axes, indexing="ij")
            return {p.name: m for p, m in zip(self.parameters, mesh, strict=True)}
        if self.combine == "zip":
            return {p.name: np.asarray(p.values, float) for p in self.parameters}
        bounds = np.array([p.bounds for p in self.parameters], float)
        points = SAMPLERS[self.combine](bounds, self.count, self.seed)
        out = {}
        for i, p in enumerate(self.parameters):
            out[p.name] = np.round(points[:, i]) if p.integer else points[:, i]
        return out

    def design_mapping(self, values: dict[str, float]) -> dict:
        """The run config mapping of one design: the base with ``values`` put in."""
        data = copy.deepcopy(self.base)
        for p in self.parameters:
            value = values[p.name]
            value = int(round(value)) if p.integer else float(value)
            _put(data, p.keys, value)
        return data

    def definition(self) -> dict:
        """What the sweep's results depend on (JSON types), recorded with them."""
        return {
            "base": self.base,
            "parameters": [
                {"name": p.name, "path": p.path, "values": p.values, "bounds": p.bounds}
                for p in self.parameters
            ],
            "combine": self.combine,
            "count": self.count,
            "seed": self.seed,
            "fixed_orientation": list(self.fixed_orientation),
            "margin_samples": self.margin_samples,
            "in_memory_cells": self.in_memory_cells,
        }

    def definition_hash(self) -> str:
        text = json.dumps(self.definition(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def load_sweep(path, *, allow_output_anywhere: bool = False) -> SweepSpec:
    """Load and validate ``SWEEP.yaml`` (docs/sweeps.md).

    Raises
    ------
    ConfigError
        With the file, the key and what is wrong, on one line.
    """
    path = Path(path)
    data = load_yaml(path)
    return sweep_from_dict(data, source=str(path), allow_output_anywhere=allow_output_anywhere)


def sweep_from_dict(data, *, source: str = "<api>", allow_output_anywhere: bool = False):
    """Validate a sweep mapping (as loaded from YAML) into a :class:`SweepSpec`.

    A relative ``base`` path is read relative to ``source``'s directory.
    """
    err = ConfigErrors(source)
    if not isinstance(data, dict):
        raise err("", f"a sweep must be a mapping, got {type(data).__name__}")
    err.unknown_keys("", data, _TOP_KEYS)
    base, base_source = _base(data.get("base"), source, err)
    base_config = config_from_dict(base, source=base_source, allow_output_anywhere=True)
    if base_config.grid.ndim != 6:
        raise err("base", "a sweep needs a 6-D grid in its base config (alpha, beta, gamma)")
    name = _name(data, source, err)
    parameters = _parameters(data.get("parameters"), base, err)
    combine, count, seed = _combine(data, parameters, err)
    output = _output(data, name, source, err, allow_output_anywhere)
    return SweepSpec(
        name, source, base, parameters, combine, count, seed, output,
        _fixed_orientation(data.get("fixed_orientation", [0, 0, 0]), err),
        _positive_int(data.get("margin_samples", 512), "margin_samples", err),
        _positive_int(data.get("in_memory_cells", DEFAULT_IN_MEMORY_CELLS), "in_memory_cells", err),
    )  # fmt: skip


def _base(value, source: str, err: ConfigErrors) -> tuple[dict, str]:
    if isinstance(value, dict):
        return value, f"{source}: base"
    if not isinstance(value, str) or not value:
        raise err("base", "give the base run config: a YAML file's path, or a mapping")
    path = Path(value)
    if not path.is_absolute() and source != "<api>":
        path = Path(source).parent / path
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise err("base", f"{path} must hold a config mapping, got {type(data).__name__}")
    return data, str(path)


def _name(data: dict, source: str, err: ConfigErrors) -> str:
    name = data.get("name", Path(source).stem if source != "<api>" else "sweep")
    if (
        not isinstance(name, str)
        or not re.fullmatch(r"[A-Za-z0-9_.-]{1,200}", name)
        or (name in (".", ".."))
    ):
        raise err(
            "name", f"must be a plain file name of letters, digits, _ . -, got {short_repr(name)}"
        )
    return name


def _output(data: dict, name: str, source: str, err, anywhere: bool) -> Path | None:
    output = data.get("output", f"results/{name}" if source != "<api>" else None)
    if output is None:
        return None
    if not isinstance(output, str) or not output or "\0" in output:
        raise err("output", f"must be a directory path (a string), got {short_repr(output)}")
    problem = output_problem(output, allow_anywhere=anywhere)
    if problem:
        raise err("output", problem)
    return Path(output)


def _parameters(value, base: dict, err: ConfigErrors) -> tuple[Parameter, ...]:
    if not isinstance(value, dict) or not value:
        raise err("parameters", "give at least one parameter: config key -> values")
    parameters = [_parameter(path, spec, base, err) for path, spec in value.items()]
    names = [p.name for p in parameters]
    # two keys ending alike (x[1] of two sections): those are named by their whole path
    parameters = [
        replace(p, name=re.sub(r"\W+", "_", p.path).strip("_")) if names.count(p.name) > 1 else p
        for p in parameters
    ]
    names = [p.name for p in parameters]
    if len(set(names)) != len(names):
        raise err("parameters", f"a parameter is given twice: {names}")
    return tuple(parameters)


def _parameter(path, spec, base: dict, err: ConfigErrors) -> Parameter:
    key = f"parameters.{path}"
    keys = _path_keys(path, key, err)
    _get(base, keys, key, err)
    integer = keys[:2] == ("grid", "n")  # the one integer a design's figures depend on
    last = max(i for i, k in enumerate(keys) if isinstance(k, str))  # base[0][2]: base_0_2
    name = "_".join(str(k) for k in keys[last:])
    if name in _RESERVED:
        name = f"parameter_{name}"
    values, bounds = _values(spec, key, integer, err)
    return Parameter(name, path, keys, values, bounds, integer)


def _path_keys(path, key: str, err: ConfigErrors) -> tuple:
    if not isinstance(path, str) or not path:
        raise err(
            "parameters",
            f"a parameter is a config key such as mechanism.base_radius, got {short_repr(path)}",
        )
    keys: list = []
    for step in path.split("."):
        match = _STEP.match(step)
        if not match:
            raise err(key, "not a config key: steps are names, each with optional [index]")
        keys.append(match.group(1))
        keys += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return tuple(keys)


def _get(data, keys: tuple, key: str, err: ConfigErrors):
    """The base config's value at ``keys``: it must be there and be a number."""
    node = data
    for i, k in enumerate(keys):
        where = ".".join(str(s) for s in keys[:i]) or "the config"
        if isinstance(k, int):
            if not isinstance(node, list) or k >= len(node):
                raise err(key, f"{where} has no item [{k}] in the base config")
        elif not isinstance(node, dict) or k not in node:
            present = sorted(node) if isinstance(node, dict) else []
            raise err(key, f"{k!r} is not a key of {where} in the base config (it has {present})")
        node = node[k]
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise err(key, f"the base config's value there is not a number: {short_repr(node)}")
    return node


def _put(data, keys: tuple, value) -> None:
    node = data
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value


def _values(spec, key: str, integer: bool, err: ConfigErrors):
    """``(values, None)`` for a list or a range, ``(None, bounds)`` for sampled bounds."""
    if isinstance(spec, list):
        if not spec:
            raise err(key, "an empty list of values")
        values = [number(v, f"{key}[{i}]", err) for i, v in enumerate(spec)]
    elif isinstance(spec, dict) and set(spec) == {"bounds"}:
        lo, hi = vector(spec["bounds"], 2, f"{key}.bounds", err)
        if not lo < hi:
            raise err(f"{key}.bounds", f"need lower < upper, got [{lo:g}, {hi:g}]")
        return None, (lo, hi)
    elif isinstance(spec, dict) and set(spec) == {"from", "to", "count"}:
        start, stop = number(spec["from"], f"{key}.from", err), number(spec["to"], f"{key}.to", err)
        count = _positive_int(spec["count"], f"{key}.count", err)
        values = value_range(start, stop, count).tolist()
    else:
        raise err(key, "give a list of values, {from: a, to: b, count: k}, or {bounds: [a, b]}")
    if integer and any(v != math.floor(v) for v in values):
        raise err(key, "grid.n counts nodes: every value must be a whole number")
    return tuple(int(v) if integer else v for v in values), None


def _combine(data: dict, parameters, err: ConfigErrors) -> tuple[str, int, int]:
    sampled = [p.bounds is not None for p in parameters]
    if any(sampled) and not all(sampled):
        raise err("parameters", "give every parameter {bounds: [a, b]} (a sample) or none")
    if all(sampled):
        if "combine" in data:
            raise err("combine", "not for a sample: the sample: section says how to draw it")
        return _sample(data.get("sample"), err)
    if "sample" in data:
        raise err("sample", "only for parameters given as {bounds: [a, b]}")
    combine = data.get("combine", "grid")
    if combine not in COMBINE:
        raise err("combine", f"must be one of {list(COMBINE)}, got {short_repr(combine)}")
    counts = [len(p.values) for p in parameters]
    if combine == "zip" and len(set(counts)) != 1:
        raise err("combine", f"zip needs equally many values per parameter, got {counts}")
    total = math.prod(counts) if combine == "grid" else counts[0]
    if total > MAX_DESIGNS:
        raise err("parameters", f"{total:,} designs; at most {MAX_DESIGNS:,} in one sweep")
    return combine, total, 0


def _sample(value, err: ConfigErrors) -> tuple[str, int, int]:
    if not isinstance(value, dict):
        raise err(
            "sample", "give {method: lhs or random, count: N, seed: S} for bounded parameters"
        )
    err.unknown_keys("sample", value, {"method", "count", "seed"})
    method = value.get("method", "lhs")
    if method not in SAMPLERS:
        raise err("sample.method", f"must be one of {list(SAMPLERS)}, got {short_repr(method)}")
    if "count" not in value:
        raise err("sample.count", "missing: how many designs to draw")
    count = _positive_int(value["count"], "sample.count", err)
    if count > MAX_DESIGNS:
        raise err("sample.count", f"at most {MAX_DESIGNS:,} designs in one sweep")
    seed = value.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise err("sample.seed", f"must be an integer in [0, 2^63), got {short_repr(seed)}")
    return method, count, seed


def _fixed_orientation(value, err: ConfigErrors) -> tuple[float, float, float]:
    degrees = vector(value, 3, "fixed_orientation", err)
    for i, (axis, a) in enumerate(zip(("alpha", "beta", "gamma"), degrees, strict=True)):
        check_degrees(a, axis, f"fixed_orientation[{i}]", err)
    return tuple(math.radians(a) for a in degrees)


def _positive_int(value, key: str, err: ConfigErrors) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 2**53:
        raise err(key, f"must be a positive integer, got {short_repr(value)}")
    return int(value)

"""The ``mechanism:`` section of a run configuration: a family and its parameters.

Families (docs/model.md, section 16): ``paper33`` (the paper's 3-3 at any size),
``semi_regular`` (the 6-6 hexapod of anchor pairs on two circles) and ``anchors`` (any six
base and platform points). ``preset: paper33`` is the paper33 family at the paper's sizes, and
a section with ``base`` and ``platform`` and no ``family`` is the anchors family. The legs are
``leg_limits: [min, max]`` or ``leg_min`` and ``stroke`` (leg_max = leg_min + stroke). Every
parameter is a plain number, so that a sweep can substitute it; every bad or degenerate value
is a one-line ConfigError naming its key. The reference is docs/cli.md, "The mechanism section".
"""

from __future__ import annotations

import math

from sgpgrid import paper
from sgpgrid.app.config_sections import ConfigErrors, number, vector
from sgpgrid.errors import MechanismError
from sgpgrid.model import Mechanism
from sgpgrid.model import families as fam
from sgpgrid.workspace.grid import short_repr

PRESETS = {"paper33": Mechanism.paper}
LEG_KEYS = ("leg_limits", "leg_min", "stroke")
# each family's own keys (besides `family` and the leg keys), and those it cannot do without
FAMILY_KEYS = {
    "paper33": ("base_size", "platform_size"),
    "semi_regular": ("base_radius", "platform_radius", "base_half_angle", "platform_half_angle"),
    "anchors": ("base", "platform"),
}
REQUIRED = {
    "paper33": (),
    "semi_regular": FAMILY_KEYS["semi_regular"],
    "anchors": ("base", "platform"),
}
NAMED = ("semi_regular", "anchors")  # the families that take a `name` (paper33's is its own)
HALF_ANGLE_DEGREES = 60.0  # exclusive: at 60 degrees neighbouring anchor pairs merge


def mechanism_section(data, err: ConfigErrors) -> Mechanism:
    """The Mechanism of a ``mechanism:`` mapping (ConfigError naming the key otherwise)."""
    if not isinstance(data, dict):
        raise err(
            "mechanism", "must be a mapping with 'family', 'preset', or 'base' and 'platform'"
        )
    family = _family(data, err)
    _check_keys(data, family, err)
    leg_min, leg_max = _legs(data, err)
    if family == "preset":
        return PRESETS[data["preset"]](leg_limits=(leg_min, leg_max))
    for key in REQUIRED[family]:
        if key not in data and "family" not in data:  # the anchors family, implicitly
            raise err(
                "mechanism",
                "needs 'family' (paper33, semi_regular or anchors), 'preset', or both 'base' "
                "and 'platform' (6 points each)",
            )
        if key not in data:
            raise err(
                f"mechanism.{key}", f"missing: family {family} needs {list(REQUIRED[family])}"
            )
    name = data.get("name", "custom" if family == "anchors" else family)
    if not isinstance(name, str):
        raise err("mechanism.name", f"must be a string, got {short_repr(name)}")
    try:
        if family == "anchors":
            base, platform = _anchor_rows(data, err)
        else:
            base, platform = _family_anchors(family, data, err)
        return Mechanism(base, platform, leg_min, leg_max, name=name)
    except MechanismError as exc:  # degenerate geometry: the message says which legs or body
        raise err("mechanism", str(exc)) from None


def _family(data: dict, err: ConfigErrors) -> str:
    """The section's family: a key of FAMILY_KEYS, or "preset"."""
    if "family" in data:
        if "preset" in data:
            raise err("mechanism", "give either 'family' or 'preset', not both")
        family = data["family"]
        if not isinstance(family, str) or family not in FAMILY_KEYS:
            raise err(
                "mechanism.family",
                f"unknown family {short_repr(family)}; choose from {list(FAMILY_KEYS)}",
            )
        return family
    if "preset" in data:
        preset = data["preset"]
        if not isinstance(preset, str) or preset not in PRESETS:
            raise err(
                "mechanism.preset",
                f"unknown preset {short_repr(preset)}; choose from {list(PRESETS)}",
            )
        return "preset"
    for family in ("paper33", "semi_regular"):
        key = next((k for k in FAMILY_KEYS[family] if k in data), None)
        if key:
            raise err(f"mechanism.{key}", f"a key of family {family}: add 'family: {family}'")
    return "anchors"


def _check_keys(data: dict, family: str, err: ConfigErrors) -> None:
    """Unknown keys, and keys of another family, are refused with the family's own keys."""
    if family == "preset":
        allowed, label = {"preset", "name", *LEG_KEYS}, f"preset {data['preset']}"
    else:
        own = FAMILY_KEYS[family] + (("name",) if family in NAMED else ())
        allowed, label = {"family", *own, *LEG_KEYS}, f"family {family}"
    for key in data:
        if key in allowed:
            continue
        other = next((f for f, keys in FAMILY_KEYS.items() if key in keys), None)
        if other is None and key == "name":
            other = "semi_regular or anchors"
        shown = key if isinstance(key, str) and key.isidentifier() else short_repr(key, 40)
        what = f"a key of family {other}, not of {label}" if other else "unknown key"
        raise err(f"mechanism.{shown}", f"{what}; allowed for {label}: {sorted(allowed)}")


def _legs(data: dict, err: ConfigErrors) -> tuple[float, float]:
    """``leg_limits: [min, max]``, or ``leg_min`` and ``stroke`` (each defaulting to the
    paper's), or the paper's limits (Eq. 16)."""
    if "leg_limits" in data:
        if "leg_min" in data or "stroke" in data:
            key = "leg_min" if "leg_min" in data else "stroke"
            raise err(f"mechanism.{key}", "give either leg_limits or leg_min and stroke, not both")
        leg_min, leg_max = vector(data["leg_limits"], 2, "mechanism.leg_limits", err)
        if not 0 < leg_min < leg_max:
            raise err(
                "mechanism.leg_limits",
                f"need 0 < leg_min < leg_max, got [{leg_min:g}, {leg_max:g}]",
            )
        return leg_min, leg_max
    if "leg_min" not in data and "stroke" not in data:
        return paper.LEG_LIMITS
    leg_min = _positive(data, "leg_min", paper.LEG_LIMITS[0], err)
    stroke = _positive(data, "stroke", fam.PAPER_STROKE, err)
    leg_max = leg_min + stroke
    if not math.isfinite(leg_max):
        raise err("mechanism.stroke", f"leg_min + stroke is not a finite number, got {leg_max}")
    if leg_max <= leg_min:
        raise err(
            "mechanism.stroke", f"{stroke:g} is too small: leg_min + stroke rounds to leg_min"
        )
    return leg_min, leg_max


def _positive(data: dict, key: str, default: float, err: ConfigErrors) -> float:
    if key not in data:
        return default
    value = number(data[key], f"mechanism.{key}", err)
    if value <= 0:
        raise err(f"mechanism.{key}", f"must be positive, got {value:g}")
    return value


def _family_anchors(family: str, data: dict, err: ConfigErrors):
    """The anchors of the paper33 or semi_regular family; degrees to radians on the way."""
    values = {k: number(data[k], f"mechanism.{k}", err) for k in FAMILY_KEYS[family] if k in data}
    if family == "semi_regular":
        for key in ("base_half_angle", "platform_half_angle"):
            degrees = values[key]
            if not 0 <= degrees < HALF_ANGLE_DEGREES:
                raise err(f"mechanism.{key}", f"must lie in [0, 60) degrees, got {degrees:g}")
            values[key] = math.radians(degrees)
        problem = fam.semi_regular_problem(**values)
        make = fam.semi_regular_anchors
    else:
        problem = fam.paper33_problem(**values)
        make = fam.paper33_anchors
    if problem:
        raise err(f"mechanism.{problem[0]}", problem[1])
    return make(**values)


def _anchor_rows(data: dict, err: ConfigErrors) -> tuple[list, list]:
    anchors = []
    for part in ("base", "platform"):
        rows = data[part]
        if not isinstance(rows, list) or len(rows) != 6:
            raise err(f"mechanism.{part}", "must be a list of 6 points [x, y, z], one per leg")
        anchors.append([vector(r, 3, f"mechanism.{part}[{i}]", err) for i, r in enumerate(rows)])
    return anchors[0], anchors[1]

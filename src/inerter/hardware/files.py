"""Hardware files: the TOML tables' meaning and checks (`hardware_from_dict`), reading a
file (`load_hardware`, `parse_hardware`) and writing one that reads back equal (`to_toml`).

The tables and their keys are described in `inerter.hardware.description`; every value
is checked here, at the boundary, with a message that names the field.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import pathlib
import re
from typing import Any

from inerter.errors import InputError, check_bounded, check_finite, check_nonnegative, check_positive
from inerter.hardware.description import (MATERIALS, MAX_MASS, MAX_PERIOD, MIN_PERIOD, Chain, ClutchKind, Frame, FrameKind,
                                          GearMaterial, GeneratorMode, Hardware, Sense, Stage, Storey)
from inerter.io.toml_files import parse_toml, read_toml_text

__all__ = ["check_name", "hardware_from_dict", "load_hardware", "parse_hardware", "to_toml"]

_TOP_KEYS = {"name", "storey", "frame", "chain", "gear_material"}
_MATERIAL_KEYS = {f.name for f in dataclasses.fields(GearMaterial)}
_STOREY_KEYS = {"mass", "stiffness", "period", "damping_ratio"}
_FRAME_KEYS = {"kind", "stiffness", "damping", "mass"}
_CLUTCH_KEYS = ("clutch_stiffness", "clutch_damping_ratio", "clutch_free_angle", "clutch_drag")
_CHAIN_KEYS = {"name", "clutch", "sense", "generator", "stage", "ratchet_teeth", *_CLUTCH_KEYS}
_CLUTCH_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Chain) if f.name in _CLUTCH_KEYS}
# The stage's imperfections, written by `to_toml` only where they are not the ideal 0.
_IMPERFECTIONS = {"backlash", "mesh_friction", "bearing_drag", "bearing_damping"}
_STAGE_KEYS = {f.name for f in dataclasses.fields(Stage)} | {"material"}


def _known(table: Any, where: str, allowed: set[str]) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise InputError(f"{where}: expected a table, got {table!r}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise InputError(
            f"{where}: unknown key '{unknown[0]}'; allowed: {', '.join(sorted(allowed))}"
        )
    return table


def _enum(kind: type[enum.Enum], field: str, value: Any) -> Any:
    try:
        return kind(value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in kind)
        raise InputError(f"{field} = {value!r}: allowed {allowed}") from None


def check_name(field: str, value: Any) -> str:
    """A hardware or chain name: letters, digits, '-' and '_' (safe in TOML and paths)."""
    if not isinstance(value, str) or not value.strip() or not value.replace("-", "").replace("_", "").isalnum():
        raise InputError(f"{field} = {value!r}: expected a name of letters, digits, '-' and '_'")
    return value


def hardware_from_dict(data: dict[str, Any], default_name: str) -> Hardware:
    """The Hardware a hardware file's tables describe (`parse_hardware` reads
    the TOML); raises InputError naming the field."""
    _known(data, "top level", _TOP_KEYS)
    name = check_name("name", data.get("name", default_name))
    if "storey" not in data:
        raise InputError("[storey]: missing; the storey's mass and stiffness or period are required")
    storey_t = _known(data["storey"], "[storey]", _STOREY_KEYS)
    if "mass" not in storey_t:
        raise InputError("storey.mass: missing (kg)")
    mass = check_bounded("storey.mass", storey_t["mass"], MAX_MASS, "kg")
    if ("stiffness" in storey_t) == ("period" in storey_t):
        raise InputError("[storey]: give exactly one of stiffness (N/m) and period (s)")
    if "period" in storey_t:
        period = check_bounded("storey.period", storey_t["period"], MAX_PERIOD, "s", low=MIN_PERIOD)
        stiffness = mass * (2.0 * math.pi / period) ** 2
    else:
        stiffness = check_positive("storey.stiffness", storey_t["stiffness"])
    storey = Storey(mass, stiffness, check_nonnegative("storey.damping_ratio", storey_t.get("damping_ratio", 0.0)))

    frame_t = _known(data.get("frame", {"kind": "rigid"}), "[frame]", _FRAME_KEYS)
    kind = _enum(FrameKind, "frame.kind", frame_t.get("kind", "rigid"))
    frame_mass = check_nonnegative("frame.mass", frame_t.get("mass", 0.0))
    if kind is FrameKind.RIGID:
        extra = sorted(set(frame_t) & {"stiffness", "damping"})
        if extra:
            raise InputError(
                f"frame.{extra[0]} = {frame_t[extra[0]]!r}: a rigid frame takes no {extra[0]}; "
                "use kind = 'flexible'"
            )
        frame = Frame(kind, mass=frame_mass)
    else:
        if "stiffness" not in frame_t:
            raise InputError("frame.stiffness: missing (N/m) for kind = 'flexible'")
        frame = Frame(
            kind,
            check_positive("frame.stiffness", frame_t["stiffness"]),
            check_nonnegative("frame.damping", frame_t.get("damping", 0.0)),
            frame_mass,
        )

    chains_t = data.get("chain", [])
    if not isinstance(chains_t, list):
        raise InputError("chain: expected [[chain]] tables")
    chains = []
    for i, chain_t in enumerate(chains_t):
        where = f"chain[{i}]"
        _known(chain_t, where, _CHAIN_KEYS)
        stages = []
        stages_t = chain_t.get("stage", [])
        if not isinstance(stages_t, list) or not stages_t:
            raise InputError(f"{where}.stage: a chain needs at least one [[chain.stage]]")
        for j, stage_t in enumerate(stages_t):
            stages.append(_stage_from_dict(stage_t, f"{where}.stage[{j}]"))
        clutch = _enum(ClutchKind, f"{where}.clutch", chain_t.get("clutch", "none"))
        imperfect = {key: float(check_finite(f"{where}.{key}", chain_t[key])) for key in _CLUTCH_KEYS if key in chain_t}
        sense = _enum(Sense, f"{where}.sense", chain_t["sense"]) if "sense" in chain_t else None
        chain = _construct(
            Chain,
            where,
            stages=tuple(stages),
            name=check_name(f"{where}.name", chain_t.get("name", f"chain{i}")),
            clutch=clutch,
            sense=sense,
            generator=_enum(GeneratorMode, f"{where}.generator", chain_t.get("generator", "none")),
            ratchet_teeth=chain_t.get("ratchet_teeth"),
            **{**_CLUTCH_DEFAULTS, **imperfect},
        )
        chains.append(chain)
    names = [c.name for c in chains]
    if len(set(names)) != len(names):
        raise InputError(f"chain.name: names must differ, got {names}")
    material = GearMaterial()
    if "gear_material" in data:
        material_t = _known(data["gear_material"], "[gear_material]", _MATERIAL_KEYS)
        values = {k: (v if k == "name" else check_finite(f"gear_material.{k}", v)) for k, v in material_t.items()}
        fields = {f.name: f.default for f in dataclasses.fields(GearMaterial)}
        fields.update({k: (v if k == "name" else float(v)) for k, v in values.items()})
        material = _construct(GearMaterial, "gear_material", **fields)
    return Hardware(storey, frame, tuple(chains), name, material)


def _stage_from_dict(stage_t: Any, where: str) -> Stage:
    _known(stage_t, where, _STAGE_KEYS)
    for key in ("pinion_radius", "gear_radius", "module", "face_width"):
        if key not in stage_t:
            raise InputError(f"{where}.{key}: missing")
    values = {k: v for k, v in stage_t.items() if k != "material"}
    if "material" in stage_t:
        if "density" in stage_t:
            raise InputError(f"{where}: give material or density, not both")
        material = stage_t["material"]
        if not isinstance(material, str) or material not in MATERIALS:
            raise InputError(
                f"{where}.material = {material!r}: allowed {', '.join(map(repr, MATERIALS))}"
            )
        values["density"] = MATERIALS[material]
    for key, value in values.items():
        check_finite(f"{where}.{key}", value)
    fields = {f.name: f.default for f in dataclasses.fields(Stage) if f.name not in values}
    fields.update({k: float(v) for k, v in values.items()})
    return _construct(Stage, where, **fields)


def _construct(cls: type, where: str, **fields: Any) -> Any:
    """Builds a frozen description, validating with the file's field path in messages."""
    obj = cls.__new__(cls)
    for key, value in fields.items():
        object.__setattr__(obj, key, value)
    obj._validate(where)
    return obj


def load_hardware(path: str | pathlib.Path) -> Hardware:
    """Reads a hardware TOML file; raises InputError naming the file and the field."""
    path = pathlib.Path(path)
    text = read_toml_text(path, what="hardware file")
    # A file without a name key is named after the file, made a valid name.
    default_name = re.sub(r"[^A-Za-z0-9_-]+", "-", path.stem).strip("-") or "hardware"
    return parse_hardware(text, source=str(path), default_name=default_name)


def parse_hardware(text: str, *, source: str = "<string>", default_name: str = "hardware") -> Hardware:
    """Parses the TOML text of a hardware file (see the module docstring)."""
    data = parse_toml(text, what="hardware file", where=source)
    try:
        return hardware_from_dict(data, default_name)
    except InputError as error:
        raise InputError(f"{source}: {error}") from None


def _number(value: float) -> str:
    return repr(float(value))


def to_toml(hardware: Hardware, *, header: str = "") -> str:
    """The hardware as TOML text that `parse_hardware` reads back to an equal object."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    if lines:
        lines.append("")
    lines += [f'name = "{hardware.name}"', "", "[storey]"]
    storey = hardware.storey
    lines += [
        f"mass = {_number(storey.mass)}  # kg",
        f"stiffness = {_number(storey.stiffness)}  # N/m (T0 = {storey.period:.6g} s)",
        f"damping_ratio = {_number(storey.damping_ratio)}",
        "",
        "[frame]",
        f'kind = "{hardware.frame.kind.value}"',
    ]
    if hardware.frame.kind is FrameKind.FLEXIBLE:
        lines += [
            f"stiffness = {_number(hardware.frame.stiffness)}  # N/m",
            f"damping = {_number(hardware.frame.damping)}  # N s/m",
        ]
    lines.append(f"mass = {_number(hardware.frame.mass)}  # kg")
    for chain in hardware.chains:
        lines += ["", "[[chain]]", f'name = "{chain.name}"', f'clutch = "{chain.clutch.value}"']
        if chain.sense is not None:
            lines.append(f'sense = "{chain.sense.value}"')
        lines.append(f'generator = "{chain.generator.value}"')
        if chain.ratchet_teeth is not None:
            lines.append(f"ratchet_teeth = {chain.ratchet_teeth}")
        for key, unit in zip(_CLUTCH_KEYS, ("N m/rad", "-", "rad", "N m")):
            value = getattr(chain, key)
            if value is not None and value != 0.0:
                lines.append(f"{key} = {_number(value)}  # {unit}")
        for stage in chain.stages:
            lines += ["", "[[chain.stage]]"]
            for field in dataclasses.fields(Stage):
                value = getattr(stage, field.name)
                if value is None or (field.name in _IMPERFECTIONS and value == 0.0):
                    continue
                lines.append(f"{field.name} = {_number(value)}")
    material = hardware.gear_material
    if material != GearMaterial():
        lines += ["", "[gear_material]", f'name = "{material.name}"']
        for field in dataclasses.fields(GearMaterial)[1:]:
            value = getattr(material, field.name)
            if value is not None:
                lines.append(f"{field.name} = {_number(value)}  # {'-' if field.name == 'poisson_ratio' else 'Pa'}")
    return "\n".join(lines) + "\n"

"""One result type for every engine: time histories of a storey with its device.

A `Response` holds named channels with units: `r["u"]`, `r["uf"]`, and `r.channels` lists
each one's name, unit and description. The hardware it came from travels with it.
`r.to_csv(path)` writes it in the project's CSV convention (`inerter.io.tables`), with the
hardware file and the run's description in the comment lines, and `read_response(path)`
gives back an equal Response, every number to the bit.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import json
import os

import numpy as np

from inerter.errors import InputError
from inerter.hardware.description import Hardware
from inerter.hardware.files import parse_hardware, to_toml
from inerter.io.tables import read_table, write_table

__all__ = ["Channel", "Engine", "Response", "read_response"]


class Engine(enum.Enum):
    """What computed a response."""

    REDUCED = "reduced"  # the paper's reduced equations
    MUJOCO = "mujoco"  # the multibody model


@dataclasses.dataclass(frozen=True, eq=False)
class Channel:
    """One named time history.

    Attributes:
        name: its name, as `Response[name]` and the CSV column take it.
        unit: SI unit ('-' for a dimensionless or 0/1 channel).
        description: what it is, in words.
        values: the samples, (n,) in `unit`.
    """

    name: str
    unit: str
    description: str
    values: np.ndarray


# The channels every response has (and two that some have), in CSV order.
CORE: dict[str, tuple[str, str]] = {
    "t": ("s", "time"),
    "u": ("m", "storey displacement relative to the ground"),
    "v": ("m/s", "u', storey velocity relative to the ground"),
    "a": ("m/s^2", "u'', storey acceleration relative to the ground"),
    "ag": ("m/s^2", "ground acceleration"),
    "total_acc": ("m/s^2", "u'' + ag, absolute storey acceleration"),
    "frame_force": ("N", "F1, the force the device transfers to its support, positive when it resists "
                         "positive u'' (eqs 24, 33, 44)"),
    "damper_force": ("N", "Fd, the force of a damper model"),
    "engaged": ("-", "1 where a chain of a ratcheted pair is engaged (eps = 1 of eq 26), else 0"),
}
_META = "response: "
_HARDWARE = "hardware | "


@dataclasses.dataclass(frozen=True, eq=False)
class Response:
    """Time histories, all arrays of shape (n,) at the times `t`.

    Attributes:
        t: time [s].
        u: displacement of the storey relative to the ground [m].
        v: u', relative velocity [m/s].
        a: u'', relative acceleration [m/s^2].
        ag: ground acceleration [m/s^2].
        frame_force: F1, the force the device (inerter chain or damper) transfers to its
            support, positive when it resists positive u'' (eq 24, 33, 44) [N].
        model: which equations produced it, e.g. "eq 15".
        engine: the engine that computed it.
        hardware: the hardware it describes.
        motion: label of the ground motion.
        damper_force: Fd of a damper model [N], else None.
        engaged: for a ratcheted pair, True where a chain is engaged (eps = 1), else None.
        switches: number of engagement changes (and force restarts) located as events.
        extra: the engine's further channels (e.g. the multibody model's shaft angles).
    """

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    ag: np.ndarray
    frame_force: np.ndarray
    model: str
    engine: Engine
    hardware: Hardware
    motion: str
    damper_force: np.ndarray | None = None
    engaged: np.ndarray | None = None
    switches: int = 0
    extra: tuple[Channel, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("u", "v", "a", "ag", "frame_force", "damper_force", "engaged"):
            value = getattr(self, name)
            if value is not None and np.shape(value) != (n,):
                raise ValueError(f"Response.{name}: shape {np.shape(value)}, expected ({n},)")
        seen = set(CORE)
        for channel in self.extra:
            if np.shape(channel.values) != (n,):
                raise ValueError(f"Response channel {channel.name}: shape {np.shape(channel.values)}, expected ({n},)")
            if channel.name in seen:
                raise ValueError(f"Response channel {channel.name}: named twice")
            seen.add(channel.name)
        object.__setattr__(self, "extra", tuple(self.extra))

    @property
    def total_acc(self) -> np.ndarray:
        """Absolute acceleration u'' + ag [m/s^2], (n,)."""
        return self.a + self.ag

    @functools.cached_property
    def channels(self) -> tuple[Channel, ...]:
        """Every channel, in CSV order: the core ones, then the engine's `extra` (built once)."""
        core = []
        for name, (unit, description) in CORE.items():
            values = getattr(self, name)
            if values is not None:
                core.append(Channel(name, unit, description,
                                    values.astype(float) if name == "engaged" else values))
        return tuple(core) + self.extra

    @functools.cached_property
    def _by_name(self) -> dict[str, Channel]:
        return {channel.name: channel for channel in self.channels}

    def channel(self, name: str) -> Channel:
        """The channel called `name`; KeyError listing the names if there is none."""
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"{name!r}: this response has the channels {', '.join(self._by_name)}") from None

    def __getitem__(self, name: str) -> np.ndarray:
        """The samples of channel `name`, (n,) in its unit (`channel(name).unit`)."""
        return self.channel(name).values

    def __contains__(self, name: str) -> bool:
        return name in self._by_name

    def peaks(self) -> dict[str, float]:
        """Peak absolute values over the samples, in SI units."""
        out = {
            "peak_u": float(np.max(np.abs(self.u))),
            "peak_v": float(np.max(np.abs(self.v))),
            "peak_total_acc": float(np.max(np.abs(self.total_acc))),
            "peak_frame_force": float(np.max(np.abs(self.frame_force))),
        }
        if self.damper_force is not None:
            out["peak_damper_force"] = float(np.max(np.abs(self.damper_force)))
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns by name (SI units: `channel(name).unit`)."""
        return {channel.name: channel.values for channel in self.channels}

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Writes every channel as a CSV table (`inerter.io.tables`), with the run's description
        and the hardware file in the comment lines: `read_response` reads it back."""
        channels = self.channels
        meta = dict(engine=self.engine.value, model=self.model, motion=self.motion, switches=self.switches,
                    descriptions={c.name: c.description for c in self.extra})
        comments = [f"inerter {self.engine.value} engine, {self.model}; hardware {self.hardware.name}; "
                    f"motion {self.motion}", _META + json.dumps(meta)]
        comments += [_HARDWARE + line for line in to_toml(self.hardware).splitlines()]
        write_table(path, {c.name: c.values for c in channels}, {c.name: c.unit for c in channels},
                    comments=comments)

    def to_json(self) -> str:
        """The peaks as JSON."""
        return json.dumps(self.peaks())


def read_response(path: str | os.PathLike[str]) -> Response:
    """The Response that `Response.to_csv` wrote to `path`, equal to it to the bit."""
    table = read_table(path)
    meta = next((c[len(_META):] for c in table.comments if c.startswith(_META)), None)
    if meta is None:
        raise InputError(f"{path}: not a response written by inerter (no '# {_META.strip()}' line)")
    meta = json.loads(meta)
    toml = "\n".join(c[len(_HARDWARE):] for c in table.comments if c.startswith(_HARDWARE))
    hardware = parse_hardware(toml + "\n", source=str(path))
    cols = table.columns
    missing = [name for name in ("t", "u", "v", "a", "ag", "frame_force") if name not in cols]
    if missing:
        raise InputError(f"{path}: the response has no column {missing[0]!r}")
    extra = tuple(Channel(name, table.units[name], meta["descriptions"].get(name, ""), np.asarray(values))
                  for name, values in cols.items() if name not in CORE)
    return Response(
        t=cols["t"], u=cols["u"], v=cols["v"], a=cols["a"], ag=cols["ag"], frame_force=cols["frame_force"],
        model=meta["model"], engine=Engine(meta["engine"]), hardware=hardware, motion=meta["motion"],
        damper_force=cols.get("damper_force"),
        engaged=cols["engaged"].astype(bool) if "engaged" in cols else None,
        switches=int(meta["switches"]), extra=extra)

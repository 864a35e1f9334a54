"""Prescribed rack strokes x(t) of a test rig, the way inerters are characterised.

On a test rig the device's frame is fixed to the ground and an actuator drives the rack
through a stroke x(t) [m] while a load cell reads the force F(t) [N]
(`inerter.rig`). Two strokes are offered:

- `SineStroke`: x(t) = X r(t) sin(2 pi f t), amplitude X [m] at frequency f [Hz];
- `SweptStroke`: x(t) = X r(t) sin(phi(t)), a linear sweep of the frequency from f0 to f1
  [Hz], phi(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)) over T = the stroke's duration.

Both start at rest (x = x' = x'' = 0 at t = 0, so that a model with play starts centred
in it): the envelope r(t) = sin^2(pi t / (2 T_r)) rises from 0 to 1 over the first
`ramp_cycles` cycles (T_r = ramp_cycles / f, the sweep's first frequency f0) and is 1
after. `steady_cycles()` gives the whole cycles after the ramp, where the work per cycle is
read.

`parse_stroke("sine:X=10mm,f=2,cycles=8")` reads a command-line spec; bad input raises
`~inerter.errors.InputError` naming the key.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
from numpy.typing import ArrayLike

from inerter.errors import InputError, check_bounded

__all__ = ["MAX_STROKE", "SineStroke", "Stroke", "SweptStroke", "parse_stroke"]

# Largest stroke amplitude [m]: a storey drifts under a metre; rigs a few hundred mm.
MAX_STROKE = 10.0
# Frequencies of a stroke [Hz]: from a slow quasi-static cycle to far above any storey.
MIN_FREQUENCY = 1e-3
MAX_FREQUENCY = 1e3
MAX_CYCLES = 10_000


@dataclasses.dataclass(frozen=True)
class Stroke:
    """A prescribed rack stroke from rest (see the module docstring).

    Attributes:
        amplitude: X [m].
        frequency: f [Hz] (the sweep's first frequency f0).
        cycles: whole cycles after the ramp [-].
        ramp_cycles: cycles of the sin^2 envelope's rise [-].
    """

    amplitude: float
    frequency: float
    cycles: int = 8
    ramp_cycles: int = 1

    def __post_init__(self) -> None:
        check_bounded("X", self.amplitude, MAX_STROKE, "m")
        check_bounded("f", self.frequency, MAX_FREQUENCY, "Hz", low=MIN_FREQUENCY)
        for key, value, low in (("cycles", self.cycles, 1), ("ramp", self.ramp_cycles, 1)):
            if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= MAX_CYCLES:
                raise InputError(f"{key} = {value!r}: allowed a whole number {low} to {MAX_CYCLES}")

    @property
    def ramp_time(self) -> float:
        """T_r = ramp_cycles / f [s]."""
        return self.ramp_cycles / self.frequency

    @property
    def duration(self) -> float:
        """The ramp and the steady cycles [s]."""
        return (self.ramp_cycles + self.cycles) / self.frequency

    @property
    def peak_frequency(self) -> float:
        """The highest frequency the stroke passes through [Hz]."""
        return self.frequency

    def _envelope(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' of the sin^2 ramp, each shaped as t."""
        a = 0.5 * math.pi / self.ramp_time
        inside = t < self.ramp_time
        r = np.where(inside, np.sin(a * t) ** 2, 1.0)
        r1 = np.where(inside, a * np.sin(2.0 * a * t), 0.0)
        r2 = np.where(inside, 2.0 * a * a * np.cos(2.0 * a * t), 0.0)
        return r, r1, r2

    def _phase(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w = 2.0 * math.pi * self.frequency
        return w * t, np.full_like(t, w), np.zeros_like(t)

    def motion(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x [m], x' [m/s], x'' [m/s^2] at `t` [s] (any shape; 0 before t = 0, and the
        stroke holds its last phase's motion after its duration)."""
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        r, r1, r2 = self._envelope(t)
        p, p1, p2 = self._phase(t)
        s, c = np.sin(p), np.cos(p)
        X = self.amplitude
        x = X * r * s
        v = X * (r1 * s + r * p1 * c)
        a = X * (r2 * s + 2.0 * r1 * p1 * c + r * (p2 * c - p1 * p1 * s))
        return x, v, a

    def displacement(self, t: ArrayLike) -> np.ndarray:
        """x(t) [m], shaped as t."""
        return self.motion(t)[0]

    def steady_cycles(self) -> np.ndarray:
        """(cycles + 1,) the times [s] that bound each whole cycle after the ramp."""
        return (self.ramp_cycles + np.arange(self.cycles + 1)) / self.frequency

    @property
    def label(self) -> str:
        return f"sine X={self.amplitude:g} m, f={self.frequency:g} Hz, {self.cycles} cycles"


class SineStroke(Stroke):
    """x(t) = X r(t) sin(2 pi f t) (the module docstring)."""


@dataclasses.dataclass(frozen=True)
class SweptStroke(Stroke):
    """x(t) = X r(t) sin(phi(t)), f rising linearly from `frequency` to `end_frequency`
    [Hz] over the stroke (the module docstring); its cycles are counted at `frequency`."""

    end_frequency: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_bounded("f1", self.end_frequency, MAX_FREQUENCY, "Hz", low=MIN_FREQUENCY)

    @property
    def peak_frequency(self) -> float:
        return max(self.frequency, self.end_frequency)

    def _phase(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rate = (self.end_frequency - self.frequency) / self.duration  # [Hz/s]
        tau = np.minimum(t, self.duration)
        p = 2.0 * math.pi * (self.frequency * tau + 0.5 * rate * tau**2)
        p1 = 2.0 * math.pi * (self.frequency + rate * tau)
        p2 = np.where(t < self.duration, 2.0 * math.pi * rate, 0.0)
        late = t > self.duration
        p = np.where(late, p + p1 * (t - self.duration), p)
        return p, p1, p2

    def steady_cycles(self) -> np.ndarray:
        raise InputError("a swept stroke has no steady cycles: its frequency changes throughout; use a sine stroke")

    @property
    def label(self) -> str:
        return (f"swept sine X={self.amplitude:g} m, f={self.frequency:g} to {self.end_frequency:g} Hz, "
                f"{self.cycles} cycles")


_LENGTH = re.compile(r"^\s*([-+0-9.eE]+)\s*(mm|m)?\s*$")


def _value(spec: str, key: str, text: str) -> float:
    match = _LENGTH.match(text) if key == "X" else None
    try:
        if match:
            return float(match.group(1)) * (1e-3 if match.group(2) == "mm" else 1.0)
        return float(text)
    except ValueError:
        raise InputError(f"stroke '{spec}': {key} = {text!r}: expected a number"
                         + (" (in m, or with 'mm')" if key == "X" else "")) from None


def parse_stroke(spec: str) -> Stroke:
    """A stroke from `sine:X=<m or mm>,f=<Hz>[,cycles=8][,ramp=1]` or
    `swept:X=...,f0=<Hz>,f1=<Hz>[,cycles=...][,ramp=...]`."""
    kind, _, rest = spec.partition(":")
    allowed = {"sine": {"X", "f", "cycles", "ramp"}, "swept": {"X", "f0", "f1", "cycles", "ramp"}}
    if kind not in allowed:
        raise InputError(f"stroke '{spec}': unknown kind {kind!r}; allowed 'sine:X=..,f=..' or "
                         "'swept:X=..,f0=..,f1=..'")
    values: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in rest.split(","))):
        key, eq, text = item.partition("=")
        if not eq or key not in allowed[kind]:
            raise InputError(f"stroke '{spec}': unknown key {key!r}; allowed {', '.join(sorted(allowed[kind]))}")
        values[key] = _value(spec, key, text)
    needed = {"X", "f"} if kind == "sine" else {"X", "f0", "f1"}
    missing = sorted(needed - set(values))
    if missing:
        raise InputError(f"stroke '{spec}': missing {missing[0]}")
    counts = {}
    for key, name in (("cycles", "cycles"), ("ramp", "ramp_cycles")):
        if key in values:
            if values[key] != int(values[key]):
                raise InputError(f"stroke '{spec}': {key} = {values[key]:g}: allowed a whole number")
            counts[name] = int(values[key])
    try:
        if kind == "sine":
            return SineStroke(values["X"], values["f"], **counts)
        return SweptStroke(values["X"], values["f0"], end_frequency=values["f1"], **counts)
    except InputError as error:
        raise InputError(f"stroke '{spec}': {error}") from None

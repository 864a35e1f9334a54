"""Ground motions for the seismic analysis of a single-degree-of-freedom structure.

Units are SI throughout: time in s, ground acceleration ``ag`` in m/s^2, jerk ``d ag/dt`` in
m/s^3. The pulses are those of Makris & Kampas (2016): the symmetric Ricker wavelet (eq 29,
second derivative of a Gaussian), the antisymmetric Ricker wavelet (eq 30, third derivative of
a Gaussian) and a one-cycle sine pulse. Recorded motions are read from PEER NGA ``.AT2`` files
or from two-column CSV files and interpolated linearly between samples.

Every motion is a `GroundMotion`:

- ``acceleration(t)``, ``jerk(t)``: vectorised, ``t`` array_like [s] -> ndarray of the same
  shape ([m/s^2], [m/s^3]);
- ``start_time``, ``end_time`` [s]: outside this window ``|ag|`` is negligible (< 1e-9 ap for
  the Rickers) or exactly zero (sine pulse, records);
- ``peak`` [m/s^2]: max ``|ag|``;
- ``max_step`` [s]: the largest ODE step that resolves the motion;
- ``breakpoints`` [s]: times where ``ag`` or its derivative is discontinuous;
- ``label``: a short human-readable description.

`parse_motion` turns a command-line spec such as ``ricker:ap=0.5g,Tp=0.5,t0=1.5`` or a record
path into a `GroundMotion`; bad input raises `~inerter.errors.InputError` with a one-line
message starting with ``motion '<spec>': `` or ``record <filename>: ``.
"""

from __future__ import annotations

import io
import math
import os
import re
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from inerter.constants import G
from inerter.errors import InputError, check_finite, check_positive

__all__ = [
    "ANTISYMMETRIC_RICKER_BETA",
    "RECORD_SUFFIXES",
    "TRUNCATION_TOLERANCE",
    "GroundMotion",
    "RickerPulse",
    "AntisymmetricRickerPulse",
    "SinePulse",
    "Record",
    "bundled_record",
    "bundled_record_names",
    "load_at2",
    "load_csv",
    "load_records",
    "parse_motion",
]


_X2_PEAK = 3.0 - math.sqrt(6.0)
ANTISYMMETRIC_RICKER_BETA: float = (
    (3.0 - _X2_PEAK) * math.sqrt(_X2_PEAK) * math.exp(-_X2_PEAK / 2.0)
)
"""max |(x^2 - 3) x exp(-x^2/2)|, reached at x^2 = 3 - sqrt(6) (about 1.3801)."""

TRUNCATION_TOLERANCE: float = 1e-6
"""A Ricker pulse with |ag(0)| > TRUNCATION_TOLERANCE * ap is rejected by `parse_motion`."""

_PULSE_STEPS_PER_PERIOD = 200
_SQRT3 = math.sqrt(3.0)


def _as_float(value: object) -> object:
    """Turns numpy scalars into Python numbers so that the `errors` checks accept them."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def _bisect_decreasing(func: Callable[[float], float], lo: float, hi: float) -> float:
    """Root of a function decreasing on [lo, hi] with func(lo) > 0 > func(hi)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if func(mid) > 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-15 * hi:
            break
    return hi


# --------------------------------------------------------------------------------------------
# Base class
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GroundMotion(ABC):
    """A horizontal ground acceleration history ag(t).

    Subclasses implement the abstract methods; all arrays are float64.
    """

    @abstractmethod
    def acceleration(self, t: ArrayLike) -> np.ndarray:
        """Ground acceleration.

        Parameters
        ----------
        t : array_like, any shape
            Time [s].

        Returns
        -------
        ndarray, same shape as `t`
            Ground acceleration ag [m/s^2]; zero before the motion starts and after a record
            ends.
        """

    @abstractmethod
    def jerk(self, t: ArrayLike) -> np.ndarray:
        """d ag/dt [m/s^3] at times `t` [s] (any shape; the result has it): analytic,
        piecewise constant for records, the value on the right at a discontinuity."""

    @property
    @abstractmethod
    def start_time(self) -> float:
        """Time [s] before which |ag| is negligible (or zero)."""

    @property
    @abstractmethod
    def end_time(self) -> float:
        """Time [s] after which |ag| is negligible (or zero)."""

    @property
    @abstractmethod
    def peak(self) -> float:
        """Peak ground acceleration max |ag| [m/s^2]."""

    @property
    @abstractmethod
    def max_step(self) -> float:
        """Largest ODE time step [s] that resolves the motion."""

    @property
    @abstractmethod
    def breakpoints(self) -> np.ndarray:
        """Times [s], shape (k,), sorted, where ag or d ag/dt is discontinuous (k may be 0)."""

    @property
    @abstractmethod
    def label(self) -> str:
        """Short human-readable description, e.g. for plot legends."""

    @property
    def duration(self) -> float:
        """Length of the window ``end_time - start_time`` [s]."""
        return self.end_time - self.start_time

    def __str__(self) -> str:
        return self.label


# --------------------------------------------------------------------------------------------
# Pulses
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Pulse(GroundMotion):
    """Common part of the analytic pulses: amplitude `ap`, period `Tp` and time `t0`.

    Parameters
    ----------
    ap : float
        Acceleration amplitude [m/s^2], > 0; max |ag| = ap.
    Tp : float
        Pulse period [s], > 0.
    t0 : float
        Reference time [s] (centre of a Ricker pulse, start of the sine pulse), finite.
    """

    ap: float
    Tp: float
    t0: float

    def __post_init__(self) -> None:
        prefix = f"{type(self).__name__}: "
        try:
            object.__setattr__(self, "ap", check_positive("ap", _as_float(self.ap)))
            object.__setattr__(self, "Tp", check_positive("Tp", _as_float(self.Tp)))
            object.__setattr__(self, "t0", check_finite("t0", _as_float(self.t0)))
        except InputError as exc:
            raise InputError(prefix + str(exc)) from None

    @property
    def peak(self) -> float:
        """Peak ground acceleration max |ag| = ap [m/s^2]."""
        return self.ap

    @property
    def max_step(self) -> float:
        """Largest ODE step Tp/200 [s]."""
        return self.Tp / _PULSE_STEPS_PER_PERIOD

    def _label(self, kind: str) -> str:
        return f"{kind} ap={self.ap:.4g} m/s^2 Tp={self.Tp:g} s t0={self.t0:g} s"


@dataclass(frozen=True)
class _Ricker(_Pulse):
    """Common part of the Ricker wavelets: a smooth pulse centred at t0."""

    window_periods: ClassVar[float]
    """Half-width of the window [start_time, end_time] in units of Tp."""
    _min_t0_periods: ClassVar[float]

    @abstractmethod
    def _shape(self, s: np.ndarray) -> np.ndarray:
        """ag / ap as a function of s = t - t0 [s]."""

    @property
    def start_time(self) -> float:
        """t0 - window_periods * Tp [s] (may be negative if t0 is small)."""
        return self.t0 - self.window_periods * self.Tp

    @property
    def end_time(self) -> float:
        """t0 + window_periods * Tp [s]."""
        return self.t0 + self.window_periods * self.Tp

    @property
    def breakpoints(self) -> np.ndarray:
        """Empty array, shape (0,): the Ricker wavelets are smooth."""
        return np.empty(0)

    def acceleration(self, t: ArrayLike) -> np.ndarray:
        s = np.asarray(t, dtype=float) - self.t0
        return np.asarray(self.ap * self._shape(s))

    @classmethod
    def min_t0(cls, Tp: float) -> float:
        """Smallest t0 [s] for which |ag(t)| <= TRUNCATION_TOLERANCE * ap for all t <= 0.

        Parameters
        ----------
        Tp : float
            Pulse period [s].

        Returns
        -------
        float
            Minimum centre time [s], proportional to `Tp`.
        """
        return cls._min_t0_periods * Tp

    def truncation_at_zero(self) -> float:
        """|ag(0)| / ap: how much of the pulse is cut off by starting a simulation at t = 0."""
        return float(abs(self._shape(np.asarray(-self.t0))))


@dataclass(frozen=True)
class RickerPulse(_Ricker):
    """Symmetric Ricker wavelet (Makris & Kampas 2016, eq 29).

    ag(t) = ap (1 - 2 pi^2 s^2 / Tp^2) exp(-pi^2 s^2 / Tp^2),  s = t - t0,

    the second derivative of a Gaussian: peak ag = ap at t = t0, zero ground velocity and
    displacement at the end. The window is |t - t0| <= 3 Tp.

    Parameters
    ----------
    ap : float
        Peak acceleration [m/s^2], > 0.
    Tp : float
        Pulse period [s], > 0.
    t0 : float
        Time of the peak [s]. Use ``t0 >= RickerPulse.min_t0(Tp)`` (about 1.33 Tp) for a motion
        that starts from rest at t = 0.
    """

    window_periods: ClassVar[float] = 3.0

    def _shape(self, s: np.ndarray) -> np.ndarray:
        u = (math.pi / self.Tp) ** 2 * s * s
        return (1.0 - 2.0 * u) * np.exp(-u)

    def jerk(self, t: ArrayLike) -> np.ndarray:
        s = np.asarray(t, dtype=float) - self.t0
        a = (math.pi / self.Tp) ** 2
        u = a * s * s
        return np.asarray(self.ap * (2.0 * u - 3.0) * np.exp(-u) * 2.0 * a * s)

    @property
    def label(self) -> str:
        return self._label("symmetric Ricker")


@dataclass(frozen=True)
class AntisymmetricRickerPulse(_Ricker):
    """Antisymmetric Ricker wavelet (Makris & Kampas 2016, eq 30).

    ag(t) = (ap / beta) (x^2 - 3) x exp(-x^2 / 2),  x = 2 pi (t - t0) / (sqrt(3) Tp),

    the third derivative of a Gaussian, with beta = `ANTISYMMETRIC_RICKER_BETA` so that
    max |ag| = ap (ag = +ap shortly before t0 and -ap shortly after, at x^2 = 3 - sqrt(6)).
    The window is |t - t0| <= 3.5 Tp.

    Parameters
    ----------
    ap : float
        Peak acceleration max |ag| [m/s^2], > 0.
    Tp : float
        Pulse period [s], > 0.
    t0 : float
        Centre (zero crossing) of the pulse [s]. Use
        ``t0 >= AntisymmetricRickerPulse.min_t0(Tp)`` for a motion that starts from rest at
        t = 0.
    """

    window_periods: ClassVar[float] = 3.5

    def _shape(self, s: np.ndarray) -> np.ndarray:
        x = (2.0 * math.pi / (_SQRT3 * self.Tp)) * s
        x2 = x * x
        return (x2 - 3.0) * x * np.exp(-0.5 * x2) / ANTISYMMETRIC_RICKER_BETA

    def jerk(self, t: ArrayLike) -> np.ndarray:
        k = 2.0 * math.pi / (_SQRT3 * self.Tp)
        x = k * (np.asarray(t, dtype=float) - self.t0)
        x2 = x * x
        dshape = (-x2 * x2 + 6.0 * x2 - 3.0) * np.exp(-0.5 * x2)
        return np.asarray(self.ap / ANTISYMMETRIC_RICKER_BETA * k * dshape)

    @property
    def label(self) -> str:
        return self._label("antisymmetric Ricker")


def _min_t0_periods(shape: Callable[[float], float], last_extremum: float, hi: float) -> float:
    """s/Tp beyond which |shape| <= TRUNCATION_TOLERANCE (|shape| decreasing there)."""
    return _bisect_decreasing(lambda q: abs(shape(q)) - TRUNCATION_TOLERANCE, last_extremum, hi)


# Beyond their last extremum the tails decrease monotonically; the thresholds are found once.
RickerPulse._min_t0_periods = _min_t0_periods(
    lambda q: (1.0 - 2.0 * (math.pi * q) ** 2) * math.exp(-((math.pi * q) ** 2)),
    math.sqrt(1.5) / math.pi,
    RickerPulse.window_periods,
)
AntisymmetricRickerPulse._min_t0_periods = _min_t0_periods(
    lambda q: (
        ((2.0 * math.pi * q / _SQRT3) ** 2 - 3.0)
        * (2.0 * math.pi * q / _SQRT3)
        * math.exp(-0.5 * (2.0 * math.pi * q / _SQRT3) ** 2)
        / ANTISYMMETRIC_RICKER_BETA
    ),
    math.sqrt(3.0 + math.sqrt(6.0)) * _SQRT3 / (2.0 * math.pi),
    AntisymmetricRickerPulse.window_periods,
)


@dataclass(frozen=True)
class SinePulse(_Pulse):
    """One-cycle sine pulse.

    ag(t) = ap sin(2 pi (t - t0) / Tp) for t0 <= t < t0 + Tp, 0 elsewhere.

    The jerk jumps at t0 and t0 + Tp (the `breakpoints`). Zero ground velocity at the end, but
    a residual ground displacement ap Tp^2 / (2 pi).

    Parameters
    ----------
    ap : float
        Peak acceleration [m/s^2], > 0.
    Tp : float
        Pulse period (duration) [s], > 0.
    t0 : float, default 0.0
        Start time [s].
    """

    t0: float = 0.0

    @property
    def start_time(self) -> float:
        """t0 [s]."""
        return self.t0

    @property
    def end_time(self) -> float:
        """t0 + Tp [s]."""
        return self.t0 + self.Tp

    @property
    def breakpoints(self) -> np.ndarray:
        """[t0, t0 + Tp] [s], shape (2,)."""
        return np.array([self.start_time, self.end_time])

    def _inside(self, t: np.ndarray) -> np.ndarray:
        return (t >= self.start_time) & (t < self.end_time)

    def acceleration(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        phase = (2.0 * math.pi / self.Tp) * (t - self.t0)
        return np.where(self._inside(t), self.ap * np.sin(phase), 0.0)

    def jerk(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        omega = 2.0 * math.pi / self.Tp
        return np.where(self._inside(t), self.ap * omega * np.cos(omega * (t - self.t0)), 0.0)

    @property
    def label(self) -> str:
        return self._label("sine pulse")


# --------------------------------------------------------------------------------------------
# Records
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Record(GroundMotion):
    """A recorded ground acceleration, sampled at a fixed time step.

    Sample i is at t = i * time_step, i = 0 .. n-1; between samples ag is interpolated
    linearly, outside [0, (n-1) time_step] it is zero. Equality and hashing are by identity.

    Parameters
    ----------
    name : str
        Short name, e.g. the file name.
    time_step : float
        Sampling interval dt [s], finite and > 0.
    samples : array_like, shape (n,)
        Ground acceleration [m/s^2], n >= 2, all finite. Stored as a read-only float64 copy.
    source : str, default ""
        Where the record comes from (file path, event and station).
    """

    name: str
    time_step: float
    samples: np.ndarray = field(repr=False)
    source: str = ""
    _times: np.ndarray = field(init=False, repr=False)
    _slopes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        prefix = f"record {self.name}: "
        try:
            dt = check_positive("time_step", _as_float(self.time_step))
        except InputError as exc:
            raise InputError(prefix + str(exc)) from None
        try:
            samples = np.array(self.samples, dtype=float, copy=True)
        except (TypeError, ValueError):
            raise InputError(prefix + "samples: expected an array of numbers") from None
        if samples.ndim != 1:
            raise InputError(prefix + f"samples: expected a 1-D array, got shape {samples.shape}")
        if samples.size < 2:
            raise InputError(prefix + f"samples: need at least 2, got {samples.size}")
        bad = np.flatnonzero(~np.isfinite(samples))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                prefix + f"samples[{i}] = {float(samples[i])!r}: expected a finite number"
            )
        samples.setflags(write=False)
        times = dt * np.arange(samples.size)
        times.setflags(write=False)
        slopes = np.diff(samples) / dt
        slopes.setflags(write=False)
        object.__setattr__(self, "time_step", dt)
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_slopes", slopes)

    @property
    def npts(self) -> int:
        """Number of samples n."""
        return int(self.samples.size)

    @property
    def times(self) -> np.ndarray:
        """Sample times i * time_step [s], shape (n,), read-only."""
        return self._times

    @property
    def start_time(self) -> float:
        """0 [s]."""
        return 0.0

    @property
    def end_time(self) -> float:
        """(n - 1) * time_step [s]."""
        return float(self._times[-1])

    @property
    def peak(self) -> float:
        """max |samples| [m/s^2]."""
        return float(np.max(np.abs(self.samples)))

    @property
    def max_step(self) -> float:
        """The record's time step [s]."""
        return self.time_step

    @property
    def breakpoints(self) -> np.ndarray:
        """[0, end_time] [s], shape (2,); the interior samples (kinks of ag) are omitted."""
        return np.array([0.0, self.end_time])

    def _interval(self, t: np.ndarray) -> np.ndarray:
        """k with times[k] <= t < times[k + 1], clipped to 0 .. n-2: O(1) per time, from
        the uniform step (np.interp's search costs O(n) a call: 1.3 ms on a million samples)."""
        last = self._slopes.size - 1
        x = np.nan_to_num(t / self.time_step, nan=0.0)
        k = np.clip(np.floor(np.clip(x, -1.0, last + 1.0)), 0, last).astype(np.int64)
        times = self._times
        k = np.where((t < times[k]) & (k > 0), k - 1, k)  # the rounding of i * dt, either way
        return np.where((t >= times[np.minimum(k + 1, last + 1)]) & (k < last), k + 1, k)

    def acceleration(self, t: ArrayLike) -> np.ndarray:
        """ag [m/s^2] at times `t` [s] (any shape): linear between the samples (as np.interp
        gives it, to the bit), zero before the first sample and after the last."""
        t = np.asarray(t, dtype=float)
        k = self._interval(t)
        times, samples = self._times, self.samples
        slope = (samples[k + 1] - samples[k]) / (times[k + 1] - times[k])
        value = np.where(t == times[-1], samples[-1], slope * (t - times[k]) + samples[k])
        return np.where((t >= 0.0) & (t <= times[-1]), value, np.where(np.isnan(t), np.nan, 0.0))

    def jerk(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        k = self._interval(t)
        inside = (t >= 0.0) & (t < self.end_time)
        return np.where(inside, self._slopes[k], 0.0)

    @property
    def label(self) -> str:
        return (
            f"record {self.name} (peak {self.peak / G:.3g} g, dt={self.time_step:g} s, "
            f"{self.end_time:g} s)"
        )


# --------------------------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------------------------

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_AT2_LINE4 = re.compile(
    rf"^\s*NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*({_NUMBER})\s*(?:SEC)?\s*,?\s*$", re.IGNORECASE
)


def _short(text: str, limit: int = 60) -> str:
    """`text` on one line, cut to `limit` characters, for error messages."""
    text = text.strip().replace("\r", " ").replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


# The largest record file read [bytes]. Ten million CSV rows (a 1 kHz record of almost three
# hours) take about 170 MB, and an hour of a 200 Hz AT2 record about 11 MB; a larger file
# is no record (or a device such as /dev/zero), and would only fill the memory.
MAX_RECORD_FILE_SIZE = 512 << 20


def _read_text(path: str | os.PathLike[str], prefix: str) -> str:
    """The text of a record file (UTF-8, undecodable bytes replaced, newlines made \\n)."""
    from inerter.io.tables import read_limited

    try:
        data = read_limited(path, MAX_RECORD_FILE_SIZE)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(f"{prefix}cannot read file '{os.fspath(path)}': {reason}") from None
    if len(data) > MAX_RECORD_FILE_SIZE:
        raise InputError(f"{prefix}is larger than {MAX_RECORD_FILE_SIZE >> 20} MiB, more than any record "
                         "(ten million CSV rows take about 170 MB)")
    # as open(..., encoding="utf-8-sig", errors="replace").read() gives it
    return data.decode("utf-8-sig", errors="replace").replace("\r\n", "\n").replace("\r", "\n")


# The largest ground acceleration a record or pulse may have, in g: the strongest recorded
# are about 4 g, shaking tables reach 10 g; beyond this is a typing error (or a unit slip),
# which the engines would turn into overflows and a wrong "lower the timestep".
MAX_ACCELERATION_G = 100.0
# The pulse periods a motion spec may give [s]: MuJoCo resolves a pulse with Tp/1000 steps,
# so a shorter pulse needs a step below the 1e-7 s the command allows; a longer one than
# the longest storey period (1000 s) takes hours of simulated time to pass.
MIN_PULSE_PERIOD = 1e-4
MAX_PULSE_PERIOD = 1e3


def _check_acceleration(value: float, g_per_unit: float, token: str, prefix: str, lineno: int) -> float:
    """`value` [in units of g_per_unit g] if within MAX_ACCELERATION_G, else InputError naming the line."""
    if abs(value) * g_per_unit > MAX_ACCELERATION_G:
        raise InputError(f"{prefix}line {lineno}: acceleration '{_short(token)}' is {abs(value) * g_per_unit:.3g} g; "
                         f"allowed up to {MAX_ACCELERATION_G:g} g (is the unit right?)")
    return value


def _parse_value(token: str, prefix: str, lineno: int, what: str = "value") -> float:
    try:
        value = float(token.replace("D", "E").replace("d", "e"))
    except ValueError:
        raise InputError(
            f"{prefix}line {lineno}: {what} '{_short(token)}' is not a number"
        ) from None
    if not math.isfinite(value):
        raise InputError(f"{prefix}line {lineno}: {what} '{_short(token)}' is not finite")
    return value


def bundled_record(name: str) -> Record:
    """One of the PEER NGA records shipped in the package (`inerter/data`, their sources in
    its README), by file name, e.g. ``RSN6_IMPVALL.I_I-ELC180-hor1.AT2`` (El Centro 1940),
    read by `load_at2`: samples [m/s^2]."""
    from importlib import resources

    names = bundled_record_names()
    if name not in names:
        raise InputError(f"record {name!r}: not one shipped with inerter; those are {', '.join(names)}")
    return load_at2(resources.files("inerter") / "data" / name)


def bundled_record_names() -> tuple[str, ...]:
    """The file names of the records shipped in the package (`bundled_record`), sorted."""
    from importlib import resources

    return tuple(sorted(p.name for p in (resources.files("inerter") / "data").iterdir() if p.name.endswith(".AT2")))


def load_at2(path: str | os.PathLike[str]) -> Record:
    """Reads a PEER NGA ``.AT2`` acceleration record.

    Format: line 1 ``PEER NGA STRONG MOTION DATABASE RECORD``, line 2 event and station, line
    3 ``ACCELERATION TIME SERIES IN UNITS OF G``, line 4 ``NPTS=   5372, DT=   .0100 SEC,``
    (or ``NPTS=  16396, DT=   0.005 SEC``), then NPTS values in g, whitespace separated.

    Parameters
    ----------
    path : str or path-like
        The ``.AT2`` file.

    Returns
    -------
    Record
        ``name`` is the file name, ``samples`` shape (NPTS,) in m/s^2 (values times `G`),
        ``time_step`` = DT [s], ``source`` the path and header line 2.

    Raises
    ------
    InputError
        One-line message ``record <filename>: ...`` if the file cannot be read, the header is
        malformed (no NPTS/DT, unit not g, DT <= 0), a value is not a finite number, or the
        number of values differs from NPTS.
    """
    name = Path(path).name
    prefix = f"record {name}: "
    lines = _read_text(path, prefix).splitlines()
    if len(lines) < 4:
        raise InputError(
            f"{prefix}expected a 4-line PEER NGA header, the file has only {len(lines)} lines"
        )
    if "UNITS OF G" not in lines[2].upper():
        raise InputError(
            f"{prefix}line 3: expected acceleration 'IN UNITS OF G' (only g is supported), "
            f"got '{_short(lines[2])}'"
        )
    match = _AT2_LINE4.match(lines[3])
    if match is None:
        raise InputError(
            f"{prefix}line 4: expected 'NPTS=<int>, DT=<seconds>', got '{_short(lines[3])}'"
        )
    npts = int(match.group(1))
    dt = float(match.group(2))
    if not dt > 0.0:
        raise InputError(f"{prefix}line 4: DT = {match.group(2)}: must be > 0 s")
    if npts < 2:
        raise InputError(f"{prefix}line 4: NPTS = {npts}: need at least 2 samples")
    values: list[float] = []
    for lineno, line in enumerate(lines[4:], start=5):
        for token in line.split():
            values.append(_check_acceleration(_parse_value(token, prefix, lineno), 1.0, token, prefix, lineno))
    if len(values) != npts:
        raise InputError(
            f"{prefix}line 4 says NPTS = {npts} but the file has {len(values)} values"
        )
    source = f"{os.fspath(path)}: {lines[1].strip()}"
    return Record(name, dt, np.array(values) * G, source)


_ACCELERATION_UNITS = {"g": G, "m/s^2": 1.0, "m/s2": 1.0}
_UNIT = re.compile(r"\[([^\]]*)\]")


# Line breaks that str.splitlines knows besides \n: a file holding one is read line by line.
_OTHER_LINE_BREAKS = "\v\f\x1c\x1d\x1e\x85\u2028\u2029"


def _load_csv_fast(text: str) -> tuple[float, np.ndarray] | None:
    """`load_csv`'s (time step, samples in m/s^2) of a well-formed CSV record, parsed by numpy's
    C reader (a million rows in a fraction of a second, where the line-by-line reader takes
    seconds); None for anything else, which the line-by-line reader then reads or refuses
    with its message. It accepts no more than that reader does: numpy's parser takes a subset
    of what float() takes (no '1_0', no Fortran 'D' exponents), a comment or blank line among
    the rows makes it fail, and the checks below are those of `load_csv`; the doubles are the
    same (both round correctly)."""
    if any(ch in text for ch in _OTHER_LINE_BREAKS):
        return None
    start = 0
    while True:  # the header: the first line that is neither blank nor a comment
        end = text.find("\n", start)
        line = (text[start:] if end < 0 else text[start:end]).strip()
        if line and not line.startswith("#"):
            break
        if end < 0:
            return None
        start = end + 1
    cells = [cell.strip() for cell in line.split(",")]
    if len(cells) != 2:
        return None
    time_unit, acc_unit = _UNIT.search(cells[0]), _UNIT.search(cells[1])
    if time_unit is None or time_unit.group(1).strip() != "s" or acc_unit is None:
        return None
    scale = _ACCELERATION_UNITS.get(acc_unit.group(1).replace(" ", "").lower())
    body = "" if end < 0 else text[end + 1:]
    if scale is None or not body or body.isspace() or "#" in body:
        return None
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, dtype=float, ndmin=2)
    except ValueError:
        return None
    if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < 2 or not np.all(np.isfinite(data)):
        return None
    if np.max(np.abs(data[:, 1])) * scale > MAX_ACCELERATION_G * G:  # the line reader names the line
        return None
    times = data[:, 0]
    if abs(times[0]) > 1e-9:
        return None
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        return None
    mean_step = (times[-1] - times[0]) / (times.size - 1)
    if np.max(np.abs(steps - mean_step) / mean_step) > 1e-6:
        return None
    return float(mean_step), data[:, 1] * scale


def load_csv(path: str | os.PathLike[str]) -> Record:
    """Reads a two-column CSV acceleration record.

    Lines starting with ``#`` and blank lines are ignored. The first other line is the header,
    two comma-separated column names carrying their units in square brackets: the time in
    ``[s]``, the acceleration in ``[g]``, ``[m/s^2]`` or ``[m/s2]``, e.g.
    ``time [s],acceleration [g]``. Then one ``time,acceleration`` row per sample; the times
    must start at 0 (within 1e-9 s) and be evenly spaced (every step within a relative 1e-6 of
    the mean step).

    Parameters
    ----------
    path : str or path-like
        The CSV file.

    Returns
    -------
    Record
        ``name`` is the file name, ``samples`` shape (n,) in m/s^2, ``time_step`` the mean
        step [s], ``source`` the path.

    Raises
    ------
    InputError
        One-line message ``record <filename>: line <k>: ...`` on a missing or unknown unit,
        a wrong number of columns, a non-numeric or non-finite value, fewer than 2 rows, a
        first time other than 0, times not strictly increasing, or an uneven time step.
    """
    name = Path(path).name
    prefix = f"record {name}: "
    allowed = ", ".join(f"[{unit}]" for unit in _ACCELERATION_UNITS)
    header: tuple[int, list[str]] | None = None
    rows: list[tuple[int, float, float]] = []
    text = _read_text(path, prefix)
    fast = _load_csv_fast(text)
    if fast is not None:
        return Record(name, fast[0], fast[1], os.fspath(path))
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [cell.strip() for cell in stripped.split(",")]
        if header is None:
            header = (lineno, cells)
            if len(cells) != 2:
                raise InputError(
                    f"{prefix}line {lineno}: header has {len(cells)} columns, expected 2 "
                    f"like 'time [s],acceleration [g]'"
                )
            time_unit = _UNIT.search(cells[0])
            if time_unit is None or time_unit.group(1).strip() != "s":
                got = "no unit" if time_unit is None else f"unit '[{time_unit.group(1)}]'"
                raise InputError(
                    f"{prefix}line {lineno}: time column '{_short(cells[0])}' has {got}; "
                    f"expected [s], e.g. 'time [s],acceleration [g]'"
                )
            acc_unit = _UNIT.search(cells[1])
            if acc_unit is None:
                raise InputError(
                    f"{prefix}line {lineno}: acceleration column '{_short(cells[1])}' has no "
                    f"unit in square brackets; allowed units: {allowed}"
                )
            unit_key = acc_unit.group(1).replace(" ", "").lower()
            if unit_key not in _ACCELERATION_UNITS:
                raise InputError(
                    f"{prefix}line {lineno}: acceleration unit '[{acc_unit.group(1)}]' is not "
                    f"allowed; allowed units: {allowed}"
                )
            scale = _ACCELERATION_UNITS[unit_key]
            continue
        if len(cells) != 2:
            raise InputError(
                f"{prefix}line {lineno}: expected 2 comma-separated columns, got {len(cells)}"
            )
        time = _parse_value(cells[0], prefix, lineno, "time")
        acc = _check_acceleration(_parse_value(cells[1], prefix, lineno, "acceleration"), scale / G, cells[1], prefix,
                                  lineno)
        rows.append((lineno, time, acc))
    if header is None:
        raise InputError(
            f"{prefix}no header line, expected e.g. 'time [s],acceleration [g]'"
        )
    if len(rows) < 2:
        raise InputError(f"{prefix}need at least 2 data rows, got {len(rows)}")
    linenos = [row[0] for row in rows]
    times = np.array([row[1] for row in rows])
    accs = np.array([row[2] for row in rows])
    if abs(times[0]) > 1e-9:
        raise InputError(
            f"{prefix}line {linenos[0]}: first time is {times[0]:g} s; the record must start "
            f"at t = 0 s (within 1e-9 s)"
        )
    steps = np.diff(times)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{prefix}line {linenos[i + 1]}: time {times[i + 1]:.17g} s is not greater than "
            f"the previous time {times[i]:.17g} s (times must be strictly increasing)"
        )
    mean_step = (times[-1] - times[0]) / (times.size - 1)
    deviation = np.abs(steps - mean_step) / mean_step
    if np.max(deviation) > 1e-6:
        i = int(np.argmax(deviation))  # the worst step, against the most different one
        other = int(np.argmin(steps)) if steps[i] > mean_step else int(np.argmax(steps))
        raise InputError(
            f"{prefix}line {linenos[i + 1]}: uneven time step: {steps[i]:.9g} s here against "
            f"{steps[other]:.9g} s (line {linenos[other + 1]}), mean step {mean_step:.9g} s; "
            f"every step must be within a relative 1e-6 of the mean"
        )
    return Record(name, float(mean_step), accs * scale, os.fspath(path))


# --------------------------------------------------------------------------------------------
# Command-line spec
# --------------------------------------------------------------------------------------------

_PULSE_KINDS: dict[str, tuple[type[_Pulse], tuple[str, ...], tuple[str, ...]]] = {
    # kind: (class, required keys, optional keys)
    "ricker": (RickerPulse, ("ap", "Tp", "t0"), ()),
    "ricker-anti": (AntisymmetricRickerPulse, ("ap", "Tp", "t0"), ()),
    "sine": (SinePulse, ("ap", "Tp"), ("t0",)),
}
_ALLOWED_KINDS = "ricker, ricker-anti, sine, or a path ending in .AT2 or .csv"
_AP = re.compile(rf"^({_NUMBER})\s*(g|m/s\^?2)?$", re.IGNORECASE)
_SECONDS = re.compile(rf"^({_NUMBER})\s*(s)?$", re.IGNORECASE)


def _parse_ap(text: str, prefix: str) -> float:
    match = _AP.match(text)
    if match is None:
        raise InputError(
            f"{prefix}ap = '{_short(text)}': expected a number with optional unit g or m/s^2 "
            f"(e.g. 0.5g, 4.9m/s2, 4.9)"
        )
    value = float(match.group(1))
    unit = (match.group(2) or "").lower()
    return value * G if unit == "g" else value


def _parse_seconds(key: str, text: str, prefix: str) -> float:
    match = _SECONDS.match(text)
    if match is None:
        raise InputError(
            f"{prefix}{key} = '{_short(text)}': expected a number of seconds, optional unit s "
            f"(e.g. 0.5 or 0.5s)"
        )
    return float(match.group(1))


def parse_motion(spec: str) -> GroundMotion:
    """Builds a ground motion from a command-line spec.

    Forms:

    - ``ricker:ap=0.5g,Tp=0.5,t0=1.5``: symmetric Ricker pulse (`RickerPulse`);
    - ``ricker-anti:ap=0.3g,Tp=1.0,t0=3``: antisymmetric Ricker pulse
      (`AntisymmetricRickerPulse`);
    - ``sine:ap=0.5g,Tp=0.5`` (optional ``t0``, default 0): one-cycle `SinePulse`;
    - a path ending in ``.AT2`` (any case, `load_at2`) or ``.csv`` (`load_csv`); a bare
      file name that is not a file here but one of `bundled_record_names` reads the record
      shipped with the package (``RSN6_IMPVALL.I_I-ELC180-hor1.AT2``, El Centro 1940).

    ``ap`` is a number with unit ``g``, ``m/s2`` or ``m/s^2`` (bare number: m/s^2); ``Tp``
    and ``t0`` are seconds with an optional ``s``. Key names are matched case-insensitively.
    ``ap`` and ``Tp`` must be > 0 and ``t0`` >= 0; a Ricker pulse must not be truncated at
    t = 0: |ag(0)| <= `TRUNCATION_TOLERANCE` * ap, i.e. ``t0 >= cls.min_t0(Tp)`` (about
    1.33 Tp for the symmetric, 1.69 Tp for the antisymmetric pulse).

    Parameters
    ----------
    spec : str
        The motion spec.

    Returns
    -------
    GroundMotion
        The pulse or record.

    Raises
    ------
    InputError
        One-line message starting with ``motion '<spec>': `` (or ``record <filename>: `` for
        a file that cannot be read or parsed).
    """
    spec = str(spec).strip()
    prefix = f"motion '{_short(spec, 80)}': "
    lowered = spec.lower()
    if lowered.endswith(".at2"):
        if not os.path.exists(spec) and os.path.basename(spec) == spec:  # a bare name: a shipped record?
            if spec in bundled_record_names():
                return bundled_record(spec)
            raise InputError(f"{prefix}no such file here, and not a record shipped with inerter "
                             f"({', '.join(bundled_record_names())})")
        return load_at2(spec)
    if lowered.endswith(".csv"):
        return load_csv(spec)
    if not spec:
        raise InputError(f"{prefix}empty spec; expected {_ALLOWED_KINDS}")
    kind, _, params = spec.partition(":")
    kind = kind.strip().lower()
    if kind not in _PULSE_KINDS:
        raise InputError(f"{prefix}unknown kind '{_short(kind)}'; allowed: {_ALLOWED_KINDS}")
    cls, required, optional = _PULSE_KINDS[kind]
    allowed_keys = required + optional
    canonical = {key.lower(): key for key in allowed_keys}
    values: dict[str, str] = {}
    unknown: list[str] = []
    items = [item.strip() for item in params.split(",")] if params.strip() else []
    for item in items:
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise InputError(
                f"{prefix}expected key=value, got '{_short(item)}'; keys for {kind}: "
                f"{', '.join(allowed_keys)}"
            )
        if key.lower() not in canonical:
            unknown.append(key)
            continue
        key = canonical[key.lower()]
        if key in values:
            raise InputError(f"{prefix}key {key} given more than once")
        values[key] = value.strip()
    if unknown:
        raise InputError(
            f"{prefix}unknown key(s) {', '.join(unknown)}; allowed for {kind}: "
            f"{', '.join(allowed_keys)}"
        )
    missing = [key for key in required if key not in values]
    if missing:
        raise InputError(
            f"{prefix}missing key(s) {', '.join(missing)}; required for {kind}: "
            f"{', '.join(required)}"
            + (f" (optional: {', '.join(optional)})" if optional else "")
        )
    ap = _parse_ap(values["ap"], prefix)
    tp = _parse_seconds("Tp", values["Tp"], prefix)
    t0 = _parse_seconds("t0", values["t0"], prefix) if "t0" in values else 0.0
    if not ap > 0.0:
        raise InputError(f"{prefix}ap = {values['ap']}: must be > 0")
    if ap > MAX_ACCELERATION_G * G:
        raise InputError(f"{prefix}ap = {values['ap']}: allowed up to {MAX_ACCELERATION_G:g} g "
                         f"({MAX_ACCELERATION_G * G:g} m/s^2)")
    if not tp > 0.0:
        raise InputError(f"{prefix}Tp = {values['Tp']}: must be > 0 s")
    if not MIN_PULSE_PERIOD <= tp <= MAX_PULSE_PERIOD:
        raise InputError(f"{prefix}Tp = {values['Tp']}: allowed {MIN_PULSE_PERIOD:g} to {MAX_PULSE_PERIOD:g} s")
    if t0 < 0.0:
        raise InputError(f"{prefix}t0 = {values['t0']}: must be >= 0 s")
    try:
        motion = cls(ap, tp, t0)
    except InputError as exc:  # e.g. an overflow to inf in a huge number
        raise InputError(prefix + str(exc)) from None
    if isinstance(motion, _Ricker):
        truncation = motion.truncation_at_zero()
        if truncation > TRUNCATION_TOLERANCE:
            t0_min = motion.min_t0(tp)
            t0_min_up = math.ceil(t0_min * 1000.0) / 1000.0
            raise InputError(
                f"{prefix}t0 = {t0:g} s is too small: the pulse is truncated at t = 0 "
                f"(|ag(0)| = {truncation:.3g} ap > {TRUNCATION_TOLERANCE:g} ap); use "
                f"t0 >= {t0_min_up:g} s ({t0_min / tp:.3f} Tp)"
            )
    return motion


RECORD_SUFFIXES = (".at2", ".csv")
"""The file endings `load_records` reads (any case): PEER's AT2 files and CSV records."""


def load_records(folder: str | os.PathLike[str]) -> list[Record]:
    """Every record in `folder`: the entries of the folder itself (not of its subfolders)
    whose names end in ``.AT2`` or ``.csv`` (any case; `RECORD_SUFFIXES`), each read by
    `parse_motion` (`load_at2`, `load_csv`: accelerations [m/s^2] at a time step [s]), in
    the order of their paths sorted (by name, as Python compares text: ``A.AT2`` before
    ``B.csv`` before ``a.AT2``). Other files are left out.

    Raises:
        InputError: `folder` is not a folder, or holds no record (its `option` is "folder");
            or a record that does not read (as `parse_motion` says).
    """
    path = Path(folder)
    if not path.is_dir():
        raise InputError(f"folder {path}: not a folder", option="folder")
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in RECORD_SUFFIXES)
    if not files:
        raise InputError(f"folder {path}: holds no records (*.AT2, *.csv)", option="folder")
    return [parse_motion(str(p)) for p in files]

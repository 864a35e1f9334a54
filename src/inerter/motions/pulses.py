"""The analytic pulses of Makris & Kampas (2016): the symmetric Ricker wavelet (eq 29), the
antisymmetric Ricker wavelet (eq 30) and a one-cycle sine pulse, in SI units."""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass
from typing import Callable, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from inerter.errors import InputError, check_finite, check_positive
from inerter.motions.base import GroundMotion, as_float

__all__ = ['ANTISYMMETRIC_RICKER_BETA', 'AntisymmetricRickerPulse', 'MAX_PULSE_PERIOD', 'MIN_PULSE_PERIOD', 'Ricker', 'RickerPulse', 'SinePulse', 'TRUNCATION_TOLERANCE']


_X2_PEAK = 3.0 - math.sqrt(6.0)


ANTISYMMETRIC_RICKER_BETA: float = (
    (3.0 - _X2_PEAK) * math.sqrt(_X2_PEAK) * math.exp(-_X2_PEAK / 2.0)
)
"""max |(x^2 - 3) x exp(-x^2/2)|, reached at x^2 = 3 - sqrt(6) (about 1.3801)."""


TRUNCATION_TOLERANCE: float = 1e-6
"""A Ricker pulse with |ag(0)| > TRUNCATION_TOLERANCE * ap is rejected by `parse_motion`."""


_PULSE_STEPS_PER_PERIOD = 200


_SQRT3 = math.sqrt(3.0)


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


# The pulse periods a motion spec may give [s]: MuJoCo resolves a pulse with Tp/1000 steps,
# so a shorter pulse needs a step below the 1e-7 s the command allows; a longer one than
# the longest storey period (1000 s) takes hours of simulated time to pass.
MIN_PULSE_PERIOD = 1e-4


MAX_PULSE_PERIOD = 1e3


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
            object.__setattr__(self, "ap", check_positive("ap", as_float(self.ap)))
            object.__setattr__(self, "Tp", check_positive("Tp", as_float(self.Tp)))
            object.__setattr__(self, "t0", check_finite("t0", as_float(self.t0)))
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
class Ricker(_Pulse):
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
class RickerPulse(Ricker):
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
class AntisymmetricRickerPulse(Ricker):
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

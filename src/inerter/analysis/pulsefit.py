"""Pulse identification: a Ricker wavelet fitted to a recorded acceleration (paper's Fig. 5).

Makris & Kampas (2016), Fig. 5, approximate the long-period acceleration pulse of a
near-fault record by a symmetric Ricker wavelet (eq 29, `~inerter.motions.pulses.RickerPulse`) or an
antisymmetric one (eq 30, `~inerter.motions.records.AntisymmetricRickerPulse`). `fit_pulse` finds the
amplitude ``ap``, period ``Tp`` and centre ``t0`` by least squares on the record's samples:

1. a grid search: for every ``Tp`` of a log-spaced grid (default 0.1-10 s) and every sample
   time ``t0`` of the window, the best signed amplitude is linear, so it is solved in closed
   form (a matched filter, evaluated for all ``t0`` at once with FFT correlations);
2. `scipy.optimize.least_squares` refines (signed amplitude, ``Tp``, ``t0``) from the best
   grid point.

A recorded pulse may point either way, whereas the pulse classes require ``ap > 0``; the fit
therefore has a ``polarity`` (+1 or -1) and the fitted wavelet is
``polarity * fit.motion().acceleration(t)`` (also `PulseFit.acceleration`).

`rotate` projects two orthogonal horizontal components onto an azimuth, e.g. the fault-normal
direction of the 1971 San Fernando earthquake at Pacoima Dam (`SAN_FERNANDO_1971_FAULT_NORMAL_DEG`).
`plot_fit` and `fig5` draw the fits and write them to PNG and CSV.

Units are SI throughout: time in s, acceleration in m/s^2 (plots in g). Bad input raises
`~inerter.errors.InputError` with a one-line message naming the argument, its value and what
is allowed.
"""

from __future__ import annotations

import enum
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares
from tqdm import tqdm

from inerter.errors import InputError
from inerter.constants import G
from inerter.motions.records import Record
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse

__all__ = [
    "PulseKind",
    "PulseFit",
    "fit_pulse",
    "rotate",
    "plot_fit",
    "draw_fit",
    "SAN_FERNANDO_1971_STRIKE_DEG",
    "SAN_FERNANDO_1971_FAULT_NORMAL_DEG",
    "DEFAULT_TP_RANGE",
]

# Whitcomb, J. H. (1973), "San Fernando earthquake series, 1971: focal mechanisms and
# tectonics", Rev. Geophys. Space Phys. 11(3), 693-730: main-shock fault plane from P-wave
# first motions, strike N67(+-6)W, dip 52 NE, rake 72 (abstract, as indexed by scilit.com).
# N67W is an azimuth of 293 deg. Other sources put the strike at about N70-73W (287-290 deg;
# not checked here), within Whitcomb's +-6 deg; at Pacoima Dam the fitted Tp changes by less
# than 0.5 % between fault normals of 197 and 203 deg (tested).
SAN_FERNANDO_1971_STRIKE_DEG: float = 293.0
"""Strike of the 1971 San Fernando main-shock fault plane [deg clockwise from north]."""

SAN_FERNANDO_1971_FAULT_NORMAL_DEG: float = SAN_FERNANDO_1971_STRIKE_DEG - 90.0
"""Fault-normal azimuth, strike - 90 = 203 deg (SSW, away from the north-dipping fault).

The opposite direction, 23 deg, gives the same motion with the opposite sign. At Pacoima Dam
it lies 39 deg from the 164-deg component and 51 deg from the 254-deg one.
"""

DEFAULT_TP_RANGE: tuple[float, float] = (0.1, 10.0)
"""Default search range of the pulse period Tp [s]."""

_TP_GRID_POINTS = 90  # ratio 1.053 between neighbours over 0.1-10 s
_MIN_TP_STEPS = 4.0  # Tp >= 4 dt: the wavelet's dominant frequency 1/Tp below half Nyquist
_ORTHOGONALITY_TOL_DEG = 1e-6
_DT_RTOL = 1e-9


class PulseKind(enum.Enum):
    """Which wavelet to fit."""

    RICKER = "ricker"
    """Symmetric Ricker wavelet, eq 29 (`RickerPulse`)."""
    RICKER_ANTI = "ricker-anti"
    """Antisymmetric Ricker wavelet, eq 30 (`AntisymmetricRickerPulse`)."""

    @property
    def pulse_class(self) -> type[RickerPulse] | type[AntisymmetricRickerPulse]:
        """The motion class of this kind."""
        return RickerPulse if self is PulseKind.RICKER else AntisymmetricRickerPulse


def _kind(kind: object) -> PulseKind:
    if isinstance(kind, PulseKind):
        return kind
    allowed = ", ".join(repr(k.value) for k in PulseKind)
    if isinstance(kind, str):
        try:
            return PulseKind(kind.strip().lower())
        except ValueError:
            pass
    raise InputError(f"kind = {kind!r}: expected a PulseKind or one of {allowed}", option="kind")


@dataclass(frozen=True)
class PulseFit:
    """A Ricker wavelet fitted to a record.

    The fitted acceleration is ``polarity * motion().acceleration(t)`` [m/s^2].

    Attributes
    ----------
    kind : PulseKind
        The wavelet.
    ap : float
        Amplitude [m/s^2], > 0: max |ag| of the wavelet.
    Tp : float
        Pulse period [s] (eq 29/30).
    t0 : float
        Centre of the wavelet [s], on the record's time axis (peak of the symmetric Ricker,
        zero crossing of the antisymmetric one).
    polarity : int
        +1 or -1: the sign of the wavelet in the record.
    residual : float
        Relative residual ``||a - fit|| / ||a||`` [-] over the record's samples in `window`
        (Euclidean norms of the sample vectors): 0 for a perfect fit, 1 for a fit that
        explains nothing.
    record : str
        Name of the fitted record.
    window : tuple of float
        (start, end) [s] of the fitted part of the record.
    """

    kind: PulseKind
    ap: float
    Tp: float
    t0: float
    polarity: int
    residual: float
    record: str
    window: tuple[float, float]

    def motion(self) -> RickerPulse | AntisymmetricRickerPulse:
        """The fitted pulse with positive amplitude `ap` (multiply by `polarity` for the fit)."""
        return self.kind.pulse_class(self.ap, self.Tp, self.t0)

    def acceleration(self, t: ArrayLike) -> np.ndarray:
        """The signed fitted wavelet ``polarity * motion().acceleration(t)`` [m/s^2]; `t` [s]."""
        return self.polarity * self.motion().acceleration(t)

    def period_ratio(self, T0: float) -> float:
        """T0 / Tp [-] for a structure of period `T0` [s] (the abscissa of the spectra)."""
        if isinstance(T0, bool) or not isinstance(T0, (int, float, np.floating)) or not T0 > 0:
            raise InputError(f"T0 = {T0!r}: expected a structural period > 0 s")
        return float(T0) / self.Tp

    @property
    def label(self) -> str:
        """Short description for plot legends: ap in g, Tp, t0 and residual."""
        sign = "-" if self.polarity < 0 else "+"
        return (
            f"{self.kind.value}: ap = {sign}{self.ap / G:.3g} g, Tp = {self.Tp:.3g} s, "
            f"t0 = {self.t0:.3g} s, residual {self.residual:.3f}"
        )


# --------------------------------------------------------------------------------------------
# Fitting
# --------------------------------------------------------------------------------------------


def _shape(kind: PulseKind, s: np.ndarray, tp: float) -> np.ndarray:
    """Unit-amplitude wavelet as a function of s = t - t0 [s]."""
    return kind.pulse_class(1.0, tp, 0.0).acceleration(s)


def _check_window(record: Record, window: object) -> tuple[float, float]:
    end = record.end_time
    if window is None:
        return 0.0, end
    allowed = f"a pair (start, end) [s] with 0 <= start < end <= {end:g} s (the record)"
    try:
        lo, hi = (float(v) for v in window)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(f"window = {window!r}: expected {allowed}", option="window") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0.0 or hi > end or not lo < hi:
        raise InputError(f"window = ({lo:g}, {hi:g}): expected {allowed}", option="window")
    return lo, hi


def _check_tp_range(tp_range: object, dt: float, duration: float) -> tuple[float, float]:
    allowed = "a pair (min, max) [s] with 0 < min < max"
    try:
        lo, hi = (float(v) for v in tp_range)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InputError(f"tp_range = {tp_range!r}: expected {allowed}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not 0.0 < lo < hi:
        raise InputError(f"tp_range = ({lo:g}, {hi:g}): expected {allowed}")
    lo_eff = max(lo, _MIN_TP_STEPS * dt)
    hi_eff = min(hi, duration)
    if not lo_eff < hi_eff:
        raise InputError(
            f"tp_range = ({lo:g}, {hi:g}): no period left between {_MIN_TP_STEPS:g} time steps "
            f"({_MIN_TP_STEPS * dt:g} s) and the window length ({duration:g} s)"
        )
    return lo_eff, hi_eff


def _grid_search(
    kind: PulseKind, a: np.ndarray, dt: float, tps: np.ndarray, progress: bool = False
) -> tuple[float, float, int]:
    """Best (signed amplitude, Tp, index of t0 in `a`) over Tp in `tps`, t0 on the samples.

    For a fixed (Tp, t0) the least-squares amplitude is c = <a, s> / <s, s> and the sum of
    squares falls by <a, s>^2 / <s, s>; both inner products are correlations over t0.
    """
    n = a.size
    ones = np.ones(n)
    best = (-1.0, 0.0, 0.0, 0)  # (score, amplitude, Tp, index)
    # scipy.signal (and matplotlib, for plot_fit) are imported where used: the command line
    # imports this module for PulseKind, and every command would wait a second or two for them
    from scipy.signal import fftconvolve

    # two FFT convolutions over the window per Tp: about half a second each on a million samples
    for tp in tqdm(tps, desc="fit-pulse", unit="Tp", delay=2.0, leave=False, disable=None if progress else True):
        half = int(math.ceil(kind.pulse_class.window_periods * tp / dt))
        s = _shape(kind, dt * np.arange(-half, half + 1), tp)
        # cross[j] = sum_i a[i] s[i - j] for centre index j (kernel centred at `half`).
        cross = fftconvolve(a, s[::-1], mode="full")[half : half + n]
        energy = fftconvolve(ones, (s * s)[::-1], mode="full")[half : half + n]
        with np.errstate(divide="ignore", invalid="ignore"):
            score = np.where(energy > 0.0, cross * cross / energy, 0.0)
        j = int(np.argmax(score))
        if score[j] > best[0]:
            best = (float(score[j]), float(cross[j] / energy[j]), float(tp), j)
    return best[1], best[2], best[3]


def fit_pulse(
    record: Record,
    kind: PulseKind | str,
    *,
    window: tuple[float, float] | None = None,
    tp_range: tuple[float, float] = DEFAULT_TP_RANGE,
    progress: bool = False,
) -> PulseFit:
    """Least-squares fit of a Ricker wavelet (eq 29 or 30) to a record's acceleration.

    Minimises ``sum_i (a_i - c * shape(t_i - t0; Tp))^2`` over the record's samples ``a_i`` at
    ``t_i = i dt`` inside `window`, where ``shape`` is the unit-amplitude wavelet of `kind` and
    ``c`` a signed amplitude (``ap = |c|``, ``polarity = sign(c)``). Start: grid over Tp
    (90 log-spaced values in `tp_range`) and t0 (every sample time in `window`) with ``c`` in
    closed form; then `scipy.optimize.least_squares` on (c, Tp, t0) with ``Tp`` kept in
    `tp_range` and ``t0`` in `window`.

    Parameters
    ----------
    record : Record
        The recorded acceleration [m/s^2].
    kind : PulseKind or str
        ``PulseKind.RICKER`` (``"ricker"``) or ``PulseKind.RICKER_ANTI`` (``"ricker-anti"``).
    window : (float, float), optional
        (start, end) [s] of the part of the record fitted, ``0 <= start < end <= end_time``;
        default the whole record. The residual is measured over this window too.
    tp_range : (float, float), default (0.1, 10.0)
        Range of the pulse period [s] searched, ``0 < min < max``; narrowed to at least 4 time
        steps and at most the window length.
    progress : bool, default False
        A progress bar on stderr (when it is a terminal) for a search longer than 2 s,
        as on a record of a million samples.

    Returns
    -------
    PulseFit
        ``ap`` [m/s^2], ``Tp`` [s], ``t0`` [s], ``polarity``, relative ``residual`` [-].

    Raises
    ------
    InputError
        `record` not a `Record`, unknown `kind`, a `window` outside the record or empty, a bad
        `tp_range`, or a window with fewer than 8 samples or with all samples zero.
    """
    if not isinstance(record, Record):
        raise InputError(f"record = {type(record).__name__}: expected an inerter.motions.records.Record")
    kind = _kind(kind)
    lo, hi = _check_window(record, window)
    dt = record.time_step
    times = record.times
    inside = np.flatnonzero((times >= lo - 1e-9 * dt) & (times <= hi + 1e-9 * dt))
    if inside.size < 8:
        raise InputError(
            f"window = ({lo:g}, {hi:g}): holds {inside.size} samples of {record.name}, "
            f"need at least 8 (dt = {dt:g} s)"
        )
    t = times[inside]
    a = np.asarray(record.samples[inside], dtype=float)
    norm_a = float(np.linalg.norm(a))
    if norm_a == 0.0:
        raise InputError(f"record {record.name}: all samples in window ({lo:g}, {hi:g}) are zero")
    tp_lo, tp_hi = _check_tp_range(tp_range, dt, float(t[-1] - t[0]))

    tps = np.geomspace(tp_lo, tp_hi, _TP_GRID_POINTS)
    c0, tp0, j0 = _grid_search(kind, a, dt, tps, progress)
    t00 = float(t[j0])

    scale = max(abs(c0), 1e-300)

    def residuals(x: np.ndarray) -> np.ndarray:
        return (x[0] * scale) * _shape(kind, t - x[2], x[1]) - a

    x0 = np.array([c0 / scale, tp0, t00])
    lower = np.array([-np.inf, tp_lo, float(t[0])])
    upper = np.array([np.inf, tp_hi, float(t[-1])])
    x0 = np.clip(x0, lower, upper)
    sol = least_squares(
        residuals, x0, bounds=(lower, upper), x_scale=np.array([1.0, tp0, tp0]),
        xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000,
    )
    x = sol.x if sol.cost <= 0.5 * float(np.sum(residuals(x0) ** 2)) else x0
    c = float(x[0] * scale)
    if c == 0.0:  # only if the record is orthogonal to every wavelet: nothing to fit
        raise InputError(f"record {record.name}: no {kind.value} pulse found in the window")
    residual = float(np.linalg.norm(residuals(x)) / norm_a)
    return PulseFit(
        kind=kind,
        ap=abs(c),
        Tp=float(x[1]),
        t0=float(x[2]),
        polarity=1 if c > 0.0 else -1,
        residual=residual,
        record=record.name,
        window=(lo, hi),
    )


# --------------------------------------------------------------------------------------------
# Rotation of two horizontal components
# --------------------------------------------------------------------------------------------


def _azimuth(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise InputError(f"{name} = {value!r}: expected an azimuth in degrees (a number)")
    value = float(value)
    if not math.isfinite(value):
        raise InputError(f"{name} = {value!r}: expected a finite azimuth in degrees")
    return value


def rotate(
    record1: Record,
    azimuth1_deg: float,
    record2: Record,
    azimuth2_deg: float,
    azimuth_deg: float,
) -> Record:
    """Projects two orthogonal horizontal components onto the direction `azimuth_deg`.

    ``a(theta) = a1 cos(theta - theta1) + a2 cos(theta - theta2)``, azimuths in degrees
    clockwise from north, each component positive towards its azimuth (the PEER convention:
    ``...-hor1.AT2`` at 164 deg is positive towards 164 deg).

    Parameters
    ----------
    record1, record2 : Record
        The two horizontal components [m/s^2], same time step (relative 1e-9) and length.
    azimuth1_deg, azimuth2_deg : float
        Their azimuths [deg]; they must differ by 90 deg (modulo 180, within 1e-6 deg).
    azimuth_deg : float
        Azimuth [deg] to project onto.

    Returns
    -------
    Record
        The projected motion, named ``<record1>+<record2>@<azimuth>deg``, same time step.

    Raises
    ------
    InputError
        Components not orthogonal, different time steps or lengths, non-finite azimuths.
    """
    for name, rec in (("record1", record1), ("record2", record2)):
        if not isinstance(rec, Record):
            raise InputError(f"{name} = {type(rec).__name__}: expected an inerter.motions.records.Record")
    th1 = _azimuth("azimuth1_deg", azimuth1_deg)
    th2 = _azimuth("azimuth2_deg", azimuth2_deg)
    th = _azimuth("azimuth_deg", azimuth_deg)
    off = abs(((th2 - th1) % 180.0) - 90.0)
    if off > _ORTHOGONALITY_TOL_DEG:
        raise InputError(
            f"azimuth2_deg - azimuth1_deg = {th2:g} - {th1:g} deg: the components must be "
            f"orthogonal (differ by 90 deg modulo 180)"
        )
    if abs(record1.time_step - record2.time_step) > _DT_RTOL * record1.time_step:
        raise InputError(
            f"record2: time step {record2.time_step:g} s differs from record1's "
            f"{record1.time_step:g} s; both components must share one time step"
        )
    if record1.npts != record2.npts:
        raise InputError(
            f"record2: {record2.npts} samples against record1's {record1.npts}; both "
            f"components must have the same length"
        )
    c1 = math.cos(math.radians(th - th1))
    c2 = math.cos(math.radians(th - th2))
    samples = c1 * record1.samples + c2 * record2.samples
    az = th % 360.0
    return Record(
        name=f"{record1.name}+{record2.name}@{az:g}deg",
        time_step=record1.time_step,
        samples=samples,
        source=(
            f"rotated to azimuth {az:g} deg from {record1.name} ({th1:g} deg) and "
            f"{record2.name} ({th2:g} deg); {record1.source} | {record2.source}"
        ),
    )


# --------------------------------------------------------------------------------------------
# Plots and the figure
# --------------------------------------------------------------------------------------------


def draw_fit(ax, fit: PulseFit, record: Record, *, title: str) -> None:  # noqa: ANN001
    """Draws `record` and the wavelet of `fit` on `ax`, in g against time [s]."""
    lo, hi = fit.window
    t = record.times
    ax.plot(t, record.samples / G, color="0.55", lw=0.7, label=record.name)
    # The wavelet on a fine grid so that short pulses are drawn smoothly.
    motion = fit.motion()
    t_fit = np.linspace(max(lo, motion.start_time), min(hi, motion.end_time), 2000)
    ax.plot(t_fit, fit.acceleration(t_fit) / G, color="k", lw=2.2, label=fit.label)
    ax.axhline(0.0, color="0.8", lw=0.5)
    ax.set_xlim(lo, hi)
    ax.set_ylabel("ground acceleration [g]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)



def plot_fit(fit: PulseFit, record: Record, path: str | os.PathLike[str]) -> None:
    """Writes a PNG of the record and the fitted wavelet against time, in g.

    Uses `matplotlib.figure.Figure` directly (no pyplot, so the caller's backend is untouched).
    The legend gives ap [g] (signed with the polarity), Tp [s], t0 [s] and the residual.

    Parameters
    ----------
    fit : PulseFit
        The fit, from `fit_pulse` on `record`.
    record : Record
        The record that was fitted.
    path : str or path-like
        Output PNG, written atomically.
    """
    from matplotlib.figure import Figure

    if not isinstance(fit, PulseFit):
        raise InputError(f"fit = {type(fit).__name__}: expected a PulseFit")
    if not isinstance(record, Record):
        raise InputError(f"record = {type(record).__name__}: expected an inerter.motions.records.Record")
    fig = Figure(figsize=(9, 3.6), layout="constrained")
    ax = fig.add_subplot()
    draw_fit(ax, fit, record, title=f"{record.name}: {fit.kind.value} wavelet fit")
    ax.set_xlabel("time [s]")
    from inerter.analysis.plots import save_png

    save_png(fig, Path(path))

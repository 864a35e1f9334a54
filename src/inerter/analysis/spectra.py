"""Response spectra: of the paper's pulses against T0 / Tp (Figs 6 and 8), and of records.

A spectrum sweeps the storey period T0 with the design held fixed. A `DesignFamily` holds
the paper's nondimensional design (sigma, zeta, lambda/T0, tau_f/T0): each point is that
design's `Hardware` at the period (`inerter.hardware.design.at_period`), and the reduced model reads
its parameters from it. A real hardware file can be swept instead with only its storey
stiffness varied (`HardwareFamily`: sigma, lambda and tau_f fixed).

Every reduced-model spectrum is one call of `inerter.reduced.batch.peak_responses`: all periods
and designs advance together through the motion in compiled loops.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import enum
import functools
import json
import math
import multiprocessing
import multiprocessing.context
import re
import signal
import threading

import numpy as np
from scipy.spatial import ConvexHull, QhullError
from tqdm import tqdm

from inerter.constants import G
from inerter.hardware.design import DEFAULT_BRAKING_RATIO, DEFAULT_MASS, at_period, design
from inerter.errors import InputError, check_finite, check_nonnegative, check_positive
from inerter.hardware.description import MAX_PERIOD, MIN_PERIOD, GeneratorMode, Hardware
from inerter.multibody.mjcf import choose_settings
from inerter.motions.records import Record
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse, SinePulse
from inerter.motions.base import GroundMotion, short_text
from inerter.multibody.engine import quiet_worker, simulate_mujoco
from inerter.reduced.kernels import propagate_linear
from inerter.reduced.maps import first_order_hold_many
from inerter.reduced.batch import BatchCase, peak_responses
from inerter.reduced.equations import OUTPUTS, ReducedModel, default_model, state_space
from inerter.io.tables import read_table, write_table
from inerter.response import Engine

__all__ = ["DEFAULT_ZETA", "DesignFamily", "HardwareFamily", "Peaks", "PulseSpectrum", "RecordSpectrum",
           "parse_design", "parse_periods", "pulse_spectra", "pulse_spectrum", "read_pulse_spectrum", "read_spectrum",
           "response_spectrum",
           "rotd_spectrum"]


@functools.lru_cache(maxsize=64)
def _reference(sigma, zeta, lambda_ratio, tau_ratio, pair, generator, braking_ratio, mass) -> Hardware:
    """The family's hardware at T0 = 1 s (the gears do not depend on T0)."""
    return design(1.0, sigma, mass=mass, zeta=zeta, lambda_ratio=lambda_ratio, tau_ratio=tau_ratio, pair=pair,
                  generator=generator, braking_ratio=braking_ratio)


@dataclasses.dataclass(frozen=True)
class DesignFamily:
    """The nondimensional design of the paper, realised for any storey period.

    Attributes:
        sigma: sigma of the chain [-] (0: the bare storey).
        zeta: storey damping ratio [-].
        lambda_ratio: lambda / T0 [-], None for a rigid frame.
        tau_ratio: tau_f / T0 [-].
        pair: a ratcheted pair instead of one chain.
        model: the reduced model; None for the one that describes the hardware.
        zeta_d: added damping of the comparison damper models [-].
        frame_sigma: sigma of the inerter whose frame a Maxwell damper shares (eq 46).
        generator: generator mode of the chains (`inerter.hardware.design`, rule 7).
        braking_ratio: braking time of a free chain per T0 [-].
        engine: the paper's reduced model, or the multibody model with real masses.
        label: legend text.
    """

    sigma: float = 0.0
    zeta: float = 0.0
    lambda_ratio: float | None = None
    tau_ratio: float | None = None
    pair: bool = False
    model: ReducedModel | None = None
    zeta_d: float | None = None
    frame_sigma: float | None = None
    generator: GeneratorMode = GeneratorMode.NONE
    braking_ratio: float = DEFAULT_BRAKING_RATIO
    engine: Engine = Engine.REDUCED
    label: str = ""

    def hardware(self, period: float, *, mass: float = DEFAULT_MASS) -> Hardware:
        """The hardware of this family for storey period T0 = `period` [s] (`design` at
        that period, its gears sized once)."""
        sigma = self.frame_sigma if self.model is ReducedModel.MAXWELL else self.sigma
        reference = _reference(sigma, self.zeta, self.lambda_ratio, self.tau_ratio, self.pair,
                               GeneratorMode(self.generator), self.braking_ratio, mass)
        return at_period(reference, period)


@dataclasses.dataclass(frozen=True, eq=False)
class HardwareFamily:
    """A real hardware file on storeys of other periods: only the storey stiffness varies,
    so sigma, lambda and tau_f stay those of the file.

    Attributes:
        base: the hardware.
        model: the reduced model; None for the one that describes the hardware.
        engine: the paper's reduced model, or the multibody model.
        label: legend text.
    """

    base: Hardware
    model: ReducedModel | None = None
    engine: Engine = Engine.REDUCED
    label: str = ""
    zeta_d: float | None = None

    @property
    def zeta(self) -> float:
        """The storey's damping ratio [-]."""
        return self.base.storey.damping_ratio

    def hardware(self, period: float, *, mass: float | None = None) -> Hardware:
        """The hardware with its storey retuned to T0 = `period` [s]."""
        return at_period(self.base, period, keep_ratios=False)


# ----------------------------------------------------------------- pulse spectra

def _pulse(kind: str, ap: float, Tp: float) -> GroundMotion:
    if kind == "ricker":
        return RickerPulse(ap, Tp, 2.0 * Tp)
    if kind == "ricker-anti":
        return AntisymmetricRickerPulse(ap, Tp, 2.5 * Tp)
    if kind == "sine":
        return SinePulse(ap, Tp, 0.0)
    raise InputError(f"pulse = {kind!r}: allowed 'ricker', 'ricker-anti', 'sine'")


@dataclasses.dataclass(frozen=True, eq=False)
class PulseSpectrum:
    """Peaks of one design family under one pulse shape, against T0 / Tp.

    Attributes:
        family: the design family.
        pulse: the pulse shape ('ricker', 'ricker-anti', 'sine').
        ap: pulse acceleration amplitude [m/s^2].
        Tp: pulse period [s].
        mass: storey mass m [kg].
        period_ratio: T0 / Tp, (n,) [-].
        peak_u: peak relative displacement, (n,) [m].
        peak_total_acc: peak absolute acceleration, (n,) [m/s^2].
        peak_frame_force: peak force to the frame (F1 or Fd), (n,) [N].
    """

    family: DesignFamily
    pulse: str
    ap: float
    Tp: float
    mass: float
    period_ratio: np.ndarray
    peak_u: np.ndarray
    peak_total_acc: np.ndarray
    peak_frame_force: np.ndarray

    @property
    def u_scale(self) -> float:
        """ap (Tp / 2 pi)^2 [m], the displacement unit of the figures."""
        return self.ap * (self.Tp / (2.0 * math.pi)) ** 2

    def normalized(self) -> dict[str, np.ndarray]:
        """The figure axes: T0/Tp, Sa/ap, Sd/(ap (Tp/2pi)^2), F1/(m ap); each (n,) [-]."""
        return {
            "T0/Tp": self.period_ratio,
            "peak_total_acc/ap": self.peak_total_acc / self.ap,
            "peak_u/(ap(Tp/2pi)^2)": self.peak_u / self.u_scale,
            "peak_frame_force/(m ap)": self.peak_frame_force / (self.mass * self.ap),
        }

    def at(self, ratio: float) -> dict[str, float]:
        """The normalised peaks at the sample nearest T0/Tp = `ratio` [-]."""
        i = int(np.argmin(np.abs(self.period_ratio - ratio)))
        return {k: float(v[i]) for k, v in self.normalized().items()}

    def to_csv(self, path) -> None:
        """Writes the peaks against T0/Tp (`inerter.io.tables`: units in the line above the column
        names), with the family and the pulse on a comment line; `read_pulse_spectrum`
        reads it back to the bit."""
        family = {f.name: (v.value if isinstance(v, enum.Enum) else v)
                  for f in dataclasses.fields(self.family) for v in [getattr(self.family, f.name)]}
        meta = dict(family=family, pulse=self.pulse, ap=self.ap, Tp=self.Tp, mass=self.mass)
        write_table(path, {"period_ratio": self.period_ratio, "peak_u": self.peak_u,
                           "peak_total_acc": self.peak_total_acc, "peak_frame_force": self.peak_frame_force},
                    {"period_ratio": "-", "peak_u": "m", "peak_total_acc": "m/s^2", "peak_frame_force": "N"},
                    comments=[f"inerter pulse spectrum: {self.family.label or 'design'}, {self.pulse} pulse, "
                              f"ap = {self.ap:.6g} m/s^2, Tp = {self.Tp:g} s, m = {self.mass:g} kg",
                              _PULSE_META + json.dumps(meta)])


_PULSE_META = "pulse spectrum: "


def read_pulse_spectrum(path) -> PulseSpectrum:
    """The PulseSpectrum that `PulseSpectrum.to_csv` wrote to `path`, equal to it to the bit."""
    table = read_table(path)
    meta = next((c[len(_PULSE_META):] for c in table.comments if c.startswith(_PULSE_META)), None)
    if meta is None:
        raise InputError(f"{path}: not a pulse spectrum written by inerter (no '# {_PULSE_META.strip()}' line)")
    meta = json.loads(meta)
    kinds = {"model": ReducedModel, "generator": GeneratorMode, "engine": Engine}
    family = DesignFamily(**{k: (kinds[k](v) if k in kinds and v is not None else v) for k, v in meta["family"].items()})
    cols = table.columns
    return PulseSpectrum(family, meta["pulse"], meta["ap"], meta["Tp"], meta["mass"],
                         *(np.asarray(cols[k]) for k in ("period_ratio", "peak_u", "peak_total_acc", "peak_frame_force")))


def _pulse_step(period: float, Tp: float) -> float:
    """The output step of a pulse spectrum point, min(T0, Tp)/400 [s]: peaks are taken on it."""
    return min(period, Tp) / 400.0


def _mujoco_peaks(family: DesignFamily, pulse: str, ap: float, Tp: float, mass: float,
                  ratio: float) -> tuple[float, float, float]:
    period = ratio * Tp
    hardware = family.hardware(period, mass=mass)
    motion = _pulse(pulse, ap, Tp)
    settings = choose_settings(hardware, max_step=motion.max_step)
    dt = settings.timestep * max(1, round(_pulse_step(period, Tp) / settings.timestep))
    peaks = simulate_mujoco(hardware, motion, dt=dt, settings=settings).peaks()
    return peaks["peak_u"], peaks["peak_total_acc"], peaks["peak_frame_force"]


class _WorkerIgnoringCtrlC(multiprocessing.context.SpawnProcess):
    """A spawned worker that starts with Ctrl-C (SIGINT) ignored, as a background job does.

    Ctrl-C in a terminal reaches every process of the group: each worker would print its own
    KeyboardInterrupt traceback (a wall of them, from wherever its imports or run were) under
    the command's one line. The parent alone handles it, and `_pool` ends the workers.
    """

    def start(self) -> None:
        if threading.current_thread() is not threading.main_thread():  # signal.signal is the main thread's
            return super().start()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited through the exec of spawn
        try:
            super().start()
        finally:
            signal.signal(signal.SIGINT, previous)


class _SpawnIgnoringCtrlC(type(multiprocessing.get_context("spawn"))):
    Process = _WorkerIgnoringCtrlC


def _start_worker() -> None:
    """The initializer of `_pool`'s workers: `quiet_worker`, and a thread lock for the tqdm
    bars of the runs (tqdm's default, a multiprocessing lock, is a named semaphore that a
    worker ended by `_pool` leaves to the resource tracker's "leaked semaphore" warning)."""
    quiet_worker()
    tqdm.set_lock(threading.RLock())


@contextlib.contextmanager
def _pool(jobs: int):
    """A process pool for the multibody runs; on any way out but the normal one (Ctrl-C, an
    error) its workers are ended at once, not waited for."""
    # spawn, not fork: the compiled kernels' OpenMP threads do not survive a fork
    pool = concurrent.futures.ProcessPoolExecutor(jobs, mp_context=_SpawnIgnoringCtrlC(), initializer=_start_worker)
    try:
        yield pool
    except BaseException:
        for worker in list((getattr(pool, "_processes", None) or {}).values()):
            worker.terminate()
        pool.shutdown(wait=True, cancel_futures=True)  # quick with no worker left; frees the queues
        raise
    pool.shutdown(wait=True)


def pulse_spectra(
    families: dict[str, DesignFamily],
    period_ratios: np.ndarray,
    *,
    pulse: str = "ricker",
    ap: float = 0.5 * G,
    Tp: float = 1.0,
    mass: float = DEFAULT_MASS,
    jobs: int = 1,
    progress: bool = False,
) -> dict[str, PulseSpectrum]:
    """Peak responses of each family to a pulse for each T0/Tp of `period_ratios` ((n,) [-]).

    The reduced-model families are computed together, in one call of the batched exact
    engine; multibody families point by point, over `jobs` processes.
    """
    ratios = np.asarray(period_ratios, dtype=float)
    motion = _pulse(pulse, ap, Tp)
    out = {}
    reduced = {k: f for k, f in families.items() if f.engine is Engine.REDUCED}
    if reduced:
        cases = [BatchCase(f.hardware(r * Tp, mass=mass), f.model, f.zeta_d, dt=_pulse_step(r * Tp, Tp))
                 for f in reduced.values() for r in ratios]
        peaks = peak_responses(cases, motion).reshape(len(reduced), len(ratios), 3)
        for (key, family), p in zip(reduced.items(), peaks):
            out[key] = PulseSpectrum(family, pulse, ap, Tp, mass, ratios, p[:, 0].copy(), p[:, 1].copy(),
                                     p[:, 2].copy())
    for key, family in families.items():
        if family.engine is Engine.REDUCED:
            continue
        work = functools.partial(_mujoco_peaks, family, pulse, ap, Tp, mass)
        label = family.label or key
        bar = dict(total=len(ratios), desc=label, disable=None if progress else True, leave=False)
        if jobs > 1:
            with _pool(jobs) as pool:
                results = list(tqdm(pool.map(work, ratios, chunksize=2), **bar))
        else:
            results = [work(r) for r in tqdm(ratios, **bar)]
        p = np.array(results).reshape(len(ratios), 3)
        out[key] = PulseSpectrum(family, pulse, ap, Tp, mass, ratios, p[:, 0], p[:, 1], p[:, 2])
    return {k: out[k] for k in families}


def pulse_spectrum(family: DesignFamily, period_ratios: np.ndarray, **options) -> PulseSpectrum:
    """`pulse_spectra` of one family."""
    return pulse_spectra({"family": family}, period_ratios, **options)["family"]


# ---------------------------------------------------------------- record spectra

_DESIGN_KEYS = {
    "bare": (),
    "inerter": ("sigma",),
    "pair": ("sigma",),
    "damper": ("zeta_d",),
    "flexible": ("sigma", "lambda", "tau"),
    "flexible-pair": ("sigma", "lambda", "tau"),
    "maxwell": ("zeta_d", "sigma", "lambda", "tau"),
}


# The storey damping ratio of a record spectrum's designs [-] (`parse_design`, `inerter
# spectrum --zeta`): the 5 % of published response spectra.
DEFAULT_ZETA = 0.05


def parse_design(spec: str, *, zeta: float = DEFAULT_ZETA) -> DesignFamily:
    """A design family from its command-line spec, e.g. 'inerter:sigma=1' or
    'flexible:sigma=1,lambda=0.02,tau=0.01' (lambda and tau per T0); `zeta` [-] is the
    storey's damping ratio.

    Kinds and keys: bare; inerter, pair: sigma [-]; damper: zeta_d [-]; flexible,
    flexible-pair: sigma [-], lambda [-], tau [-] (lambda/T0 and tau_f/T0); maxwell: zeta_d
    [-] and the frame's sigma, lambda, tau [-] (eq 46).
    """
    kind, _, rest = spec.strip().partition(":")
    if kind not in _DESIGN_KEYS:
        raise InputError(f"design {spec!r}: unknown kind {kind!r}; allowed: {', '.join(_DESIGN_KEYS)}",
                         option="design")
    values: dict[str, float] = {}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, text = item.partition("=")
        key = key.strip()
        if key not in _DESIGN_KEYS[kind]:
            allowed = ", ".join(_DESIGN_KEYS[kind]) or "none"
            raise InputError(f"design {spec!r}: unknown key {key!r} for '{kind}'; allowed: {allowed}",
                             option="design")
        try:
            values[key] = float(text) if eq else float("nan")
        except ValueError:
            raise InputError(f"design {spec!r}: {key} = {text!r}: expected a number", option="design") from None
        check_positive(f"design {spec!r}: {key}", values[key], option="design")
    missing = [k for k in _DESIGN_KEYS[kind] if k not in values and not (k == "tau")]
    if missing:
        raise InputError(f"design {spec!r}: missing {', '.join(missing)} (e.g. {kind}:"
                         + ",".join(f"{k}=1" for k in _DESIGN_KEYS[kind]) + ")", option="design")
    zeta = check_nonnegative("zeta", zeta, option="zeta")
    label = spec.strip()
    if kind == "bare":
        return DesignFamily(0.0, zeta, label=label)
    if kind in ("inerter", "pair"):
        return DesignFamily(values["sigma"], zeta, pair=kind == "pair", label=label)
    if kind == "damper":
        return DesignFamily(0.0, zeta, model=ReducedModel.DAMPER, zeta_d=values["zeta_d"], label=label)
    if kind in ("flexible", "flexible-pair"):
        return DesignFamily(values["sigma"], zeta, values["lambda"], values.get("tau", 0.0),
                            pair=kind == "flexible-pair", label=label)
    return DesignFamily(0.0, zeta, values["lambda"], values.get("tau", 0.0), model=ReducedModel.MAXWELL,
                        zeta_d=values["zeta_d"], frame_sigma=values["sigma"], label=label)


# The most periods of a spectrum: PEER's spectra have about a hundred, and each period is
# a run of every record and design (a multibody run each with engine='mujoco').
MAX_PERIODS = 10_000


def parse_periods(text: str) -> np.ndarray:
    """'a:b:n' gives n log-spaced periods from a to b; 'T1,T2,...' gives them as listed [s]."""
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), parts[2]
            if not re.fullmatch(r"\d+", n.strip()) or int(n) < 1:
                raise InputError(f"periods {text!r}: n = {n!r}: expected a whole number >= 1", option="periods")
            if int(n) > MAX_PERIODS:
                raise InputError(f"periods {text!r}: n = {n.strip()}: allowed 1 to {MAX_PERIODS} periods",
                                 option="periods")
            if not (a > 0 and b >= a and math.isfinite(b)):
                raise InputError(f"periods {text!r}: expected 0 < a <= b", option="periods")
            periods = np.geomspace(a, b, int(n))
        else:
            periods = np.array([float(x) for x in text.split(",")])
    except InputError:
        raise
    except ValueError:
        raise InputError(f"periods {text!r}: expected 'a:b:n' (n log-spaced periods) or 'T1,T2,...' in s",
                         option="periods") from None
    bad = periods[~(np.isfinite(periods) & (periods > 0))]
    if bad.size:
        raise InputError(f"periods {text!r}: period {bad[0]:g} s: periods must be > 0", option="periods")
    if periods.size > MAX_PERIODS:
        raise InputError(f"periods: {periods.size} periods given: allowed 1 to {MAX_PERIODS}", option="periods")
    bad = periods[(periods < MIN_PERIOD) | (periods > MAX_PERIOD)]
    if bad.size:
        raise InputError(f"periods {short_text(text)!r}: period {bad[0]:g} s: allowed {MIN_PERIOD:g} to "
                         f"{MAX_PERIOD:g} s (the storey periods a hardware file may have)", option="periods")
    return periods


class Peaks(enum.Enum):
    """Where a record spectrum's peaks are taken (`response_spectrum`'s `peaks`).

    SAMPLES: at the record's samples (PEER's convention, the default).
    CONTINUOUS: between the samples too, to 1e-6 of the peak.
    """

    SAMPLES = "samples"
    CONTINUOUS = "continuous"


@dataclasses.dataclass(frozen=True, eq=False)
class RecordSpectrum:
    """Peak responses of designs against storey period, for one or more records.

    Attributes:
        records: record names, (R,).
        designs: design labels, (D,).
        periods: storey periods T0, (P,) [s].
        sd: peak |u| relative to the ground, (R, D, P) [m].
        sa_total: peak |u'' + ag|, (R, D, P) [m/s^2].
        frame_force: peak force to the frame (F1, or Fd of a damper), (R, D, P) [N].
        zeta: storey damping ratio [-].
        peaks: where peaks are taken: 'samples' (the record's, PEER's convention).
        mass: storey mass [kg].
        component: 'as recorded', or 'RotD50' etc.
    """

    records: tuple[str, ...]
    designs: tuple[str, ...]
    periods: np.ndarray
    sd: np.ndarray
    sa_total: np.ndarray
    frame_force: np.ndarray
    zeta: float
    peaks: str = Peaks.SAMPLES.value
    mass: float = DEFAULT_MASS
    component: str = "as recorded"

    @property
    def psa(self) -> np.ndarray:
        """Pseudo-spectral acceleration w0^2 Sd, (R, D, P) [m/s^2]."""
        return (2.0 * math.pi / self.periods) ** 2 * self.sd

    def quantities(self) -> dict[str, np.ndarray]:
        """{name: (R, D, P) array} in the CSV's order."""
        return {"sd": self.sd, "psa": self.psa, "sa_total": self.sa_total, "frame_force": self.frame_force}

    def statistics(self) -> dict[str, dict[str, np.ndarray]]:
        """Across the records: geometric mean, and the 16th and 84th percentiles of a
        lognormal fitted to them (geomean x exp(-/+ the standard deviation of ln)); each
        {name: (D, P)}. Zero values (a design without frame force) stay zero."""
        out = {"geomean": {}, "p16": {}, "p84": {}}
        for name, value in self.quantities().items():
            with np.errstate(divide="ignore", invalid="ignore"):
                logs = np.log(value)
                mean = np.exp(np.mean(logs, axis=0))
                spread = np.std(logs, axis=0, ddof=1) if len(self.records) > 1 else np.zeros_like(mean)
            zero = np.all(value == 0.0, axis=0)
            out["geomean"][name] = np.where(zero, 0.0, mean)
            out["p16"][name] = np.where(zero, 0.0, mean * np.exp(-spread))
            out["p84"][name] = np.where(zero, 0.0, mean * np.exp(spread))
        return out

    def rows(self) -> list[tuple]:
        """The tidy table: (record, design, period, sd, psa, sa_total, frame_force), with
        rows 'geomean', 'p16', 'p84' after the records when there are several."""
        q = self.quantities()
        rows = [(r, d, float(T), *(float(q[k][i, j, p]) for k in q))
                for i, r in enumerate(self.records) for j, d in enumerate(self.designs)
                for p, T in enumerate(self.periods)]
        if len(self.records) > 1:
            for stat, values in self.statistics().items():
                rows += [(stat, d, float(T), *(float(values[k][j, p]) for k in q))
                         for j, d in enumerate(self.designs) for p, T in enumerate(self.periods)]
        return rows

    def to_csv(self, path) -> None:
        """Writes the tidy table (`inerter.io.tables`: units in the line above the column names)."""
        names = ("record", "design", "period", "sd", "psa", "sa_total", "frame_force")
        units = ("-", "-", "s", "m", "m/s^2", "m/s^2", "N")
        rows = self.rows()
        meta = dict(records=list(self.records), designs=list(self.designs), zeta=self.zeta, peaks=self.peaks,
                    mass=self.mass, component=self.component)
        write_table(path, {name: [row[k] for row in rows] for k, name in enumerate(names)}, dict(zip(names, units)),
                    comments=[f"inerter response spectrum, {self.component}; storey zeta = {self.zeta:g}, "
                              f"m = {self.mass:g} kg; peaks at the record's {self.peaks}",
                              _META + json.dumps(meta)])


_META = "spectrum: "


def read_spectrum(path) -> RecordSpectrum:
    """The RecordSpectrum that `RecordSpectrum.to_csv` wrote to `path`, equal to it to the
    bit (the statistics rows are recomputed from the records, not read)."""
    table = read_table(path)
    meta = next((c[len(_META):] for c in table.comments if c.startswith(_META)), None)
    if meta is None:
        raise InputError(f"{path}: not a response spectrum written by inerter (no '# {_META.strip()}' line)")
    meta = json.loads(meta)
    cols = table.columns
    R, D = len(meta["records"]), len(meta["designs"])
    P = len(cols["period"]) // ((R + 3 if R > 1 else R) * D)  # the records' rows, then geomean, p16, p84
    n, shape = R * D * P, (R, D, P)
    values = {k: np.asarray(cols[k][:n]).reshape(shape) for k in ("sd", "sa_total", "frame_force")}
    periods = np.asarray(cols["period"][:P])
    return RecordSpectrum(tuple(meta["records"]), tuple(meta["designs"]), periods, values["sd"], values["sa_total"],
                          values["frame_force"], meta["zeta"], peaks=meta["peaks"], mass=meta["mass"],
                          component=meta["component"])


def _check_periods(periods) -> np.ndarray:
    """The periods as a (P,) array [s], refused unless 1-D, non-empty, finite and > 0."""
    periods = np.asarray(periods, dtype=float)
    if periods.ndim != 1 or not periods.size or not np.all(np.isfinite(periods) & (periods > 0)):
        raise InputError("periods: expected a 1-D array of periods > 0 s", option="periods")
    return periods


def _families(designs, hardware) -> list:
    families = list(designs)
    if hardware is not None:
        families.append(HardwareFamily(hardware, label=f"hardware {hardware.name}"))
    if not families:
        raise InputError("designs: none given; give at least one design family (e.g. parse_design('bare')) "
                         "or `hardware`", option="designs")
    return families


def _family_option(family) -> str:
    """The keyword argument a family came from: `hardware` or `designs`."""
    return "hardware" if isinstance(family, HardwareFamily) else "designs"


def response_spectrum(
    records: list[Record] | Record,
    periods: np.ndarray,
    *,
    designs: list[DesignFamily] | DesignFamily = (),
    hardware: Hardware | None = None,
    mass: float = DEFAULT_MASS,
    duration: float | None = None,
    peaks: Peaks | str = Peaks.SAMPLES,
    engine: Engine = Engine.REDUCED,
    jobs: int = 1,
    progress: bool = False,
) -> RecordSpectrum:
    """Response spectra of records for each design, by the exact reduced engine.

    Args:
        records: one or more ground-motion records (or any motions).
        periods: storey periods T0, (P,) [s].
        designs: design families (the paper's nondimensional designs, e.g. from
            `parse_design`); each keeps its zeta, sigma, lambda/T0, tau_f/T0 at every T0.
        hardware: also a real hardware file with its storey retuned to each period.
        mass: storey mass of the design families [kg].
        duration: simulated time [s]; by default each record's own length (the convention
            of PEER, eqsig and pyrotd): the free vibration after a record is left out.
        peaks: `Peaks.SAMPLES` (at the record's samples, as PEER publishes them) or
            `Peaks.CONTINUOUS` (between them too, to 1e-6: up to 0.8 % higher at T = 10 dt),
            or its value ('samples', 'continuous').
        engine: the paper's reduced models (all periods together), or the multibody model
            with real masses (one MuJoCo run per design and period, over `jobs` processes,
            each with its own model: the result does not depend on `jobs`).

    Returns:
        A RecordSpectrum, peaks taken at the record's samples.
    """
    try:
        peaks = Peaks(peaks)
    except (ValueError, TypeError):
        raise InputError(f"peaks {peaks!r}: allowed 'samples' (PEER's convention) or 'continuous'",
                         option="peaks") from None
    records = [records] if isinstance(records, GroundMotion) else list(records)
    if not records:
        raise InputError("records: none given")
    periods = _check_periods(periods)
    designs = [designs] if isinstance(designs, (DesignFamily, HardwareFamily)) else list(designs)
    families = _families(designs, hardware)
    shape = (len(records), len(families), len(periods))
    sd, sa, force = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    engine = Engine(engine)
    if engine is Engine.MUJOCO:
        for f in families:
            if f.model in (ReducedModel.DAMPER, ReducedModel.MAXWELL):
                raise InputError(f"{_family_option(f)} {f.label!r}: the multibody model has no viscous damper; "
                                 "use `engine='reduced'` for the comparison dampers", option=_family_option(f))
        if peaks is not Peaks.SAMPLES:
            raise InputError(f"peaks {peaks.value!r}: the multibody engine gives peaks at the record's samples",
                             option="peaks")
        values = _mujoco_spectrum(families, records, periods, mass, duration, jobs, progress)
        return RecordSpectrum(tuple(r.name if isinstance(r, Record) else r.label for r in records),
                              tuple(f.label for f in families), periods, values[..., 0], values[..., 1],
                              values[..., 2], families[0].zeta, mass=mass, component="as recorded, multibody")
    machines = [(f, f.hardware(T, mass=mass)) for f in families for T in periods]  # once for all records
    for i, record in enumerate(records):
        step = record.time_step if isinstance(record, Record) else None
        length = duration if duration is not None else record.end_time
        cases = [BatchCase(hw, f.model, f.zeta_d, dt=step, duration=length) for f, hw in machines]
        values = peak_responses(cases, record, continuous=peaks is Peaks.CONTINUOUS)
        values = values.reshape(len(families), len(periods), 3)
        sd[i], sa[i], force[i] = values[..., 0], values[..., 1], values[..., 2]
    return RecordSpectrum(tuple(r.name if isinstance(r, Record) else r.label for r in records),
                          tuple(f.label for f in families), periods, sd, sa, force, families[0].zeta,
                          peaks=peaks.value, mass=mass)


def _mujoco_record_peaks(family, record: GroundMotion, period: float, mass: float, duration: float | None,
                         ) -> tuple[float, float, float]:
    """Peaks of the multibody model of `family` at T0 = `period` under `record`, at the
    record's samples (the MuJoCo step divides the record's step)."""
    hardware = family.hardware(period, mass=mass)
    settings = choose_settings(hardware, max_step=record.max_step)
    if isinstance(record, Record):
        per_sample = max(1, math.ceil(record.time_step / settings.timestep - 1e-9))
        settings = dataclasses.replace(settings, timestep=record.time_step / per_sample)
        dt = record.time_step
    else:
        dt = settings.timestep * max(1, round(record.max_step / settings.timestep))
    length = duration if duration is not None else record.end_time
    peaks = simulate_mujoco(hardware, record, duration=length, dt=dt, settings=settings).peaks()
    return peaks["peak_u"], peaks["peak_total_acc"], peaks["peak_frame_force"]


def _mujoco_spectrum(families, records, periods, mass, duration, jobs, progress) -> np.ndarray:
    """(R, D, P, 3) peaks from the multibody model; each run in its own process (spawned,
    with its own compiled model), so the runs cannot share state."""
    work = [(i, j, p) for i in range(len(records)) for j in range(len(families)) for p in range(len(periods))]
    out = np.zeros((len(records), len(families), len(periods), 3))
    bar = dict(total=len(work), desc="multibody spectrum", disable=None if progress else True, leave=False)
    calls = [functools.partial(_mujoco_record_peaks, families[j], records[i], float(periods[p]), mass, duration)
             for i, j, p in work]
    if jobs > 1:
        with _pool(jobs) as pool:
            futures = [pool.submit(call) for call in calls]
            for (i, j, p), future in tqdm(zip(work, futures), **bar):
                out[i, j, p] = future.result()
    else:
        for (i, j, p), call in tqdm(zip(work, calls), **bar):
            out[i, j, p] = call()
    return out


# ------------------------------------------------------------------------- RotD


def rotd_spectrum(
    h1: Record,
    h2: Record,
    periods: np.ndarray,
    *,
    designs: list[DesignFamily] | DesignFamily = (),
    percentile: float = 50.0,
    hardware: Hardware | None = None,
    mass: float = DEFAULT_MASS,
    angles: int = 180,
) -> RecordSpectrum:
    """RotD spectra (Boore 2010) of two horizontal components, for linear designs.

    For each period the response to the components rotated by theta, cos(theta) h1 +
    sin(theta) h2, is that combination of the responses to each (the models are linear);
    its peak over time is taken at `angles` angles in [0, 180) degrees, and the
    `percentile` over the angles is reported (50: RotD50, 100: RotD100). Each quantity
    (Sd, Sa, frame force) is rotated on its own, as PEER does for PSA.
    """
    percentile = check_finite("percentile", percentile, option="percentile")
    if not (0.0 <= percentile <= 100.0):
        raise InputError(f"percentile {percentile:g}: allowed 0 to 100 (50: RotD50, 100: RotD100)",
                         option="percentile")
    if h1.time_step != h2.time_step or h1.npts != h2.npts:
        raise InputError(f"h2 {h2.name!r}: needs the step and length of `h1` {h1.name!r} "
                         f"({h1.time_step:g} s, {h1.npts} samples), has {h2.time_step:g} s, {h2.npts}", option="h2")
    periods = _check_periods(periods)
    designs = [designs] if isinstance(designs, (DesignFamily, HardwareFamily)) else list(designs)
    families = _families(designs, hardware)
    models = [default_model(f.hardware(periods[0], mass=mass)) if f.model is None else f.model for f in families]
    for f, model in zip(families, models):
        if model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR):
            raise InputError(f"{_family_option(f)} {f.label!r}: switches (a ratcheted pair), so its response to a "
                             "rotated motion is not the rotation of its responses; RotD is for linear designs",
                             option=_family_option(f))
    theta = np.radians(np.arange(angles) * 180.0 / angles)
    rows = [OUTPUTS.index(k) for k in ("u", "total_acc", "frame_force")]
    out = np.zeros((len(families), len(periods), 3))
    for j, (family, model) in enumerate(zip(families, models)):
        for p, T in enumerate(periods):
            hw = family.hardware(T, mass=mass)
            full = state_space(hw, model, zeta_d=family.zeta_d)
            system = dataclasses.replace(full, C=full.C[rows], d=full.d[rows])
            maps = first_order_hold_many([system], h1.time_step)
            y1, y2 = (propagate_linear(maps, [system], np.zeros((1, system.A.shape[0])), c.samples,
                                       history=True)[1][0] for c in (h1, h2))
            for q in range(3):
                out[j, p, q] = np.percentile(_rotated_peaks(y1[:, q], y2[:, q], theta), percentile)
            out[j, p, 2] *= hw.storey.mass
    return RecordSpectrum((f"{h1.name}+{h2.name}",), tuple(f.label for f in families), periods,
                          out[None, ..., 0], out[None, ..., 1], out[None, ..., 2], families[0].zeta, mass=mass,
                          component=f"RotD{percentile:g}")


def _rotated_peaks(y1: np.ndarray, y2: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """max_t |cos(theta) y1 + sin(theta) y2| for each theta, (A,): the support function of
    the trajectory's convex hull (exact; the hull has few vertices)."""
    points = np.column_stack([y1, y2])
    try:
        points = points[ConvexHull(points).vertices]
    except QhullError:  # degenerate (collinear, all zero): every point counts
        pass
    return np.max(np.abs(points @ np.vstack([np.cos(theta), np.sin(theta)])), axis=0)


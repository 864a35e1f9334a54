"""`identify`: a device's inertance, mesh stiffness and damping, backlash and friction,
fitted to what a test rig records (the stroke x(t) and the force F(t) of one run or
several), with the uncertainty of each.

The model fitted (`RigModel`) is the lumped imperfect inerter of
`inerter.reduced.imperfect` on the rig (`inerter.rig`), in the rack's coordinates: the rack
follows the measured stroke x; the chain (its rotational mass at the rack, the inertance
b, with travel y) is driven across the play g through the contact

    F = k (delta - g/2) + c delta'  for delta > g/2,  k (delta + g/2) + c delta'  for delta < -g/2,
    F = 0 in between,  delta = x - y,

and drags a Coulomb force F_c (the bearings' drag reflected to the rack), sticking where
it stops and F is within F_c. Between samples the stroke is the cubic spline through them,
clamped at rest at the start, so that x'' is linear between samples: the event-exact
kernel's own input (`inerter.reduced.imperfect_kernel.run_one`), run with a storey
HEAVY times the inertance that follows the stroke.

The fit is nonlinear least squares (scipy's trust-region reflective method) on the force
residuals of every run together, each run weighted by its own noise (estimated from its
residuals), with a finite-difference Jacobian. The covariance is (J^T W J)^-1 at the
optimum and the 95 % intervals are +-1.96 standard errors: first order, for white
Gaussian noise on the force. A parameter the runs do not excite (no stroke wider than the
play, say) is reported as not identified, not given a number.

    from inerter.identify import identify, RigRun
    result = identify([RigRun.read("rig-10mm.csv"), RigRun.read("rig-30mm.csv")], guess)
    print(result.format())
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import ClutchKind, Frame, FrameKind, Hardware
from inerter.hardware.meshes import mesh_modes
from inerter.reduced.imperfect import ImperfectInerter, fastest_rate, mode_tables
from inerter.reduced.imperfect_kernel import run_one

__all__ = ["HEAVY", "PARAMETERS", "Identified", "RigModel", "RigRun", "identify", "rig_model_force"]

# The storey that carries the rack in the kernel, per the inertance it drives: it follows
# the stroke to 1e-12 of the chain's reaction.
HEAVY = 1e12
# The fitted parameters: (field, symbol, unit, what it is).
PARAMETERS = (
    ("inertance", "b", "kg", "the chain's rotational mass at the rack"),
    ("stiffness", "k", "N/m", "the contact stiffness of the meshes with play, at the rack"),
    ("damping", "c", "N s/m", "the contact damping, at the rack"),
    ("backlash", "g", "m", "the play at the rack"),
    ("friction", "F_c", "N", "the Coulomb drag at the rack"),
)
# Substeps per period of the contact mode where the kernel watches its switching functions.
SUBSTEPS_PER_PERIOD = 16
# The finite-difference steps of the Jacobian, per parameter: the fit's (forward), and the
# covariance's (central). The contact's damper makes the force jump where the teeth meet,
# and a step that moves that instant across a sample makes a difference of jump / step: at
# 1e-7 those swamped the Jacobian of some fits (intervals 1000 times too narrow, measured),
# at 1e-4 they are a few per cent of it; the fit itself steers best at 1e-7 (at 1e-4 it
# lost its way from a guess 20 % off).
DIFF_STEP = 1e-7
COVARIANCE_STEP = 1e-4
# The play and the friction act through the instants the teeth meet and the chain sticks,
# and with them the number of grazing contacts and short stops changes: their differences
# are taken over a step that spans such changes. Over 100 noisy multibody runs
# (tests/test_identify.py) the 95 % intervals held the truth 93-96 times for b, k, c at
# 1e-4 but 84-87 for g and F_c; at 1e-3 95-97 for g and F_c, 76-83 for b, k, c.
COVARIANCE_STEPS = {"backlash": 1e-3, "friction": 1e-3}
# The fit stops where a step changes the parameters or the residuals by less than this
# fraction: a thousandth of the smallest standard error met in the tests (1e-4 of b).
TOLERANCE = 1e-8
# The fractions of the runs a fit from the guess takes in turn, before all of them.
WINDOWS = (0.15, 0.3, 0.6)
# The substeps' grid is that of the guess's fastest mode times this: the fit's models may be stiffer.
GRID_MARGIN = 1.5
# A parameter whose standard error exceeds this fraction of its estimate is not identified.
UNIDENTIFIED = 0.5
# The start of a run must be at rest: the speed of its first step, (x_1 - x_0) / dt, below this
# fraction of the peak speed. A stroke that starts at rest under a ramp reads about
# (dt / T_ramp)^2 of its peak there: 1e-3 at 40 samples per ramp.
REST_TOLERANCE = 1e-2


@dataclasses.dataclass(frozen=True)
class RigModel:
    """The lumped rig model of the module docstring, at the rack.

    Attributes:
        inertance: b [kg].
        stiffness: k [N/m].
        damping: c [N s/m].
        backlash: g [m] (0: the meshes touch throughout, compliant).
        friction: F_c [N].
    """

    inertance: float
    stiffness: float
    damping: float
    backlash: float
    friction: float

    def __post_init__(self) -> None:
        for name, symbol, unit, _ in PARAMETERS:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)) or value < 0.0 or \
                    (value == 0.0 and name in ("inertance", "stiffness")):
                allowed = "> 0" if name in ("inertance", "stiffness") else ">= 0"
                raise InputError(f"{name} ({symbol}) = {value!r} {unit}: allowed a finite number {allowed}")

    @property
    def damping_ratio(self) -> float:
        """c / (2 sqrt(k b)), the contact's damping ratio on the inertance [-]."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.inertance))

    @property
    def series_frequency(self) -> float:
        """sqrt(k / b) / 2 pi, the series resonance of the contact and the inertance [Hz]."""
        return math.sqrt(self.stiffness / self.inertance) / (2.0 * math.pi)

    def vector(self) -> np.ndarray:
        """(5,) the parameters in the order of PARAMETERS."""
        return np.array([getattr(self, name) for name, *_ in PARAMETERS])

    @classmethod
    def from_vector(cls, values) -> "RigModel":
        return cls(*(float(v) for v in values))

    @classmethod
    def from_hardware(cls, hardware: Hardware) -> "RigModel":
        """The model `hardware` describes: one chain without a clutch, its play and the
        contact law of its meshes with play (`inerter.hardware.meshes.mesh_modes`, in
        series, reflected to the rack), else its rack mesh's."""
        if len(hardware.chains) != 1 or hardware.chains[0].clutch is not ClutchKind.NONE:
            raise InputError("chains: identification takes one chain without a one-way clutch "
                             f"(this hardware has {len(hardware.chains)} chains)")
        if hardware.frame.kind is not FrameKind.RIGID:  # on the rig the frame is fixed to the ground
            hardware = dataclasses.replace(hardware, frame=Frame())
        lumped = ImperfectInerter.from_hardware(hardware)
        chain = hardware.chains[0]
        k, c = lumped.k_c, lumped.c_c
        if lumped.gap == 0.0:  # no play: the rack mesh's own contact law
            mode = next(m for m in mesh_modes(hardware) if m.name == f"{chain.name}_mesh1")
            ratio = chain.stages[0].pinion_radius * chain.shaft_speed_ratios[0]
            k, c = mode.stiffness * ratio**2, mode.damping * ratio**2
        return cls(float(lumped.M), float(k), float(c), float(lumped.gap), float(lumped.F_c))


@dataclasses.dataclass(frozen=True, eq=False)
class RigRun:
    """One measured run: arrays of shape (n,) at a uniform step, from rest.

    Attributes:
        t: time [s], uniform.
        x: the rack's stroke [m].
        force: F, the force the rig pushes the rack into the device with [N].
        label: where it came from.
    """

    t: np.ndarray
    x: np.ndarray
    force: np.ndarray
    label: str = "run"

    def __post_init__(self) -> None:
        t, x, f = (np.asarray(a, dtype=float) for a in (self.t, self.x, self.force))
        if t.ndim != 1 or x.shape != t.shape or f.shape != t.shape:
            raise InputError(f"{self.label}: t, x and force must be 1-D of one length (got {t.shape}, {x.shape}, "
                             f"{f.shape})")
        if len(t) < 16:
            raise InputError(f"{self.label}: {len(t)} samples; identification needs at least 16")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(f))):
            raise InputError(f"{self.label}: t, x and force must be finite")
        dt = np.diff(t)
        if not (dt[0] > 0.0 and np.max(np.abs(dt - dt[0])) <= 1e-6 * dt[0]):
            raise InputError(f"{self.label}: t must be uniform and increasing (steps from {dt.min():.6g} to "
                             f"{dt.max():.6g} s)")
        speed = np.diff(x) / dt
        peak = float(np.max(np.abs(speed)))
        if peak == 0.0:
            raise InputError(f"{self.label}: the stroke x never moves")
        if abs(speed[0]) > REST_TOLERANCE * peak:
            raise InputError(f"{self.label}: the run must start at rest (x' = {speed[0]:.3g} m/s at t = {t[0]:g} s; "
                             f"allowed below {REST_TOLERANCE:g} of its peak {peak:.3g} m/s): the device's state at "
                             "the start is otherwise unknown")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "force", f)

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    @classmethod
    def read(cls, path) -> "RigRun":
        """A run from a CSV with columns t [s], x [m] and force [N] (what `inerter rig -o`
        writes; other columns are ignored)."""
        from inerter.io.tables import read_table

        table = read_table(path)
        missing = [name for name in ("t", "x", "force") if name not in table.columns]
        if missing:
            raise InputError(f"{path}: no column {missing[0]!r}; a rig run needs t [s], x [m] and force [N]")
        return cls(table.columns["t"], table.columns["x"], table.columns["force"], label=str(path))

    @classmethod
    def from_test(cls, test, label: str | None = None) -> "RigRun":
        """The run of an `inerter.rig.RigTest`."""
        return cls(test.t, test.x, test.force, label=label or f"{test.engine.value} rig, {test.stroke.label}")


class _Input:
    """A run's input as the kernel takes it: ag = -x'' of the clamped cubic spline through
    the samples, linear between them, each interval in `sub` substeps."""

    def __init__(self, run: RigRun) -> None:
        from scipy.interpolate import CubicSpline

        x = run.x - run.x[0]  # the play is centred where the run starts
        spline = CubicSpline(run.t - run.t[0], x, bc_type=((1, 0.0), (2, 0.0)))
        self.ag = np.ascontiguousarray(-spline(run.t - run.t[0], 2))
        self.n = len(run.t)
        self.dt = run.dt
        self.out_at = np.arange(self.n, dtype=np.int64)

    def grid(self, rate: float) -> tuple[np.ndarray, float]:
        sub = max(1, int(math.ceil(self.dt * rate / (2.0 * math.pi) * SUBSTEPS_PER_PERIOD)))
        counts = np.full(self.n, sub, dtype=np.int64)
        return counts, self.dt / sub


def _lumped(model: RigModel) -> ImperfectInerter:
    return ImperfectInerter(HEAVY * model.inertance, 0.0, 0.0, (model.inertance,), (0.0,), (model.friction,), (1.0,),
                            model.backlash, model.stiffness, model.damping)


def _run(model: RigModel, run_input: _Input, grid: tuple[np.ndarray, float], tables) -> tuple[np.ndarray, np.ndarray]:
    """(F [N], the contact state (-1, 0, +1)) at the samples, each (n,), through `grid`
    (`_Input.grid`: the substeps per sample and the substep [s]) with `model`'s mode tables
    over that substep (`mode_tables`)."""
    counts, hs = grid
    out = np.zeros((run_input.n, 8))
    counters = np.zeros(2, dtype=np.int64)
    run_one(*tables, run_input.ag, counts, run_input.out_at, hs, np.zeros(5), out, counters)
    if counters[1]:
        raise NumericalError("the rig model located more than a million events (stick-slip chatter) for "
                             f"{model}; the friction or the step is out of range")
    return out[:, 4], out[:, 6]


def _smooth_samples(contact: np.ndarray) -> np.ndarray:
    """(n,) bool: the samples away from where the teeth meet or part. The contact's damper
    makes F jump there, so a sample next to it jumps as a parameter moves the instant across
    it: its residual is not a smooth function of the parameters, and is left out of the fit."""
    change = np.flatnonzero(contact[1:] != contact[:-1])  # between samples i and i + 1
    keep = np.ones(len(contact), dtype=bool)
    keep[change] = False
    keep[change + 1] = False
    return keep


def rig_model_force(model: RigModel, run: RigRun) -> np.ndarray:
    """F [N], (n,): the force `model` gives at the samples of `run` driven by its stroke."""
    run_input = _Input(run)
    grid = run_input.grid(fastest_rate(_lumped(model)))
    return _run(model, run_input, grid, mode_tables(_lumped(model), grid[1]))[0]


def _jacobian(residuals, theta: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """d residuals / d theta, (m, len(theta)), by central differences of `steps` (one per
    theta) relative to each theta, keeping only the rows where it is smooth: where the forward and
    the backward difference differ by more than a tenth of their size (a contact made or
    lost by the step, whose damper's jump is no derivative), the row is left out of that
    column (0)."""
    base = residuals(theta)
    J = np.empty((len(base), len(theta)))
    for column in range(len(theta)):
        step = np.zeros(len(theta))
        step[column] = steps[column] * abs(theta[column])
        forward = (residuals(theta + step) - base) / step[column]
        backward = (base - residuals(theta - step)) / step[column]
        central = 0.5 * (forward + backward)
        floor = 1e-6 * float(np.max(np.abs(central)))
        smooth = np.abs(forward - backward) <= 0.1 * (np.abs(forward) + np.abs(backward)) + floor
        J[:, column] = np.where(smooth, central, 0.0)
    return J


@dataclasses.dataclass(frozen=True)
class Identified:
    """What `identify` found.

    Attributes:
        estimate: the fitted model.
        covariance: (5, 5) of the parameters in the order of PARAMETERS [their units squared].
        guess: where the fit started.
        noise: (n_runs,) each run's residual RMS [N].
        rms_force: (n_runs,) each run's RMS force [N].
        samples: samples fitted, all runs (those next to a contact change are left out).
        evaluations: model runs the fit took.
        labels: the runs' labels.
        fixed: parameters held at the guess (not fitted).
    """

    estimate: RigModel
    covariance: np.ndarray
    guess: RigModel
    noise: np.ndarray
    rms_force: np.ndarray
    samples: int
    evaluations: int
    labels: tuple[str, ...]
    fixed: tuple[str, ...] = ()

    @property
    def standard_errors(self) -> np.ndarray:
        """(5,) in the order of PARAMETERS [their units]; 0 for a fixed one."""
        return np.sqrt(np.maximum(np.diag(self.covariance), 0.0))

    def interval(self, name: str, level: float = 0.95) -> tuple[float, float]:
        """The `level` interval of parameter `name` (first order, Gaussian) [its unit]."""
        from scipy.stats import norm

        names = [p[0] for p in PARAMETERS]
        if name not in names:
            raise InputError(f"parameter {name!r}: allowed {', '.join(names)}")
        if not 0.0 < level < 1.0:
            raise InputError(f"level = {level!r}: allowed between 0 and 1")
        i = names.index(name)
        half = float(norm.ppf(0.5 + 0.5 * level)) * self.standard_errors[i]
        value = float(self.estimate.vector()[i])
        return value - half, value + half

    def identified(self, name: str) -> bool:
        """Whether the runs pin parameter `name` down: fitted, and its standard error within
        UNIDENTIFIED of its estimate."""
        names = [p[0] for p in PARAMETERS]
        i = names.index(name)
        value, error = float(self.estimate.vector()[i]), float(self.standard_errors[i])
        return name not in self.fixed and math.isfinite(error) and error <= UNIDENTIFIED * abs(value)

    def format(self) -> str:
        """The table an engineer reads: each parameter's estimate, standard error and 95 %
        interval beside the guess."""
        lines = [f"{'parameter':<34} {'estimate':>13} {'std error':>11} {'95 % interval':>29} {'guess':>13}"]
        errors = self.standard_errors
        for (name, symbol, unit, _), value, error, start in zip(PARAMETERS, self.estimate.vector(), errors,
                                                                 self.guess.vector()):
            label = f"{name} {symbol} [{unit}]"
            if name in self.fixed:
                lines.append(f"{label:<34} {value:>13.6g} {'(fixed)':>11} {'':>29} {start:>13.6g}")
            elif not self.identified(name):
                lines.append(f"{label:<34} {'not identified':>13} {error:>11.3g} {'':>29} {start:>13.6g}")
            else:
                low, high = self.interval(name)
                d = _digits(value, error)
                lines.append(f"{label:<34} {value:>13.{d}g} {error:>11.3g} {f'{low:.{d}g} to {high:.{d}g}':>29} "
                             f"{start:>13.6g}")
        e = self.estimate
        lines.append(f"series resonance sqrt(k/b)/2pi = {e.series_frequency:.4g} Hz, contact damping ratio "
                     f"{e.damping_ratio:.3g}")
        for label, noise, rms in zip(self.labels, self.noise, self.rms_force):
            lines.append(f"{label}: residual RMS {noise:.4g} N ({100.0 * noise / rms:.3g} % of its RMS force)")
        lines.append(f"{self.samples} samples, {self.evaluations} model runs; intervals first order, for white "
                     "Gaussian noise on the force")
        return "\n".join(lines)


def _digits(value: float, error: float) -> int:
    """Significant digits that show `value` to a tenth of its standard error `error`."""
    if error <= 0.0 or value == 0.0:
        return 6
    return int(min(12, max(6, math.ceil(math.log10(abs(value) / error)) + 1)))


def identify(runs, guess: RigModel, *, fixed: tuple[str, ...] = (), windows: tuple[float, ...] = WINDOWS,
             max_evaluations: int = 400, jobs: int = 2) -> Identified:
    """Fits `RigModel` to the measured `runs` (a `RigRun` or several), from `guess`.

    Args:
        runs: the measured runs (at least one).
        guess: where the fit starts (`RigModel.from_hardware` of the nominal design; a
            guess with no play or no friction starts those at 1e-3 of the largest stroke and
            of the RMS force).
        fixed: parameters held at the guess (names of PARAMETERS).
        windows: the fractions of the runs fitted in turn before all of them (WINDOWS); ()
            where the guess is already close (a fit of the same runs without their noise).
        max_evaluations: the most model evaluations of the fit.
        jobs: threads that run the model (its kernel releases the GIL).

    Raises:
        InputError: bad runs or options.
        NumericalError: the fit did not converge, or the runs do not determine the model.
    """
    from concurrent.futures import ThreadPoolExecutor

    from scipy.optimize import least_squares

    runs = [runs] if isinstance(runs, RigRun) else list(runs)
    if not runs or not all(isinstance(r, RigRun) for r in runs):
        raise InputError("runs: give one RigRun or several")
    names = [p[0] for p in PARAMETERS]
    bad = [f for f in fixed if f not in names]
    if bad:
        raise InputError(f"fixed: {bad[0]!r} is not a parameter; allowed {', '.join(names)}")
    if not all(isinstance(w, float) and 0.0 < w < 1.0 for w in windows):
        raise InputError(f"windows = {windows!r}: allowed fractions between 0 and 1")
    if not isinstance(jobs, int) or jobs < 1:
        raise InputError(f"jobs = {jobs!r}: allowed a whole number >= 1")
    inputs = [_Input(r) for r in runs]
    rms = np.array([float(np.sqrt(np.mean(r.force**2))) for r in runs])
    start = guess.vector()
    if start[3] == 0.0 and "backlash" not in fixed:
        start[3] = 1e-3 * max(float(np.max(np.abs(r.x - r.x[0]))) for r in runs)
    if start[4] == 0.0 and "friction" not in fixed:
        start[4] = 1e-3 * float(np.max(rms))
    free = [i for i, name in enumerate(names) if name not in fixed]
    scale = np.where(start > 0.0, start, 1.0)
    weights = [1.0 / w for w in rms]
    evaluations = [0]
    pool = ThreadPoolExecutor(max_workers=min(jobs, len(runs))) if jobs > 1 and len(runs) > 1 else None

    def model_of(theta):
        values = start.copy()
        values[free] = theta * scale[free]
        return RigModel.from_vector(np.maximum(values, 0.0))

    # one grid of substeps for the whole fit (the guess's fastest mode, with a margin), so
    # that the parameters' steps do not move the substeps
    rate = GRID_MARGIN * fastest_rate(_lumped(model_of(np.clip(start[free] / scale[free], 1e-6, np.inf))))

    grids = [i.grid(rate) for i in inputs]

    def outputs(theta):
        model = model_of(theta)
        evaluations[0] += 1
        lumped = _lumped(model)
        tables = {}
        for _, step in grids:  # each substep's mode tables once per model (runs sampled alike share them)
            if step not in tables:
                tables[step] = mode_tables(lumped, step)
        jobs_ = [(model, i, grid, tables[grid[1]]) for i, grid in zip(inputs, grids)]
        if pool is None:
            return [_run(*job) for job in jobs_]
        return list(pool.map(lambda job: _run(*job), jobs_))

    masks = [np.ones(i.n, dtype=bool) for i in inputs]  # every sample, until the model's contact changes are known

    def residuals(theta):
        return np.concatenate([((f - r.force) * w)[keep]
                               for (f, _), r, w, keep in zip(outputs(theta), runs, weights, masks)])

    lower = np.array([1e-6 if names[i] in ("inertance", "stiffness") else 0.0 for i in free])
    try:
        theta = np.clip(start[free] / scale[free], lower, np.inf)
        # first on the runs' beginnings, then on more of them: a sweep's start, below the series
        # resonance, pins b and g down, from which the rest is a short way (from the whole sweep
        # at once, a guess 20 % off found another minimum, measured)
        everything = masks
        def fit_from(theta):
            return least_squares(residuals, theta, bounds=(lower, np.inf), method="trf", x_scale="jac",
                                 diff_step=DIFF_STEP, xtol=TOLERANCE, ftol=TOLERANCE, gtol=TOLERANCE,
                                 max_nfev=max_evaluations)

        for fraction in windows:
            masks = [keep & (np.arange(len(keep)) < fraction * len(keep)) for keep in everything]
            theta = fit_from(theta).x
        masks = everything
        # twice on all of them: the second with each run weighted by the noise the first left in
        # it, and with the samples next to the contact changes of the first's model left out
        for _ in range(2):
            fit = fit_from(theta)
            if fit.status <= 0:
                raise NumericalError(f"the fit did not converge in {max_evaluations} model runs ({fit.message}); "
                                     "start from a closer guess (the nominal design's file) or give more evaluations")
            theta = fit.x
            found = outputs(theta)
            masks = [_smooth_samples(contact) for _, contact in found]
            noise = np.array([float(np.sqrt(np.mean(((f - r.force)[keep]) ** 2)))
                              for (f, _), r, keep in zip(found, runs, masks)])
            weights = [1.0 / s for s in np.maximum(noise, 1e-15 * rms)]
        model = model_of(theta)
        steps = np.array([COVARIANCE_STEPS.get(names[i], COVARIANCE_STEP) for i in free])
        J = _jacobian(residuals, theta, steps) / scale[free][None, :]  # d residual / d parameter, per noise
    finally:
        if pool is not None:
            pool.shutdown()
    information = J.T @ J
    try:
        covariance_free = np.linalg.inv(information)
    except np.linalg.LinAlgError:
        raise NumericalError("the runs do not determine the model (its Jacobian is singular): a stroke wider "
                             "than the play, through the series resonance, excites every parameter; or fix "
                             "the ones it cannot see") from None
    covariance = np.zeros((len(names), len(names)))
    covariance[np.ix_(free, free)] = covariance_free
    return Identified(model, covariance, guess, noise, rms, int(sum(k.sum() for k in masks)), evaluations[0],
                      tuple(r.label for r in runs), tuple(fixed))

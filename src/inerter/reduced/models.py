"""The paper's reduced models (Makris & Kampas 2016), exactly as published.

Every model reads sigma, lambda, tau_f, w0 and zeta from a `Hardware` description; none
takes them as loose numbers. The comparison dampers of the paper (eqs 28, 44) take their
added damping ratio zeta_d, because they are not part of the hardware.

Time-domain models are integrated with an explicit 8th-order Runge-Kutta method (DOP853)
at a relative tolerance of 1e-10, splitting the integration where the ground motion starts
and ends. Switching (the ratcheted pair) is resolved exactly: every change of eps is
located as an event of the integrator, and the model is restarted from there.

The ratcheted pair, eqs 26-27. With a0 = -ag - 2 zeta w0 u' - w0^2 u, eq 26 gives
u'' = a0 / (1 + eps sigma): u'' has the sign of a0 whatever eps is, so the implicit rule
(eps = 1 when u' u'' >= 0) is well posed and cannot chatter: eps = 1 exactly when
u' a0 >= 0. eps changes only where u' or a0 crosses zero, and these are the events.

The ratcheted pair on a flexible frame, eqs 52-53, read literally: while u' u'' >= 0 the
frame force F1 obeys eq 38; otherwise F1 = 0. The paper does not say from which state
F1, F1' restart; here a chain engages with its frame relaxed and its flywheels turning
with the rack (uf = uf' = 0), which gives F1 = 0 and F1' = cf u''. Read literally, the rule
also disengages a chain whenever u'' (which includes -F1/m) crosses zero while u' keeps
its sign; F1 then drops to 0, u'' jumps back to a0, and the chain engages again at once.
So within one cycle F1 can be zeroed and restarted many times; `Response.switches` counts
these restarts. Whether real hardware does this is the question of the ratchet issue.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from tqdm import tqdm

from inerter.errors import InputError, NumericalError, check_positive
from inerter.reduced.kernels import (StateSpace, Switched, _linear_cases, _switched_cases, fastest_rate, first_order_hold_many,
                           modal, peak_substeps, propagate_linear, propagate_switched, start_switched, substeps)
from inerter.hardware.description import Configuration, FrameKind, Hardware
from inerter.motions.records import GroundMotion, Record
from inerter.response import Channel, Engine, Response
from inerter.sampling import default_duration, default_step

__all__ = [
    "Case",
    "Method",
    "ReducedModel",
    "default_model",
    "frame_transfer",
    "frequency_response",
    "maxwell_time_constant",
    "maxwell_transfer",
    "peak_responses",
    "simulate_frequency_domain",
    "simulate_reduced",
]

RTOL = 1e-10


class Method(enum.Enum):
    """How the reduced equations are solved in time."""

    EXACT = "exact"  # exact discrete-time propagation for ag linear between samples (the default)
    DOP853 = "dop853"  # adaptive 8th-order Runge-Kutta with located events (the independent check)


class ReducedModel(enum.Enum):
    """The paper's reduced models, by the name the CLI uses."""

    SINGLE = "single"  # eq 15: one inerter on a rigid frame
    PAIR = "pair"  # eqs 26-27: ratcheted pair on a rigid frame
    DAMPER = "damper"  # eq 28: linear viscous damper (needs zeta_d)
    FLEXIBLE = "flexible"  # eqs 38-43: one inerter on a flexible frame
    FLEXIBLE_PAIR = "flexible-pair"  # eqs 52-53: ratcheted pair on a flexible frame
    MAXWELL = "maxwell"  # eqs 44-46: viscous damper on the flexible frame (needs zeta_d)

    @property
    def equations(self) -> str:
        return {
            ReducedModel.SINGLE: "eq 15",
            ReducedModel.PAIR: "eqs 26-27",
            ReducedModel.DAMPER: "eq 28",
            ReducedModel.FLEXIBLE: "eqs 38-43",
            ReducedModel.FLEXIBLE_PAIR: "eqs 52-53",
            ReducedModel.MAXWELL: "eqs 44-46",
        }[self]

    @property
    def frequency_equations(self) -> str:
        """The paper's frequency-domain form of the model (linear models only)."""
        return {
            ReducedModel.SINGLE: "eqs 49-50 (rigid)",
            ReducedModel.DAMPER: "eq 28 (frequency domain)",
            ReducedModel.FLEXIBLE: "eqs 49-50",
            ReducedModel.MAXWELL: "eq 51",
        }[self]

    @property
    def is_damper(self) -> bool:
        return self in (ReducedModel.DAMPER, ReducedModel.MAXWELL)

    @property
    def flexible(self) -> bool:
        """An inerter on the flexible frame (eqs 38-43, 52-53): the states [u, u', uf, w']."""
        return self in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR)


def default_model(hardware: Hardware) -> ReducedModel:
    """The reduced model that describes `hardware` (its chains and frame)."""
    configuration = hardware.configuration
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    if configuration is Configuration.PAIR:
        return ReducedModel.FLEXIBLE_PAIR if flexible else ReducedModel.PAIR
    if configuration in (Configuration.SINGLE, Configuration.BARE):
        return ReducedModel.FLEXIBLE if flexible and configuration is Configuration.SINGLE else ReducedModel.SINGLE
    _ = hardware.rotational_mass  # raises the InputError that says why no model fits
    raise AssertionError("unreachable")


def _check_model(hardware: Hardware, model: ReducedModel, zeta_d: float | None) -> None:
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    if model.is_damper:
        if zeta_d is None:
            raise InputError(f"model '{model.value}': needs zeta_d, the added damping ratio (e.g. 0.2)")
        check_positive("zeta_d", zeta_d)
        if model is ReducedModel.MAXWELL and not flexible:
            raise InputError("model 'maxwell': needs a flexible frame (the damper's support, eq 44)")
        return
    if zeta_d is not None:
        raise InputError(f"zeta_d = {zeta_d:g}: only the damper models 'damper' and 'maxwell' take it")
    wanted = default_model(hardware)
    if model is not wanted and not (
        hardware.configuration is Configuration.BARE and model is ReducedModel.SINGLE
    ):
        raise InputError(
            f"model '{model.value}': does not describe hardware '{hardware.name}' "
            f"({hardware.configuration.value} chains on a {hardware.frame.kind.value} frame); "
            f"allowed: '{wanted.value}', 'damper'" + (", 'maxwell'" if flexible else "")
        )
    for chain in hardware.chains:
        if any(s.generator_damping > 0.0 for s in chain.stages) and model in (
            ReducedModel.SINGLE, ReducedModel.FLEXIBLE
        ):
            raise InputError(
                f"chain '{chain.name}': generator_damping > 0, which the paper's eq 15 and eqs "
                "38-43 leave out; set it to 0 for the reduced engine, or use --engine mujoco"
            )


def _time_grid(hardware: Hardware, motion: GroundMotion, duration: float | None, dt: float | None) -> np.ndarray:
    """The output times t = 0, dt, 2 dt, ... up to the duration, (n,) [s]."""
    dt, n = _grid(hardware, motion, duration, dt)
    return np.arange(n) * dt


def _grid(hardware: Hardware, motion: GroundMotion, duration: float | None, dt: float | None) -> tuple[float, int]:
    """(dt [s], number of samples n) of the output grid, validated."""
    if duration is None:
        duration = default_duration(hardware, motion)
    duration = check_positive("duration", duration)
    if dt is None:
        dt = default_step(hardware, motion)
    dt = check_positive("dt", dt)
    if dt > duration:
        raise InputError(f"dt = {dt:g} s: must not exceed the duration {duration:g} s")
    n = int(math.floor(duration / dt + 1e-9)) + 1
    if n > 20_000_001:
        raise InputError(f"dt = {dt:g} s: gives {n:.3g} samples over {duration:g} s; allowed up to 2e7")
    return dt, n


def _windows(motion: GroundMotion, t_end: float, fastest: float = 0.0) -> list[tuple[float, float, float]]:
    """(start, end, max_step) pieces: fine steps only while the ground moves, and never
    longer than 1/5 of the system's fastest time constant 1/`fastest` [s] (DOP853's dense
    output of a stiff mode, a Maxwell damper's relaxation, departs by 1e-6 otherwise)."""
    marks = {0.0, t_end}
    start = max(0.0, motion.start_time)
    end = min(t_end, motion.end_time)
    for mark in (start, end, *np.asarray(motion.breakpoints, dtype=float)):
        if 0.0 < mark < t_end:
            marks.add(float(mark))
    if isinstance(motion, Record):  # every sample is a kink: step on each one
        marks.update(float(x) for x in motion.times if 0.0 < x < t_end)
    marks = sorted(marks)
    # A record's kinks must each be stepped on; a smooth analytic pulse only must not be
    # stepped over, the error control of the integrator does the rest.
    max_step = motion.max_step if isinstance(motion, Record) else (motion.end_time - motion.start_time) / 50.0
    out = []
    cap = 0.2 / fastest if fastest > 0.0 else np.inf
    for a, b in zip(marks[:-1], marks[1:]):
        inside = b > start and a < end
        out.append((a, b, min(max_step if inside else np.inf, cap)))
    return out


def _significant(motion: GroundMotion) -> tuple[np.ndarray, np.ndarray]:
    """A pulse's window from t = 0 on 20001 points [s], and the indices where |ag| reaches
    1e-9 of its peak."""
    start = max(0.0, motion.start_time)
    grid = np.linspace(start, max(start, motion.end_time), 20001)
    return grid, np.flatnonzero(np.abs(motion.acceleration(grid)) >= 1e-9 * motion.peak)


def _first_motion_time(motion: GroundMotion) -> float:
    """Where the response starts; before it the storey is at rest.

    A record starts at its first non-zero sample. An analytic pulse starts where |ag|
    first reaches 1e-9 of its peak: before that the response is far below the
    integrator's tolerance, and the switching rule of the pair must not be decided on
    numbers that are only noise (a Ricker tail is 1e-36 of its peak at t = 0).
    """
    if isinstance(motion, Record):
        nonzero = np.flatnonzero(motion.samples)
        if nonzero.size == 0:
            raise InputError(f"record {motion.name}: all samples are zero")
        return max(0.0, (nonzero[0] - 1) * motion.time_step)
    grid, significant = _significant(motion)
    return float(grid[max(significant[0] - 1, 0)]) if significant.size else grid[0]


def _last_motion_time(motion: GroundMotion) -> float:
    """Where an analytic pulse's |ag| last reaches 1e-9 of its peak (its end beyond which
    the output step samples it well enough: there |ag''| is as small), or a kink after it."""
    grid, significant = _significant(motion)
    last = float(grid[min(significant[-1] + 1, len(grid) - 1)]) if significant.size else grid[-1]
    kinks = [float(b) for b in np.asarray(motion.breakpoints, dtype=float) if b > last]
    return max([last, *kinks])


class _System:
    """A first-order system y' = f(t, y, mode) with outputs, per unit storey mass."""

    def __init__(self, hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None):
        self.model = model
        self.motion = motion
        storey = hardware.storey
        self.m = storey.mass
        self.w0 = storey.omega0
        self.zeta = storey.damping_ratio
        self.zeta_d = zeta_d
        flexible_frame = hardware.frame.kind is FrameKind.FLEXIBLE
        self.kf_m = hardware.frame.stiffness / self.m if flexible_frame else math.inf
        self.cf_m = hardware.frame.damping / self.m if flexible_frame else 0.0
        if model.is_damper:
            self.sigma = 0.0
            # eq 46: tau = Cd / kf, Cd = 2 zeta_d w0 m.
            self.tau_d = maxwell_time_constant(hardware, zeta_d) if model is ReducedModel.MAXWELL else 0.0
        else:
            self.sigma = hardware.sigma
            self.lam2 = hardware.lambda_**2
            self.tau_f = hardware.tau_f
        self.switching = model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR)
        self.quiet = False  # True after a record's end, where ag = 0 (its right limit there)
        self.fastest = float(np.max(np.abs(np.linalg.eigvals(state_space(hardware, model, zeta_d=zeta_d).A))))
        self.n_states = {ReducedModel.FLEXIBLE: 4, ReducedModel.FLEXIBLE_PAIR: 4, ReducedModel.MAXWELL: 3}.get(model, 2)

    def ag(self, t):
        if self.quiet:
            return 0.0 if np.ndim(t) == 0 else np.zeros(np.shape(t))
        value = self.motion.acceleration(t)
        return float(value) if np.ndim(value) == 0 else value

    def a0(self, t: float, y: np.ndarray) -> float:
        """Acceleration of the storey without its device: -ag - 2 zeta w0 u' - w0^2 u."""
        return -self.ag(t) - 2.0 * self.zeta * self.w0 * y[1] - self.w0**2 * y[0]

    def accel(self, t: float, y: np.ndarray, engaged: bool) -> float:
        """u'' [m/s^2]."""
        a0 = self.a0(t, y)
        model = self.model
        if model is ReducedModel.SINGLE:
            return a0 / (1.0 + self.sigma)  # eq 15
        if model is ReducedModel.PAIR:
            return a0 / (1.0 + self.sigma * engaged)  # eq 26 (engaged: eps, scalar or array)
        if model is ReducedModel.DAMPER:
            return a0 - 2.0 * self.zeta_d * self.w0 * y[1]  # eq 28
        # eq 43 (inerter, F1/m = y[2]) and eq 44 (Maxwell damper, Fd/m = y[2])
        return a0 - y[2]

    def jerk(self, t: float, y: np.ndarray, engaged: bool) -> float:
        """u''' [m/s^3], from the analytic derivative of the ground motion."""
        a = self.accel(t, y, engaged)
        a0_rate = -(0.0 if self.quiet else float(self.motion.jerk(t))) - 2.0 * self.zeta * self.w0 * a - self.w0**2 * y[1]
        model = self.model
        if model is ReducedModel.SINGLE or (model is ReducedModel.PAIR and engaged):
            return a0_rate / (1.0 + self.sigma)
        if model is ReducedModel.PAIR:
            return a0_rate
        if model is ReducedModel.DAMPER:
            return a0_rate - 2.0 * self.zeta_d * self.w0 * a
        if model is ReducedModel.MAXWELL:
            return a0_rate - self.fd_rate(y)
        return a0_rate - y[3]

    def fd_rate(self, y: np.ndarray) -> float:
        return (2.0 * self.zeta_d * self.w0 * y[1] - y[2]) / self.tau_d  # eq 44

    def rhs(self, t: float, y: np.ndarray, engaged: bool) -> np.ndarray:
        a = self.accel(t, y, engaged)
        model = self.model
        if self.n_states == 2:
            return np.array([y[1], a])
        if model is ReducedModel.MAXWELL:
            return np.array([y[1], a, self.fd_rate(y)])
        if model is ReducedModel.FLEXIBLE_PAIR and not engaged:
            return np.array([y[1], a, 0.0, 0.0])  # eq 53: F1 = 0
        jerk = self.jerk(t, y, engaged)
        # eq 38 divided by m: lambda^2 f'' + tau_f f' + f = sigma (u'' + tau_f u''')
        f_acc = (self.sigma * (a + self.tau_f * jerk) - self.tau_f * y[3] - y[2]) / self.lam2
        return np.array([y[1], a, y[3], f_acc])

    def frame_force(self, t: float, y: np.ndarray, engaged: bool) -> float:
        """F1 per unit storey mass [m/s^2]."""
        model = self.model
        if model is ReducedModel.SINGLE:
            return self.sigma * self.accel(t, y, engaged)  # eq 24
        if model is ReducedModel.PAIR:
            return self.sigma * engaged * self.accel(t, y, engaged)  # eq 25
        if model is ReducedModel.DAMPER:
            return 2.0 * self.zeta_d * self.w0 * y[1]  # eq 28, Fd / m
        return y[2]

    def restart(self, t: float, y: np.ndarray) -> np.ndarray:
        """The state with which a flexible-frame chain engages: uf = uf' = 0."""
        y = y.copy()
        if self.model is ReducedModel.FLEXIBLE_PAIR:
            y[2] = 0.0
            y[3] = self.cf_m * self.a0(t, y)  # F1' = cf u'' with F1 = 0
        return y

    def chain_energy(self, t: float, y: np.ndarray) -> float:
        """Energy held by an engaged chain and its frame, per unit storey mass [J/kg]."""
        if self.model is ReducedModel.PAIR:
            return 0.5 * self.sigma * y[1] ** 2
        # Massless frame: F1 = kf uf + cf uf' (eq 33) and F1 = M_R (u'' - uf'') (eq 35).
        f, f_rate = y[2], y[3]
        uf_acc = self.accel(t, y, True) - f / self.sigma
        uf_rate = (f_rate - self.cf_m * uf_acc) / self.kf_m
        uf = (f - self.cf_m * uf_rate) / self.kf_m
        return 0.5 * self.sigma * (y[1] - uf_rate) ** 2 + 0.5 * self.kf_m * uf**2


def _sign(x: float) -> float:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def _integrate(system: _System, t_out: np.ndarray, t_first: float, *, progress: bool = False):
    """Integrates from rest at t_first; with `progress`, a bar of the simulated time on
    stderr for runs longer than 2 s (none when stderr is not a terminal).

    Returns the states (n, n_states), eps (n,) bool, the number of switches, the energy
    the switching chains have taken out up to each sample (n,) [J/kg], and the times of
    the located events [s]. A call of the integrator spans at most PROGRESS_PERIODS
    storey periods, so that a long run reports its progress.
    """
    with tqdm(total=float(t_out[-1] - t_first), unit="s", desc="dop853", delay=2.0, leave=False,
              bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated [{elapsed}<{remaining}]",
              disable=None if progress else True) as bar:
        return _integrate_windows(system, t_out, t_first, bar)


# The longest span of one call of DOP853, in storey periods (`_integrate`).
PROGRESS_PERIODS = 100


def _integrate_windows(system: _System, t_out: np.ndarray, t_first: float, bar):
    """`_integrate`'s work, advancing `bar` by the simulated time [s]."""
    n = len(t_out)
    states = np.zeros((n, system.n_states))
    engaged_out = np.ones(n, dtype=bool)
    y = np.zeros(system.n_states)
    t = t_first
    engaged = True
    switches = 0
    harvested = 0.0  # energy taken out by the switching chains, per unit mass
    harvested_out = np.zeros(n)
    event_times: list[float] = []
    directions = [0.0, 0.0]
    record = system.motion if isinstance(system.motion, Record) else None
    if record is not None and t == 0.0 and system.n_states == 4:
        y[3] = -system.cf_m * record.samples[0]  # ag steps from 0 at t = 0: F1' jumps by -cf dag (eq 38)
    if system.switching:
        engaged, directions = _after_event(system, t, y, zero_v=True, zero_a=False)
    filled = int(np.searchsorted(t_out, t, side="right"))  # samples before t_first stay at rest
    t_end = t_out[-1]
    scale_u = max(system.motion.peak / system.w0**2, 1e-30)
    atol = np.array([scale_u, scale_u * system.w0, scale_u * system.w0**2, scale_u * system.w0**3])[: system.n_states] * 1e-12
    last_event_t = -np.inf
    close_events = 0
    for w_start, w_end, max_step in _windows(system.motion, t_end, system.fastest):
        if w_end <= t:
            continue
        if record is not None and w_start >= record.end_time and not system.quiet:
            # the record ends: ag steps to 0 (by -ag_end), so F1' jumps by cf ag_end (eq 38)
            ag_end = float(record.samples[-1])
            a_before = system.accel(t, y, engaged)
            system.quiet = True
            if system.n_states == 4 and (engaged or not system.switching):
                y = y.copy()
                y[3] += system.cf_m * ag_end
            if system.switching and a_before * system.accel(t, y, engaged) <= 0.0 and ag_end != 0.0:
                # u'' changes sign with the step: an event, as where it crosses zero
                was_engaged = engaged
                restarts = system.model is ReducedModel.FLEXIBLE_PAIR
                candidate = system.restart(t, y) if restarts else y
                engaged, directions = _after_event(system, t, candidate, zero_v=y[1] == 0.0, zero_a=False)
                y, gained, switched = _switch_state(system, t, y, candidate, was_engaged, engaged, restarts)
                harvested += gained
                switches += switched
                event_times.append(t)
        while t < w_end:
            span_end = min(w_end, t + PROGRESS_PERIODS * 2.0 * math.pi / system.w0)
            events = []
            if system.switching:
                events = [_event(lambda tt, yy: yy[1], directions[0]),
                          _event(lambda tt, yy, e=engaged: system.accel(tt, yy, e), directions[1])]
            mask = (t_out > t) & (t_out <= span_end)
            if filled == 0 and t_out[0] == t:
                mask[0] = True
            t_eval = t_out[mask]
            if not t_eval.size or t_eval[-1] < span_end:
                t_eval = np.append(t_eval, span_end)  # the state where the span ends
            sol = solve_ivp(
                lambda tt, yy, e=engaged: system.rhs(tt, yy, e),
                (t, span_end), y, method="DOP853", t_eval=t_eval, rtol=RTOL, atol=atol,
                max_step=max_step, events=events or None,
            )
            if sol.status == -1:
                # sol.t holds only the output times reached: none where it fails before the first
                reached = float(sol.t[-1]) if np.size(sol.t) else t
                raise NumericalError(
                    f"{system.model.equations}: the integrator failed after t = {reached:.6g} s "
                    f"({sol.message}); check the hardware for extreme ratios (e.g. lambda/T0 < 1e-4)"
                )
            y_steps = np.asarray(sol.y).reshape(system.n_states, -1)
            t_steps = np.asarray(sol.t)
            k = min(int(np.searchsorted(t_out, t_steps[-1], side="right")) - filled, y_steps.shape[1]) if t_steps.size else 0
            states[filled:filled + k] = y_steps[:, :k].T
            engaged_out[filled:filled + k] = engaged
            harvested_out[filled:filled + k] = harvested
            filled += k
            if sol.status == 1:  # an event: u' or u'' crossed zero
                which = 0 if sol.t_events[0].size else 1
                t_event = float(sol.t_events[which][0])
                y_event = sol.y_events[which][0]
                near = t_event - last_event_t < 1e-12 * system.motion.max_step
                if near:
                    close_events += 1
                    if close_events > 50:
                        raise NumericalError(
                            f"{system.model.equations}: switching accumulates at t = {t_event:.9g} s "
                            "(Zeno behaviour); the pair cannot be resolved there"
                        )
                else:
                    close_events = 0
                last_event_t = t_event
                was_engaged = engaged
                restarts = system.model is ReducedModel.FLEXIBLE_PAIR and not (was_engaged and which == 0)
                candidate = system.restart(t_event, y_event) if restarts else y_event
                # u'' is zero after the event where it was the function that crossed zero, but not
                # where a chain that was engaged restarted: there F1 drops to 0 and u'' jumps to a0
                # (at an accumulation point of restarts, a0 has reached zero: u'' takes that limit)
                engaged, directions = _after_event(system, t_event, candidate, zero_v=which == 0,
                                                   zero_a=which == 1 and not (restarts and was_engaged and not near))
                y, gained, switched = _switch_state(system, t_event, y_event, candidate, was_engaged, engaged, restarts)
                harvested += gained
                switches += switched
                event_times.append(t_event)
                bar.update(t_event - t)
                t = t_event
            else:
                y = y_steps[:, -1].copy()
                bar.update(span_end - t)
                t = span_end
    if filled != n:
        raise NumericalError(f"{system.model.equations}: filled {filled} of {n} samples; report this as a bug")
    return states, engaged_out, switches, harvested_out, event_times


def _switch_state(system: _System, t: float, y_event: np.ndarray, candidate: np.ndarray, was_engaged: bool,
                  engaged: bool, restarts: bool) -> tuple[np.ndarray, float, bool]:
    """The state after an event, the energy harvested by it [J/kg], and whether it switched.

    The idealisation's harvest: what a chain holds when it lets go, less what it must hold
    when it takes hold again (its flywheels turning with the rack).
    """
    y = candidate if engaged else _disengaged(system, y_event)
    released = was_engaged and (restarts or not engaged)
    taken = engaged and (restarts or not was_engaged)
    gained = (system.chain_energy(t, y_event) if released else 0.0) - (system.chain_energy(t, y) if taken else 0.0)
    return y, gained, released or taken


def _disengaged(system: _System, y: np.ndarray) -> np.ndarray:
    """The state of an idle pair: F1 = F1' = 0 on a flexible frame (eq 53)."""
    y = y.copy()
    if system.model is ReducedModel.FLEXIBLE_PAIR:
        y[2:] = 0.0
    return y


def _event(fun: Callable, direction: float) -> Callable:
    fun.terminal = True
    fun.direction = direction
    return fun


def _after_event(system: _System, t: float, y: np.ndarray, *, zero_v: bool, zero_a: bool):
    """eps just after a point where u' (zero_v) or u'' (zero_a) is zero, and the
    directions in which the two event functions may next cross zero.

    With the chain engaged from the restart state `y`, the signs just after the point
    follow from a Taylor expansion: u' ~ u'' dt (or u''' dt^2 / 2), u'' ~ u''' dt. The
    sign of u'' does not depend on eps (see the module docstring), so the engaged state
    decides for both.
    """
    a = system.accel(t, y, True)
    jerk = system.jerk(t, y, True)
    zero_a = zero_a or a == 0.0
    zero_v = zero_v or y[1] == 0.0
    s_a = _sign(jerk) if zero_a else _sign(a)
    s_v = s_a if zero_v else _sign(y[1])
    engaged = s_v * s_a > 0.0 or (zero_v and s_a == 0.0)
    if zero_v and zero_a and s_a == 0.0:
        raise NumericalError(
            f"{system.model.equations}: u', u'' and u''' all vanish at t = {t:.9g} s; "
            "the switching rule (eq 27) has no direction there"
        )
    directions = [-s_v if zero_v else 0.0, -s_a if zero_a else 0.0]
    return engaged, directions


def _channels(model: ReducedModel, f1_rate: np.ndarray | None, harvested: np.ndarray | None,
              uf: np.ndarray | None = None) -> tuple[Channel, ...]:
    """The reduced engine's further channels: the frame deflection uf [m] under a single
    inerter on a flexible frame, F1' [N/s] on a flexible frame, the energy [J] a ratcheted
    pair's free chains leave behind (harvested by their generators)."""
    out = []
    if uf is not None:
        out.append(Channel("uf", "m", "frame deflection (eq 33: F1 = kf uf + cf uf')", uf))
    if f1_rate is not None:
        out.append(Channel("F1_rate", "N/s", "F1', the rate of the frame force (it jumps where ag does, eq 38)",
                           f1_rate))
    if harvested is not None:
        out.append(Channel("harvested_energy", "J", "energy of the chains' flywheels when they disengage, summed",
                           harvested))
    return tuple(out)


def simulate_reduced(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    model: ReducedModel | None = None,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
    method: Method = Method.EXACT,
    progress: bool = False,
) -> Response:
    """The response of a reduced model in the time domain.

    Args:
        hardware: the storey and its device; sigma, lambda, tau_f come from it.
        motion: the ground motion.
        model: which equations; by default the one that describes `hardware`.
        zeta_d: added damping ratio of the comparison dampers ('damper', 'maxwell') [-].
        duration: simulated time [s]; by default the motion plus 3 periods T0 sqrt(1+sigma).
        dt: output sampling step [s]; by default T0/200 or the motion's own step, whichever
            is smaller (for a record, its step divided by a whole number).
        method: the exact discrete-time engine (default; exact for a record, within 1e-9 of
            the peak for an analytic pulse, see `interpolation_step`), or DOP853 at a
            relative tolerance of 1e-10 with located events (the independent check).
        progress: DOP853: a bar of the simulated time on stderr for runs longer than 2 s.

    Returns:
        A Response sampled at t = 0, dt, 2 dt, ...
    """
    if model is None:
        model = default_model(hardware)
    _check_model(hardware, model, zeta_d)
    t_out = _time_grid(hardware, motion, duration, dt)
    method = Method(method)
    if method is Method.EXACT:
        return _response_exact(hardware, motion, model, zeta_d, t_out)
    system = _System(hardware, motion, model, zeta_d)
    states, engaged, switches, harvested, _ = _integrate(system, t_out, _first_motion_time(motion),
                                                          progress=progress)
    system.quiet = False  # the outputs below see the motion as it is
    m = system.m
    u, v = states[:, 0], states[:, 1]
    a = system.accel(t_out, states.T, engaged) * np.ones(len(t_out))
    f = system.frame_force(t_out, states.T, engaged) * np.ones(len(t_out))
    ag = np.asarray(motion.acceleration(t_out), dtype=float)
    if not np.all(np.isfinite(states)):
        raise NumericalError(f"{model.equations}: the response is not finite; check the hardware and motion")
    uf = None
    if model is ReducedModel.FLEXIBLE:  # from F1, F1' and u'': uf'' = u'' - F1 / M_R (eq 35), F1 = kf uf + cf uf'
        f1, f1_rate = states[:, 2], states[:, 3]  # per unit storey mass
        uf_rate = (f1_rate - system.cf_m * (a - f1 / system.sigma)) / system.kf_m
        uf = (f1 - system.cf_m * uf_rate) / system.kf_m
    extra = _channels(model, states[:, 3] * m if model.flexible else None, harvested * m if system.switching else None,
                      uf)
    return Response(
        t=t_out, u=u, v=v, a=a, ag=ag, frame_force=f * m,
        model=model.equations, engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f * m if model.is_damper else None,
        engaged=engaged if system.switching else None,
        switches=switches, extra=extra,
    )


# --------------------------------------------------------- exact discrete-time engine

OUTPUTS = ("u", "v", "a", "total_acc", "frame_force", "frame_force_rate", "uf")
"""The outputs of `state_space`, per unit storey mass: u [m], u' [m/s], u'' [m/s^2], u'' + ag
[m/s^2], F/m [m/s^2] (F1, or Fd of a damper), F1'/m [m/s^3] and the frame's deflection uf
[m] (a single inerter on a flexible frame; 0 otherwise)."""


def maxwell_time_constant(hardware: Hardware, zeta_d: float) -> float:
    """tau = Cd / kf of the damper on the inerter's frame, Cd = 2 zeta_d w0 m (eq 46) [s]."""
    storey = hardware.storey
    return 2.0 * zeta_d * storey.omega0 * storey.mass / hardware.frame.stiffness


def frame_transfer(hardware: Hardware, omega: np.ndarray) -> np.ndarray:
    """F1 / (M_R u'') of the inerter on its frame in the frequency domain (eqs 38, 50):
    (1 + i w tau_f) / (1 + i w tau_f - lambda^2 w^2), 1 on a rigid frame; `omega` (n,)
    [rad/s] -> (n,) complex [-]."""
    w = np.asarray(omega, dtype=float)
    tau_f, lam = hardware.tau_f, hardware.lambda_
    return (1.0 + 1j * w * tau_f) / (1.0 + 1j * w * tau_f - lam**2 * w**2)


def maxwell_transfer(hardware: Hardware, zeta_d: float, omega: np.ndarray) -> np.ndarray:
    """Fd / (Cd u') of the Maxwell damper on the inerter's frame (eq 51): 1 / (1 + i w tau),
    tau = `maxwell_time_constant`; `omega` (n,) [rad/s] -> (n,) complex [-]."""
    return 1.0 / (1.0 + 1j * np.asarray(omega, dtype=float) * maxwell_time_constant(hardware, zeta_d))


def state_space(hardware: Hardware, model: ReducedModel, *, zeta_d: float | None = None,
                engaged: bool = True) -> StateSpace:
    """The reduced model as x' = A x + b ag, y = C x + d ag, per unit storey mass.

    States: [u, u'] (eqs 15, 26, 28); [u, u', Fd/m] (eqs 44-46); on a flexible frame
    [u, u', uf, s] (eqs 31-43), with uf the frame's deflection and s = u' - w' the storey's
    speed less w', the rack's speed on the frame (s = uf' while the chain is engaged).
    These states need no ag', so a step in ag (a record that does not start or end at
    zero) is exact: F1 = kf uf + cf s (eq 33) and M_R w'' = F1 (eq 35) are eq 38 before uf
    is eliminated. s rather than w' keeps F1 and F1' well conditioned on a stiff frame:
    with w', F1 = cf (u' - w') + kf uf cancels u' in cf u' (at lambda/T0 = 1e-5, 8 of 16
    digits lost in F1, all of them in F1'). `engaged` picks the mode of a ratcheted pair
    (eps of eq 26; F1 = 0 while free, eq 53). Outputs: `OUTPUTS`.
    """
    storey = hardware.storey
    w0, zeta = storey.omega0, storey.damping_ratio
    c0 = 2.0 * zeta * w0
    d_force = 0.0
    if model in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR):
        sigma = hardware.sigma
        kf, cf = hardware.frame.stiffness / storey.mass, hardware.frame.damping / storey.mass
        if not engaged:  # eq 53: F1 = 0
            kf = cf = 0.0
        force = np.array([0.0, 0.0, kf, cf])  # F1/m = kf uf + cf s, eq 33
        A = np.zeros((4, 4))
        A[0, 1] = 1.0
        A[1] = np.array([-(w0**2), -c0, 0.0, 0.0]) - force  # eq 43
        if engaged:
            A[2] = [0.0, 0.0, 0.0, 1.0]  # uf' = s
        A[3] = A[1] - force / sigma  # s' = u'' - w'', eq 35: w'' = F1 / M_R
        b = np.array([0.0, -1.0, 0.0, -1.0])
    elif model is ReducedModel.MAXWELL:
        tau = maxwell_time_constant(hardware, zeta_d)
        A = np.array([[0.0, 1.0, 0.0], [-(w0**2), -c0, -1.0], [0.0, 2.0 * zeta_d * w0 / tau, -1.0 / tau]])  # eq 44
        b = np.array([0.0, -1.0, 0.0])
        force = np.array([0.0, 0.0, 1.0])
    elif model is ReducedModel.DAMPER:
        A = np.array([[0.0, 1.0], [-(w0**2), -(c0 + 2.0 * zeta_d * w0)]])  # eq 28
        b = np.array([0.0, -1.0])
        force = np.array([0.0, 2.0 * zeta_d * w0])
    else:
        sigma = hardware.sigma if (model is ReducedModel.SINGLE or engaged) else 0.0
        A = np.array([[0.0, 1.0], [-(w0**2), -c0]]) / (1.0 + sigma)  # eqs 15, 26
        A[0, 1] = 1.0
        b = np.array([0.0, -1.0 / (1.0 + sigma)])
        force, d_force = sigma * A[1], sigma * b[1]  # eqs 24-25: F1 = eps sigma m u''
    n = A.shape[0]
    C = np.zeros((len(OUTPUTS), n))
    d = np.zeros(len(OUTPUTS))
    C[0, 0] = 1.0
    C[1, 1] = 1.0
    C[2], d[2] = A[1], b[1]
    C[3], d[3] = A[1], b[1] + 1.0
    C[4], d[4] = force, d_force
    if model in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR):
        C[5], d[5] = force @ A, force @ b  # F1'/m: it jumps where ag does (tau_f u''' of eq 38)
    if model is ReducedModel.FLEXIBLE:
        C[6, 2] = 1.0  # uf (a free chain of the pair leaves the idealised frame undefined, eq 53)
    return StateSpace(A, b, C, d)


def switched_system(hardware: Hardware, model: ReducedModel) -> Switched:
    """The ratcheted pair as a two-mode system (eqs 26-27 or 52-53)."""
    free = state_space(hardware, model, engaged=False)
    engaged = state_space(hardware, model, engaged=True)
    n = engaged.A.shape[0]
    Q = np.zeros((n, n))
    R = np.eye(n)
    if model is ReducedModel.FLEXIBLE_PAIR:
        Q[2, 2] = hardware.frame.stiffness / hardware.storey.mass  # kf uf^2 / 2 (massless frame)
        w = np.array([0.0, 1.0, 0.0, -1.0])  # w' = u' - s
        Q += hardware.sigma * np.outer(w, w)  # M_R w'^2 / 2
        R[2, 2] = 0.0  # takes hold with the frame relaxed (uf = 0) ...
        R[3, 3] = 0.0  # ... and its flywheels turning with the rack (w' = u', s = 0)
    else:
        Q[1, 1] = hardware.sigma  # M_R u'^2 / 2
    return Switched((free, engaged), Q, R, model is ReducedModel.FLEXIBLE_PAIR, model.equations)


def interpolation_step(motion: GroundMotion, *, tolerance: float = 1e-9) -> float:
    """The sample step at which the analytic pulse joined by straight lines stays within
    `tolerance` of its peak: h^2 max|ag''| / 8 <= tolerance max|ag| [s]."""
    t = np.linspace(motion.start_time, motion.end_time, 40001)
    with np.errstate(all="ignore"):
        curvature = np.max(np.abs(np.gradient(np.asarray(motion.jerk(t), dtype=float), t)))
        step = math.sqrt(8.0 * tolerance * motion.peak / (1.05 * curvature)) if curvature > 0 else motion.max_step
    if not (math.isfinite(step) and step > 0.0):
        raise NumericalError(f"{motion.label}: its curvature is not finite (an amplitude too large for floating "
                             "point?); give an amplitude below 1e100 m/s^2")
    return step


@dataclasses.dataclass(frozen=True)
class Segment:
    """ag (m,) [m/s^2] sampled at step h [s] from t_start [s]; outputs at every stride-th
    sample (not the first if skip_first); at rest up to sample `first`; a step in ag just
    after sample `step_at` (to zero: a record's end), -1 for none."""

    h: float
    ag: np.ndarray
    stride: int
    t_start: float = 0.0
    skip_first: bool = False
    first: int = 0
    step_at: int = -1


def _multiple(a: float, b: float) -> int | None:
    """a / b if it is a whole number >= 1 (to 1e-9), else None."""
    q = a / b
    return int(round(q)) if round(q) >= 1 and abs(q - round(q)) <= 1e-9 * q else None


def input_segments(motion: GroundMotion, t_out: np.ndarray, *, cache: dict | None = None) -> list[Segment]:
    """How the exact engine samples `motion` for outputs at `t_out` ((n,), uniform [s]).

    A record is exact as it is (linear between samples, zero after its end); the output
    step must divide its step or be a whole multiple of it. An analytic pulse is sampled at
    `interpolation_step` (1e-9 of its peak) while it lasts, then at the output step; its
    kinks (a sine pulse's ends) must fall on the output grid. `cache` shares the sampled
    pulse between grids of one step.
    """
    dt = float(t_out[1] - t_out[0]) if len(t_out) > 1 else motion.max_step
    n = len(t_out)
    t_first = _first_motion_time(motion)
    if isinstance(motion, Record):
        up, stride, h = _multiple(motion.time_step, dt), 1, dt
        if up is None:
            stride, up, h = _multiple(dt, motion.time_step), 1, motion.time_step
            if stride is None:
                raise InputError(f"dt = {dt:g} s: the exact engine needs an output step that divides the record's "
                                 f"step {motion.time_step:g} s or is a whole multiple of it")
        s = motion.samples
        k = np.arange((len(s) - 1) * up + 1)
        i = np.minimum(k // up, len(s) - 2)
        ag = s[i] + (s[i + 1] - s[i]) * ((k - i * up) / up)  # exact: the record is linear between samples
        m = (n - 1) * stride + 1
        step_at = -1
        if m > len(ag):
            step_at = len(ag) - 1
            ag = np.concatenate([ag, np.zeros(m - len(ag))])
        return [Segment(h, ag[:m], stride, first=max(0, int(math.floor(t_first / h + 1e-9))), step_at=step_at)]
    for b in np.asarray(motion.breakpoints, dtype=float):
        if 0.0 < b < t_out[-1] and _multiple(b, dt) is None:
            raise InputError(f"dt = {dt:g} s: the exact engine needs the pulse's kinks (at t = "
                             f"{', '.join(f'{x:g}' for x in motion.breakpoints)} s) on the output grid; "
                             "give a dt that divides them")
    cache = {} if cache is None else cache
    n1 = min(n - 1, max(1, int(math.ceil(_last_motion_time(motion) / dt - 1e-9))))
    if (dt, n1) not in cache:
        q = max(1, int(math.ceil(dt / interpolation_step(motion))))
        h = dt / q
        fine = np.asarray(motion.acceleration(np.arange(n1 * q + 1) * h), dtype=float)
        cache[dt, n1] = Segment(h, fine, q, first=max(0, int(math.floor(t_first / h))))
    segments = [cache[dt, n1]]
    if n1 < n - 1:
        segments.append(Segment(dt, np.asarray(motion.acceleration(t_out[n1:]), dtype=float), 1,
                                t_start=float(t_out[n1]), skip_first=True))
    return segments


def _simulate_exact(hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None,
                    t_out: np.ndarray, *, max_events: int = 0):
    """Outputs (n, len(OUTPUTS)) per unit mass, engaged (n,) or None, harvest (n,) [J/kg]
    or None, switches and events [(time [s], kind, new mode)]."""
    segments = input_segments(motion, t_out)
    if model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR):
        system = switched_system(hardware, model)
        first = segments[0]
        k = first.first
        slope = (first.ag[min(k + 1, len(first.ag) - 1)] - first.ag[k]) / first.h
        run = start_switched(system, float(first.ag[k]), slope, len(OUTPUTS))
        pieces = [propagate_switched(system, run, seg.ag, seg.h, t_start=seg.t_start, first=seg.first,
                                     stride=seg.stride, skip_first=seg.skip_first, step_at=seg.step_at,
                                     t_close=1e-12 * motion.max_step, history=True, max_events=max_events)
                  for seg in segments]
        return (np.concatenate([p[0] for p in pieces]), np.concatenate([p[1] for p in pieces]),
                np.concatenate([p[2] for p in pieces]), run.switches, run.events)
    system = state_space(hardware, model, zeta_d=zeta_d)
    X = np.zeros((1, system.A.shape[0]))
    peaks = np.zeros((1, len(OUTPUTS)))
    pieces = []
    for seg in segments:
        _, hist = propagate_linear(first_order_hold_many([system], seg.h), [system], X, seg.ag, stride=seg.stride,
                                   skip_first=seg.skip_first, step_at=seg.step_at, peaks=peaks, history=True)
        pieces.append(hist[0])
    return np.concatenate(pieces), None, None, 0, []


def _response_exact(hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None,
                    t_out: np.ndarray) -> Response:
    out, engaged, harvested, switches, _ = _simulate_exact(hardware, motion, model, zeta_d, t_out)
    if not np.all(np.isfinite(out)):
        raise NumericalError(f"{model.equations}: the response is not finite; check the hardware and motion")
    m = hardware.storey.mass
    f = out[:, 4] * m
    extra = _channels(model, out[:, 5] * m if model.flexible else None, harvested * m if engaged is not None else None,
                      out[:, 6] if model is ReducedModel.FLEXIBLE else None)
    return Response(
        t=t_out, u=out[:, 0], v=out[:, 1], a=out[:, 2], ag=np.asarray(motion.acceleration(t_out), dtype=float),
        frame_force=f, model=model.equations, engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f if model.is_damper else None, engaged=engaged, switches=switches, extra=extra,
    )


@dataclasses.dataclass(frozen=True)
class Case:
    """One reduced-model run of a batch: its hardware, model and output grid.

    Attributes:
        hardware: the storey and its device.
        model: the reduced model; None for the one that describes the hardware.
        zeta_d: added damping ratio of the comparison dampers [-].
        dt: output step [s] (peaks are taken on it); None for `default_step`.
        duration: simulated time [s]; None for `default_duration`.
    """

    hardware: Hardware
    model: ReducedModel | None = None
    zeta_d: float | None = None
    dt: float | None = None
    duration: float | None = None


def peak_responses(cases: list[Case], motion: GroundMotion, *, continuous: bool = False) -> np.ndarray:
    """Peaks over the output samples of many cases under one motion, computed together.

    All cases advance through the motion at once in compiled loops (linear models in
    parallel over the cores; the ratcheted pairs each with their located switches), by the
    exact engine of `simulate_reduced`, which gives the same peaks one case at a time.
    With `continuous`, peaks between the samples count too, to 1e-6 of themselves
    (`inerter.reduced.kernels.peak_substeps`); by default they are taken at the output samples (for a
    record, its own: PEER's convention).

    Returns:
        (N, 3): peak |u| [m], peak |u'' + ag| [m/s^2], peak |F| [N] (F1, or Fd of a damper).
    """
    rows = [OUTPUTS.index(k) for k in ("u", "total_acc", "frame_force")]
    resolved = []
    for case in cases:
        model = default_model(case.hardware) if case.model is None else ReducedModel(case.model)
        _check_model(case.hardware, model, case.zeta_d)
        resolved.append(model)
    grids: dict[tuple[float, int], list[Segment]] = {}
    shared: dict = {}
    plans = []
    for case in cases:
        key = _grid(case.hardware, motion, case.duration, case.dt)
        if key not in grids:
            grids[key] = input_segments(motion, np.arange(key[1]) * key[0], cache=shared)
        plans.append(grids[key])
    offsets = {}
    chunks = []
    total = 0
    for segments in grids.values():
        for seg in segments:
            if id(seg) not in offsets:
                offsets[id(seg)] = total
                chunks.append(seg.ag)
                total += len(seg.ag)
    ag_all = np.ascontiguousarray(np.concatenate(chunks)) if chunks else np.zeros(0)
    out = np.zeros((len(cases), 3))
    switching = [i for i, m in enumerate(resolved) if m in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR)]
    linear = sorted(set(range(len(cases))) - set(switching))
    by_size: dict[int, list[int]] = {}
    for i in linear:
        by_size.setdefault(_state_size(resolved[i]), []).append(i)
    for group in by_size.values():
        out[group] = _linear_peaks([cases[i] for i in group], [resolved[i] for i in group],
                                   [plans[i] for i in group], offsets, ag_all, rows, continuous)
    by_size = {}
    for i in switching:
        by_size.setdefault(_state_size(resolved[i]), []).append(i)
    for group in by_size.values():
        out[group] = _switched_peaks([cases[i] for i in group], [resolved[i] for i in group],
                                     [plans[i] for i in group], offsets, ag_all, motion, continuous)[:, rows]
    out[:, 2] *= np.array([c.hardware.storey.mass for c in cases])
    if not np.all(np.isfinite(out)):
        raise NumericalError("peak_responses: a response is not finite (it overflows); check the hardware and "
                             "the motion's amplitude")
    return out


def _state_size(model: ReducedModel) -> int:
    return {ReducedModel.FLEXIBLE: 4, ReducedModel.FLEXIBLE_PAIR: 4, ReducedModel.MAXWELL: 3}.get(model, 2)


def _linear_peaks(cases, models, plans, offsets, ag_all, rows, continuous) -> np.ndarray:
    """Peaks (N, len(rows)) per unit mass of linear cases with one state size (the kernels
    take 2 or 4 states: the Maxwell damper's 3 are padded with a state that stays zero)."""
    systems = [state_space(case.hardware, model, zeta_d=case.zeta_d) for case, model in zip(cases, models)]
    if systems[0].A.shape[0] == 3:
        systems = [system.padded(4) for system in systems]
    n = systems[0].A.shape[0]
    segs = [(j, seg) for j, segments in enumerate(plans) for seg in segments]
    rates = [fastest_rate(s) for s in systems] if continuous else None
    sub = np.array([peak_substeps(rates[j], seg.h) if continuous and seg.stride == 1 else 1 for j, seg in segs],
                   dtype=np.int64)
    by_h: dict[float, list[int]] = {}
    for s, (j, seg) in enumerate(segs):
        by_h.setdefault(seg.h / sub[s], []).append(s)
    phi = np.zeros((len(segs), n, n))
    g0 = np.zeros((len(segs), n))
    g1 = np.zeros((len(segs), n))
    for h, members in by_h.items():
        p, a, b = first_order_hold_many([systems[segs[s][0]] for s in members], h)
        phi[members], g0[members], g1[members] = p, a, b
    case_seg = np.zeros(len(cases) + 1, dtype=np.int64)
    for j, _ in segs:
        case_seg[j + 1] += 1
    C = np.array([s.C[rows] for s in systems])
    d = np.array([s.d[rows] for s in systems])
    live = np.flatnonzero(np.any(C != 0.0, axis=(0, 2)) | np.any(d != 0.0, axis=0))  # e.g. no force: bare
    peaks = np.zeros((len(cases), len(rows)))
    found = np.zeros((len(cases), len(live)))
    _linear_cases(phi, g0, g1, np.ascontiguousarray(C[:, live]), np.ascontiguousarray(d[:, live]),
                  np.array([offsets[id(seg)] for _, seg in segs], dtype=np.int64),
                  np.array([len(seg.ag) for _, seg in segs], dtype=np.int64),
                  np.array([seg.stride for _, seg in segs], dtype=np.int64),
                  np.array([seg.skip_first for _, seg in segs], dtype=np.bool_),
                  np.array([seg.step_at for _, seg in segs], dtype=np.int64),
                  np.array([seg.first for _, seg in segs], dtype=np.int64), sub,
                  np.cumsum(case_seg), ag_all, found)
    peaks[:, live] = found
    return peaks


def _switched_peaks(cases, models, plans, offsets, ag_all, motion, continuous) -> np.ndarray:
    """Peaks (N, len(OUTPUTS)) per unit mass of switched cases, in parallel over cases."""
    N = len(cases)
    systems = [switched_system(c.hardware, m) for c, m in zip(cases, models)]
    modal_data = [[modal(mode, what=s.what) for mode in s.modes] for s in systems]
    segs = [(j, seg) for j, segments in enumerate(plans) for seg in segments]
    n_sub = np.array([substeps(systems[j], seg.h, continuous=continuous and seg.stride == 1) for j, seg in segs],
                     dtype=np.int64)
    n = systems[0].modes[0].A.shape[0]
    phi = np.zeros((len(segs), 2, n, n))
    g0 = np.zeros((len(segs), 2, n))
    g1 = np.zeros((len(segs), 2, n))
    for mode in range(2):
        by_h: dict[float, list[int]] = {}
        for s, (j, seg) in enumerate(segs):
            by_h.setdefault(seg.h / n_sub[s], []).append(s)
        for hs, members in by_h.items():
            p, a, b = first_order_hold_many([systems[segs[s][0]].modes[mode] for s in members], hs)
            phi[members, mode], g0[members, mode], g1[members, mode] = p, a, b
    state0 = np.zeros((N, 4))  # [mode, sign u', sign u'', harvested]
    for j, segments in enumerate(plans):
        first = segments[0]
        k = first.first
        slope = (first.ag[min(k + 1, len(first.ag) - 1)] - first.ag[k]) / first.h
        state0[j] = start_switched(systems[j], float(first.ag[k]), slope, len(OUTPUTS)).state
    case_seg = np.zeros(N + 1, dtype=np.int64)
    for j, _ in segs:
        case_seg[j + 1] += 1
    stack = lambda f: np.ascontiguousarray([[f(j, mode) for mode in range(2)] for j in range(N)])  # noqa: E731
    peaks = np.zeros((N, len(OUTPUTS)))
    counters = np.zeros((N, 4), dtype=np.int64)
    _switched_cases(
        phi, g0, g1, stack(lambda j, m: modal_data[j][m].lam), stack(lambda j, m: modal_data[j][m].V),
        stack(lambda j, m: modal_data[j][m].W), stack(lambda j, m: modal_data[j][m].wb),
        stack(lambda j, m: systems[j].modes[m].A), stack(lambda j, m: systems[j].modes[m].b),
        stack(lambda j, m: systems[j].modes[m].C), stack(lambda j, m: systems[j].modes[m].d),
        np.ascontiguousarray([s.energy for s in systems]), np.ascontiguousarray([s.restart for s in systems]),
        np.array([s.restart_on_release for s in systems], dtype=np.bool_), n_sub,
        np.array([seg.h for _, seg in segs]), np.array([seg.t_start for _, seg in segs]),
        np.array([offsets[id(seg)] for _, seg in segs], dtype=np.int64),
        np.array([len(seg.ag) for _, seg in segs], dtype=np.int64),
        np.array([seg.stride for _, seg in segs], dtype=np.int64),
        np.array([seg.skip_first for _, seg in segs], dtype=np.bool_),
        np.array([seg.step_at for _, seg in segs], dtype=np.int64),
        np.array([seg.first for _, seg in segs], dtype=np.int64),
        np.cumsum(case_seg), 1e-12 * motion.max_step, ag_all, state0, peaks, counters, bool(continuous))
    for j in np.flatnonzero(counters[:, 2]):
        what = {1: "switching accumulates (Zeno behaviour)", 2: "u', u'' and u''' all vanish",
                3: "it chatters"}[int(counters[j, 2])]
        raise NumericalError(f"{systems[j].what}, T0 = {cases[j].hardware.T0:.6g} s: {what}; "
                             "the pair cannot be resolved there")
    return peaks


# ------------------------------------------------------------------ frequency domain

def frequency_response(
    hardware: Hardware, omega: np.ndarray, *, model: ReducedModel | None = None, zeta_d: float | None = None
) -> np.ndarray:
    """H(w) = U(w) / Ag(w) of a linear reduced model, (n,) complex [s^2].

    Eqs 49-50 (inerter on a flexible frame; kf -> inf gives eq 15 with damping), eq 51
    (Maxwell damper) and eq 28. `omega` is (n,) [rad/s].
    """
    if model is None:
        model = default_model(hardware)
    _check_model(hardware, model, zeta_d)
    if model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR):
        raise InputError(f"model '{model.value}': switches, so it has no frequency response; use the time domain")
    w = np.asarray(omega, dtype=float)
    storey = hardware.storey
    w0, zeta = storey.omega0, storey.damping_ratio
    base = w0**2 - w**2 + 2j * zeta * w0 * w
    if model is ReducedModel.DAMPER:
        denominator = base + 2j * zeta_d * w0 * w
    elif model is ReducedModel.MAXWELL:
        denominator = base + 2j * zeta_d * w0 * w * maxwell_transfer(hardware, zeta_d, w)  # eq 51
    else:
        denominator = base - hardware.sigma * w**2 * frame_transfer(hardware, w)  # eq 50
    return -1.0 / denominator


def simulate_frequency_domain(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    model: ReducedModel | None = None,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
    pad_factor: int = 8,
) -> Response:
    """u(t) of a linear model by FFT of the sampled ground motion through H(w) (eq 49).

    `duration` and `dt` [s] as in `simulate_reduced`; `zeta_d` [-] a damper's added damping
    ratio. The record is padded with zeros to `pad_factor` times its length so that the
    free vibration decays before it wraps around; without damping it never decays, and
    the wrap-around is an error of this method, not of the model.
    """
    if model is None:
        model = default_model(hardware)
    t = _time_grid(hardware, motion, duration, dt)
    step = t[1] - t[0]
    n_fft = 1 << int(math.ceil(math.log2(pad_factor * len(t))))
    ag_full = np.asarray(motion.acceleration(np.arange(n_fft) * step), dtype=float)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n_fft, step)
    h = frequency_response(hardware, omega, model=model, zeta_d=zeta_d)
    spectrum = np.fft.rfft(ag_full)
    n = len(t)
    u_full = np.fft.irfft(h * spectrum, n_fft)
    tail = np.max(np.abs(u_full[-max(n_fft // 20, 1):]))
    if tail > 1e-6 * np.max(np.abs(u_full)):
        raise NumericalError(
            f"frequency domain: the response has not died out within the padded window "
            f"({n_fft * step:.4g} s; at its end |u| is {tail / np.max(np.abs(u_full)):.1e} of the peak), so the "
            "FFT wraps it around; add damping (zeta > 0), or use the time domain"
        )
    u = u_full[:n]
    v = np.fft.irfft(1j * omega * h * spectrum, n_fft)[:n]
    a = np.fft.irfft(-(omega**2) * h * spectrum, n_fft)[:n]
    m = hardware.storey.mass
    if model.is_damper:
        w0 = hardware.storey.omega0
        force_h = 2.0 * zeta_d * w0 * m * 1j * omega * h
        if model is ReducedModel.MAXWELL:
            force_h = force_h * maxwell_transfer(hardware, zeta_d, omega)  # eq 51
    else:  # eq 38 in the frequency domain: F1 = M_R frame_transfer (-w^2 U)
        force_h = hardware.sigma * m * frame_transfer(hardware, omega) * (-(omega**2) * h)
    f = np.fft.irfft(force_h * spectrum, n_fft)[:n]
    return Response(
        t=t, u=u, v=v, a=a, ag=ag_full[:n], frame_force=f,
        model=model.frequency_equations,
        engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f if model.is_damper else None,
    )

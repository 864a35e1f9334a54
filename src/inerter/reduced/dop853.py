"""The DOP853 reference path of the reduced engine: scipy's 8th-order Runge-Kutta at a
relative tolerance of 1e-10, every switch of the ratcheted pair located as an event."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp
from tqdm import tqdm

from inerter.errors import NumericalError
from inerter.hardware.description import FrameKind, Hardware
from inerter.motions.records import Record
from inerter.motions.base import GroundMotion
from inerter.response import Engine, Response
from inerter.reduced.equations import ReducedModel, extra_channels, maxwell_time_constant, state_space
from inerter.sampling import first_motion_time

__all__ = ["Dop853System", "PROGRESS_PERIODS", "RTOL", "integrate", "simulate_dop853"]

RTOL = 1e-10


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


class Dop853System:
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


def integrate(system: Dop853System, t_out: np.ndarray, t_first: float, *, progress: bool = False):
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


# The longest span of one call of DOP853, in storey periods (`integrate`).
PROGRESS_PERIODS = 100


def _integrate_windows(system: Dop853System, t_out: np.ndarray, t_first: float, bar):
    """`integrate`'s work, advancing `bar` by the simulated time [s]."""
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


def _switch_state(system: Dop853System, t: float, y_event: np.ndarray, candidate: np.ndarray, was_engaged: bool,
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


def _disengaged(system: Dop853System, y: np.ndarray) -> np.ndarray:
    """The state of an idle pair: F1 = F1' = 0 on a flexible frame (eq 53)."""
    y = y.copy()
    if system.model is ReducedModel.FLEXIBLE_PAIR:
        y[2:] = 0.0
    return y


def _event(fun: Callable, direction: float) -> Callable:
    fun.terminal = True
    fun.direction = direction
    return fun


def _after_event(system: Dop853System, t: float, y: np.ndarray, *, zero_v: bool, zero_a: bool):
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


def simulate_dop853(hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None,
                    t_out: np.ndarray, *, progress: bool = False) -> Response:
    """The response of `model` (checked against `hardware` by the caller, `check_model`) at
    the times `t_out` ((n,) [s], from 0), integrated by DOP853 from rest at the motion's
    first significant time; with `progress`, a bar of the simulated time on stderr."""
    system = Dop853System(hardware, motion, model, zeta_d)
    states, engaged, switches, harvested, _ = integrate(system, t_out, first_motion_time(motion),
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
    extra = extra_channels(model, states[:, 3] * m if model.flexible else None,
                           harvested * m if system.switching else None, uf=uf)
    return Response(
        t=t_out, u=u, v=v, a=a, ag=ag, frame_force=f * m,
        model=model.equations, engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f * m if model.is_damper else None,
        engaged=engaged if system.switching else None,
        switches=switches, extra=extra,
    )

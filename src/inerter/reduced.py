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

import enum
import math
from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

from inerter.errors import InputError, NumericalError, check_positive
from inerter.hardware import Configuration, FrameKind, Hardware
from inerter.motions import GroundMotion, Record
from inerter.response import Engine, Response

__all__ = [
    "ReducedModel",
    "default_model",
    "frequency_response",
    "simulate_frequency_domain",
    "simulate_reduced",
]

RTOL = 1e-10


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


def default_duration(hardware: Hardware, motion: GroundMotion) -> float:
    """The motion plus 3 periods of the slowest mode, T0 sqrt(1 + sigma) [s]."""
    # Long enough for the free vibration after the motion to reach its peak: 3 periods
    # of the slowest mode, T0 sqrt(1 + sigma).
    sigma = hardware.sigma if hardware.configuration is not Configuration.OTHER else 0.0
    return motion.end_time + 3.0 * hardware.T0 * math.sqrt(1.0 + sigma)


def _time_grid(hardware: Hardware, motion: GroundMotion, duration: float | None, dt: float | None) -> np.ndarray:
    if duration is None:
        duration = default_duration(hardware, motion)
    duration = check_positive("duration", duration)
    if dt is None:
        dt = min(hardware.T0 / 200.0, motion.max_step)
    dt = check_positive("dt", dt)
    if dt > duration:
        raise InputError(f"dt = {dt:g} s: must not exceed the duration {duration:g} s")
    n = int(math.floor(duration / dt + 1e-9)) + 1
    if n > 20_000_001:
        raise InputError(f"dt = {dt:g} s: gives {n} samples over {duration:g} s; allowed up to 2e7")
    return np.arange(n) * dt


def _windows(motion: GroundMotion, t_end: float) -> list[tuple[float, float, float]]:
    """(start, end, max_step) pieces: fine steps only while the ground moves."""
    marks = {0.0, t_end}
    start = max(0.0, motion.start_time)
    end = min(t_end, motion.end_time)
    for mark in (start, end, *np.asarray(motion.breakpoints, dtype=float)):
        if 0.0 < mark < t_end:
            marks.add(float(mark))
    marks = sorted(marks)
    # A record's kinks must each be stepped on; a smooth analytic pulse only must not be
    # stepped over, the error control of the integrator does the rest.
    max_step = motion.max_step if isinstance(motion, Record) else (motion.end_time - motion.start_time) / 50.0
    out = []
    for a, b in zip(marks[:-1], marks[1:]):
        inside = b > start and a < end
        out.append((a, b, max_step if inside else np.inf))
    return out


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
    start = max(0.0, motion.start_time)
    grid = np.linspace(start, max(start, motion.end_time), 20001)
    significant = np.flatnonzero(np.abs(motion.acceleration(grid)) >= 1e-9 * motion.peak)
    return float(grid[max(significant[0] - 1, 0)]) if significant.size else start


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
            self.tau_d = 2.0 * zeta_d * self.w0 / self.kf_m if model is ReducedModel.MAXWELL else 0.0
        else:
            self.sigma = hardware.sigma
            self.lam2 = hardware.lambda_**2
            self.tau_f = hardware.tau_f
        self.switching = model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR)
        self.n_states = {ReducedModel.FLEXIBLE: 4, ReducedModel.FLEXIBLE_PAIR: 4, ReducedModel.MAXWELL: 3}.get(model, 2)

    def ag(self, t):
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
        a0_rate = -float(self.motion.jerk(t)) - 2.0 * self.zeta * self.w0 * a - self.w0**2 * y[1]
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


def _integrate(system: _System, t_out: np.ndarray, t_first: float):
    """Integrates from rest at t_first.

    Returns the states (n, n_states), eps (n,) bool, the number of switches, and the
    energy the switching chains have taken out up to each sample (n,) [J/kg].
    """
    n = len(t_out)
    states = np.zeros((n, system.n_states))
    engaged_out = np.ones(n, dtype=bool)
    y = np.zeros(system.n_states)
    t = t_first
    engaged = True
    switches = 0
    harvested = 0.0  # energy taken out by the switching chains, per unit mass
    harvested_out = np.zeros(n)
    directions = [0.0, 0.0]
    if system.switching:
        engaged, directions = _after_event(system, t, y, zero_v=True, zero_a=False)
    filled = int(np.searchsorted(t_out, t, side="right"))  # samples before t_first stay at rest
    t_end = t_out[-1]
    scale_u = max(system.motion.peak / system.w0**2, 1e-30)
    atol = np.array([scale_u, scale_u * system.w0, scale_u * system.w0**2, scale_u * system.w0**3])[: system.n_states] * 1e-12
    last_event_t = -np.inf
    close_events = 0
    for _, w_end, max_step in _windows(system.motion, t_end):
        if w_end <= t:
            continue
        while t < w_end:
            events = []
            if system.switching:
                events = [_event(lambda tt, yy: yy[1], directions[0]),
                          _event(lambda tt, yy, e=engaged: system.accel(tt, yy, e), directions[1])]
            mask = (t_out > t) & (t_out <= w_end)
            if filled == 0 and t_out[0] == t:
                mask[0] = True
            t_eval = t_out[mask]
            if not t_eval.size or t_eval[-1] < w_end:
                t_eval = np.append(t_eval, w_end)  # the state where the window ends
            sol = solve_ivp(
                lambda tt, yy, e=engaged: system.rhs(tt, yy, e),
                (t, w_end), y, method="DOP853", t_eval=t_eval, rtol=RTOL, atol=atol,
                max_step=max_step, events=events or None,
            )
            if sol.status == -1:
                raise NumericalError(
                    f"{system.model.equations}: the integrator failed at t = {sol.t[-1]:.6g} s "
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
                if t_event - last_event_t < 1e-12 * system.motion.max_step:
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
                engaged, directions = _after_event(system, t_event, candidate, zero_v=which == 0, zero_a=which == 1)
                y = candidate if engaged else _disengaged(system, y_event)
                # The idealisation's harvest: what a chain holds when it lets go, less what
                # it must hold when it takes hold again (its flywheels turning with the rack).
                released = was_engaged and (restarts or not engaged)
                taken = engaged and (restarts or not was_engaged)
                if released:
                    harvested += system.chain_energy(t_event, y_event)
                if taken:
                    harvested -= system.chain_energy(t_event, y)
                switches += released or taken
                t = t_event
            else:
                y = y_steps[:, -1].copy()
                t = w_end
    if filled != n:
        raise NumericalError(f"{system.model.equations}: filled {filled} of {n} samples; report this as a bug")
    return states, engaged_out, switches, harvested_out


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


def simulate_reduced(
    hardware: Hardware,
    motion: GroundMotion,
    model: ReducedModel | None = None,
    *,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
) -> Response:
    """The response of a reduced model in the time domain.

    Args:
        hardware: the storey and its device; sigma, lambda, tau_f come from it.
        motion: the ground motion.
        model: which equations; by default the one that describes `hardware`.
        zeta_d: added damping ratio of the comparison dampers ('damper', 'maxwell') [-].
        duration: simulated time [s]; by default the motion plus 3 periods T0 sqrt(1+sigma).
        dt: output sampling step [s] (the integration is adaptive); by default
            min(T0/200, the motion's own step).

    Returns:
        A Response sampled at t = 0, dt, 2 dt, ...
    """
    if model is None:
        model = default_model(hardware)
    _check_model(hardware, model, zeta_d)
    t_out = _time_grid(hardware, motion, duration, dt)
    system = _System(hardware, motion, model, zeta_d)
    states, engaged, switches, harvested = _integrate(system, t_out, _first_motion_time(motion))
    m = system.m
    u, v = states[:, 0], states[:, 1]
    a = system.accel(t_out, states.T, engaged) * np.ones(len(t_out))
    f = system.frame_force(t_out, states.T, engaged) * np.ones(len(t_out))
    ag = np.asarray(motion.acceleration(t_out), dtype=float)
    if not np.all(np.isfinite(states)):
        raise NumericalError(f"{model.equations}: the response is not finite; check the hardware and motion")
    extra = {}
    if model in (ReducedModel.FLEXIBLE, ReducedModel.FLEXIBLE_PAIR):
        extra["F1_rate [N/s]"] = states[:, 3] * m
    if system.switching:
        extra["harvested_energy [J]"] = harvested * m
    return Response(
        t=t_out, u=u, v=v, a=a, ag=ag, frame_force=f * m,
        model=model.equations, engine=Engine.REDUCED, hardware=hardware.name, motion=motion.label,
        damper_force=f * m if model.is_damper else None,
        engaged=engaged if system.switching else None,
        switches=switches, extra=extra,
    )


# ------------------------------------------------------------------ frequency domain

def frequency_response(
    hardware: Hardware, omega: np.ndarray, model: ReducedModel | None = None, *, zeta_d: float | None = None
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
        tau = 2.0 * zeta_d * w0 * storey.mass / hardware.frame.stiffness  # eq 46
        denominator = base + 2j * zeta_d * w0 * w / (1.0 + 1j * w * tau)  # eq 51
    else:
        sigma, lam, tau_f = hardware.sigma, hardware.lambda_, hardware.tau_f
        denominator = base - sigma * w**2 * (1.0 + 1j * w * tau_f) / (1.0 + 1j * w * tau_f - lam**2 * w**2)  # eq 50
    return -1.0 / denominator


def simulate_frequency_domain(
    hardware: Hardware,
    motion: GroundMotion,
    model: ReducedModel | None = None,
    *,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
    pad_factor: int = 8,
) -> Response:
    """u(t) of a linear model by FFT of the sampled ground motion through H(w) (eq 49).

    The record is padded with zeros to `pad_factor` times its length so that the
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
    h = frequency_response(hardware, omega, model, zeta_d=zeta_d)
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
            force_h = force_h / (1.0 + 1j * omega * 2.0 * zeta_d * w0 * m / hardware.frame.stiffness)
    else:
        sigma, lam, tau_f = hardware.sigma, hardware.lambda_, hardware.tau_f
        # eq 38 in the frequency domain: F1 = M_R (1 + i w tau_f) / (1 + i w tau_f - lambda^2 w^2) (-w^2 U)
        force_h = sigma * m * (1.0 + 1j * omega * tau_f) / (1.0 + 1j * omega * tau_f - lam**2 * omega**2) * (-(omega**2) * h)
    f = np.fft.irfft(force_h * spectrum, n_fft)[:n]
    return Response(
        t=t, u=u, v=v, a=a, ag=ag_full[:n], frame_force=f,
        model=model.frequency_equations,
        engine=Engine.REDUCED, hardware=hardware.name, motion=motion.label,
        damper_force=f if model.is_damper else None,
    )

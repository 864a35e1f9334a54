"""The paper's reduced models against independent truth: closed forms, a second
formulation, the frequency domain, limits and energy balance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson, solve_ivp

from conftest import DATA
from inerter.constants import G
from inerter.hardware.design import design
from inerter.errors import InputError
from inerter.hardware.description import Hardware
from inerter.motions.records import load_at2
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse, SinePulse
from inerter.reduced.simulate import simulate_reduced
from inerter.reduced.frequency import frequency_response, simulate_frequency_domain
from inerter.reduced.equations import ReducedModel, frame_transfer, maxwell_time_constant, maxwell_transfer



def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| over the peak of b."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def _input_energy(r) -> np.ndarray:
    """W_in(t) = -int m ag u' dt per unit mass [J/kg], by Simpson's rule on the samples."""
    return cumulative_simpson(-r.ag * r.v, x=r.t, initial=0.0)


# ------------------------------------------------------------------ closed forms

@pytest.mark.parametrize("sigma", [0.0, 0.5, 1.0, 2.0])
def test_single_inerter_matches_closed_form_one_sine_response(sigma):
    # Undamped (1 + sigma) u'' + w0^2 u = -ap sin(W t) on [0, Tp], then free vibration.
    ap, Tp, T0 = 0.5 * G, 0.5, 1.0
    hw = design(T0, sigma)
    r = simulate_reduced(hw, SinePulse(ap, Tp), duration=3.0, dt=1e-3)
    w = 2 * math.pi / T0 / math.sqrt(1 + sigma)
    W = 2 * math.pi / Tp
    A = ap / (1 + sigma)
    t = r.t
    c = -A / (w**2 - W**2)
    u_in = c * (np.sin(W * t) - W / w * np.sin(w * t))
    v_in = c * (W * np.cos(W * t) - W * np.cos(w * t))
    a_in = c * (-(W**2) * np.sin(W * t) + W * w * np.sin(w * t))
    uT = c * (np.sin(W * Tp) - W / w * np.sin(w * Tp))
    vT = c * (W * np.cos(W * Tp) - W * np.cos(w * Tp))
    s = t - Tp
    u_free = uT * np.cos(w * s) + vT / w * np.sin(w * s)
    u = np.where(t <= Tp, u_in, u_free)
    a = np.where(t <= Tp, a_in, -(w**2) * u_free)  # u'' of the closed form, differentiated by hand
    assert _rel(r.u, u) < 1e-8
    assert _rel(r.v[t <= Tp], v_in[t <= Tp]) < 1e-8
    assert _rel(r.a, a) < 1e-8  # measured <= 1.8e-10
    # eq 24: F1 = sigma m u'', with u'' of the closed form (not the engine's own u'')
    if sigma == 0.0:
        assert np.max(np.abs(r.frame_force)) == 0.0
    else:
        assert _rel(r.frame_force, sigma * hw.storey.mass * a) < 1e-8


def test_viscous_damper_matches_damped_free_vibration_closed_form():
    zeta_d, T0, ap, Tp = 0.2, 1.0, 0.3 * G, 0.25
    hw = design(T0, 0.0)
    r = simulate_reduced(hw, SinePulse(ap, Tp), model=ReducedModel.DAMPER, zeta_d=zeta_d, duration=4.0, dt=1e-3)
    w0 = 2 * math.pi / T0
    wd = w0 * math.sqrt(1 - zeta_d**2)
    i = int(np.searchsorted(r.t, Tp))
    t0, u0, v0 = r.t[i], r.u[i], r.v[i]
    s = r.t[i:] - t0
    b = (v0 + zeta_d * w0 * u0) / wd
    decay = np.exp(-zeta_d * w0 * s)
    u = decay * (u0 * np.cos(wd * s) + b * np.sin(wd * s))
    v = decay * ((wd * b - zeta_d * w0 * u0) * np.cos(wd * s) - (zeta_d * w0 * b + wd * u0) * np.sin(wd * s))
    assert _rel(r.u[i:], u) < 1e-8
    assert _rel(r.v[i:], v) < 1e-8
    # eq 28: Fd = 2 zeta_d w0 m u', with u' of the closed form (not the engine's own u')
    assert _rel(r.damper_force[i:], 2 * zeta_d * w0 * hw.storey.mass * v) < 1e-8


# ------------------------------------------------------------- second formulation

def _two_dof(hw: Hardware, motion, t: np.ndarray) -> np.ndarray:
    """eqs 31-35 written in the rack travel w = u - uf instead of F1 (no ag' needed):
    M_R w'' = F1 = kf (u - w) + cf (u' - w'),  m u'' + c u' + k u = -m ag - F1."""
    m, k, c = hw.storey.mass, hw.storey.stiffness, hw.storey.damping
    kf, cf, MR = hw.frame.stiffness, hw.frame.damping, hw.rotational_mass

    def f(tt, y):
        u, v, w, wv = y
        force = kf * (u - w) + cf * (v - wv)
        return [v, (-m * float(motion.acceleration(tt)) - c * v - k * u - force) / m, wv, force / MR]

    sol = solve_ivp(f, (0, t[-1]), [0, 0, 0, 0], t_eval=t, method="DOP853", rtol=1e-11, atol=1e-14,
                    max_step=motion.max_step)
    return sol.y


@pytest.mark.parametrize("lam,tau,sigma", [(0.01, 0.01, 1.0), (0.04, 0.001, 0.5), (0.02, 0.0, 1.0)])
def test_flexible_frame_eq38_matches_two_dof_rack_travel_formulation(lam, tau, sigma):
    hw = design(1.0, sigma, zeta=0.02, lambda_ratio=lam, tau_ratio=tau)
    motion = AntisymmetricRickerPulse(0.4 * G, 0.6, 2.0)
    r = simulate_reduced(hw, motion, duration=6.0, dt=2e-3)
    u, v, w, wv = _two_dof(hw, motion, r.t)
    assert _rel(r.u, u) < 1e-7
    force = hw.frame.stiffness * (u - w) + hw.frame.damping * (v - wv)
    assert _rel(r.frame_force, force) < 1e-6


# --------------------------------------------------------------- frequency domain

@pytest.mark.parametrize(
    "kwargs,model,zeta_d",
    [
        (dict(sigma=1.0, zeta=0.05), None, None),
        (dict(sigma=0.5, zeta=0.05, lambda_ratio=0.02, tau_ratio=0.01), None, None),
        (dict(sigma=1.0, zeta=0.05, lambda_ratio=0.04, tau_ratio=0.001), None, None),
        (dict(sigma=0.0, zeta=0.02), ReducedModel.DAMPER, 0.1),
        (dict(sigma=1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01), ReducedModel.MAXWELL, 0.3),
    ],
)
def test_frequency_domain_matches_time_domain(kwargs, model, zeta_d):
    hw = design(1.0, **kwargs)
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    td = simulate_reduced(hw, motion, model=model, zeta_d=zeta_d, duration=8.0, dt=2e-3)
    fd = simulate_frequency_domain(hw, motion, model=model, zeta_d=zeta_d, duration=8.0, dt=2e-3, pad_factor=16)
    # The FFT interpolates the pulse's samples band-limited, which for a smooth pulse is as
    # exact as the time domain's own: measured <= 2.7e-9 in every channel, at dt = 2 ms as
    # at 1 ms (the sampling is not what limits it).
    assert _rel(fd.u, td.u) < 1e-8
    assert _rel(fd.total_acc, td.total_acc) < 1e-8
    assert _rel(fd.frame_force, td.frame_force) < 1e-8


def test_frequency_response_of_rigid_frame_has_eq15s_static_resonant_and_inertial_limits():
    sigma, zeta = 1.0, 0.02
    hw = design(1.0, sigma, zeta=zeta)
    w0 = hw.storey.omega0
    wn = w0 / math.sqrt(1 + sigma)  # eq 15: the inerter lengthens the period by sqrt(1 + sigma)
    h0, hn, high = frequency_response(hw, np.array([0.0, wn, 1e6 * w0]))
    assert h0 == pytest.approx(-1 / w0**2, rel=1e-12)  # static: the storey's spring alone
    assert abs(hn.real) < 1e-12 * abs(hn)  # 90 deg out of phase at the lengthened period ...
    assert abs(hn) == pytest.approx(1 / (2 * zeta * w0 * wn), rel=1e-12)  # ... where only damping resists
    assert high * (1e6 * w0) ** 2 == pytest.approx(1 / (1 + sigma), rel=1e-6)  # fast: the mass m + M_R
    # the resonance peak, on a fine grid, where a damped oscillator of ratio zeta / sqrt(1 + sigma) has it
    w = np.linspace(0.5 * wn, 1.5 * wn, 200_001)
    peak = w[np.argmax(np.abs(frequency_response(hw, w)))]
    assert peak == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2 / (1 + sigma)), rel=1e-7)


def _two_dof_frequency_response(hw: Hardware, omega: np.ndarray) -> np.ndarray:
    """U / Ag of eqs 31-35 in the rack travel w (as `_two_dof`), by solving the 4x4 system
    (i omega - A) x = b at each frequency: no eq 50."""
    m, k, c = hw.storey.mass, hw.storey.stiffness, hw.storey.damping
    kf, cf, MR = hw.frame.stiffness, hw.frame.damping, hw.rotational_mass
    A = np.array([[0.0, 1.0, 0.0, 0.0],
                  [-(k + kf) / m, -(c + cf) / m, kf / m, cf / m],
                  [0.0, 0.0, 0.0, 1.0],
                  [kf / MR, cf / MR, -kf / MR, -cf / MR]])
    b = np.array([0.0, -1.0, 0.0, 0.0])
    return np.array([np.linalg.solve(1j * x * np.eye(4) - A, b)[0] for x in omega])


@pytest.mark.parametrize("lam,tau,sigma", [(0.01, 0.01, 1.0), (0.04, 0.001, 0.5), (0.02, 0.0, 1.0)])
def test_flexible_frame_eq50_matches_the_two_dof_system_solved_at_each_frequency(lam, tau, sigma):
    hw = design(1.0, sigma, zeta=0.02, lambda_ratio=lam, tau_ratio=tau)
    w = np.geomspace(0.01, 30.0, 500) / hw.lambda_
    expected = _two_dof_frequency_response(hw, w)
    assert np.max(np.abs(frequency_response(hw, w) - expected) / np.abs(expected)) < 1e-9  # measured <= 1.2e-12


def test_undamped_frame_and_flywheels_are_a_tuned_absorber_at_one_over_lambda():
    # M_R on the spring kf has the frequency sqrt(kf / M_R) = 1 / lambda (eq 39): there the
    # branch holds the storey still; far above it the spring isolates the flywheels.
    hw = design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.0)
    h0 = abs(frequency_response(hw, np.array([0.0]))[0])
    near = frequency_response(hw, np.array([1 - 1e-6, 1 + 1e-6]) / hw.lambda_)
    assert np.all(np.abs(near) < 1e-6 * h0)  # measured 3.2e-8
    fast = 1e3 / hw.lambda_
    assert frequency_response(hw, np.array([fast]))[0] * fast**2 == pytest.approx(1.0, rel=1e-5)  # m alone


# ------------------------------------------------------------------------ limits

def test_stiff_frame_recovers_eq15_as_its_departure_falls_like_lambda_squared():
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    rigid = simulate_reduced(design(1.0, 1.0, zeta=0.02), motion, duration=5.0, dt=1e-3)
    errors = []
    for lam in (1e-2, 3e-3, 1e-3):
        flex = simulate_reduced(design(1.0, 1.0, zeta=0.02, lambda_ratio=lam, tau_ratio=0.0), motion,
                                duration=5.0, dt=1e-3)
        errors.append(_rel(flex.u, rigid.u))
    # The departure falls as the frame stiffens, like lambda^2 (kf = M_R / lambda^2).
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-4
    assert errors[0] / errors[2] > 30


def test_the_frame_transfer_is_one_at_rest_and_on_a_rigid_frame_and_amplifies_at_the_frame_mode():
    flexible = design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.01)
    w_frame = 1.0 / flexible.lambda_  # eq 41: the frame mode, 1 + i w tau_f - lambda^2 w^2 = i w tau_f there
    w = np.array([0.0, 0.1, w_frame])
    transfer = frame_transfer(flexible, w)
    assert transfer[0] == 1.0
    assert transfer[2] == pytest.approx((1.0 + 1j * w_frame * flexible.tau_f) / (1j * w_frame * flexible.tau_f))
    assert abs(transfer[2]) == pytest.approx(math.sqrt(5.0))  # tau_f / lambda = 1/2: sqrt(1 + 1/4) / (1/2)
    np.testing.assert_array_equal(frame_transfer(design(1.0, 1.0), w), np.ones(3))  # rigid: lambda = tau_f = 0
    tau = maxwell_time_constant(flexible, 0.2)
    assert maxwell_transfer(flexible, 0.2, np.array([1.0 / tau]))[0] == pytest.approx(1.0 / (1.0 + 1j))


def test_stiff_frame_maxwell_damper_recovers_viscous_damper():
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    viscous = simulate_reduced(design(1.0, 0.0, zeta=0.02), motion, model=ReducedModel.DAMPER, zeta_d=0.2,
                               duration=5.0, dt=1e-3)
    maxwell = simulate_reduced(design(1.0, 1.0, zeta=0.02, lambda_ratio=1e-3), motion, model=ReducedModel.MAXWELL,
                               zeta_d=0.2, duration=5.0, dt=1e-3)
    assert _rel(maxwell.u, viscous.u) < 1e-3


@pytest.mark.parametrize("sigma", [0.5, 1.0])
def test_flexible_pair_with_frame_damping_converges_to_rigid_pair_like_lambda_squared(sigma):
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    rigid = simulate_reduced(design(1.0, sigma, pair=True), motion, duration=4.0, dt=1e-3)
    errors = [
        _rel(simulate_reduced(design(1.0, sigma, pair=True, lambda_ratio=lam, tau_ratio=lam), motion,
                              duration=4.0, dt=1e-3).u, rigid.u)
        for lam in (1e-3, 1e-4)
    ]
    assert errors[1] < 2e-6
    assert errors[0] / errors[1] > 50  # ~100 for lambda^2


@pytest.mark.parametrize("sigma", [0.5, 1.0])
def test_flexible_pair_on_undamped_frame_converges_to_rigid_pair_as_the_frame_stiffens(sigma):
    # With cf = 0 every engagement from a relaxed frame rings the frame at ~1/lambda and the
    # ringing never decays, yet the pair converges to eqs 26-27, slower than lambda^2: a
    # chain that lets go where u'' = a0 - F1/m crosses zero restarts with u'' = a0, whose
    # sign (not that of the jerk) decides eq 52. Deciding it by the jerk there, as an
    # earlier version did, released chains early and kept peak u ~50 % off at any stiffness.
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    rigid = simulate_reduced(design(1.0, sigma, pair=True), motion, duration=4.0, dt=1e-3)
    errors = [
        _rel(simulate_reduced(design(1.0, sigma, pair=True, lambda_ratio=lam, tau_ratio=0.0), motion,
                              duration=4.0, dt=1e-3).u, rigid.u)
        for lam in (1e-2, 1e-3, 1e-4)
    ]
    # measured: 5.0e-2, 3.3e-3, 1.5e-4 for sigma = 0.5; 0.22, 0.066, 0.020 for sigma = 1
    # (and 2.6e-3 at lambda/T0 = 1e-5, where restarts cascade by the thousand)
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < errors[0] / 10
    assert errors[2] > errors[0] / 1e4  # slower than lambda^2, which gains 1e4 over two decades


# ------------------------------------------------------------------ energy balance

@pytest.mark.parametrize("sigma", [0.5, 1.0])
def test_single_inerter_undamped_conserves_energy(sigma):
    hw = design(1.0, sigma)
    r = simulate_reduced(hw, RickerPulse(0.5 * G, 0.5, 1.5), duration=5.0, dt=5e-4)
    w0 = hw.storey.omega0
    stored = 0.5 * (1 + sigma) * r.v**2 + 0.5 * w0**2 * r.u**2  # per unit mass
    w_in = _input_energy(r)
    assert np.max(np.abs(stored - w_in)) < 1e-6 * np.max(np.abs(w_in))


def test_flexible_frame_undamped_conserves_energy():
    hw = design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.0)
    r = simulate_reduced(hw, RickerPulse(0.5 * G, 0.5, 1.5), duration=5.0, dt=2e-4)
    m, kf = hw.storey.mass, hw.frame.stiffness
    uf = r.frame_force / kf
    uf_rate = r["F1_rate"] / kf
    stored = 0.5 * r.v**2 + 0.5 * hw.storey.omega0**2 * r.u**2 + (
        0.5 * hw.rotational_mass * (r.v - uf_rate) ** 2 + 0.5 * kf * uf**2) / m
    w_in = _input_energy(r)
    assert np.max(np.abs(stored - w_in)) < 1e-6 * np.max(np.abs(w_in))


@pytest.mark.parametrize("lam", [None, 0.02])
def test_ratcheted_pair_energy_balance_closes_with_harvest(lam):
    hw = design(1.0, 1.0, pair=True, lambda_ratio=lam, tau_ratio=None if lam is None else 0.0)
    r = simulate_reduced(hw, SinePulse(0.5 * G, 0.5), duration=5.0, dt=2e-4)
    m = hw.storey.mass
    structure = 0.5 * r.v**2 + 0.5 * hw.storey.omega0**2 * r.u**2
    if lam is None:
        chain = np.where(r.engaged, 0.5 * hw.sigma * r.v**2, 0.0)
    else:
        kf = hw.frame.stiffness
        uf, uf_rate = r.frame_force / kf, r["F1_rate"] / kf
        chain = np.where(r.engaged, 0.5 * hw.rotational_mass * (r.v - uf_rate) ** 2 + 0.5 * kf * uf**2, 0.0) / m
    harvested = r["harvested_energy"] / m
    w_in = _input_energy(r)
    # Simpson's rule across the kinks of u' at the switches limits this check to ~1e-6.
    assert np.max(np.abs(structure + chain + harvested - w_in)) < 1e-5 * np.max(np.abs(w_in))
    assert harvested[-1] > 0.3 * w_in[-1]  # the pair does take energy out (Fig. 4 right decays)


# ------------------------------------------------------------------ ratcheted pair

@pytest.mark.parametrize(
    "motion",
    [SinePulse(0.5 * G, 0.5), RickerPulse(0.5 * G, 0.5, 1.5), AntisymmetricRickerPulse(0.3 * G, 1.0, 3.0)],
)
def test_ratcheted_pair_force_never_drives_the_storey(motion):
    # The paper's claim for eqs 26-27: the force of the chains on the storey, -F1,
    # never has the sign of u'.
    hw = design(1.0, 1.0, zeta=0.02, pair=True)
    r = simulate_reduced(hw, motion, dt=1e-3)
    power_on_storey = -r.frame_force * r.v
    assert np.max(power_on_storey) <= 1e-9 * np.max(np.abs(r.frame_force)) * np.max(np.abs(r.v))
    assert r.switches > 2


def test_flexible_pair_frame_rebound_can_drive_the_storey():
    # A finding: on a flexible frame, eqs 52-53 keep a chain engaged while u' u'' >= 0,
    # and the frame's elastic rebound can then push the storey along its motion.
    hw = design(1.0, 1.0, zeta=0.02, pair=True, lambda_ratio=0.02, tau_ratio=0.01)
    r = simulate_reduced(hw, SinePulse(0.5 * G, 0.5), dt=1e-3)
    power_on_storey = -r.frame_force * r.v
    assert np.max(power_on_storey) > 0.01 * np.max(np.abs(r.frame_force)) * np.max(np.abs(r.v))
    assert np.all(r.engaged[power_on_storey > 0])  # it happens while engaged, as eq 52 allows


def test_ratcheted_pair_obeys_eq27_at_every_sample():
    hw = design(1.0, 1.0, zeta=0.05, pair=True)
    r = simulate_reduced(hw, AntisymmetricRickerPulse(0.4 * G, 0.8, 2.5), dt=1e-3)
    w0 = hw.storey.omega0
    a0 = -r.ag - 2 * 0.05 * w0 * r.v - w0**2 * r.u
    decided = np.abs(r.v * a0) > 1e-9 * np.max(np.abs(r.v * a0))
    assert np.all(r.engaged[decided] == (r.v * a0 >= 0)[decided])
    # eq 26 on the trajectory: u'' from the samples of u' by a five-point stencil (error
    # h^4 |u^(5)| / 30, ~1e-9 of the peak here), three samples clear of every switch
    h = r.t[1] - r.t[0]
    k = np.arange(2, len(r.t) - 2)
    rate = (r.v[k - 2] - 8 * r.v[k - 1] + 8 * r.v[k + 1] - r.v[k + 2]) / (12 * h)
    switch = np.flatnonzero(np.diff(r.engaged.astype(int)))
    clear = np.all(np.abs(k[:, None] - switch[None, :]) > 3, axis=1)
    assert switch.size > 10 and np.mean(clear) > 0.9
    residual = (1 + hw.sigma * r.engaged[k]) * rate - a0[k]
    assert np.max(np.abs(residual[clear])) < 1e-8 * np.max(np.abs(a0))  # measured 6.5e-10
    assert np.max(np.abs(rate - r.a[k])[clear]) < 1e-8 * np.max(np.abs(r.a))  # the u'' channel is u''


def test_ratcheted_pair_switching_converges_without_chattering(monkeypatch):
    # Located events: the switch count does not grow as the integrator's tolerance tightens,
    # and the exact engine (switches located to 1e-15 of a step) finds the same ones.
    import inerter.reduced.dop853

    hw = design(1.0, 1.0, pair=True)
    motion = SinePulse(0.5 * G, 0.5)
    runs = []
    for rtol in (1e-7, 1e-12):
        monkeypatch.setattr(inerter.reduced.dop853, "RTOL", rtol)
        runs.append(simulate_reduced(hw, motion, duration=4.0, dt=1e-3, method=Method.DOP853))
    exact = simulate_reduced(hw, motion, duration=4.0, dt=1e-3)
    assert runs[0].switches == runs[1].switches == exact.switches
    assert exact.switches < 4 * 4 * 2  # at most a few per half cycle over 4 s at T ~ 1 s
    assert _rel(runs[1].u, exact.u) < 1e-9


def test_flexible_pair_counts_frame_force_restarts():
    # Read literally, eqs 52-53 zero and restart F1 whenever u'' crosses zero while u'
    # keeps its sign: there are more switches than on the rigid frame.
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    rigid = simulate_reduced(design(1.0, 1.0, pair=True), motion, duration=4.0)
    flexible = simulate_reduced(design(1.0, 1.0, pair=True, lambda_ratio=0.01, tau_ratio=0.0), motion, duration=4.0)
    assert flexible.switches > rigid.switches


# ------------------------------------------------------------------------ records

def test_single_inerter_runs_on_pacoima_record_and_conserves_energy():
    record = load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2")
    hw = design(1.0, 1.0)
    r = simulate_reduced(hw, record, duration=12.0, dt=record.time_step / 4)
    stored = 0.5 * 2.0 * r.v**2 + 0.5 * hw.storey.omega0**2 * r.u**2
    w_in = _input_energy(r)
    assert np.max(np.abs(stored - w_in)) < 1e-5 * np.max(np.abs(w_in))
    assert np.max(np.abs(r.ag)) == pytest.approx(record.peak, rel=1e-12)


# ------------------------------------------------------------------------ input

def test_damper_model_without_zeta_d_is_an_input_error():
    with pytest.raises(InputError, match="zeta_d"):
        simulate_reduced(design(1.0, 0.0), SinePulse(1.0, 0.5), model=ReducedModel.DAMPER)


def test_pair_model_on_single_chain_is_an_input_error():
    with pytest.raises(InputError, match="model 'pair'"):
        simulate_reduced(design(1.0, 1.0), SinePulse(1.0, 0.5), model=ReducedModel.PAIR)


def test_maxwell_needs_flexible_frame():
    with pytest.raises(InputError, match="flexible frame"):
        simulate_reduced(design(1.0, 1.0), SinePulse(1.0, 0.5), model=ReducedModel.MAXWELL, zeta_d=0.1)


def test_pair_has_no_frequency_response():
    with pytest.raises(InputError, match="switches"):
        frequency_response(design(1.0, 1.0, pair=True), np.ones(3))


# --------------------------------------------- the exact engine against DOP853

from inerter.motions.records import Record  # noqa: E402
from inerter.reduced.dop853 import Dop853System, integrate  # noqa: E402
from inerter.reduced.exact import exact_outputs  # noqa: E402
from inerter.sampling import first_motion_time, time_grid  # noqa: E402
from inerter.reduced.simulate import Method

ELCENTRO = load_at2(DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2")
# its first 8 s: the strong part, starting and ending away from zero (0.001 g, -0.036 g)
# El Centro's first 1.6 s: it starts at 2 % of its own peak and ends at 75 % of it, so a step
# at either end is there for the engines to handle alike.
ELCENTRO_START = Record("ELC180-1.6s", ELCENTRO.time_step, ELCENTRO.samples[:161])

MODELS = {
    "bare": (lambda: design(1.0, 0.0, zeta=0.05), None, None),
    "single": (lambda: design(1.0, 1.0, zeta=0.02), None, None),
    "damper": (lambda: design(1.0, 0.0, zeta=0.02), ReducedModel.DAMPER, 0.2),
    "pair": (lambda: design(1.0, 1.0, zeta=0.02, pair=True), None, None),
    "flexible": (lambda: design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01), None, None),
    "maxwell": (lambda: design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01), ReducedModel.MAXWELL, 0.2),
    "flexible-pair": (lambda: design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, pair=True), None,
                      None),
}
CHANNELS = ("u", "v", "total_acc", "frame_force")


def _departure(a, b) -> dict[str, float]:
    return {k: float(np.max(np.abs(getattr(a, k) - getattr(b, k))) / np.max(np.abs(getattr(b, k))))
            for k in CHANNELS if np.max(np.abs(getattr(b, k))) > 0}


@pytest.mark.parametrize("motion", [RickerPulse(0.5 * G, 0.5, 1.5), SinePulse(0.5 * G, 0.5)], ids=["ricker", "sine"])
@pytest.mark.parametrize("name", list(MODELS))
def test_exact_engine_matches_dop853_to_1e9_of_peak_on_pulses(name, motion):
    make, model, zeta_d = MODELS[name]
    hw = make()
    duration = motion.end_time + hw.T0  # the pulse and a period of free vibration after it
    exact = simulate_reduced(hw, motion, model=model, zeta_d=zeta_d, duration=duration)
    check = simulate_reduced(hw, motion, model=model, zeta_d=zeta_d, method=Method.DOP853, duration=duration)
    departure = _departure(exact, check)
    # measured: <= 1.0e-9 in u, u', F; total acceleration <= 2.2e-9 of its peak, which is
    # below the ground's (the pulse's interpolation, 1e-9 of ap, is the larger part of it)
    assert max(departure[k] for k in departure if k != "total_acc") < 1e-9, departure
    assert departure["total_acc"] < 1e-9 * np.max(np.abs(check.ag)) / np.max(np.abs(check.total_acc)) * 2.5
    assert exact.switches == check.switches or name == "flexible-pair"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["bare", "single", "damper", "pair"])
def test_exact_engine_matches_dop853_to_1e9_of_peak_on_el_centro(name):
    # its strong motion, the first 15 s (the peak is at 2.2 s; DOP853 steps on each of the
    # 1500 samples, where the whole record's 5372 took 8-14 s a model)
    make, model, zeta_d = MODELS[name]
    hw = make()
    strong = Record("ELC180-15s", ELCENTRO.time_step, ELCENTRO.samples[:1501])
    assert strong.peak == ELCENTRO.peak
    exact = simulate_reduced(hw, strong, model=model, zeta_d=zeta_d)
    check = simulate_reduced(hw, strong, model=model, zeta_d=zeta_d, method=Method.DOP853)
    assert max(_departure(exact, check).values()) < 1e-9
    assert exact.switches == check.switches  # (measured: 131 for the pair)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["flexible", "maxwell", "flexible-pair"])
def test_exact_engine_matches_dop853_on_a_record_that_starts_and_ends_away_from_zero(name):
    make, model, zeta_d = MODELS[name]
    hw = make()
    # DOP853 on the stiff frame steps on every sample, about 0.04 s of work each on a quiet
    # machine: 1.6 s of record (8 s took a minute) and 0.9 s of free vibration, past a period
    samples = ELCENTRO_START.samples
    assert abs(samples[0]) > 0.01 * ELCENTRO_START.peak and abs(samples[-1]) > 0.5 * ELCENTRO_START.peak
    exact = simulate_reduced(hw, ELCENTRO_START, model=model, zeta_d=zeta_d, duration=2.5)
    check = simulate_reduced(hw, ELCENTRO_START, model=model, zeta_d=zeta_d, duration=2.5, method=Method.DOP853)
    assert max(_departure(exact, check).values()) < 1e-9


def test_switch_instants_of_the_exact_pair_match_the_located_events_of_dop853():
    hw = design(1.0, 1.0, zeta=0.02, pair=True)
    motion = AntisymmetricRickerPulse(0.4 * G, 0.8, 2.5)
    t_out = time_grid(hw, motion, None, None)
    _, _, _, switches, events = exact_outputs(hw, motion, ReducedModel.PAIR, None, t_out, max_events=1000)
    *_, located = integrate(Dop853System(hw, motion, ReducedModel.PAIR, None), t_out, first_motion_time(motion))
    times = np.array([e[0] for e in events])
    assert len(times) == len(located) > 10
    assert np.max(np.abs(times - np.array(located))) < 1e-9


@pytest.mark.slow
def test_a_record_starting_and_ending_away_from_zero_agrees_in_both_formulations_of_the_frame():
    # Eq 38 carries tau_f times the jerk: a step dag in ag makes F1' jump by -cf dag. The
    # DOP853 path (states F1, F1') applies that jump; the exact engine's states (uf, w')
    # need none. The earlier engine left the jump out: 15 % of peak total acceleration off.
    hw = design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01)
    dt = 0.01
    t = np.arange(0, 1.6 + dt / 2, dt)  # two cycles (DOP853 steps on each sample of the stiff frame: 4 s took 27 s)
    samples = 0.07 * G + 0.2 * G * np.sin(2 * np.pi * t / 0.8) - 0.04 * G * t / t[-1]  # 0.07 g ... 0.03 g
    record = Record("steps", dt, samples)
    exact = simulate_reduced(hw, record, duration=3.0, dt=dt)
    check = simulate_reduced(hw, record, duration=3.0, dt=dt, method=Method.DOP853)
    assert max(_departure(exact, check).values()) < 1e-9
    end = int(round(record.end_time / dt))
    rate = exact["F1_rate"]
    assert abs(rate[end]) > 0.01 * np.max(np.abs(rate))  # the step is not negligible here


@pytest.mark.parametrize("pair", [False, True], ids=["single", "pair"])
def test_the_frame_force_rate_of_a_stiff_frame_is_the_derivative_of_the_frame_force(pair):
    # At lambda/T0 = 1e-5 (kf/m = 1e10 1/s^2, cf/m = 1e8 1/s) the exact engine's F1' is
    # kf s + cf s' from states that do not cancel (s = u' - w'): with w' as the state it
    # was round-off, 7 % of its peak off the derivative of F1 (now 1.2e-4 single, 2.4e-7
    # pair; the rest follows the first-order hold's kinks in ag, at every sample).
    from inerter.engines import simulate

    hardware = design(1.0, 1.0, lambda_ratio=1e-5, tau_ratio=0.01, pair=pair)
    r = simulate(hardware, RickerPulse(0.5 * G, 1.0, 1.5), duration=3.0, dt=5e-4)
    rate = r["F1_rate"]
    derivative = np.gradient(r["frame_force"], r.t)
    assert np.median(np.abs(rate - derivative)) < 1e-3 * np.max(np.abs(rate))


def test_a_single_inerter_on_a_flexible_frame_reports_its_frame_deflection_by_both_methods():
    """uf from the exact engine's state and from DOP853's F1, F1' and u'' (eqs 33, 35): the
    two agree, and F1 = kf uf + cf uf' holds on the samples."""
    hw = MODELS["flexible"][0]()
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    exact = simulate_reduced(hw, motion)
    check = simulate_reduced(hw, motion, method=Method.DOP853)
    uf, uf_check = exact["uf"], check["uf"]
    assert exact.channel("uf").unit == "m" and np.max(np.abs(uf)) > 0.0
    assert np.max(np.abs(uf - uf_check)) < 1e-8 * np.max(np.abs(uf))
    spring = hw.frame.stiffness * uf + hw.frame.damping * np.gradient(uf, exact.t)  # uf' to O(dt^2)
    assert np.max(np.abs(spring - exact.frame_force)) < 1e-3 * np.max(np.abs(exact.frame_force))
    for name in ("pair", "flexible-pair", "single"):  # no frame to deflect, or none defined while a chain is free
        assert "uf" not in [c.name for c in simulate_reduced(MODELS[name][0](), motion).channels]

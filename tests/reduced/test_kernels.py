"""The exact discrete-time propagation (first-order hold), against closed forms and a
second formulation of the same maps."""

import math

import numpy as np
import pytest

from inerter.reduced.kernels import _state_at, propagate_linear
from inerter.reduced.maps import StateSpace, first_order_hold, first_order_hold_many, modal


def _oscillator(w0: float, zeta: float) -> StateSpace:
    """u'' + 2 zeta w0 u' + w0^2 u = -ag; outputs u, u'."""
    return StateSpace(np.array([[0.0, 1.0], [-(w0**2), -2 * zeta * w0]]), np.array([0.0, -1.0]), np.eye(2),
                      np.zeros(2))


@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.7])
def test_modal_maps_equal_the_matrix_exponential_of_the_augmented_system(zeta):
    systems = [_oscillator(w0, zeta) for w0 in (0.3, 6.0, 200.0)]
    for h in (1e-4, 0.01, 0.3):
        phi, g0, g1 = first_order_hold_many(systems, h)
        for i, s in enumerate(systems):
            exact = first_order_hold(s, h)
            scale = np.max(np.abs(exact.phi))
            np.testing.assert_allclose(phi[i], exact.phi, atol=1e-11 * scale, rtol=0)
            np.testing.assert_allclose(g0[i], exact.g0, atol=1e-11 * np.max(np.abs(exact.g0)), rtol=0)  # 1.2e-12 seen
            np.testing.assert_allclose(g1[i], exact.g1, atol=1e-11 * np.max(np.abs(exact.g1)), rtol=0)


def test_undamped_oscillator_under_a_ramp_matches_its_closed_form_at_any_step():
    # ag = s t from rest: u = -(s / w0^2) (t - sin(w0 t) / w0), exactly.
    w0, s = 2 * math.pi / 0.7, 3.0
    system = _oscillator(w0, 0.0)
    for h in (0.001, 0.05, 0.35):
        t = np.arange(0, 10.0 + h / 2, h)
        X = np.zeros((1, 2))
        _, hist = propagate_linear(first_order_hold_many([system], h), [system], X, s * t, history=True)
        expected = -(s / w0**2) * (t - np.sin(w0 * t) / w0)
        assert np.max(np.abs(hist[0, :, 0] - expected)) < 1e-12 * np.max(np.abs(expected))


def test_a_record_upsampled_linearly_gives_the_same_response_at_its_samples():
    # Joining the samples by straight lines is what the engine assumes; inserting the
    # points of those lines changes nothing.
    rng = np.random.default_rng(1)
    ag = rng.normal(size=400)
    h, up = 0.01, 7
    fine = np.interp(np.arange((len(ag) - 1) * up + 1) * (h / up), np.arange(len(ag)) * h, ag)
    system = _oscillator(2 * math.pi / 0.13, 0.05)
    coarse = propagate_linear(first_order_hold_many([system], h), [system], np.zeros((1, 2)), ag, history=True)[1]
    upsampled = propagate_linear(first_order_hold_many([system], h / up), [system], np.zeros((1, 2)), fine,
                                 stride=up, history=True)[1]
    assert np.max(np.abs(coarse - upsampled)) < 1e-12 * np.max(np.abs(coarse))


def test_explicit_solution_within_a_step_equals_the_step_map():
    system = _oscillator(9.0, 0.03)
    m = modal(system)
    x0, g0, slope = np.array([0.02, -0.3]), 1.5, -40.0
    for tau in (1e-6, 0.004, 0.11):
        out = np.empty(2)
        _state_at(m.lam, m.V, m.W, m.wb, x0, g0, slope, tau, out)
        step = first_order_hold(system, tau)
        expected = step.phi @ x0 + step.g0 * g0 + step.g1 * (g0 + slope * tau)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-15)


def test_an_overdamped_stiff_frame_does_not_set_the_substeps_of_a_switched_run():
    # At lambda/T0 = 1e-5 the engaged flexible pair has a real mode at -2e8 1/s (the frame's
    # decay). Real modes cannot hide a double zero crossing nor a crest between samples, so
    # the substeps follow the oscillations, as for the rigid pair (5775 a sample before).
    from inerter.hardware.design import design
    from inerter.reduced.maps import substeps
    from inerter.reduced.equations import ReducedModel, switched_system

    stiff = switched_system(design(1.0, 1.0, lambda_ratio=1e-5, tau_ratio=0.01, pair=True), ReducedModel.FLEXIBLE_PAIR)
    rigid = switched_system(design(1.0, 1.0, pair=True), ReducedModel.PAIR)
    assert min(np.min(np.linalg.eigvals(m.A).real) for m in stiff.modes) < -1e8
    for h in (1e-5, 1e-3):
        assert substeps(stiff, h) == substeps(rigid, h)


def test_the_flexible_pair_approaches_the_rigid_pair_as_its_frame_stiffens():
    # kf = M_R / lambda^2 -> infinity (lambda -> 0 at a fixed tau_f/T0): eqs 52-53 go over
    # to eqs 26-27. The exact engine runs lambda/T0 = 1e-5 in about a second.
    from inerter.hardware.design import design
    from inerter.engines import simulate
    from inerter.motions.pulses import RickerPulse

    motion = RickerPulse(0.5 * 9.80665, 1.0, 1.5)
    rigid = simulate(design(1.0, 1.0, pair=True), motion, duration=3.0)
    gaps = []
    for ratio in (1e-3, 1e-4, 1e-5):
        r = simulate(design(1.0, 1.0, lambda_ratio=ratio, tau_ratio=0.01, pair=True), motion, duration=3.0)
        gaps.append(np.max(np.abs(r.u - rigid.u)) / np.max(np.abs(rigid.u)))
    assert gaps[2] < 1e-3
    assert gaps[2] < gaps[1] < gaps[0]

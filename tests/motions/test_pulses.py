"""Tests of inerter.motions.pulses: the paper's Ricker, antisymmetric Ricker and sine pulses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from inerter.motions.pulses import ANTISYMMETRIC_RICKER_BETA, AntisymmetricRickerPulse, RickerPulse, SinePulse
from inerter.motions.base import GroundMotion

from motions_support import PULSES, raises_one_line


def test_sine_jerk_equals_central_difference_inside_and_is_zero_outside():
    pulse = SinePulse(ap=3.0, Tp=0.8, t0=0.4)
    h = 1e-6
    t = np.linspace(pulse.start_time + 2 * h, pulse.end_time - 2 * h, 1001)
    fd = (pulse.acceleration(t + h) - pulse.acceleration(t - h)) / (2.0 * h)
    np.testing.assert_allclose(pulse.jerk(t), fd, rtol=1e-6, atol=1e-6 * 3.0 * 2 * math.pi / 0.8)
    outside = np.concatenate(
        [np.linspace(-1.0, pulse.start_time, 50, endpoint=False), np.linspace(pulse.end_time, 3.0, 50)]
    )
    assert np.all(pulse.jerk(outside) == 0.0)


def test_symmetric_ricker_peak_is_ap_at_t0():
    pulse = RickerPulse(ap=2.0, Tp=0.7, t0=2.0)
    assert pulse.acceleration(2.0) == pytest.approx(2.0, rel=1e-15)
    assert pulse.jerk(2.0) == 0.0
    t = np.linspace(pulse.start_time, pulse.end_time, 100_001)
    assert np.max(np.abs(pulse.acceleration(t))) == pytest.approx(2.0, rel=1e-12)
    assert pulse.peak == 2.0


def test_symmetric_ricker_first_zero_crossing_after_peak_is_at_Tp_over_sqrt2_pi():
    ap, tp, t0 = 4.0, 0.5, 1.5
    pulse = RickerPulse(ap, tp, t0)
    root = brentq(lambda t: float(pulse.acceleration(t)), t0, t0 + 0.5 * tp, xtol=1e-15)
    assert root - t0 == pytest.approx(tp / (math.sqrt(2.0) * math.pi), rel=1e-10)
    between = np.linspace(t0, root, 1000)[:-1]
    assert np.all(pulse.acceleration(between) > 0.0)


def test_ricker_windows_are_3_Tp_symmetric_and_3_5_Tp_antisymmetric():
    sym = RickerPulse(1.0, 0.5, 2.0)
    anti = AntisymmetricRickerPulse(1.0, 0.5, 2.0)
    assert (sym.start_time, sym.end_time) == pytest.approx((0.5, 3.5))
    assert (anti.start_time, anti.end_time) == pytest.approx((0.25, 3.75))
    assert sym.breakpoints.shape == (0,) and anti.breakpoints.shape == (0,)


def test_antisymmetric_ricker_beta_is_about_1_3801():
    assert ANTISYMMETRIC_RICKER_BETA == pytest.approx(1.3801, abs=5e-5)
    x = np.linspace(0.0, 6.0, 2_000_001)
    shape_max = np.max(np.abs((x**2 - 3.0) * x * np.exp(-(x**2) / 2.0)))
    assert ANTISYMMETRIC_RICKER_BETA == pytest.approx(shape_max, rel=1e-10)


def test_antisymmetric_ricker_max_abs_acceleration_over_fine_grid_equals_ap():
    ap, tp, t0 = 2.5, 0.8, 3.0
    pulse = AntisymmetricRickerPulse(ap, tp, t0)
    t = np.linspace(pulse.start_time, pulse.end_time, 2_000_001)
    ag = pulse.acceleration(t)
    assert np.max(np.abs(ag)) == pytest.approx(ap, rel=1e-6)
    assert pulse.peak == ap
    # eq 30: a positive lobe before t0, a negative one after, zero at t0
    assert t[np.argmax(ag)] < t0 < t[np.argmin(ag)]
    assert pulse.acceleration(t0) == 0.0


def test_antisymmetric_ricker_matches_eq_30_of_the_paper():
    ap, tp, t0 = 1.7, 0.6, 2.5
    pulse = AntisymmetricRickerPulse(ap, tp, t0)
    t = np.linspace(0.0, 5.0, 501)
    s = t - t0
    beta = ANTISYMMETRIC_RICKER_BETA
    eq30 = (
        (ap / beta)
        * (4 * np.pi**2 * s**2 / (3 * tp**2) - 3)
        * (2 * np.pi * s / (np.sqrt(3) * tp))
        * np.exp(-2 * np.pi**2 * s**2 / (3 * tp**2))
    )
    np.testing.assert_allclose(pulse.acceleration(t), eq30, rtol=1e-12, atol=1e-15)


def test_symmetric_ricker_matches_eq_29_of_the_paper():
    ap, tp, t0 = 1.7, 0.6, 2.5
    s = np.linspace(-2.0, 2.0, 401)
    eq29 = ap * (1 - 2 * np.pi**2 * s**2 / tp**2) * np.exp(-np.pi**2 * s**2 / tp**2)
    np.testing.assert_allclose(RickerPulse(ap, tp, t0).acceleration(s + t0), eq29, rtol=1e-12, atol=1e-15)


def test_sine_pulse_integral_over_its_window_is_zero_and_it_is_zero_outside():
    ap, tp, t0 = 3.0, 0.5, 0.25
    pulse = SinePulse(ap, tp, t0)
    velocity, _ = quad(lambda t: float(pulse.acceleration(t)), t0, t0 + tp, epsabs=1e-12, limit=200)
    assert abs(velocity) < 1e-12 * ap * tp
    outside = np.concatenate([np.linspace(-1.0, t0, 100, endpoint=False), np.linspace(t0 + tp, 5.0, 100)])
    assert np.all(pulse.acceleration(outside) == 0.0)
    assert pulse.acceleration(t0 + tp / 4) == pytest.approx(ap, rel=1e-14)
    assert pulse.acceleration(t0 + 3 * tp / 4) == pytest.approx(-ap, rel=1e-14)


def test_sine_pulse_window_breakpoints_and_default_start():
    pulse = SinePulse(ap=1.0, Tp=0.5)
    assert pulse.t0 == 0.0
    assert (pulse.start_time, pulse.end_time) == (0.0, 0.5)
    np.testing.assert_array_equal(pulse.breakpoints, [0.0, 0.5])


def test_pulse_max_step_is_Tp_over_200():
    for pulse in [*PULSES, SinePulse(1.0, 0.4)]:
        assert pulse.max_step == pytest.approx(pulse.Tp / 200)


def test_pulses_are_ground_motions_frozen_and_comparable():
    pulse = RickerPulse(1.0, 0.5, 1.5)
    assert isinstance(pulse, GroundMotion)
    assert pulse == RickerPulse(1.0, 0.5, 1.5)
    assert hash(pulse) == hash(RickerPulse(1.0, 0.5, 1.5))
    with pytest.raises(AttributeError):
        pulse.ap = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(ap=0.0, Tp=1.0, t0=2.0), "ap"),
        (dict(ap=1.0, Tp=-1.0, t0=2.0), "Tp"),
        (dict(ap=1.0, Tp=1.0, t0=float("nan")), "t0"),
        (dict(ap="1", Tp=1.0, t0=2.0), "ap"),
    ],
)
def test_pulse_constructor_rejects_bad_parameters_naming_the_field(kwargs, field):
    with raises_one_line(rf"^RickerPulse: {field} = "):
        RickerPulse(**kwargs)


def test_pulse_constructor_accepts_numpy_scalars():
    pulse = RickerPulse(np.float32(1.5), np.int64(1), np.float64(2.0))
    assert type(pulse.ap) is float and pulse.Tp == 1.0


def test_symmetric_ricker_minimum_t0_is_between_1_and_1_5_Tp():
    assert 1.0 < RickerPulse.min_t0(1.0) < 1.5
    assert 1.5 < AntisymmetricRickerPulse.min_t0(1.0) < 2.0
    assert RickerPulse.min_t0(2.0) == pytest.approx(2 * RickerPulse.min_t0(1.0))

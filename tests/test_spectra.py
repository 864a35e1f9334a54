"""Pulse spectra: the sweep over T0/Tp keeps the nondimensional design fixed."""

import math

import numpy as np
import pytest

from inerter.design import STANDARD_GRAVITY as G
from inerter.reduced import ReducedModel
from inerter.spectra import DesignFamily, pulse_spectrum


def test_family_hardware_keeps_sigma_and_lambda_ratio_at_every_period():
    family = DesignFamily(1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01)
    for period in (0.2, 1.0, 5.0):
        hw = family.hardware(period)
        assert hw.T0 == pytest.approx(period, rel=1e-12)
        assert hw.sigma == pytest.approx(1.0, rel=1e-9)
        assert hw.lambda_ / hw.T0 == pytest.approx(0.02, rel=1e-9)
        assert hw.tau_f / hw.T0 == pytest.approx(0.01, rel=1e-9)


def test_spectrum_is_independent_of_pulse_scale():
    # Linear model: peaks / ap and peaks / (ap Tp^2) depend on T0/Tp only.
    family = DesignFamily(0.5, zeta=0.05)
    ratios = np.array([0.5, 1.0, 2.5])
    a = pulse_spectrum(family, ratios, ap=0.3 * G, Tp=1.0).normalized()
    b = pulse_spectrum(family, ratios, ap=0.6 * G, Tp=0.4).normalized()
    for key in a:
        np.testing.assert_allclose(a[key], b[key], rtol=1e-6)


def test_bare_storey_spectrum_tends_to_ground_acceleration_for_stiff_storeys():
    # T0 -> 0: the storey moves with the ground, peak total acceleration -> ap.
    s = pulse_spectrum(DesignFamily(0.0), np.array([0.02]))
    assert s.peak_total_acc[0] / s.ap == pytest.approx(1.0, rel=2e-3)


def test_damper_force_of_very_flexible_storey_is_damping_times_peak_ground_velocity():
    # T0 >> Tp: the storey stays put, u' ~ -ug', and the Ricker's ground velocity
    # ug' = ap t exp(-pi^2 t^2 / Tp^2) peaks at ap Tp exp(-1/2) / (sqrt(2) pi).
    zeta_d, ratio = 0.2, 40.0
    s = pulse_spectrum(DesignFamily(model=ReducedModel.DAMPER, zeta_d=zeta_d), np.array([ratio]))
    w0 = 2 * math.pi / (ratio * s.Tp)
    v_max = s.ap * s.Tp * math.exp(-0.5) / (math.sqrt(2) * math.pi)
    assert s.peak_frame_force[0] == pytest.approx(2 * zeta_d * w0 * s.mass * v_max, rel=0.03)


def test_parallel_jobs_give_identical_spectrum():
    family = DesignFamily(1.0, pair=True)
    ratios = np.array([0.5, 1.5, 3.0, 4.5])
    serial = pulse_spectrum(family, ratios)
    parallel = pulse_spectrum(family, ratios, jobs=2)
    np.testing.assert_array_equal(serial.peak_u, parallel.peak_u)

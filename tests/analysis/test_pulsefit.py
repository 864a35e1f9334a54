"""Tests of inerter.analysis.pulsefit: Ricker wavelet fits (the paper's Fig. 5) and component rotation.

About the noise tests. With white noise of standard deviation sigma = 0.2 ap at dt = 0.01 s,
no estimator can recover ap and Tp to 1 %: the Cramer-Rao bound (computed below from the
model's Jacobian) is a standard deviation of about 4 % for ap and 2.3 % for Tp of a Ricker
pulse with Tp = 1 s (the least-squares fit attains it: 200-seed Monte Carlo standard deviations
of 4.0 % and 2.5 %). So at that noise level the test checks the errors against 4 times the bound
(and t0, whose bound is 0.06 % of t0, against 1 %); the 1 % recovery of all three parameters is
checked at 1 % noise, where 1 % is at least 5 times the bound.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import DATA
from inerter.errors import InputError
from inerter.constants import G
from inerter.motions.records import Record, load_at2
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse
from inerter.analysis.pulsefit import (
    SAN_FERNANDO_1971_FAULT_NORMAL_DEG,
    PulseFit,
    PulseKind,
    fit_pulse,
    plot_fit,
    rotate,
)

PACOIMA_164 = DATA / "RSN77_SFERN_PUL164-hor1.AT2"
PACOIMA_254 = DATA / "RSN77_SFERN_PUL254-hor2.AT2"

DT = 0.01
KINDS = [(PulseKind.RICKER, RickerPulse), (PulseKind.RICKER_ANTI, AntisymmetricRickerPulse)]
# Tp and t0 deliberately off the fitting grid and off the sample times.
AP, TP, T0 = 0.4 * G, 1.037, 6.003


def synthetic(cls, *, noise: float, seed: int = 20160901, sign: float = 1.0, n: int = 1201):
    """Record of sign * cls(AP, TP, T0) + white noise of std noise * AP, at DT; and the pulse."""
    pulse = cls(AP, TP, T0)
    t = DT * np.arange(n)
    rng = np.random.default_rng(seed)
    samples = sign * pulse.acceleration(t) + noise * AP * rng.standard_normal(n)
    return Record("synthetic", DT, samples), pulse


def cramer_rao_std(cls, pulse, n: int, sigma: float) -> np.ndarray:
    """Cramer-Rao standard deviations of (ap, Tp, t0) for white noise of std sigma [m/s^2]."""
    t = DT * np.arange(n)
    x = np.array([pulse.ap, pulse.Tp, pulse.t0])
    steps = 1e-6 * np.array([pulse.ap, pulse.Tp, pulse.Tp])
    jac = np.column_stack([
        (cls(*(x + e * h)).acceleration(t) - cls(*(x - e * h)).acceleration(t)) / (2 * h)
        for e, h in zip(np.eye(3), steps)
    ])
    return sigma * np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))


@pytest.fixture(scope="module")
def pacoima():
    r164, r254 = load_at2(PACOIMA_164), load_at2(PACOIMA_254)
    fault_normal = rotate(r164, 164.0, r254, 254.0, SAN_FERNANDO_1971_FAULT_NORMAL_DEG)
    return r164, r254, fault_normal


# ------------------------------------------------------------------ synthetic records


@pytest.mark.parametrize("kind, cls", KINDS)
def test_noise_free_wavelet_is_fitted_with_residual_below_1e_6(kind, cls):
    record, pulse = synthetic(cls, noise=0.0)
    fit = fit_pulse(record, kind)
    assert fit.residual < 1e-6
    assert fit.polarity == 1
    assert fit.ap == pytest.approx(pulse.ap, rel=1e-6)
    assert fit.Tp == pytest.approx(pulse.Tp, rel=1e-6)
    assert fit.t0 == pytest.approx(pulse.t0, abs=1e-6 * pulse.Tp)


@pytest.mark.parametrize("kind, cls", KINDS)
def test_fit_recovers_ap_tp_t0_within_1_percent_at_1_percent_noise(kind, cls):
    record, pulse = synthetic(cls, noise=0.01)
    fit = fit_pulse(record, kind)
    # 1 % is at least 5 Cramer-Rao standard deviations here, so this is no matter of luck.
    bound = cramer_rao_std(cls, pulse, record.npts, 0.01 * AP) / [AP, TP, T0]
    assert np.all(0.01 >= 5 * bound)
    assert fit.ap == pytest.approx(pulse.ap, rel=0.01)
    assert fit.Tp == pytest.approx(pulse.Tp, rel=0.01)
    assert fit.t0 == pytest.approx(pulse.t0, rel=0.01)


@pytest.mark.parametrize("kind, cls", KINDS)
def test_fit_at_20_percent_noise_is_within_4_cramer_rao_std_and_t0_within_1_percent(kind, cls):
    record, pulse = synthetic(cls, noise=0.20)
    fit = fit_pulse(record, kind)
    std = cramer_rao_std(cls, pulse, record.npts, 0.20 * AP)
    assert abs(fit.ap - pulse.ap) < 4 * std[0]
    assert abs(fit.Tp - pulse.Tp) < 4 * std[1]
    assert abs(fit.t0 - pulse.t0) < 4 * std[2]
    assert fit.t0 == pytest.approx(pulse.t0, rel=0.01)
    # The residual is that of the noise: ||noise|| / ||pulse + noise||, within a few %.
    clean = pulse.acceleration(record.times)
    noise = record.samples - clean
    assert fit.residual == pytest.approx(
        np.linalg.norm(noise) / np.linalg.norm(record.samples), rel=0.05
    )


@pytest.mark.parametrize("kind, cls", KINDS)
def test_negative_pulse_gives_polarity_minus_1_and_positive_ap(kind, cls):
    record, pulse = synthetic(cls, noise=0.01, sign=-1.0)
    fit = fit_pulse(record, kind)
    assert fit.polarity == -1
    assert fit.ap == pytest.approx(pulse.ap, rel=0.01)
    assert fit.Tp == pytest.approx(pulse.Tp, rel=0.01)
    assert fit.t0 == pytest.approx(pulse.t0, rel=0.01)
    # The signed wavelet is polarity * motion().acceleration(t).
    t = record.times
    np.testing.assert_allclose(fit.acceleration(t), -fit.motion().acceleration(t))
    assert isinstance(fit.motion(), cls) and fit.motion().ap > 0


def test_window_restricts_the_fit_to_the_pulse_it_contains():
    # Two pulses: a big short one at 3 s and a smaller long one at 12 s.
    t = DT * np.arange(2001)
    big, small = RickerPulse(0.6 * G, 0.4, 3.0), RickerPulse(0.3 * G, 1.5, 12.0)
    record = Record("two", DT, big.acceleration(t) + small.acceleration(t))
    whole = fit_pulse(record, PulseKind.RICKER)
    late = fit_pulse(record, PulseKind.RICKER, window=(7.0, 20.0))
    assert whole.Tp == pytest.approx(0.4, rel=1e-3) and whole.t0 == pytest.approx(3.0, abs=1e-3)
    assert late.Tp == pytest.approx(1.5, rel=1e-3) and late.t0 == pytest.approx(12.0, abs=1e-3)
    assert late.window == (7.0, 20.0)


def test_kind_given_as_string_is_the_enum_and_period_ratio_is_t0_over_tp():
    record, _ = synthetic(AntisymmetricRickerPulse, noise=0.0)
    fit = fit_pulse(record, "ricker-anti")
    assert fit.kind is PulseKind.RICKER_ANTI
    assert fit.period_ratio(2.0) == pytest.approx(2.0 / TP, rel=1e-6)  # T0 / Tp of the pulse in the record
    assert fit.record == "synthetic"


# ------------------------------------------------------------------ rotation


def test_rotating_to_a_components_own_azimuth_returns_that_component(pacoima):
    r164, r254, _ = pacoima
    np.testing.assert_allclose(rotate(r164, 164, r254, 254, 164).samples, r164.samples,
                               rtol=0, atol=1e-12 * r164.peak)
    np.testing.assert_allclose(rotate(r164, 164, r254, 254, 254 - 360).samples, r254.samples,
                               rtol=0, atol=1e-12 * r254.peak)
    # The other handedness: the second component given positive towards 74 deg.
    flipped = Record("flipped", r254.time_step, -r254.samples)
    np.testing.assert_allclose(rotate(r164, 164, flipped, 74, 164).samples, r164.samples,
                               rtol=0, atol=1e-12 * r164.peak)
    np.testing.assert_allclose(rotate(r164, 164, flipped, 74, 254).samples, r254.samples,
                               rtol=0, atol=1e-12 * r254.peak)


@pytest.mark.parametrize("azimuth", [0.0, 37.5, SAN_FERNANDO_1971_FAULT_NORMAL_DEG, 300.0])
def test_rotation_to_az_and_az_plus_90_preserves_the_sum_of_squares(pacoima, azimuth):
    r164, r254, _ = pacoima
    a = rotate(r164, 164, r254, 254, azimuth).samples
    b = rotate(r164, 164, r254, 254, azimuth + 90).samples
    np.testing.assert_allclose(a**2 + b**2, r164.samples**2 + r254.samples**2,
                               rtol=1e-12, atol=1e-12 * r164.peak**2)


def test_rotated_record_keeps_time_step_and_names_its_azimuth(pacoima):
    r164, _, fn = pacoima
    assert fn.time_step == r164.time_step and fn.npts == r164.npts
    assert fn.name.endswith("@203deg")


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize(
    "kwargs, argument",
    [
        ({"window": (-1.0, 5.0)}, "window"),
        ({"window": (5.0, 1e3)}, "window"),
        ({"window": (5.0, 5.0)}, "window"),
        ({"window": (5.0, 5.02)}, "window"),  # 3 samples
        ({"window": "all"}, "window"),
        ({"tp_range": (2.0, 1.0)}, "tp_range"),
        ({"tp_range": (0.001, 0.02)}, "tp_range"),  # below 4 time steps
    ],
)
def test_bad_fit_option_raises_input_error_naming_the_argument(kwargs, argument):
    record, _ = synthetic(RickerPulse, noise=0.0)
    with pytest.raises(InputError, match=rf"^{argument} = ") as info:
        fit_pulse(record, PulseKind.RICKER, **kwargs)
    assert "\n" not in str(info.value)


def test_unknown_kind_raises_input_error_listing_the_allowed_kinds():
    record, _ = synthetic(RickerPulse, noise=0.0)
    with pytest.raises(InputError, match=r"^kind = 'sine': expected .*'ricker', 'ricker-anti'"):
        fit_pulse(record, "sine")
    with pytest.raises(InputError, match=r"^kind = 3"):
        fit_pulse(record, 3)


def test_fit_of_a_non_record_or_all_zero_record_raises_input_error():
    with pytest.raises(InputError, match=r"^record = RickerPulse: expected"):
        fit_pulse(RickerPulse(1.0, 1.0, 3.0), PulseKind.RICKER)
    with pytest.raises(InputError, match=r"all samples .* are zero"):
        fit_pulse(Record("zero", DT, np.zeros(500)), PulseKind.RICKER)


def test_period_ratio_of_a_non_positive_period_raises_input_error():
    fit = fit_pulse(synthetic(RickerPulse, noise=0.0)[0], PulseKind.RICKER)
    with pytest.raises(InputError, match=r"^T0 = -1"):
        fit.period_ratio(-1.0)


def test_rotate_rejects_non_orthogonal_components_and_mismatched_records(pacoima):
    r164, r254, _ = pacoima
    with pytest.raises(InputError, match=r"^azimuth2_deg - azimuth1_deg = 250 - 164 deg"):
        rotate(r164, 164, r254, 250, 200)
    with pytest.raises(InputError, match=r"^azimuth_deg = nan"):
        rotate(r164, 164, r254, 254, float("nan"))
    coarse = Record("coarse", 0.02, r254.samples)
    with pytest.raises(InputError, match=r"^record2: time step 0.02 s differs"):
        rotate(r164, 164, coarse, 254, 200)
    short = Record("short", r254.time_step, r254.samples[:-1])
    with pytest.raises(InputError, match=r"^record2: 4171 samples against record1's 4172"):
        rotate(r164, 164, short, 254, 200)
    with pytest.raises(InputError, match=r"^record1 = ndarray"):
        rotate(r164.samples, 164, r254, 254, 200)


# ------------------------------------------------------------------ the Pacoima Dam record


def test_pacoima_fault_normal_pulse_has_tp_near_1_3_s_early_and_beats_noise_fits(pacoima):
    _, _, fn = pacoima
    fit = fit_pulse(fn, PulseKind.RICKER_ANTI)
    # Near-fault literature: a long-period pulse of period about 1-1.5 s, in the first seconds.
    assert 0.8 < fit.Tp < 2.0
    assert 1.5 < fit.t0 < 5.0
    assert 0.2 * G < fit.ap < fn.peak
    # Null models: white noise of the record's RMS, and surrogates with the record's amplitude
    # spectrum but random phases (same frequency content, no coherent pulse). The pulse fit of
    # the real record must explain clearly more.
    rng = np.random.default_rng(1971)
    nulls = [Record("noise", fn.time_step, fn.samples.std() * rng.standard_normal(fn.npts))]
    spectrum = np.fft.rfft(fn.samples)
    for _ in range(3):
        phase = np.exp(2j * np.pi * rng.random(spectrum.size))
        phase[0] = 1.0
        nulls.append(Record("surrogate", fn.time_step, np.fft.irfft(spectrum * phase, fn.npts)))
    null_residuals = [fit_pulse(r, PulseKind.RICKER_ANTI).residual for r in nulls]
    assert fit.residual < min(null_residuals) - 0.03


@pytest.mark.parametrize("kind", list(PulseKind))
def test_pacoima_fitted_tp_changes_by_less_than_half_a_percent_across_the_strikes_uncertainty(pacoima, kind):
    # pulsefit's note on the strike: other sources put it at N70-73W, within Whitcomb's
    # N67(+-6)W; fault normals of 197 and 203 deg give Tp within 0.5 % (measured 0.19 %, 0.28 %).
    r164, r254, _ = pacoima
    tp = [fit_pulse(rotate(r164, 164.0, r254, 254.0, azimuth), kind).Tp for azimuth in (197.0, 203.0)]
    assert SAN_FERNANDO_1971_FAULT_NORMAL_DEG == 203.0
    assert abs(tp[0] / tp[1] - 1.0) < 5e-3


def test_fault_normal_pacoima_has_the_larger_pulse_than_the_254_component(pacoima):
    r164, r254, fn = pacoima
    fit_fn = fit_pulse(fn, PulseKind.RICKER_ANTI)
    fit_254 = fit_pulse(r254, PulseKind.RICKER_ANTI)
    # The 254-deg component (51 deg from fault normal) shows no long-period pulse: its best
    # wavelet is a short one, whereas the fault-normal motion carries the pulse.
    assert fit_254.Tp < 0.7 < fit_fn.Tp
    assert 1.1 * G < fn.peak


# ------------------------------------------------------------------ outputs


def test_plot_fit_writes_a_png(tmp_path):
    record, _ = synthetic(RickerPulse, noise=0.2)
    fit = fit_pulse(record, PulseKind.RICKER)
    assert isinstance(fit, PulseFit)
    plot_fit(fit, record, tmp_path / "fit.png")
    assert (tmp_path / "fit.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_importing_pulsefit_leaves_the_matplotlib_backend_alone():
    code = (
        "import matplotlib; matplotlib.use('svg'); import inerter.analysis.pulsefit; "
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_test_data_copy_of_the_254_component_is_byte_identical_to_the_shared_file():
    shared = Path("/work/shared/data/records/RSN77_SFERN_PUL254-hor2.AT2")
    if not shared.exists():
        pytest.skip("shared data folder not present")
    assert PACOIMA_254.read_bytes() == shared.read_bytes()

"""Pulse spectra: the sweep over T0/Tp keeps the nondimensional design fixed."""

import math

import numpy as np
import pytest

from conftest import DATA
from inerter.constants import G
from inerter.hardware.description import GeneratorMode
from inerter.reduced.equations import ReducedModel
from inerter.analysis.spectra import DesignFamily, pulse_spectrum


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


# ------------------------------------------------------------------ record spectra

import json  # noqa: E402

from inerter.hardware.design import at_period, design  # noqa: E402
from inerter.motions.records import Record, load_at2  # noqa: E402
from inerter.reduced.simulate import simulate_reduced  # noqa: E402
from inerter.reduced.batch import BatchCase, peak_responses
from inerter.analysis.spectra import parse_design, parse_periods, response_spectrum, rotd_spectrum  # noqa: E402
from inerter.errors import InputError  # noqa: E402

PEER = json.loads((DATA / "peer_published_RSN8883.json").read_text())
PEER_T = np.array(PEER["period_s"])
H1 = load_at2(DATA / PEER["components"]["h1"])
H2 = load_at2(DATA / PEER["components"]["h2"])
ELCENTRO = load_at2(DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2")


def _published(damping: float, key: str) -> np.ndarray:
    return np.array(next(s for s in PEER["spectra"] if s["damping"] == damping)[key])


@pytest.mark.parametrize("component, index", [("h1", 0), ("h2", 1)])
def test_psa_of_both_chino_hills_components_matches_peer_published_values(component, index):
    s = response_spectrum([H1, H2], PEER_T, designs=[parse_design("bare", zeta=0.05)])
    error = np.abs(s.psa[index, 0] / G / _published(0.05, component) - 1)
    long = PEER_T >= 0.05
    assert np.max(error[long]) < 5e-4  # measured 1.4e-5 (h1), 7.3e-5 (h2): the published digits
    assert np.max(error[~long]) < 0.03  # below ten steps PEER resamples: 2.0 %, 0.8 %


@pytest.mark.slow
@pytest.mark.parametrize("damping", [0.05, 0.02])
def test_rotd50_of_chino_hills_matches_peer_published_values(damping):
    s = rotd_spectrum(H1, H2, PEER_T, designs=[parse_design("bare", zeta=damping)], percentile=50)
    error = np.abs(s.psa[0, 0] / G / _published(damping, "rotd50") - 1)
    assert np.max(error[PEER_T >= 0.05]) < 0.01  # measured 4.2e-5 (5 %), 3.4e-5 (2 %)


def test_rotd100_is_the_largest_rotation_and_at_least_each_component():
    designs = [parse_design("bare", zeta=0.05)]
    T = np.array([0.2, 1.0, 3.0])
    rot100 = rotd_spectrum(H1, H2, T, designs=designs, percentile=100).psa[0, 0]
    rot50 = rotd_spectrum(H1, H2, T, designs=designs, percentile=50).psa[0, 0]
    each = response_spectrum([H1, H2], T, designs=designs).psa[:, 0]
    assert np.all(rot100 >= rot50) and np.all(rot100 >= each.max(axis=0) * (1 - 1e-12))


def test_rotd_of_a_ratcheted_pair_is_refused_because_it_is_not_linear():
    with pytest.raises(InputError, match="switches"):
        rotd_spectrum(H1, H2, np.array([1.0]), designs=[parse_design("pair:sigma=1")])


@pytest.mark.parametrize("spec", ["bare", "inerter:sigma=1", "pair:sigma=1", "damper:zeta_d=0.2",
                                  "flexible:sigma=1,lambda=0.02,tau=0.01", "flexible-pair:sigma=0.5,lambda=0.02,tau=0.01",
                                  "maxwell:zeta_d=0.2,sigma=1,lambda=0.02,tau=0.01"])
def test_batched_spectrum_equals_each_period_simulated_on_its_own(spec):
    family = parse_design(spec, zeta=0.05)
    T = np.array([0.07, 0.4, 2.5])
    s = response_spectrum(ELCENTRO, T, designs=[family])
    for p, period in enumerate(T):
        peaks = simulate_reduced(family.hardware(period), ELCENTRO, model=family.model, zeta_d=family.zeta_d,
                                 dt=ELCENTRO.time_step, duration=ELCENTRO.end_time).peaks()
        assert s.sd[0, 0, p] == pytest.approx(peaks["peak_u"], rel=1e-12)
        assert s.sa_total[0, 0, p] == pytest.approx(peaks["peak_total_acc"], rel=1e-12)
        assert s.frame_force[0, 0, p] == pytest.approx(peaks["peak_frame_force"], rel=1e-12, abs=1e-9)


@pytest.mark.slow
def test_continuous_peaks_lie_above_sampled_ones_and_match_a_finely_resampled_run():
    family = parse_design("bare", zeta=0.05)
    T = np.array([0.05, 0.1])
    sampled = response_spectrum(H1, T, designs=[family])
    continuous = response_spectrum(H1, T, designs=[family], peaks="continuous")
    assert np.all(continuous.sd >= sampled.sd)
    assert continuous.sd[0, 0, 0] / sampled.sd[0, 0, 0] - 1 > 1e-3  # T = 10 dt: measured +0.18 %
    for p, period in enumerate(T):
        fine = simulate_reduced(family.hardware(period), H1, dt=H1.time_step / 400, duration=H1.end_time)
        assert continuous.sd[0, 0, p] == pytest.approx(fine.peaks()["peak_u"], rel=3e-6)


def test_ensemble_statistics_of_identical_records_are_the_record_itself():
    T = np.array([0.3, 1.0])
    s = response_spectrum([ELCENTRO, ELCENTRO], T, designs=[parse_design("inerter:sigma=0.5")])
    stats = s.statistics()
    for key, value in s.quantities().items():
        np.testing.assert_allclose(stats["geomean"][key], value[0], rtol=1e-12)
        np.testing.assert_allclose(stats["p16"][key], value[0], rtol=1e-12)


def test_ensemble_band_brackets_the_geometric_mean():
    T = np.array([0.3, 1.0, 3.0])
    s = response_spectrum([ELCENTRO, H1, H2], T, designs=[parse_design("bare")])
    stats = s.statistics()
    assert np.all(stats["p16"]["psa"] <= stats["geomean"]["psa"])
    assert np.all(stats["geomean"]["psa"] <= stats["p84"]["psa"])
    np.testing.assert_allclose(stats["geomean"]["psa"], np.exp(np.mean(np.log(s.psa), axis=0)), rtol=1e-12)


def test_hardware_family_keeps_the_files_sigma_lambda_and_tau_at_every_period():
    base = design(1.0, 1.0, zeta=0.05, lambda_ratio=0.02, tau_ratio=0.01)
    for period in (0.3, 3.0):
        hw = at_period(base, period, keep_ratios=False)
        assert hw.T0 == pytest.approx(period, rel=1e-12)
        assert (hw.sigma, hw.lambda_, hw.tau_f) == (base.sigma, base.lambda_, base.tau_f)


def test_design_family_at_a_period_is_the_design_at_that_period():
    family = DesignFamily(1.0, zeta=0.05, lambda_ratio=0.02, tau_ratio=0.01, pair=True)
    direct = design(0.37, 1.0, zeta=0.05, lambda_ratio=0.02, tau_ratio=0.01, pair=True)
    hw = family.hardware(0.37)
    assert hw.sigma == pytest.approx(direct.sigma, rel=1e-12)
    assert hw.lambda_ == pytest.approx(direct.lambda_, rel=1e-12)
    assert hw.tau_f == pytest.approx(direct.tau_f, rel=1e-12)
    assert hw.storey.stiffness == pytest.approx(direct.storey.stiffness, rel=1e-12)


@pytest.mark.parametrize("spec, pattern", [
    ("inerter:sigma=1,colour=red", "unknown key 'colour'"), ("wave:sigma=1", "unknown kind 'wave'"),
    ("inerter", "missing sigma"), ("inerter:sigma=-1", "must be > 0"), ("damper:zeta_d=abc", "expected a number")])
def test_bad_design_specs_name_the_key_and_what_is_allowed(spec, pattern):
    with pytest.raises(InputError, match=pattern):
        parse_design(spec)


@pytest.mark.parametrize("text, pattern", [("0:10:100", "0 < a <= b"), ("-1,2", "must be > 0"), ("1:2", "expected"),
                                           ("0.1:1:x", "whole number"), ("a,b", "expected")])
def test_bad_periods_are_refused(text, pattern):
    with pytest.raises(InputError, match=pattern):
        parse_periods(text)


def test_periods_a_b_n_are_log_spaced():
    p = parse_periods("0.05:10:100")
    assert len(p) == 100 and p[0] == pytest.approx(0.05) and p[-1] == pytest.approx(10.0)
    np.testing.assert_allclose(np.diff(np.log(p)), np.log(200) / 99, rtol=1e-9)


def test_peak_responses_reject_a_model_that_does_not_describe_the_hardware():
    with pytest.raises(InputError, match="does not describe"):
        peak_responses([BatchCase(design(1.0, 1.0), ReducedModel.PAIR)], ELCENTRO)


@pytest.mark.slow
def test_multibody_spectrum_in_parallel_processes_equals_the_same_runs_one_after_the_other():
    # Each run owns its own compiled model: two at once give the bytes of two in turn.
    from inerter.motions.records import Record
    from inerter.response import Engine

    record = Record("ELC180-2s", ELCENTRO.time_step, ELCENTRO.samples[100:301])
    designs = [parse_design("pair:sigma=1", zeta=0.02)]
    T = np.array([0.6, 1.3])
    serial = response_spectrum(record, T, designs=designs, engine=Engine.MUJOCO, jobs=1)
    parallel = response_spectrum(record, T, designs=designs, engine=Engine.MUJOCO, jobs=2)
    for key, value in serial.quantities().items():
        assert value.tobytes() == parallel.quantities()[key].tobytes(), key
    single = [parse_design("inerter:sigma=1", zeta=0.02)]
    multibody = response_spectrum(record, T, designs=single, engine=Engine.MUJOCO, jobs=2)
    reduced = response_spectrum(record, T, designs=single)
    # real pinion and shaft masses on the frame move the peaks by a few per cent (eq 15 is
    # the massless idealisation), no more
    np.testing.assert_allclose(multibody.sd, reduced.sd, rtol=0.05)
    assert not np.array_equal(multibody.sd, reduced.sd)


def test_response_spectrum_is_exported_from_the_package_for_notebooks():
    import inerter

    s = inerter.response_spectrum(ELCENTRO, np.array([0.5, 1.0]), designs=[inerter.parse_design("bare")])
    assert s.psa.shape == (1, 1, 2) and np.all(s.psa > 0)


@pytest.mark.parametrize("family", [DesignFamily(1.0, pair=True, generator=GeneratorMode.IDLE, label="pair"),
                                    DesignFamily(model=ReducedModel.MAXWELL, zeta_d=0.2, lambda_ratio=0.02,
                                                 frame_sigma=1.0, tau_ratio=0.01)])
def test_a_pulse_spectrum_csv_reads_back_to_the_bit_with_its_family(tmp_path, family):
    from inerter.analysis.spectra import read_pulse_spectrum

    s = pulse_spectrum(family, np.array([0.5, 1.0, 2.0]), ap=0.4 * G, Tp=0.8)
    s.to_csv(tmp_path / "p.csv")
    back = read_pulse_spectrum(tmp_path / "p.csv")
    assert back.family == family and (back.pulse, back.ap, back.Tp, back.mass) == (s.pulse, s.ap, s.Tp, s.mass)
    for name in ("period_ratio", "peak_u", "peak_total_acc", "peak_frame_force"):
        assert getattr(back, name).tobytes() == getattr(s, name).tobytes(), name
    assert "# pulse spectrum: " in (tmp_path / "p.csv").read_text()


@pytest.mark.parametrize("n_records", [1, 3])
def test_spectrum_csv_reads_back_to_the_bit(tmp_path, n_records):
    from inerter.analysis.spectra import read_spectrum

    records = [ELCENTRO] + [Record(f"scaled{k}", ELCENTRO.time_step, (0.5 + 0.2 * k) * ELCENTRO.samples)
                            for k in range(n_records - 1)]
    s = response_spectrum(records, np.geomspace(0.1, 3.0, 7),
                          designs=[parse_design("bare"), parse_design("flexible:sigma=1,lambda=0.02,tau=0.01")])
    s.to_csv(tmp_path / "s.csv")
    back = read_spectrum(tmp_path / "s.csv")
    for name in ("records", "designs", "zeta", "peaks", "mass", "component"):
        assert getattr(back, name) == getattr(s, name), name
    for name in ("periods", "sd", "sa_total", "frame_force"):
        assert getattr(back, name).tobytes() == getattr(s, name).tobytes(), name

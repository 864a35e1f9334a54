"""Tests of inerter.motions.specs: the command-line motion spec."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest

from inerter.errors import InputError
from inerter.motions.records import bundled_record, Record
from inerter.motions.specs import parse_motion
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse, SinePulse

from motions_support import PACOIMA, raises_one_line, write


def test_pulse_labels_state_kind_and_parameters():
    assert parse_motion("ricker:ap=0.5g,Tp=0.5,t0=1.5").label == (
        "symmetric Ricker ap=4.903 m/s^2 Tp=0.5 s t0=1.5 s"
    )
    assert parse_motion("ricker-anti:ap=0.3g,Tp=1.0,t0=3").label.startswith("antisymmetric Ricker")
    assert parse_motion("sine:ap=2,Tp=0.5").label == "sine pulse ap=2 m/s^2 Tp=0.5 s t0=0 s"


@pytest.mark.parametrize(
    "ap_text, ap",
    [("0.5g", 0.5 * 9.80665), ("4.9m/s2", 4.9), ("4.9 m/s^2", 4.9), ("4.9", 4.9), (".5G", 0.5 * 9.80665), ("1e1", 10.0)],
)
def test_parse_motion_ap_accepts_g_m_per_s2_and_bare_numbers(ap_text, ap):
    motion = parse_motion(f"ricker:ap={ap_text},Tp=0.5,t0=1.5")
    assert isinstance(motion, RickerPulse)
    assert motion.ap == pytest.approx(ap, rel=1e-15)


def test_parse_motion_builds_each_pulse_kind():
    sym = parse_motion("ricker:ap=0.5g,Tp=0.5,t0=1.5")
    assert sym == RickerPulse(0.5 * 9.80665, 0.5, 1.5)
    anti = parse_motion(" ricker-anti: ap=0.3g, Tp=1.0s, t0=3 s ")
    assert anti == AntisymmetricRickerPulse(0.3 * 9.80665, 1.0, 3.0)
    sine = parse_motion("sine:ap=0.5g,Tp=0.5")
    assert sine == SinePulse(0.5 * 9.80665, 0.5, 0.0)
    assert parse_motion("sine:ap=1,tp=0.5,T0=0.2") == SinePulse(1.0, 0.5, 0.2)


def test_parse_motion_reads_at2_and_csv_paths(tmp_path):
    assert parse_motion(str(PACOIMA)).npts == 4172
    lower = tmp_path / "pacoima.at2"
    shutil.copy(PACOIMA, lower)
    assert isinstance(parse_motion(str(lower)), Record)
    csv = write(tmp_path, "m.csv", "time [s],acc [m/s^2]\n0,0\n0.01,1\n0.02,0\n")
    rec = parse_motion(str(csv))
    assert rec.peak == 1.0 and rec.time_step == pytest.approx(0.01)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("quake:ap=1,Tp=1", r"unknown kind 'quake'; allowed: ricker, ricker-anti, sine, or a path ending in \.AT2 or \.csv"),
        ("", r"empty spec"),
        ("ricker", r"missing key\(s\) ap, Tp, t0; required for ricker: ap, Tp, t0"),
        ("ricker:ap=1,Tp=1", r"missing key\(s\) t0; required for ricker"),
        ("sine:Tp=1", r"missing key\(s\) ap; required for sine: ap, Tp \(optional: t0\)"),
        ("ricker:ap=1,Tp=1,t0=2,width=3", r"unknown key\(s\) width; allowed for ricker: ap, Tp, t0"),
        ("ricker:ap=1,Tp=1,t0=2,ap=2", r"key ap given more than once"),
        ("ricker:ap=1,Tp=1,t0=2,TP=2", r"key Tp given more than once"),
        ("ricker:ap=1,Tp,t0=2", r"expected key=value, got 'Tp'"),
        ("ricker:ap=1,,Tp=1,t0=2", r"expected key=value, got ''"),
        ("ricker:ap=half,Tp=1,t0=2", r"ap = 'half': expected a number with optional unit g or m/s\^2"),
        ("ricker:ap=0.5gal,Tp=1,t0=2", r"ap = '0.5gal': expected a number"),
        ("ricker:ap=nan,Tp=1,t0=2", r"ap = 'nan': expected a number"),
        ("ricker:ap=1,Tp=1x,t0=2", r"Tp = '1x': expected a number of seconds"),
        ("ricker:ap=1,Tp=1,t0=2ms", r"t0 = '2ms': expected a number of seconds"),
        ("ricker:ap=0g,Tp=1,t0=2", r"ap = 0g: must be > 0"),
        ("sine:ap=-0.5g,Tp=1", r"ap = -0.5g: must be > 0"),
        ("ricker:ap=1,Tp=0,t0=2", r"Tp = 0: must be > 0"),
        ("ricker-anti:ap=1,Tp=-1s,t0=2", r"Tp = -1s: must be > 0"),
        ("sine:ap=1,Tp=1,t0=-0.1", r"t0 = -0.1: must be >= 0"),
        ("ricker:ap=1,Tp=1,t0=1", r"t0 = 1 s is too small: the pulse is truncated at t = 0 .*; use t0 >= [0-9.]+ s"),
        ("ricker-anti:ap=1,Tp=1,t0=1.5", r"t0 = 1.5 s is too small: the pulse is truncated at t = 0"),
    ],
)
def test_parse_motion_rejects_bad_specs_with_one_line_message(spec, match):
    prefix = re.escape(f"motion '{spec.strip()}': ")
    with raises_one_line(rf"^{prefix}{match}"):
        parse_motion(spec)


def test_parse_motion_unreadable_path_names_the_record(tmp_path):
    with raises_one_line(r"^record missing\.AT2: cannot read file"):
        parse_motion(str(tmp_path / "missing.AT2"))
    with raises_one_line(r"^record missing\.csv: cannot read file"):
        parse_motion(str(tmp_path / "missing.csv"))


@pytest.mark.parametrize("kind, cls", [("ricker", RickerPulse), ("ricker-anti", AntisymmetricRickerPulse)])
def test_parse_motion_truncation_error_states_a_minimum_t0_that_works(kind, cls):
    tp, ap = 0.8, 2.0
    with pytest.raises(InputError) as info:
        parse_motion(f"{kind}:ap={ap},Tp={tp},t0={0.5 * tp}")
    t0_min = float(re.search(r"t0 >= ([0-9.]+) s", str(info.value)).group(1))
    motion = parse_motion(f"{kind}:ap={ap},Tp={tp},t0={t0_min}")
    assert abs(float(motion.acceleration(0.0))) <= 1e-6 * ap
    # the stated minimum is tight: 2 % less and the pulse is truncated
    assert abs(float(cls(ap, tp, 0.98 * t0_min).acceleration(0.0))) > 1e-6 * ap
    # |ag| stays below the tolerance for all t <= 0
    t = np.linspace(-5 * tp, 0.0, 5001)
    assert np.max(np.abs(motion.acceleration(t))) <= 1e-6 * ap


def test_a_motion_spec_that_is_a_bundled_record_name_reads_the_shipped_record(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no file of that name here: the package's copy is read
    record = parse_motion("RSN6_IMPVALL.I_I-ELC180-hor1.AT2")
    np.testing.assert_array_equal(record.samples, bundled_record("RSN6_IMPVALL.I_I-ELC180-hor1.AT2").samples)
    with pytest.raises(InputError, match=r"^motion 'elcentro.AT2': no such file here, and not a record shipped "
                                         r"with inerter \(RSN6_IMPVALL"):
        parse_motion("elcentro.AT2")

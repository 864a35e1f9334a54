"""Tests of inerter.motions.records (and base): records, their readers, the bundled records."""

from __future__ import annotations

import re
import shutil

import numpy as np
import pytest
from scipy.integrate import quad

from conftest import DATA
from inerter.constants import G
from inerter.errors import InputError
from inerter.motions.records import bundled_record, Record, load_at2, load_csv
from inerter.motions.pulses import SinePulse

from motions_support import PACOIMA, CHINO_HILLS, PULSES, raw_at2_values, raises_one_line, AT2_HEADER, write, assert_refused


@pytest.mark.parametrize("pulse", PULSES, ids=lambda p: type(p).__name__)
def test_ricker_jerk_equals_central_difference_of_acceleration(pulse):
    t = np.linspace(pulse.start_time, pulse.end_time, 2001)
    h = 1e-5 * pulse.Tp
    fd = (pulse.acceleration(t + h) - pulse.acceleration(t - h)) / (2.0 * h)
    jerk = pulse.jerk(t)
    scale = np.max(np.abs(jerk))
    np.testing.assert_allclose(jerk, fd, rtol=1e-6, atol=1e-6 * scale)


def test_acceleration_returns_array_of_the_same_shape_as_t():
    for motion in [*PULSES, SinePulse(1.0, 1.0), Record("r", 0.1, [0.0, 1.0, 0.0])]:
        t = np.linspace(0.0, 2.0, 12).reshape(3, 4)
        assert motion.acceleration(t).shape == (3, 4)
        assert motion.jerk(t).shape == (3, 4)
        assert isinstance(motion.acceleration(0.05), np.ndarray)
        assert motion.acceleration(0.05).shape == () == motion.jerk(0.05).shape
        assert isinstance(motion.jerk(0.05), np.ndarray)
        assert motion.acceleration([0.0, 0.1]).shape == (2,)


@pytest.mark.parametrize("pulse", PULSES, ids=lambda p: type(p).__name__)
def test_ricker_ground_velocity_and_displacement_vanish_after_the_window(pulse):
    # both are derivatives of a Gaussian: the integral and double integral of ag are zero
    start, end = pulse.start_time, pulse.end_time
    acc = lambda t: float(pulse.acceleration(t))  # noqa: E731
    velocity, _ = quad(acc, start, end, epsabs=1e-13, epsrel=1e-13, limit=200)
    displacement, _ = quad(lambda t: (end - t) * acc(t), start, end, epsabs=1e-13, limit=200)
    assert abs(velocity) < 1e-8 * pulse.ap * pulse.Tp
    assert abs(displacement) < 1e-8 * pulse.ap * pulse.Tp**2


@pytest.mark.parametrize("pulse", PULSES, ids=lambda p: type(p).__name__)
def test_ricker_tail_outside_window_is_below_1e_9_ap(pulse):
    tp = pulse.Tp
    before = np.linspace(pulse.start_time - 10 * tp, pulse.start_time, 2001)
    after = np.linspace(pulse.end_time, pulse.end_time + 10 * tp, 2001)
    assert np.max(np.abs(pulse.acceleration(before))) < 1e-9 * pulse.ap
    assert np.max(np.abs(pulse.acceleration(after))) < 1e-9 * pulse.ap


def test_record_interpolation_reproduces_samples_and_midpoints():
    samples = np.array([0.0, 1.0, -2.0, 0.5, 3.0])
    rec = Record("test", 0.02, samples, "made up")
    t = 0.02 * np.arange(5)
    np.testing.assert_allclose(rec.acceleration(t), samples, rtol=0, atol=1e-15)
    mid = t[:-1] + 0.01
    np.testing.assert_allclose(rec.acceleration(mid), 0.5 * (samples[:-1] + samples[1:]), atol=1e-14)
    np.testing.assert_allclose(rec.jerk(mid), np.diff(samples) / 0.02, rtol=1e-12)


def test_record_is_zero_outside_its_window():
    rec = Record("test", 0.1, [1.0, 2.0, 3.0])
    assert (rec.start_time, rec.end_time) == (0.0, pytest.approx(0.2))
    outside = np.array([-1.0, -1e-9, 0.2 + 1e-9, 5.0])
    assert np.all(rec.acceleration(outside) == 0.0)
    assert np.all(rec.jerk(outside) == 0.0)
    np.testing.assert_allclose(rec.breakpoints, [0.0, 0.2])


def test_record_peak_is_its_largest_sample_its_step_the_max_step_and_its_label_names_it():
    rec = Record("X.AT2", 0.005, [0.1, -0.4 * G, 0.2])
    assert rec.peak == pytest.approx(0.4 * G)
    assert rec.max_step == 0.005
    assert rec.npts == 3
    assert "X.AT2" in rec.label and "0.4 g" in rec.label


def test_record_samples_are_a_read_only_copy():
    samples = np.array([0.0, 1.0, 2.0])
    rec = Record("test", 0.1, samples)
    samples[1] = 99.0
    assert rec.samples[1] == 1.0
    with pytest.raises(ValueError):
        rec.samples[0] = 5.0
    assert Record("a", 0.1, [0.0, 1.0]) != Record("a", 0.1, [0.0, 1.0])  # identity equality
    assert len({rec, rec}) == 1  # hashable


@pytest.mark.parametrize(
    "time_step, samples, match",
    [
        (0.0, [0.0, 1.0], r"^record r: time_step = 0: must be > 0$"),
        (float("inf"), [0.0, 1.0], r"^record r: time_step = inf: expected a finite number$"),
        (0.01, [[0.0, 1.0], [2.0, 3.0]], r"^record r: samples: expected a 1-D array"),
        (0.01, [1.0], r"^record r: samples: need at least 2, got 1$"),
        (0.01, [0.0, float("nan"), 1.0], r"^record r: samples\[1\] = nan: expected a finite"),
        (0.01, ["a", "b"], r"^record r: samples: expected an array of numbers$"),
    ],
)
def test_record_validation_rejects_bad_input(time_step, samples, match):
    with raises_one_line(match):
        Record("r", time_step, samples)


def test_a_bundled_record_is_read_by_name_and_an_unknown_name_lists_those_shipped():
    elcentro = bundled_record("RSN6_IMPVALL.I_I-ELC180-hor1.AT2")
    assert len(elcentro.samples) == 5372 and elcentro.time_step == 0.01
    np.testing.assert_array_equal(elcentro.samples, load_at2(DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2").samples)
    with pytest.raises(InputError, match=r"record 'elcentro': not one shipped with inerter; those are RSN6_"):
        bundled_record("elcentro")


def test_load_at2_pacoima_dam_has_npts_4172_dt_0_01_and_peak_of_raw_values():
    rec = load_at2(PACOIMA)
    raw = raw_at2_values(PACOIMA)
    assert rec.npts == 4172 == raw.size
    assert rec.time_step == 0.01
    assert rec.name == "RSN77_SFERN_PUL164-hor1.AT2"
    assert "Pacoima Dam" in rec.source
    assert rec.samples[0] / G == pytest.approx(-0.4486975e-03, rel=1e-12)  # first value in file
    np.testing.assert_allclose(rec.samples / G, raw, rtol=1e-14)
    assert rec.peak / G == pytest.approx(np.max(np.abs(raw)), rel=1e-14)
    assert rec.peak / G > 1.0  # Pacoima Dam 1971: the first record with a PGA above 1 g
    assert rec.end_time == pytest.approx(4171 * 0.01)


def test_load_at2_chino_hills_with_other_header_style_has_npts_16396_dt_0_005():
    rec = load_at2(str(CHINO_HILLS))
    raw = raw_at2_values(CHINO_HILLS)
    assert rec.npts == 16396 == raw.size
    assert rec.time_step == 0.005
    assert rec.peak / G == pytest.approx(np.max(np.abs(raw)), rel=1e-14)
    assert rec.max_step == 0.005


@pytest.mark.parametrize(
    "text, match",
    [
        (AT2_HEADER, r"line 4: expected 'NPTS=<int>, DT=<seconds>'|only 3 lines"),
        ("A\nB\n", r"expected a 4-line PEER header, the file has only 2 lines"),
        (AT2_HEADER + "NPTS 3 DT .01\n .1 .2 .3\n",
         r"line 4: expected 'NPTS=<int>, DT=<seconds>' \(NGA\) or '<int> <seconds> NPTS, DT' \(the older layout\), "
         r"got 'NPTS 3 DT .01'"),
        (AT2_HEADER + "DT= .0100 SEC,\n .1 .2 .3\n", r"line 4: expected 'NPTS=<int>, DT=<seconds>'"),
        (AT2_HEADER.replace("UNITS OF G", "UNITS OF CM/SEC/SEC") + "NPTS= 3, DT= .01 SEC,\n .1 .2 .3\n",
         r"line 3: acceleration in units of CM/SEC/SEC: allowed G \(PEER's\)"),
        (AT2_HEADER.replace("ACCELERATION TIME SERIES", "STRAIN SERIES") + "NPTS= 3, DT= .01 SEC,\n .1 .2 .3\n",
         r"line 3: expected 'ACCELERATION \(or VELOCITY, DISPLACEMENT\) ... IN UNITS OF <unit>'"),
        (AT2_HEADER + "NPTS= 3, DT= 1e300 SEC,\n .1 .2 .3\n", r"line 4: DT = 1e300 s: allowed up to 1 s"),
        (AT2_HEADER + "NPTS= 4, DT= .01 SEC,\n .1 .2 .3\n", r"NPTS = 4 but the file has 3 values"),
        (AT2_HEADER + "NPTS= 2, DT= .01 SEC,\n .1 .2 .3\n", r"NPTS = 2 but the file has 3 values"),
        (AT2_HEADER + "NPTS= 3, DT= .01 SEC,\n .1 .2\n abc\n", r"line 6: value 'abc' is not a number"),
        (AT2_HEADER + "NPTS= 3, DT= .01 SEC,\n .1 NaN .3\n", r"line 5: value 'NaN' is not finite"),
        (AT2_HEADER + "NPTS= 3, DT= .01 SEC,\n .1 .2 -inf\n", r"line 5: value '-inf' is not finite"),
        (AT2_HEADER + "NPTS= 3, DT= 0.000 SEC,\n .1 .2 .3\n", r"line 4: DT = 0.000: must be > 0"),
        (AT2_HEADER + "NPTS= 3, DT= -.01 SEC,\n .1 .2 .3\n", r"line 4: DT = -.01: must be > 0"),
    ],
)
def test_load_at2_rejects_bad_files_naming_file_and_problem(tmp_path, text, match):
    assert_refused(load_at2, tmp_path, "bad.AT2", text, match)


def test_load_at2_missing_file_says_it_cannot_be_read(tmp_path):
    with raises_one_line(r"^record nothere\.AT2: cannot read file '.*nothere\.AT2': "):
        load_at2(tmp_path / "nothere.AT2")


def test_load_at2_accepts_both_dt_header_forms_and_fortran_d_exponents(tmp_path):
    for line4 in ("NPTS=   3, DT=   .0100 SEC,", "NPTS=  3, DT=   0.01 SEC"):
        path = write(tmp_path, "ok.AT2", AT2_HEADER + line4 + "\n  .1E+00 -.2D+00\n  .3E+00\n")
        rec = load_at2(path)
        assert rec.time_step == 0.01
        np.testing.assert_allclose(rec.samples, np.array([0.1, -0.2, 0.3]) * 9.80665)


def test_csv_round_trip_in_g_and_in_m_per_s2(tmp_path):
    rec = load_at2(PACOIMA)
    times = rec.time_step * np.arange(rec.npts)
    for unit, scale in (("g", 9.80665), ("m/s^2", 1.0), ("m/s2", 1.0)):
        path = tmp_path / f"pacoima_{unit.replace('/', '_')}.csv"
        rows = "\n".join(f"{float(t)!r},{float(a) / scale!r}" for t, a in zip(times, rec.samples))
        path.write_text(f"# Pacoima Dam, converted\ntime [s],acceleration [{unit}]\n{rows}\n")
        back = load_csv(path)
        assert back.npts == rec.npts
        assert back.time_step == pytest.approx(rec.time_step, rel=1e-12)
        np.testing.assert_allclose(back.samples, rec.samples, rtol=1e-15, atol=0)
        assert back.name == path.name


def test_csv_accepts_comments_blank_lines_and_spaces(tmp_path):
    path = write(tmp_path, "a.csv", "# c1\n\n  # c2\ntime [s] , acc [ G ]\n0, 0.1\n\n0.5 ,-0.2\n1.0,0\n")
    rec = load_csv(path)
    assert rec.time_step == 0.5
    np.testing.assert_allclose(rec.samples, np.array([0.1, -0.2, 0.0]) * 9.80665)


@pytest.mark.parametrize(
    "text, match",
    [
        ("time [s],acceleration\n0,1\n0.1,2\n", r"line 1: acceleration column 'acceleration' has no unit in square brackets; allowed units: \[g\], \[m/s\^2\], \[m/s2\]"),
        ("# hi\ntime [s],acc [cm/s^2]\n0,1\n0.1,2\n", r"line 2: acceleration unit '\[cm/s\^2\]' is not allowed; allowed units: \[g\], \[m/s\^2\], \[m/s2\]"),
        ("time,acc [g]\n0,1\n0.1,2\n", r"line 1: time column 'time' has no unit; expected \[s\]"),
        ("time [ms],acc [g]\n0,1\n0.1,2\n", r"line 1: time column 'time \[ms\]' has unit '\[ms\]'; expected \[s\]"),
        ("time [s],acc [g],x\n0,1\n0.1,2\n", r"line 1: header has 3 columns, expected 2"),
        ("time [s],acc [g]\n0,1\n0.1,2,3\n", r"line 3: expected 2 comma-separated columns, got 3"),
        ("time [s],acc [g]\n0,1\n0.1\n", r"line 3: expected 2 comma-separated columns, got 1"),
        ("time [s],acc [g]\n0,1\n0.1,x1\n", r"line 3: acceleration 'x1' is not a number"),
        ("time [s],acc [g]\n0,1\nabc,1\n", r"line 3: time 'abc' is not a number"),
        ("time [s],acc [g]\n0,1\n0.1,nan\n", r"line 3: acceleration 'nan' is not finite"),
        ("time [s],acc [g]\n0,1\n", r"need at least 2 data rows, got 1"),
        ("# only a comment\n", r"no header line"),
        ("time [s],acc [g]\n0,1\n0.1,2\n0.1,3\n", r"line 4: time 0.1\d* s is not greater than the previous time 0.1\d* s"),
        ("time [s],acc [g]\n0,1\n0.1,2\n0.05,3\n", r"line 4: time 0.05\d* s is not greater"),
        ("time [s],acc [g]\n0,1\n0.01,2\n0.02,3\n0.04,3\n", r"line 5: uneven time step: 0.02 s here against 0.01 s \(line 3\)"),
        ("time [s],acc [g]\n0,1\n0.02,2\n0.03,3\n0.04,3\n", r"line 3: uneven time step: 0.02 s here against 0.01 s \(line [45]\)"),
        ("time [s],acc [g]\n0.5,1\n0.6,2\n", r"line 2: first time is 0.5 s; the record must start at t = 0 s \(within 1e-9 s\)"),
        ("time [s],acc [g]\n1e-6,1\n0.010001,2\n", r"line 2: first time is 1e-06 s; the record must start at t = 0 s"),
    ],
)
def test_load_csv_rejects_bad_files_naming_file_line_and_problem(tmp_path, text, match):
    assert_refused(load_csv, tmp_path, "bad.csv", text, match)


def test_load_csv_missing_file_says_it_cannot_be_read(tmp_path):
    with raises_one_line(r"^record gone\.csv: cannot read file"):
        load_csv(tmp_path / "gone.csv")


def test_load_csv_time_step_tolerance_is_relative_1e_6_of_the_mean_step(tmp_path):
    # steps 0.01, 0.01, 0.0100001: deviations 3.3e-6 and 6.7e-6 from the mean -> rejected
    uneven = write(tmp_path, "u.csv", "time [s],acc [g]\n0,1\n0.01,2\n0.02,2\n0.0300001,3\n")
    with raises_one_line(r"^record u\.csv: line 5: uneven time step: 0.0100001 s here against 0.01 s"):
        load_csv(uneven)
    # steps 0.01 and 0.01000001: each deviates 5e-7 from the mean -> accepted
    close = write(tmp_path, "c.csv", "time [s],acc [g]\n0,1\n0.01,2\n0.02000001,3\n")
    assert load_csv(close).time_step == pytest.approx(0.010000005, rel=1e-12)


def test_record_lookup_is_np_interp_to_the_bit_and_costs_the_same_on_a_long_record():
    import time

    rng = np.random.default_rng(3)
    long, short = (Record("r", 0.01, rng.standard_normal(n)) for n in (2_000_000, 1_000))
    t = np.concatenate([rng.uniform(-1.0, long.end_time + 1.0, 5000), long.times[::997], [long.end_time, -0.0]])
    reference = np.interp(t, long.times, long.samples, left=0.0, right=0.0)
    assert long.acceleration(t).tobytes() == reference.tobytes()

    def per_call(record):
        start = time.perf_counter()
        for k in range(300):
            record.acceleration(0.003 * k)
        return time.perf_counter() - start

    # one lookup at a time, as the DOP853 path and the controls make them: O(1) in the length
    assert per_call(long) < 3.0 * per_call(short)


def test_load_records_reads_the_at2_and_csv_files_of_a_folder_in_sorted_order(tmp_path):
    from inerter.motions.records import load_records

    shutil.copy(PACOIMA, tmp_path / "b.at2")
    shutil.copy(CHINO_HILLS, tmp_path / "A.AT2")
    (tmp_path / "c.CSV").write_text("time [s],acceleration [g]\n0,0\n0.01,0.1\n0.02,0\n")
    (tmp_path / "notes.txt").write_text("not a record")
    (tmp_path / "sub").mkdir()
    shutil.copy(PACOIMA, tmp_path / "sub" / "d.AT2")  # a subfolder's records are not read
    records = load_records(tmp_path)
    assert [r.name for r in records] == ["A.AT2", "b.at2", "c.CSV"]
    assert np.array_equal(records[1].samples, load_at2(PACOIMA).samples)
    assert records[2].time_step == pytest.approx(0.01) and records[2].samples[1] == pytest.approx(0.1 * G)


def test_load_records_refuses_a_path_that_is_no_folder_or_holds_no_record(tmp_path):
    from inerter.motions.records import load_records

    (tmp_path / "notes.txt").write_text("")
    for path, message in ((tmp_path / "absent", f"folder {tmp_path / 'absent'}: not a folder"),
                          (tmp_path / "notes.txt", f"folder {tmp_path / 'notes.txt'}: not a folder"),
                          (tmp_path, f"folder {tmp_path}: holds no records (*.AT2, *.csv)")):
        with pytest.raises(InputError) as error:
            load_records(path)
        assert (str(error.value), error.value.option) == (message, "folder")


# PEER's older layout (the strong motion database before NGA), as its files were written
OLD_HEADER = ("PEER STRONG MOTION DATABASE RECORD. PROCESSING BY PACIFIC ENGINEERING.\n"
              "IMPERIAL VALLEY 10/15/79 2316, EL CENTRO ARRAY #6, 230\n")


def test_the_older_at2_layout_with_numbers_first_on_line_4_reads_as_the_nga_one(tmp_path):
    old = write(tmp_path, "old.AT2", OLD_HEADER + "ACCELERATION TIME HISTORY IN UNITS OF G.  FILTER POINTS:  HP=0.1 Hz "
                "LP=40.0 Hz\n    5    0.01000    NPTS, DT\n  .1000E-01 -.2000E-01  .3000E-01\n  .0000E+00  .5000E-02\n")
    nga = write(tmp_path, "nga.AT2", AT2_HEADER + "NPTS=    5, DT=   .0100 SEC,\n .01 -.02 .03\n .0 .005\n")
    a, b = load_at2(old), load_at2(nga)
    assert (a.time_step, a.npts) == (b.time_step, b.npts) == (0.01, 5)
    np.testing.assert_array_equal(a.samples, b.samples)
    assert a.samples[1] == -0.02 * G and "EL CENTRO ARRAY #6" in a.source


@pytest.mark.parametrize("name, header, factor", [
    ("v.VT2", AT2_HEADER.replace("ACCELERATION TIME SERIES IN UNITS OF G", "VELOCITY TIME SERIES IN UNITS OF CM/S")
     + "NPTS=    3, DT=   .0050 SEC,\n", 0.01),
    ("v-old.VT2", OLD_HEADER + "VELOCITY TIME HISTORY IN UNITS OF CM/SEC\n    3    0.00500    NPTS, DT\n", 0.01),
    ("d.DT2", AT2_HEADER.replace("ACCELERATION TIME SERIES IN UNITS OF G", "DISPLACEMENT TIME SERIES IN UNITS OF CM")
     + "NPTS=    3, DT=   .0050 SEC,\n", 0.01),
    ("d-old.DT2", OLD_HEADER + "DISPLACEMENT TIME HISTORY IN UNITS OF CM\n    3    0.00500    NPTS, DT\n", 0.01),
])
def test_velocity_and_displacement_files_read_in_si_and_are_refused_as_ground_accelerations(tmp_path, name, header,
                                                                                         factor):
    from inerter.motions.records import load_peer

    path = write(tmp_path, name, header + "  12.5  -40.0  250.0\n")  # cm/s or cm: beyond any acceleration bound in g
    series = load_peer(path)
    assert series.kind == ("velocity" if name.startswith("v") else "displacement")
    assert series.time_step == 0.005 and series.unit == ("m/s" if series.kind == "velocity" else "m")
    np.testing.assert_array_equal(series.values, np.array([12.5, -40.0, 250.0]) * factor)
    with raises_one_line(rf"record {re.escape(name)}: line 3: a {series.kind} record \(\.[VD]T2\); a ground motion is "
                         "its acceleration"):
        load_at2(path)

"""Tests of the `inerter` command: design, info and simulate, their outputs and their errors.

The command runs in-process through `inerter.cli.main.main(argv)`, and as a subprocess to prove
that `python -m inerter.cli` works. Expected values come from the paper's equations
(Makris & Kampas 2016) applied to the written CSV columns, not from the code's output.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import DATA, ROOT
from inerter.cli.main import main

HARDWARE = DATA / "hardware"
PACOIMA = DATA / "RSN77_SFERN_PUL164-hor1.AT2"
from inerter.constants import G  # noqa: E402
RICKER = "ricker:ap=0.5g,Tp=0.5,t0=1.5"
AP, TP, T0_PULSE = 0.5 * G, 0.5, 1.5


def run(capsys, *argv: str) -> tuple[int, str, str]:
    """Runs the command in-process; returns (status, stdout, stderr)."""
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """The columns of a CSV written by `inerter simulate`, by header name."""
    lines = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    names = lines[0].split(",")
    table = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return {name: table[:, i] for i, name in enumerate(names)}


def csv_units(path: Path) -> str:
    return next(line for line in path.read_text().splitlines() if line.startswith("# units:"))


def ricker(t: np.ndarray) -> np.ndarray:
    """Eq 29: ap (1 - 2 pi^2 s^2 / Tp^2) exp(-pi^2 s^2 / Tp^2), s = t - t0."""
    u = (math.pi * (t - T0_PULSE) / TP) ** 2
    return AP * (1.0 - 2.0 * u) * np.exp(-u)


def eq15_solution(t: np.ndarray, *, sigma: float, zeta: float, zeta_d: float = 0.0,
                  w0: float = 2.0 * math.pi) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """u, u', u'' at `t` of (1 + sigma) u'' + 2 (zeta + zeta_d) w0 u' + w0^2 u = -ag (eqs 15
    and 28 divided by m) under the Ricker pulse of eq 29, from rest: integrated here by
    DOP853 at rtol 1e-12, independently of the engines."""
    def accel(tt, u, v):
        return (-ricker(tt) - 2.0 * (zeta + zeta_d) * w0 * v - w0**2 * u) / (1.0 + sigma)

    sol = solve_ivp(lambda tt, y: [y[1], accel(tt, y[0], y[1])], (0.0, t[-1]), [0.0, 0.0], t_eval=t,
                    method="DOP853", rtol=1e-12, atol=1e-15, max_step=TP / 50)
    u, v = sol.y
    return u, v, accel(t, u, v)


@pytest.fixture
def designed(tmp_path, capsys):
    """A rigid single-chain design, sigma 0.5, T0 1 s, zeta 0.05, written by the CLI."""
    path = tmp_path / "sys.toml"
    status, _, err = run(capsys, "design", "--period", "1", "--sigma", "0.5", "--zeta", "0.05", "-o", path)
    assert status == 0, err
    return path


# ------------------------------------------------------------------- design and info


def test_design_writes_the_file_it_reports(tmp_path, capsys):
    path = tmp_path / "sys.toml"
    status, out, err = run(capsys, "design", "--period", "2", "--sigma", "0.8", "-o", path)
    assert status == 0
    assert err == ""
    assert path.is_file()
    assert f"wrote {path}" in out
    assert [p.name for p in tmp_path.iterdir()] == ["sys.toml"]  # no temporary file left


def test_info_prints_the_requested_sigma_and_period(tmp_path, capsys):
    path = tmp_path / "sys.toml"
    assert run(capsys, "design", "--period", "2", "--sigma", "0.8", "-o", path)[0] == 0
    status, out, err = run(capsys, "info", path)
    assert status == 0 and err == ""
    rows = dict(re.split(r"\s{2,}", line.strip(), maxsplit=1) for line in out.splitlines())
    assert float(rows["sigma [-]"]) == pytest.approx(0.8, rel=1e-6)
    assert float(rows["T0 [s]"]) == pytest.approx(2.0, rel=1e-6)


def test_info_json_gives_the_requested_sigma_lambda_and_tau(tmp_path, capsys):
    path = tmp_path / "sys.toml"
    status, _, _ = run(
        capsys, "design", "--period", "0.5", "--sigma", "1.5", "--lambda-ratio", "0.03",
        "--tau-ratio", "0.002", "--pair", "-o", path,
    )
    assert status == 0
    status, out, err = run(capsys, "info", path, "--json")
    assert status == 0 and err == ""
    summary = json.loads(out)
    assert summary["configuration"] == "pair"
    assert summary["frame"] == "flexible"
    assert summary["sigma [-]"] == pytest.approx(1.5, rel=1e-9)
    assert summary["T0 [s]"] == pytest.approx(0.5, rel=1e-9)
    assert summary["lambda/T0 [-]"] == pytest.approx(0.03, rel=1e-9)
    assert summary["tau_f/T0 [-]"] == pytest.approx(0.002, rel=1e-9)
    assert summary["M_R [kg]"] == pytest.approx(1.5 * summary["m [kg]"], rel=1e-9)


def test_info_json_of_a_hand_written_file_gives_its_hand_computed_sigma(capsys):
    status, out, _ = run(capsys, "info", HARDWARE / "valid_two_stage.toml", "--json")
    assert status == 0
    # eq 20 with pinions and shafts, for the numbers in the file
    inertia1 = 2525.0 * 0.8**2 / 2 + 150.0 * 0.32**2 / 2 + 2.0
    inertia2 = 1000.0 * 0.6**2 / 2 + 40.0 * 0.16**2 / 2 + 0.5
    rotational_mass = inertia1 / 0.32**2 + inertia2 * (0.8 / (0.32 * 0.16)) ** 2
    summary = json.loads(out)
    assert summary["sigma [-]"] == pytest.approx(rotational_mass / 1.0e5, rel=1e-12)
    assert summary["lambda [s]"] == pytest.approx(math.sqrt(rotational_mass / 1.0e9), rel=1e-12)


def test_console_entry_runs_design_and_info_as_a_subprocess(tmp_path):
    path = tmp_path / "sys.toml"
    command = [sys.executable, "-m", "inerter.cli"]
    done = subprocess.run([*command, "design", "--period", "1", "--sigma", "0.25", "-o", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    done = subprocess.run([*command, "info", str(path), "--json"], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)["sigma [-]"] == pytest.approx(0.25, rel=1e-9)


def test_console_entry_reports_bad_input_with_status_2_on_one_line(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "inerter.cli", "info", str(HARDWARE / "negative_storey_mass.toml")],
        capture_output=True, text=True, timeout=60,
    )
    assert done.returncode == 2
    assert done.stdout == ""
    assert len(done.stderr.splitlines()) == 1
    assert done.stderr.startswith("inerter: error: ")
    assert "storey.mass = -50000" in done.stderr


def test_design_output_file_has_the_permissions_of_a_normally_created_file(tmp_path, capsys):
    umask = os.umask(0)
    os.umask(umask)
    path = tmp_path / "sys.toml"
    assert run(capsys, "design", "--period", "1", "--sigma", "0.5", "-o", path)[0] == 0
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


# ------------------------------------------------------------------------- simulate


def test_simulate_writes_si_columns_and_json_peaks_that_match_them(designed, tmp_path, capsys):
    out_csv = tmp_path / "out.csv"
    status, out, err = run(capsys, "simulate", designed, "--motion", RICKER, "-o", out_csv, "--json")
    assert status == 0 and err == ""
    peaks = json.loads(out)
    cols = read_csv(out_csv)
    assert {"t", "u", "v", "total_acc", "frame_force"} <= set(cols)
    units = csv_units(out_csv)
    for unit in ("t [s]", "u [m]", "v [m/s]", "total_acc [m/s^2]", "frame_force [N]"):
        assert unit in units
    assert peaks["peak_u"] == pytest.approx(np.max(np.abs(cols["u"])), rel=1e-6)
    assert peaks["peak_total_acc"] == pytest.approx(np.max(np.abs(cols["total_acc"])), rel=1e-6)
    assert peaks["peak_frame_force"] == pytest.approx(np.max(np.abs(cols["frame_force"])), rel=1e-6)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "sys.toml"]


def test_simulate_csv_holds_the_ricker_pulse_in_m_per_s2_and_obeys_eq_15(designed, tmp_path, capsys):
    out_csv = tmp_path / "out.csv"
    assert run(capsys, "simulate", designed, "--motion", RICKER, "-o", out_csv)[0] == 0
    c = read_csv(out_csv)
    t = c["t"]
    assert t[0] == 0.0
    assert np.diff(t) == pytest.approx(np.full(len(t) - 1, t[1] - t[0]), rel=1e-6)
    assert c["ag"] == pytest.approx(ricker(t), abs=1e-8 * AP)
    # eq 15 with sigma 0.5, zeta 0.05, integrated here: the columns are its u, u', u'' and u'' + ag
    u, v, a = eq15_solution(t, sigma=0.5, zeta=0.05)
    for name, expected in (("u", u), ("v", v), ("a", a), ("total_acc", a + ricker(t))):
        assert np.max(np.abs(c[name] - expected)) < 1e-7 * np.max(np.abs(expected)), name
    # eq 24: the inerter pushes on its support with M_R u'', M_R = 0.5 m = 5e4 kg
    assert np.max(np.abs(c["frame_force"] - 0.5 * 1.0e5 * a)) < 1e-7 * 5e4 * np.max(np.abs(a))


def test_simulate_damper_model_uses_zeta_d_and_reports_the_damper_force(designed, tmp_path, capsys):
    out_csv = tmp_path / "out.csv"
    status, out, err = run(capsys, "simulate", designed, "--motion", RICKER, "--model", "damper",
                           "--zeta-d", "0.2", "-o", out_csv, "--json")
    assert status == 0 and err == ""
    c = read_csv(out_csv)
    # eq 28 divided by m, u'' + 2 (zeta + zeta_d) w0 u' + w0^2 u = -ag, integrated here: the
    # damper model leaves the inerter out (sigma = 0)
    u, v, a = eq15_solution(c["t"], sigma=0.0, zeta=0.05, zeta_d=0.2)
    for name, expected in (("u", u), ("v", v), ("a", a)):
        assert np.max(np.abs(c[name] - expected)) < 1e-7 * np.max(np.abs(expected)), name
    damper_force = 2.0 * 0.2 * (2.0 * math.pi) * 1.0e5 * v  # cd u', cd = 2 zeta_d w0 m
    assert np.max(np.abs(c["damper_force"] - damper_force)) < 1e-7 * np.max(np.abs(damper_force))
    peaks = json.loads(out)
    assert peaks["peak_damper_force"] == pytest.approx(np.max(np.abs(c["damper_force"])), rel=1e-6)


@pytest.mark.parametrize("model", [[], ["--model", "damper", "--zeta-d", "0.2"]], ids=["inerter", "damper"])
def test_frequency_domain_peaks_equal_time_domain_peaks_of_damped_hardware(designed, capsys, model):
    status, out, err = run(capsys, "simulate", designed, "--motion", RICKER, *model, "--json", "--domain", "frequency")
    assert status == 0 and err == ""
    frequency = json.loads(out)
    status, out, _ = run(capsys, "simulate", designed, "--motion", RICKER, *model, "--json", "--domain", "time")
    assert status == 0
    time = json.loads(out)
    for key in ("peak_u", "peak_total_acc", "peak_frame_force"):
        assert frequency[key] == pytest.approx(time[key], rel=1e-5), key


def test_frequency_domain_refuses_undamped_hardware_whose_free_vibration_never_dies_out(tmp_path, capsys):
    # Undamped, the storey rings for ever: the FFT's padded window would wrap it around.
    path = tmp_path / "undamped.toml"
    assert run(capsys, "design", "--period", "1", "--sigma", "0.5", "-o", path)[0] == 0
    status, out, err = run(capsys, "simulate", path, "--motion", RICKER, "--json", "--domain", "frequency")
    assert status == 1 and out == "" and err.count("\n") == 1, err
    assert "has not died out" in err and "add damping" in err
    assert run(capsys, "simulate", path, "--motion", RICKER, "--json")[0] == 0  # the time domain runs it


def test_simulate_a_record_writes_it_interpolated_in_m_per_s2_over_the_given_duration(designed, tmp_path, capsys):
    out_csv = tmp_path / "out.csv"
    status, out, err = run(capsys, "simulate", designed, "--motion", PACOIMA, "--duration", "5", "-o", out_csv, "--json")
    assert status == 0 and err == ""
    c = read_csv(out_csv)
    assert c["t"][0] == 0.0
    assert c["t"][-1] == pytest.approx(5.0, abs=1e-9)
    # The record in m/s^2, linearly interpolated between its samples at DT = 0.01 s.
    lines = PACOIMA.read_text().splitlines()
    samples = np.array(" ".join(lines[4:]).split(), dtype=float) * G
    expected = np.interp(c["t"], 0.01 * np.arange(samples.size), samples)
    assert c["ag"] == pytest.approx(expected, abs=1e-8 * np.max(np.abs(samples)))
    assert json.loads(out)["peak_u"] == pytest.approx(np.max(np.abs(c["u"])), rel=1e-6)


# --------------------------------------------------------------------------- errors


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def _short_at2(line3: str = "ACCELERATION TIME SERIES IN UNITS OF G",
               line4: str = "NPTS=   10, DT=   .0100 SEC,", values: str = "0 1e-3 2e-3 1e-3 0\n0 -1e-3 -2e-3 -1e-3 0") -> str:
    return f"PEER NGA STRONG MOTION DATABASE RECORD\nTest, 1/1/2000, Nowhere, 0\n{line3}\n{line4}\n{values}\n"


MOTION_FILES = {
    "bad_unit.AT2": _short_at2(line3="ACCELERATION TIME SERIES IN UNITS OF CM/SEC/SEC"),
    "no_dt.AT2": _short_at2(line4="NPTS=   10"),
    "nan_value.AT2": _short_at2(values="0 1e-3 NaN 1e-3 0\n0 -1e-3 -2e-3 -1e-3 0"),
    "uneven.csv": "time [s],acceleration [g]\n0,0\n0.01,0.1\n0.02,0.2\n0.035,0.1\n0.045,0\n",
    "no_time_unit.csv": "time,acceleration [g]\n0,0\n0.01,0.1\n0.02,0\n",
    "no_acc_unit.csv": "time [s],acceleration\n0,0\n0.01,0.1\n0.02,0\n",
}

SIM = ("simulate", "{hw}", "--motion", RICKER)
ERRORS = [
    # (id, argv with {hw} = a valid designed file, {dir} = the test folder; pattern on stderr)
    ("design negative sigma", ("design", "--period", "1", "--sigma", "-1"), "--sigma -1: must be >= 0"),
    ("design zero period", ("design", "--period", "0", "--sigma", "0.5"), "--period 0: must be > 0"),
    ("design five stages", ("design", "--period", "1", "--sigma", "0.5", "--stages", "5"), "--stages 5: allowed 1, 2, 3 or 4"),
    ("design tau without lambda", ("design", "--period", "1", "--sigma", "0.5", "--tau-ratio", "0.01"),
     "--tau-ratio 0.01: needs --lambda-ratio (a flexible frame)"),
    ("design pair without chain", ("design", "--period", "1", "--sigma", "0", "--pair"), "--pair: needs --sigma > 0"),
    ("design too heavy", ("design", "--period", "1", "--sigma", "1", "--mass", "1e9", "--design-acceleration", "100"),
     "inerter: error: design: the rack force 1e+11 N needs a module above the largest of 100 mm; split the storey "
     "mass over several devices (smaller --mass) or lower --design-acceleration\n"),
    ("negative storey mass", ("simulate", str(HARDWARE / "negative_storey_mass.toml"), "--motion", RICKER), "storey.mass = -50000"),
    ("nan period", ("simulate", str(HARDWARE / "nan_period.toml"), "--motion", RICKER), "storey.period = nan"),
    ("unknown stage key", ("simulate", str(HARDWARE / "unknown_stage_key.toml"), "--motion", RICKER), "chain[0].stage[1]: unknown key 'colour'"),
    ("non-whole teeth", ("simulate", str(HARDWARE / "non_whole_teeth.toml"), "--motion", RICKER), "chain[0].stage[0].pinion_radius = 0.33"),
    ("rigid frame stiffness", ("simulate", str(HARDWARE / "rigid_frame_with_stiffness.toml"), "--motion", RICKER), "frame.stiffness"),
    ("one-way without sense", ("simulate", str(HARDWARE / "one_way_without_sense.toml"), "--motion", RICKER), "chain[0].sense"),
    ("invalid TOML", ("simulate", str(HARDWARE / "invalid_toml.toml"), "--motion", RICKER), "not valid TOML"),
    ("missing hardware file", ("simulate", "{dir}/absent.toml", "--motion", RICKER), "absent.toml: cannot read"),
    ("lone one-way chain", ("simulate", str(HARDWARE / "lone_one_way_chain.toml"), "--motion", RICKER), "'front' (one-way)"),
    ("ricker missing keys", ("simulate", "{hw}", "--motion", "ricker:ap=0.5g"), "missing key(s) Tp, t0"),
    ("unknown motion kind", ("simulate", "{hw}", "--motion", "wave:ap=1"), "unknown kind 'wave'"),
    ("ap not a number", ("simulate", "{hw}", "--motion", "ricker:ap=abc,Tp=1,t0=2"), "ap = 'abc'"),
    ("negative Tp", ("simulate", "{hw}", "--motion", "ricker:ap=0.5g,Tp=-1,t0=2"), "Tp = -1"),
    ("AT2 unit not g", ("simulate", "{hw}", "--motion", "{dir}/bad_unit.AT2"), "record bad_unit.AT2: line 3"),
    ("AT2 without DT", ("simulate", "{hw}", "--motion", "{dir}/no_dt.AT2"), "record no_dt.AT2: line 4"),
    ("AT2 NaN value", ("simulate", "{hw}", "--motion", "{dir}/nan_value.AT2"), "record nan_value.AT2: line 5: value 'NaN'"),
    ("missing AT2 file", ("simulate", "{hw}", "--motion", "{dir}/absent.AT2"), "record absent.AT2: cannot read"),
    ("CSV uneven step", ("simulate", "{hw}", "--motion", "{dir}/uneven.csv"), "record uneven.csv: line 5: uneven time step"),
    ("CSV no time unit", ("simulate", "{hw}", "--motion", "{dir}/no_time_unit.csv"), "record no_time_unit.csv: line 1: time column 'time' has no unit"),
    ("CSV no acc unit", ("simulate", "{hw}", "--motion", "{dir}/no_acc_unit.csv"), "record no_acc_unit.csv: line 1: acceleration column 'acceleration' has no unit"),
    ("zeta-d on inerter", (*SIM, "--zeta-d", "0.2"), "zeta_d = 0.2"),
    ("damper without zeta-d", (*SIM, "--model", "damper"), "model 'damper': needs zeta_d"),
    ("negative zeta-d", (*SIM, "--model", "damper", "--zeta-d", "-0.2"), "zeta_d = -0.2"),
    ("pair model on single chain", (*SIM, "--model", "pair"), "model 'pair': does not describe"),
    ("maxwell on rigid frame", (*SIM, "--model", "maxwell", "--zeta-d", "0.2"), "model 'maxwell': needs a flexible frame"),
    ("zero dt", (*SIM, "--dt", "0"), "--dt 0 s: allowed 1e-07 s"),
    ("zero dt frequency", (*SIM, "--dt", "0", "--domain", "frequency"), "--dt 0 s: allowed 1e-07 s"),
    ("negative duration", (*SIM, "--duration", "-1"), "--duration -1: must be > 0"),
]


@pytest.mark.parametrize("argv, pattern", [e[1:] for e in ERRORS], ids=[e[0] for e in ERRORS])
def test_bad_input_exits_2_with_one_error_line_and_writes_nothing(tmp_path, capsys, argv, pattern):
    hardware = tmp_path / "sys.toml"
    shutil.copyfile(HARDWARE / "valid_two_stage.toml", hardware)
    hardware.write_text(hardware.read_text().replace('kind = "flexible"', 'kind = "rigid"', 1)
                        .replace("stiffness = 1.0e9\ndamping = 1.0e6\n", ""))
    for name, text in MOTION_FILES.items():
        _write(tmp_path, name, text)
    before = sorted(p.name for p in tmp_path.iterdir())
    suffix = ".toml" if argv[0] == "design" else ".csv"
    output = tmp_path / f"result{suffix}"
    argv = [a.format(hw=hardware, dir=tmp_path) for a in argv] + ["-o", str(output)]
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert out == ""
    assert err.startswith("inerter: error: ")
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert pattern in err
    assert not output.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    "name, pattern",
    [("negative_storey_mass.toml", "storey.mass = -50000"), ("invalid_toml.toml", "not valid TOML"),
     ("unknown_stage_key.toml", "unknown key 'colour'")],
)
def test_info_on_a_bad_hardware_file_exits_2_with_one_error_line(capsys, name, pattern):
    status, out, err = run(capsys, "info", HARDWARE / name)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith(f"inerter: error: {HARDWARE / name}: ")
    assert pattern in err


# ------------------------------------------------------------- the multibody engine


def test_simulate_mujoco_writes_internal_coordinates_and_matches_reduced_peaks(designed, tmp_path, capsys):
    out_mj, out_red = tmp_path / "mj.csv", tmp_path / "red.csv"
    status, stdout, err = run(capsys, "simulate", designed, "--motion", RICKER, "--engine", "mujoco",
                              "--idealisation", "paper", "-o", out_mj, "--json")
    assert status == 0, err
    mj = read_csv(out_mj)
    assert {"t", "u", "v", "total_acc", "frame_force", "chain_theta1", "chain_omega2"} <= set(mj)
    assert "chain_theta1 [rad]" in csv_units(out_mj)
    peaks = json.loads(stdout)
    assert peaks["peak_u"] == pytest.approx(np.max(np.abs(mj["u"])), rel=1e-6)
    status, stdout, err = run(capsys, "simulate", designed, "--motion", RICKER, "-o", out_red, "--json")
    reduced = json.loads(stdout)
    for key in ("peak_u", "peak_total_acc", "peak_frame_force"):
        assert peaks[key] == pytest.approx(reduced[key], rel=2e-3), key


def test_info_reports_sigma_measured_in_mujoco_beside_eq20(designed, capsys):
    status, stdout, _ = run(capsys, "info", designed, "--json")
    info = json.loads(stdout)
    assert info["sigma measured in MuJoCo [-]"] == pytest.approx(info["sigma [-]"], rel=1e-12)


def test_build_writes_mjcf_that_mujoco_loads(designed, tmp_path, capsys):
    import mujoco

    out = tmp_path / "sys.xml"
    status, stdout, err = run(capsys, "build", designed, "-o", out)
    assert status == 0, err
    assert "mujoco.viewer" in stdout
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.neq == 2 and model.nu == 1


def test_build_of_a_ratcheted_pair_writes_two_clutches(tmp_path, capsys):
    import mujoco

    path = tmp_path / "pair.toml"
    run(capsys, "design", "--period", "1", "--sigma", "1", "--pair", "-o", path)
    out = tmp_path / "pair.xml"
    status, stdout, err = run(capsys, "build", path, "-o", out)
    assert status == 0, err
    model = mujoco.MjModel.from_xml_path(str(out))
    assert [model.actuator(i).name for i in range(model.nu)] == ["shaker"]
    # the clutches are joint equalities (locks), after every mesh; the engine switches them
    names = [model.equality(i).name for i in range(model.neq)]
    assert names[-2:] == ["front_clutch", "back_clutch"]
    assert all(model.eq_type[model.equality(n).id] == mujoco.mjtEq.mjEQ_JOINT for n in names[-2:])


def verify_table(stdout: str, title: str) -> list[list[float]]:
    """The rows of numbers (timestep, then one per channel) of the table under `title`."""
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(title)) + 2  # past the column names
    rows = []
    for line in lines[start:]:
        if not re.match(r"\s+[0-9.e-]+\s", line):
            break
        rows.append([float(x) for x in line.split()])
    return rows


def test_verify_prints_differences_at_dt_and_half_dt(designed, capsys):
    status, stdout, err = run(capsys, "verify", designed, "--motion", RICKER, "--duration", "3")
    assert status == 0, err
    rows = verify_table(stdout, "max |difference| / peak:")
    assert len(rows) == 2
    h0, h1 = rows[0][0], rows[1][0]
    assert h1 == pytest.approx(h0 / 2)
    assert all(x < 1e-3 for x in rows[0][1:] + rows[1][1:])
    assert "why:" not in stdout  # nothing to explain


def test_verify_prints_peaks_events_and_the_shifted_difference_and_says_why_the_pair_differs(capsys):
    pair = ROOT / "models" / "fig4-pair-idle" / "fig4-pair-idle.toml"
    status, stdout, err = run(capsys, "verify", pair, "--motion", RICKER, "--duration", "4")
    assert status == 0, err
    pointwise = verify_table(stdout, "max |difference| / peak:")
    shifted = verify_table(stdout, "the same, a jump taken at different samples shifted")
    assert [r[0] for r in shifted] == [r[0] for r in pointwise]
    # total_acc (column 2): the jump at the engagement at 3.46 s, at neighbouring samples
    assert pointwise[0][2] > 0.1 and shifted[0][2] < 0.25 * pointwise[0][2]
    assert shifted[0][1] == pointwise[0][1]  # u has no jumps
    peaks = {line.split()[0]: line.split()[2:] for line in stdout.splitlines()
             if re.match(r"\s+(u|total_acc|frame_force) \[", line)}
    assert set(peaks) == {"u", "total_acc", "frame_force"}
    reduced, at_reduced, multibody, at_multibody, difference = (float(x) for x in peaks["total_acc"])
    assert difference == pytest.approx((multibody - reduced) / reduced, abs=1e-4) and abs(difference) < 5e-3
    assert at_reduced == at_multibody == pytest.approx(1.505)
    events = {m.group(1): m.group(2) for m in re.finditer(r"^  (\w+): (\d+ reduced, \d+ multibody, \d+ paired.*)$",
                                                              stdout, re.MULTILINE)}
    assert set(events) == {"total_acc", "frame_force", "engaged"}
    counts = [int(x) for x in re.match(r"(\d+) reduced, (\d+) multibody, (\d+) paired", events["engaged"]).groups()]
    assert counts[0] == counts[1] == counts[2] > 5  # every engagement and release, in both engines
    assert "u: none in either engine" in stdout
    why = stdout.split("why:")[1]
    assert "total_acc: " in why and "event-time difference" in why.split("total_acc: ")[1].splitlines()[0]


def test_reduced_only_options_are_refused_by_the_mujoco_engine(designed, tmp_path, capsys):
    out = tmp_path / "x.csv"
    status, _, err = run(capsys, "simulate", designed, "--motion", RICKER, "--engine", "mujoco", "--model", "single",
                         "-o", out)
    assert status == 2 and "--model" in err and not out.exists()


@pytest.mark.slow
def test_bench_prints_the_overhead_as_the_ratio_of_the_two_rates_it_measured(capsys):
    status, stdout, err = run(capsys, "bench", "multibody", "--repeats", "1")
    assert status == 0, err
    lines = stdout.splitlines()
    k = next(i for i, line in enumerate(lines) if "overhead" in line)
    raw, engine = (float(lines[i].split("steps/s")[0].split()[-1].replace(",", "")) for i in (k - 2, k - 1))
    # the ratio printed is the one of the two rates measured (the engine's time over raw rollout's)
    assert float(lines[k].split()[1]) == pytest.approx(raw / engine, rel=2e-3)


def test_simulate_writes_a_rerun_recording_and_meshes_export(designed, tmp_path, capsys):
    rec = tmp_path / "run.rrd"
    status, stdout, err = run(capsys, "simulate", designed, "--motion", RICKER, "--engine", "mujoco",
                              "--duration", "1", "--rerun", rec)
    assert status == 0, err
    assert rec.stat().st_size > 10_000 and f"rerun {rec}" in stdout
    status, stdout, err = run(capsys, "meshes", designed, "-o", tmp_path / "meshes")
    assert status == 0, err
    assert sorted(p.name for p in (tmp_path / "meshes").iterdir()) == [
        "chain_pinion1.stl", "chain_pinion2.stl", "chain_rack.stl", "chain_wheel1.stl", "chain_wheel2.stl"]


def test_rerun_with_the_reduced_engine_is_refused(designed, tmp_path, capsys):
    rec = tmp_path / "run.rrd"
    status, _, err = run(capsys, "simulate", designed, "--motion", RICKER, "--rerun", rec)
    assert status == 2 and "--rerun" in err and not rec.exists()


# ------------------------------------------------------------------- outputs are safe


@pytest.mark.parametrize("command", ["simulate", "build"])
def test_an_output_that_is_the_hardware_input_is_refused_and_the_input_kept(designed, capsys, command):
    before = designed.read_bytes()
    argv = [command, designed, "-o", designed] + (["--motion", RICKER] if command == "simulate" else [])
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert err.count("\n") == 1 and "is an input of this run" in err, err
    assert designed.read_bytes() == before


def test_an_output_that_is_the_motion_record_is_refused_and_the_record_kept(designed, tmp_path, capsys):
    record = tmp_path / "pacoima.AT2"
    shutil.copyfile(PACOIMA, record)
    before = record.read_bytes()
    status, _, err = run(capsys, "simulate", designed, "--motion", record, "-o", tmp_path / "." / "pacoima.AT2")
    assert status == 2 and "is an input of this run" in err, err
    assert record.read_bytes() == before


def test_an_output_that_is_a_directory_or_a_pipe_is_refused_before_any_work(designed, tmp_path, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    for target in (folder, pipe):
        status, out, err = run(capsys, "simulate", designed, "--motion", RICKER, "-o", target)
        assert status == 2 and "is not a regular file" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder", "pipe", "sys.toml"]
    assert list(folder.iterdir()) == []


def test_an_output_under_a_file_is_refused(designed, tmp_path, capsys):
    status, _, err = run(capsys, "design", "--period", "1", "--sigma", "1", "-o", designed / "x.toml")
    assert status == 2 and "is not a folder" in err, err


# ------------------------------------------------------------------- spectrum, fit-pulse

ELCENTRO = DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2"


def test_spectrum_writes_the_tidy_csv_of_the_librarys_spectrum_with_units(tmp_path, capsys):
    from inerter.motions.records import load_at2
    from inerter.analysis.spectra import parse_design, response_spectrum

    out = tmp_path / "spec.csv"
    status, stdout, err = run(capsys, "spectrum", "--motion", ELCENTRO, "--periods", "0.1,0.5,2", "--design", "bare",
                              "--design", "pair:sigma=1", "-o", out, "--plot", tmp_path / "spec.png")
    assert status == 0, err
    lines = out.read_text().splitlines()
    header = lines.index("record,design,period,sd,psa,sa_total,frame_force")  # the units line just above it
    assert lines[header - 1].startswith("# units:") and "psa [m/s^2]" in lines[header - 1]
    rows = [line.split(",") for line in lines[header + 1:]]
    assert [(row[1], float(row[2])) for row in rows] == [(d, p) for d in ("bare", "pair:sigma=1") for p in (0.1, 0.5, 2)]
    # the numbers are those of `response_spectrum` (whose PSA is checked against PEER's), to the bit
    direct = response_spectrum(load_at2(ELCENTRO), np.array([0.1, 0.5, 2.0]),
                               designs=[parse_design(d, zeta=0.05) for d in ("bare", "pair:sigma=1")])
    for k, name in enumerate(("sd", "psa", "sa_total", "frame_force"), start=3):
        assert np.array([float(row[k]) for row in rows]).tobytes() == direct.quantities()[name][0].ravel().tobytes(), name
    assert (tmp_path / "spec.png").stat().st_size > 10_000


def test_spectrum_of_several_records_adds_geomean_and_percentile_rows(tmp_path, capsys):
    out = tmp_path / "spec.csv"
    status, _, err = run(capsys, "spectrum", "--motion", ELCENTRO, "--motion", PACOIMA, "--periods", "0.5,1",
                         "--design", "bare", "-o", out)
    assert status == 0, err
    records = [line.split(",")[0] for line in out.read_text().splitlines()[3:]]
    assert records.count("geomean") == 2 and records.count("p16") == 2 and records.count("p84") == 2


def test_spectrum_rotd50_of_two_components_gives_one_psa_per_period(tmp_path, capsys):
    h2 = DATA / "RSN8883_14383980_13849090.AT2"
    h1 = DATA / "RSN8883_14383980_13849360.AT2"
    status, out, err = run(capsys, "spectrum", "--motion", h1, "--motion-pair", h2, "--rotd", "50", "--periods",
                           "0.2,1", "--design", "bare", "--json")
    assert status == 0, err
    data = json.loads(out)
    assert data["component"] == "RotD50" and len(data["psa_m_s2"][0][0]) == 2


@pytest.mark.parametrize("argv, pattern", [
    (["--design", "inerter:sigma=1,mass=3"], "--design 'inerter:sigma=1,mass=3': unknown key 'mass' for 'inerter'; "
                                             "allowed: sigma"),
    (["--design", "bare", "--periods", "0,1"], "--periods '0,1': period 0 s: periods must be > 0"),
    (["--design", "bare", "--periods=-1:2:5"], "--periods '-1:2:5': expected 0 < a <= b"),
    (["--design", "cable"], "--design 'cable': unknown kind 'cable'; allowed: bare, inerter, pair, damper"),
    (["--periods", "1"], "--design: give at least one design (e.g. --design bare) or --hardware"),
    (["--design", "bare", "--zeta", "-1"], "--zeta -1: must be >= 0"),
    # the library's advice names keyword arguments (`engine='reduced'`): the command line names the flags
    (["--design", "damper:zeta_d=0.1", "--engine", "mujoco"], "--design 'damper:zeta_d=0.1': the multibody model has "
                                                              "no viscous damper; use --engine reduced for the "
                                                              "comparison dampers"),
    (["--design", "bare", "--engine", "mujoco", "--peaks", "continuous"],
     "--peaks 'continuous': the multibody engine gives peaks at the record's samples"),
])
def test_spectrum_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, argv, pattern):
    out = tmp_path / "spec.csv"
    status, stdout, err = run(capsys, "spectrum", "--motion", ELCENTRO, *argv, "-o", out)
    assert status == 2 and stdout == ""
    assert err.count("\n") == 1 and pattern in err, err
    assert not out.exists()


def test_spectrum_of_an_empty_records_folder_is_refused(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    status, _, err = run(capsys, "spectrum", "--records", tmp_path / "empty", "--design", "bare",
                         "-o", tmp_path / "x.csv")
    assert status == 2 and "holds no records" in err
    assert not (tmp_path / "x.csv").exists()


def test_fit_pulse_prints_the_fitted_parameters_and_plots(tmp_path, capsys):
    status, out, err = run(capsys, "fit-pulse", PACOIMA, "--kind", "ricker-anti", "--json")
    assert status == 0, err
    fit = json.loads(out)
    assert 0.8 < fit["Tp_s"] < 2.0 and fit["ap_m_s2"] > 0
    status, out, err = run(capsys, "fit-pulse", PACOIMA, "--plot", tmp_path / "fit.png")
    assert status == 0 and (tmp_path / "fit.png").stat().st_size > 10_000


def test_simulate_method_dop853_agrees_with_the_exact_default(designed, tmp_path, capsys):
    peaks = {}
    for method in ("exact", "dop853"):
        status, out, err = run(capsys, "simulate", designed, "--motion", RICKER, "--method", method, "--json")
        assert status == 0, err
        peaks[method] = json.loads(out)
    for key, value in peaks["exact"].items():
        assert value == pytest.approx(peaks["dop853"][key], rel=1e-8)
    status, _, err = run(capsys, "simulate", designed, "--motion", RICKER, "--engine", "mujoco", "--method", "exact")
    assert status == 2 and "--method" in err


def test_sweep_command_computes_then_skips_what_is_done(tmp_path, capsys):
    study = DATA / "studies" / "small.toml"
    status, out, err = run(capsys, "sweep", study, "-o", tmp_path / "sweep", "--quiet", "--workers", "1")
    assert status == 0, err
    assert "4 computed, 0 skipped" in out
    status, out, err = run(capsys, "sweep", study, "-o", tmp_path / "sweep", "--quiet", "--workers", "1")
    assert status == 0 and "0 computed, 4 skipped" in out


@pytest.mark.parametrize("argv", [
    ["simulate", "{hw}", "--motion", RICKER, "-o", "{out}.csv"],
    ["simulate", "{hw}", "--motion", RICKER, "--engine", "mujoco", "--duration", "1.5", "-o", "{out}.csv"],
    ["loads", "{hw}", "--motion", RICKER, "--duration", "1.5", "-o", "{out}.json", "--csv", "{out}.csv"],
    ["spectrum", "--motion", str(DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2"), "--periods", "0.1:3:9",
     "--design", "bare", "--design", "pair:sigma=1", "-o", "{out}.csv"],
], ids=["simulate-reduced", "simulate-mujoco", "loads", "spectrum"])
def test_the_same_input_gives_the_same_bytes(designed, tmp_path, capsys, argv):
    files = []
    for k in range(2):
        out = tmp_path / f"run{k}"
        status, _, err = run(capsys, *[a.format(hw=designed, out=out) for a in argv])
        assert status == 0, err
        files.append(sorted(p.read_bytes() for p in tmp_path.glob(f"run{k}.*")))
    assert files[0] and files[0] == files[1]


# ------------------------------------------------------------- defaults and choices


def test_the_parsers_defaults_and_choices_are_the_librarys_constants_and_enums():
    """Each default or choice list the command shares with the library is the library's own
    (its constant, enum or keyword default), so one changed there changes the command."""
    import argparse
    import importlib
    import inspect

    from inerter import constants
    from tools import bench
    from inerter.analysis import spectra
    from inerter.cli.parser import build_parser
    from inerter.multibody.mjcf import ClutchModel
    from inerter.paper import experiments
    from inerter.paper.reproduce import reproduce
    from inerter.multibody.recording import record

    def default(function, name):
        return inspect.signature(function).parameters[name].default

    def choices(command, dest):
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
        return next(a for a in sub._actions if a.dest == dest).choices

    design = importlib.import_module("inerter.hardware.design")  # the package's `design` is the function
    parser = build_parser()
    args = parser.parse_args(["design", "--period", "1", "--sigma", "1", "-o", "x.toml"])
    assert (args.mass, args.zeta, args.stages, args.braking_ratio, args.design_acceleration) == (
        design.DEFAULT_MASS, design.DEFAULT_ZETA, design.DEFAULT_STAGES, design.DEFAULT_BRAKING_RATIO,
        design.DEFAULT_DESIGN_ACCELERATION)
    assert [default(design.design, k) for k in ("mass", "zeta", "stages", "braking_ratio", "design_acceleration")] \
        == [args.mass, args.zeta, args.stages, args.braking_ratio, args.design_acceleration]
    args = parser.parse_args(["simulate", "h.toml", "--motion", RICKER])
    assert args.fps == constants.DEFAULT_FPS == default(record, "fps")
    args = parser.parse_args(["loads", "h.toml", "--motion", RICKER])
    assert args.clutch == ClutchModel.LOCK.value and choices("loads", "clutch") == [c.value for c in ClutchModel]
    args = parser.parse_args(["paper"])
    assert (args.points, args.jobs) == (experiments.REPRODUCE_POINTS, experiments.REPRODUCE_JOBS) \
        == (default(reproduce, "points"), default(reproduce, "jobs"))
    args = parser.parse_args(["spectrum"])
    assert args.zeta == spectra.DEFAULT_ZETA == default(spectra.parse_design, "zeta")
    assert args.peaks == spectra.Peaks.SAMPLES.value == default(spectra.response_spectrum, "peaks").value
    assert choices("spectrum", "peaks") == [p.value for p in spectra.Peaks]
    assert parser.parse_args(["bench"]).repeats is None  # the harness's own: it is not in the package
    assert bench.DEFAULT_REPEATS == default(bench.run_benchmarks, "repeats") == default(bench.engine_overhead, "repeats")
    assert parser.parse_args(["departure"]).ratios == list(experiments.DEPARTURE_RATIOS)
    assert parser.parse_args(["braking"]).ratios == list(experiments.BRAKING_RATIOS)


def test_the_documented_spectrum_example_reads_the_bundled_record_by_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # docs/records-and-spectra.md's first command, from a folder without the file
    status, _, err = run(capsys, "spectrum", "--motion", "RSN6_IMPVALL.I_I-ELC180-hor1.AT2", "--periods", "0.05:10:5",
                         "--zeta", "0.05", "--design", "bare", "--design", "pair:sigma=1", "-o", "spec.csv")
    assert status == 0, err
    rows = (tmp_path / "spec.csv").read_text().splitlines()
    assert sum(row.startswith("RSN6_IMPVALL.I_I-ELC180-hor1.AT2,") for row in rows) == 2 * 5


def test_the_harness_commands_say_in_one_line_that_they_need_a_checkout(capsys, monkeypatch, tmp_path):
    import inerter.cli.main as cli

    monkeypatch.setattr(cli, "__file__", str(tmp_path / "site-packages" / "inerter" / "cli" / "main.py"))
    for argv in (["tables", "--list"], ["bench", "spectra"]):
        status, out, err = run(capsys, *argv)
        assert status == 2 and out == "", argv
        assert err.count("\n") == 1 and f"inerter {argv[0]}: needs a checkout of the repository" in err, err


def test_every_command_of_the_parser_has_its_handler():
    import argparse

    import inerter.cli.main as cli
    from inerter.cli.parser import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for command in sub.choices:
        assert callable(getattr(cli, "_cmd_" + command.replace("-", "_"))), command


def test_tolerance_writes_its_map_and_limits_and_states_each_findings_largest_backlash_and_mu(tmp_path, capsys):
    status, out, err = run(capsys, "tolerance", "--points", "3", "--ratios", "6", "--ap", "0.3", "-o",
                           str(tmp_path / "tol"))
    assert status == 0, err
    assert "largest backlash [mm]" in out and "Fig 6: sigma=1 suppresses Sd for T0/Tp > 1.5" in out
    for name in ("tolerance-map.csv", "tolerance-limits.csv", "tolerance-map.png"):
        assert (tmp_path / "tol" / name).is_file()


@pytest.mark.parametrize("args, words", [
    (["--friction-max", "2"], "--friction-max 2: allowed mu > 0 and up to 1"),
    (["--ap", "0"], "--ap 0: allowed a pulse amplitude > 0 and up to 5 g"),
    (["--points", "1"], "--points 1 / --ratios 60: allowed 2 or more"),
])
def test_tolerance_refuses_bad_grids_in_one_line_with_status_2_and_writes_nothing(tmp_path, capsys, args, words):
    status, _, err = run(capsys, "tolerance", *args, "-o", str(tmp_path / "tol"))
    assert status == 2 and words in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "tol").exists()


def test_rig_prints_the_work_per_cycle_and_writes_the_force_history(tmp_path, capsys):
    status, out, err = run(capsys, "rig", "models/fig4-single/fig4-single.toml", "--stroke", "sine:X=20mm,f=1,cycles=2",
                           "-o", str(tmp_path / "rig.csv"))
    assert status == 0, err
    assert "work per steady cycle [J]" in out and "ideal inerter force amplitude" in out
    assert (tmp_path / "rig.csv").read_text().count("\n") > 100
    status, _, err = run(capsys, "rig", "models/fig4-pair/fig4-pair.toml", "--stroke", "sine:X=20mm,f=1")
    assert status == 2 and "the test rig takes chains without one-way clutches" in err


def test_meshes_that_fail_midway_leave_the_folder_as_it_was(designed, tmp_path, capsys, monkeypatch):
    import tempfile

    folder = tmp_path / "meshes"
    assert run(capsys, "meshes", designed, "-o", folder)[0] == 0
    before = sorted(p.name for p in folder.iterdir())
    real = tempfile.mkstemp
    calls = []

    def failing(*args, **kwargs):  # the third file cannot be written, as on a full disk
        calls.append(1)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", failing)
    status, _, err = run(capsys, "meshes", designed, "-o", folder, "--format", "glb")
    assert status == 2 and "No space left on device" in err and len(calls) == 3
    assert sorted(p.name for p in folder.iterdir()) == before  # no .glb of this run, no temporary file
    calls.clear()
    status, _, _ = run(capsys, "meshes", designed, "-o", tmp_path / "new", "--format", "glb")
    assert status == 2 and not (tmp_path / "new").exists()  # a folder it made goes again

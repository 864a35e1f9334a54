"""Every failure of the `inerter` command is one line on stderr with the right status.

Issue 12, point 2: bad input (status 2), numerical trouble (1), Ctrl-C (130) and bugs
(1, "internal error") each print one line naming the thing to change, with no traceback
unless `--debug` is given; nothing is left behind: no output file, no temporary file, no
MUJOCO_LOG.TXT in the working folder. The commands run in-process (`inerter.cli.main`)
in a fresh working folder (`tmp_path`).
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import mujoco
import numpy as np
import pytest

from inerter import cli
from inerter.cli import main
from inerter.hardware import MAX_DAMPING_RATIO, MAX_LENGTH, MAX_PERIOD, MIN_LENGTH, MIN_PERIOD
from inerter.io import load_hardware, parse_hardware
from inerter.errors import InputError

SINE = "sine:ap=0.5g,Tp=0.5"


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A fresh working folder holding `sys.toml`: a rigid single chain, T0 = 1 s."""
    monkeypatch.chdir(tmp_path)
    assert main(["design", "--period", "1", "--sigma", "0.5", "--zeta", "0.05", "-o", "sys.toml"]) == 0
    return tmp_path


def run(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def leftovers(folder: Path, before: set[str]) -> list[str]:
    """Files that a command left in `folder` (recursively) that were not there `before`."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if str(p.relative_to(folder)) not in before)


def snapshot(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


def assert_one_line(err: str, *patterns: str) -> None:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("inerter: "), err
    assert "Traceback" not in err
    for pattern in patterns:
        assert re.search(pattern, lines[0]), (pattern, lines[0])


def no_mujoco_log(folder: Path) -> None:
    assert not (folder / "MUJOCO_LOG.TXT").exists()


# ------------------------------------------------------------------------- output paths


def _make_targets(folder: Path) -> None:
    (folder / "adir").mkdir()
    (folder / "afile").write_text("x\n")
    ro = folder / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)


OUTPUT_COMMANDS = {
    "simulate": ("simulate", "sys.toml", "--motion", SINE, "-o"),
    "design": ("design", "--period", "1", "--sigma", "0.5", "-o"),
    "build": ("build", "sys.toml", "-o"),
    "loads": ("loads", "sys.toml", "--motion", SINE, "--duration", "1", "-o"),
}
OUTPUTS = {
    "directory": ("adir", r"-o adir: is not a regular file"),
    "read-only folder": ("ro/out.txt", r"-o ro/out\.txt: folder ro is not writable"),
    "under a file": ("afile/out.txt", r"-o afile/out\.txt: afile is not a folder"),
}


@pytest.mark.parametrize("output", OUTPUTS)
@pytest.mark.parametrize("command", OUTPUT_COMMANDS)
def test_unusable_output_paths_are_refused_in_one_line(folder, capsys, monkeypatch, command, output):
    _make_targets(folder)
    path, pattern = OUTPUTS[output]
    if output == "read-only folder" and os.geteuid() == 0:  # root writes anywhere: the folder says it is read-only
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p).name == "ro" else real_access(p, mode, **kw))
    before = snapshot(folder)
    status, out, err = run(capsys, *OUTPUT_COMMANDS[command], path)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: ", pattern)
    assert leftovers(folder, before) == []  # no output, no .NAME.XXXX.tmp
    no_mujoco_log(folder)


def test_an_os_error_while_writing_is_one_line_naming_the_path(folder, capsys, monkeypatch):
    import inerter.io

    def refuse(self):
        raise PermissionError(13, "Permission denied", str(self.path))

    monkeypatch.setattr(inerter.io.write_atomically, "__enter__", refuse)
    status, _, err = run(capsys, "design", "--period", "1", "--sigma", "0.5", "-o", "new.toml")
    assert status == 2
    assert_one_line(err, r"^inerter: error: new\.toml: Permission denied")
    assert not (folder / "new.toml").exists()


# ------------------------------------------------------------------------- hardware files


def _with(folder: Path, old: str, new: str) -> Path:
    text = (folder / "sys.toml").read_text()
    assert re.search(old, text, flags=re.M), old
    path = folder / "bad.toml"
    path.write_text(re.sub(old, new, text, count=1, flags=re.M))
    return path


BAD_FILES = {
    "binary": (lambda f: (f / "bad.toml").write_bytes(bytes(range(256)) * 40),
               r"bad\.toml: not a UTF-8 text file \(byte 0x80 at offset 128\)"),
    "latin-1": (lambda f: (f / "bad.toml").write_bytes((f / "sys.toml").read_text().replace(
        '"T1-sigma0p5"', '"caf\u00e9"').encode("latin-1")), r"bad\.toml: not a UTF-8 text file .*save it as UTF-8"),
    "junk": (lambda f: (f / "bad.toml").write_bytes(np.random.default_rng(1).integers(32, 127, 200_000, np.uint8)
                                                     .tobytes()), r"bad\.toml: not valid TOML"),
    "too large": (lambda f: (f / "bad.toml").write_text("# " + "x" * (2 << 20) + "\n"),
                  r"bad\.toml: is larger than 1 MiB"),
    "nested too deeply": (lambda f: (f / "bad.toml").write_text("x = " + "[" * 100_000 + "]" * 100_000 + "\n"),
                          r"bad\.toml: not valid TOML"),
    "a folder": (lambda f: (f / "bad.toml").mkdir(), r"bad\.toml: cannot read the hardware file"),
    "gear radius 1e300": (lambda f: _with(f, r"^gear_radius = 0\.568$", "gear_radius = 1e300"),
                          r"chain\[0\]\.stage\[1\]\.gear_radius = 1e\+300 m: allowed 1e-06 to 100 m"),
    "face width 1e300": (lambda f: _with(f, r"^face_width = 0\.2$", "face_width = 1e300"),
                         r"stage\[0\]\.face_width = 1e\+300 m: allowed 1e-06 to 100 m"),
    "flywheel thickness 1e300": (lambda f: _with(f, r"^flywheel_thickness = .*$", "flywheel_thickness = 1e300"),
                                 r"stage\[1\]\.flywheel_thickness = 1e\+300 m: allowed 1e-06 to 100 m"),
    "module 1e300": (lambda f: _with(f, r"^module = 0\.02$", "module = 1e300"),
                     r"stage\[0\]\.module = 1e\+300 m: allowed"),
    "period 1e300": (lambda f: _with(f, r"^stiffness = .*$", "period = 1e300"),
                     r"storey\.period = 1e\+300 s: allowed 0\.001 to 1000 s"),
    "stiffness giving T0 1e4 s": (lambda f: _with(f, r"^stiffness = .*$", "stiffness = 0.0394784"),
                                  r"storey\.stiffness = 0\.0394784 N/m: with mass = 100000 kg gives T0 = 10000 s; "
                                  r"allowed T0 0\.001 to 1000 s"),
    "damping ratio 1e300": (lambda f: _with(f, r"^damping_ratio = .*$", "damping_ratio = 1e300"),
                            r"storey\.damping_ratio = 1e\+300: allowed 0 to 100"),
    "storey mass 1e300": (lambda f: _with(f, r"^mass = 100000\.0.*$", "mass = 1e300"),
                          r"storey\.mass = 1e\+300 kg: allowed > 0 and up to 1e\+09 kg"),
    "mesh stiffness 1e300": (lambda f: _with(f, r"^mesh_stiffness = .*$", "mesh_stiffness = 1e300"),
                             r"mesh_stiffness = 1e\+300 N/m per m: allowed"),
    "youngs modulus 1e300": (lambda f: _with(f, r"^youngs_modulus = .*$", "youngs_modulus = 1e300"),
                             r"gear_material\.youngs_modulus = 1e\+300 Pa: allowed"),
}


@pytest.mark.parametrize("case", BAD_FILES)
@pytest.mark.parametrize("command", ["info", "simulate"])
def test_bad_hardware_files_are_one_line_naming_the_field(folder, capsys, command, case):
    make, pattern = BAD_FILES[case]
    make(folder)
    before = snapshot(folder)
    argv = ["info", "bad.toml"] if command == "info" else ["simulate", "bad.toml", "--motion", SINE, "-o", "out.csv"]
    status, out, err = run(capsys, *argv)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: ", pattern)
    assert leftovers(folder, before) == []
    no_mujoco_log(folder)


def test_bounds_are_named_constants_that_the_library_applies_too():
    text = Path(__file__).parent.joinpath("data", "hardware", "valid_two_stage.toml").read_text()
    hardware = parse_hardware(text)
    assert MIN_LENGTH < hardware.chains[0].stages[0].module < MAX_LENGTH
    assert MIN_PERIOD < hardware.T0 < MAX_PERIOD
    import dataclasses

    with pytest.raises(InputError, match=r"storey\.damping_ratio = 101: allowed 0 to 100"):
        dataclasses.replace(hardware.storey, damping_ratio=MAX_DAMPING_RATIO + 1)
    with pytest.raises(InputError, match=r"storey\.stiffness = .* gives T0 = .*; allowed T0 0\.001 to 1000 s"):
        dataclasses.replace(hardware.storey, stiffness=1e-300)
    assert dataclasses.replace(hardware.storey, damping_ratio=MAX_DAMPING_RATIO).damping_ratio == MAX_DAMPING_RATIO


def test_a_period_at_the_bounds_is_accepted(folder):
    for period in (MIN_PERIOD, MAX_PERIOD):
        path = _with(folder, r"^stiffness = .*$", f"period = {period!r}")
        assert load_hardware(path).T0 == pytest.approx(period, rel=1e-12)


# ------------------------------------------------------------------------- steps and sizes


STEP_CASES = {
    "Tp=1e-9 on mujoco": (("simulate", "sys.toml", "--motion", "ricker:ap=0.5g,Tp=1e-9,t0=1e-8", "--engine", "mujoco"),
                          r"the MuJoCo timestep would be 1e-12 s, below the 1e-07 s allowed: it resolves the "
                          r"motion's step .*Tp"),
    "--timestep 1e-9": (("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--timestep", "1e-9"),
                        r"--timestep 1e-09 s: allowed 1e-07 s and longer"),
    "--timestep nan": (("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--timestep", "nan"),
                       r"--timestep nan s: allowed 1e-07 s and longer"),
    "build --timestep 1e-9": (("build", "sys.toml", "-o", "out.xml", "--timestep", "1e-9"),
                              r"--timestep 1e-09 s: allowed 1e-07 s"),
    "loads --timestep 1e-9": (("loads", "sys.toml", "--motion", SINE, "--timestep", "1e-9"),
                              r"--timestep 1e-09 s: allowed 1e-07 s"),
    "--dt 1e-9 reduced": (("simulate", "sys.toml", "--motion", SINE, "--dt", "1e-9"), r"--dt 1e-09 s: allowed 1e-07 s"),
    "--dt 1e-9 mujoco": (("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--dt", "1e-9"),
                         r"--dt 1e-09 s: allowed 1e-07 s"),
    "--duration 1e9 on mujoco": (("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--duration", "1e9"),
                                 r"--duration 1e\+09 s at the MuJoCo timestep 0\.0005 s: 2e\+12 steps and about "
                                 r"[0-9.e+]+ GiB of states, beyond the 1e\+08 steps and 2 GiB allowed; shorten "
                                 r"--duration or give --force"),
    "--duration 1e9 on verify": (("verify", "sys.toml", "--motion", SINE, "--duration", "1e9"),
                                 r"--duration 1e\+09 s .*: 6e\+12 steps"),
    "--duration 1e9 on loads": (("loads", "sys.toml", "--motion", SINE, "--duration", "1e9", "-o", "out.json"),
                                r"--duration 1e\+09 s .*give --force"),
    "--duration 1e300 reduced": (("simulate", "sys.toml", "--motion", SINE, "--duration", "1e300"),
                                 r"gives [0-9.]+e\+302 samples over 1e\+300 s; allowed up to 2e7"),
    "--ratios nan": (("departure", "--ratios", "nan"), r"--ratios nan: allowed T0/Tp from 0\.01 to 100"),
    "--ratios 0": (("departure", "--ratios", "1", "0"), r"--ratios 0: allowed T0/Tp"),
    "braking --ratios inf": (("braking", "--ratios", "inf"), r"--ratios inf: allowed tau_g/T0"),
}


@pytest.mark.parametrize("case", STEP_CASES)
def test_steps_and_sizes_are_refused_before_the_work(folder, capsys, case):
    argv, pattern = STEP_CASES[case]
    before = snapshot(folder)
    status, out, err = run(capsys, *argv)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: ", pattern)
    assert not re.search(r"\d{12,}", err)  # no 300-digit counts
    assert out == ""
    assert leftovers(folder, before) == []
    no_mujoco_log(folder)


def test_force_lifts_the_bound_on_the_work(folder, capsys, monkeypatch):
    import inerter.engines

    seen = {}

    def fake(hardware, motion, **options):
        seen.update(options)
        raise KeyboardInterrupt  # the run starts: stop it there

    monkeypatch.setattr(inerter.engines, "simulate", fake)
    status, _, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--duration", "1e9",
                         "--force")
    assert status == 130
    assert seen["duration"] == 1e9


# ------------------------------------------------------------------------- status by kind of failure


def _raiser(error: BaseException):
    def command(args):
        raise error
    return command


def test_ctrl_c_is_one_line_and_status_130(folder, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_cmd_simulate", _raiser(KeyboardInterrupt()))
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE)
    assert status == 130
    assert err == "inerter: interrupted\n"


def test_an_unexpected_error_is_an_internal_error_line(folder, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_cmd_info", _raiser(RuntimeError("the flux capacitor\nis empty")))
    status, out, err = run(capsys, "info", "sys.toml")
    assert status == 1
    assert_one_line(err, r"^inerter: internal error: RuntimeError: the flux capacitor is empty "
                         r"\(run with --debug for the traceback; please report it\)$")


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_lets_the_error_propagate(folder, capsys, monkeypatch, where):
    monkeypatch.setattr(cli, "_cmd_info", _raiser(RuntimeError("boom")))
    argv = ["--debug", "info", "sys.toml"] if where == "before" else ["info", "sys.toml", "--debug"]
    with pytest.raises(RuntimeError, match="boom"):
        main(argv)


@pytest.mark.parametrize("error, pattern", [
    (FloatingPointError("overflow encountered in multiply"),
     r"^inerter: numerical trouble: FloatingPointError: overflow encountered in multiply; .*extreme values"),
    (OverflowError("(34, 'Numerical result out of range')"), r"^inerter: numerical trouble: OverflowError: "),
    (np.linalg.LinAlgError("Singular matrix"), r"^inerter: numerical trouble: LinAlgError: Singular matrix; "),
    (ZeroDivisionError("float division by zero"), r"^inerter: numerical trouble: ZeroDivisionError: "),
    (MemoryError("Unable to allocate 31.1 GiB"), r"^inerter: numerical trouble: out of memory \(Unable to allocate"),
])
def test_numerical_trouble_deep_inside_is_status_1(folder, capsys, monkeypatch, error, pattern):
    monkeypatch.setattr(cli, "_cmd_info", _raiser(error))
    status, _, err = run(capsys, "info", "sys.toml")
    assert status == 1
    assert_one_line(err, pattern)


def test_python_warnings_do_not_add_lines_to_a_failure(folder, capsys, monkeypatch):
    def command(args):
        np.float64(1e300) * np.float64(1e300)  # RuntimeWarning: overflow
        raise InputError("--thing 1: allowed 2 to 3")

    monkeypatch.setattr(cli, "_cmd_info", command)
    status, _, err = run(capsys, "info", "sys.toml")
    assert status == 2
    assert err == "inerter: error: --thing 1: allowed 2 to 3\n"


def test_no_command_lists_the_commands(capsys):
    status, out, err = run(capsys)
    assert status == 2
    for command in ("design", "info", "simulate", "build", "loads", "spectrum", "paper"):
        assert re.search(rf"^\s+{command}\s", out, flags=re.M), command
    assert "--debug" in out


# ------------------------------------------------------------------------- MuJoCo's warnings and log


def _warn_in_mujoco(args):
    """A command in which MuJoCo warns (a NaN position), then the engine gives up."""
    model = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><body><joint type="slide"/><geom size="1"/></body></worldbody></mujoco>')
    data = mujoco.MjData(model)
    data.qpos[0] = np.nan
    mujoco.mj_step(model, data)
    from inerter.errors import NumericalError

    raise NumericalError("MuJoCo warned during the run; lower the timestep")


def test_a_mujoco_warning_is_in_the_one_line_and_not_in_a_log(folder, capsys, monkeypatch):
    monkeypatch.setattr(cli, "_cmd_info", _warn_in_mujoco)
    status, out, err = run(capsys, "info", "sys.toml")
    assert status == 1
    assert_one_line(err, r"^inerter: numerical trouble: MuJoCo warned during the run; lower the timestep; "
                         r"MuJoCo warned: Nan, Inf or huge value in QPOS")
    no_mujoco_log(folder)
    assert mujoco.get_mju_user_warning() is None  # the handler is put back
    assert mujoco.MjLogConfig.get().logto_file


def test_a_diverging_mujoco_run_leaves_no_log(folder, capsys):
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", "sine:ap=1e12,Tp=0.5", "--engine", "mujoco",
                           "--duration", "0.01")
    assert status == 1
    assert_one_line(err, r"^inerter: numerical trouble: .*MuJoCo warned: Nan, Inf or huge value")
    no_mujoco_log(folder)


def test_a_log_a_worker_wrote_is_read_and_removed(folder, capsys, monkeypatch):
    def worker_wrote(args):
        Path("MUJOCO_LOG.TXT").write_text("WARNING Wed Dec 16 06:22:46 2026: Nan, Inf or huge value in QACC at DOF 2.\n")
        from inerter.errors import NumericalError

        raise NumericalError("MuJoCo warned during the run")

    monkeypatch.setattr(cli, "_cmd_info", worker_wrote)
    status, _, err = run(capsys, "info", "sys.toml")
    assert status == 1
    assert_one_line(err, r"MuJoCo warned: Nan, Inf or huge value in QACC at DOF 2\.$")
    no_mujoco_log(folder)


def test_a_log_that_was_there_before_is_left_alone(folder, capsys):
    (folder / "MUJOCO_LOG.TXT").write_text("someone else's\n")
    assert run(capsys, "info", "sys.toml")[0] == 0
    assert (folder / "MUJOCO_LOG.TXT").read_text() == "someone else's\n"


# ------------------------------------------------------------------------- the reduced engine's error path


def test_the_integrator_failing_before_its_first_output_gives_its_message(folder, capsys, monkeypatch):
    """reduced.py read sol.t[-1] of an empty array when DOP853 failed before its first
    output time, so the intended message never printed."""
    import inerter.reduced
    from scipy.integrate._ivp.ivp import OdeResult

    def failing(fun, span, y0, **options):
        return OdeResult(t=np.empty(0), y=np.empty((len(y0), 0)), status=-1, t_events=None, y_events=None,
                         message="Required step size is less than spacing between numbers.")

    monkeypatch.setattr(inerter.reduced, "solve_ivp", failing)
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--method", "dop853")
    assert status == 1
    assert_one_line(err, r"^inerter: numerical trouble: .*the integrator failed after t = 0 s \(Required step size")

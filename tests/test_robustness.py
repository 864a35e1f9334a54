"""Every failure of the `inerter` command is one line on stderr with the right status.

Issue 12, point 2: bad input (status 2), numerical trouble (1), Ctrl-C (130) and bugs
(1, "internal error") each print one line naming the thing to change, with no traceback
unless `--debug` is given; nothing is left behind: no output file, no temporary file, no
MUJOCO_LOG.TXT in the working folder. The commands run in-process (`inerter.cli.main.main`)
in a fresh working folder (`tmp_path`).
"""

# Issue 12's list of failures, each with the test that reproduces it (here unless named):
#
# Data loss
#   simulate SYS.toml -o SYS.toml, build SYS.toml -o SYS.toml
#       cli/test_main.py::test_an_output_that_is_the_hardware_input_is_refused_and_the_input_kept
#   -o the motion's record (CSV; AT2)   test_an_output_that_is_the_motion_csv_is_refused_and_the_record_kept;
#       cli/test_main.py::test_an_output_that_is_the_motion_record_is_refused_and_the_record_kept
#   -o a named pipe, a symlink, a device     test_an_output_that_is_a_pipe_a_link_or_a_device_is_left_as_it_was
# Tracebacks and the wrong exit status
#   -o a directory, a read-only folder, under a file: simulate, design, build, loads, --rerun
#       test_unusable_output_paths_are_refused_in_one_line; meshes (and paper, sweep, whose -o
#       is a folder): test_unusable_output_folders_are_refused_in_one_line
#   a binary, Latin-1, 50 MB hardware file  test_bad_hardware_files_are_one_line_naming_the_field[binary,
#       latin-1, junk, too large]
#   gear radius, face width, flywheel thickness 1e300   the same test [gear radius 1e300, ...]
#   Tp=1e-9 on mujoco           test_steps_and_sizes_are_refused_before_the_work[Tp=1e-9 on mujoco]
#   a tiny AT2 step on mujoco   test_a_record_step_too_fine_for_mujoco_is_refused_before_the_run
#   --timestep 1e-9, --duration 1e9 on mujoco   test_steps_and_sizes_are_refused_before_the_work
#   departure with a zero ratio     test_steps_and_sizes_are_refused_before_the_work[--ratios 0]
# Wrong numbers with exit 0
#   a storey with no chain at --timestep 0.5 and 1 on mujoco
#       test_a_step_too_coarse_for_a_bare_storey_is_refused_before_the_run
# The bug in the error path (damping_ratio = 1e300)
#   test_bad_hardware_files_are_one_line_naming_the_field[damping ratio 1e300] (refused where read);
#   test_the_integrator_failing_before_its_first_output_gives_its_message (the empty sol.t)
# Leftovers
#   .NAME.XXXX.tmp after -o a directory     test_unusable_output_paths_are_refused_in_one_line (leftovers)
#   MUJOCO_LOG.TXT in the working folder    test_a_mujoco_warning_is_in_the_one_line_and_not_in_a_log,
#       test_a_diverging_mujoco_run_leaves_no_log, test_a_log_a_worker_wrote_is_read_and_removed
#   the log tracked in src/     test_no_mujoco_log_is_in_the_sources
# Silent hangs
#   --duration 1e4 on mujoco    test_a_long_mujoco_run_shows_a_progress_bar_with_its_step_count
#   a 10-million-row CSV record     test_the_csv_reader_reads_a_long_record_fast_and_as_the_line_reader_does,
#       test_a_record_file_larger_than_any_record_is_refused_by_size; the O(1) lookup:
#       motions/test_records.py::test_record_lookup_is_np_interp_to_the_bit_and_costs_the_same_on_a_long_record
#   design --lambda-ratio 1e-6 (single and pair)    test_an_extreme_design_is_refused_naming_the_option
#   a 1e-4 s storey on mujoco   test_bad_hardware_files_are_one_line_naming_the_field[period 1e-4]
#   a 1e4 s storey with the default duration    the same test [stiffness giving T0 1e4 s]
# Interruption
#   mujoco.rollout ignores Ctrl-C   multibody/test_engine.py::test_ctrl_c_stops_a_long_multibody_run_within_a_second
#   a traceback wall on Ctrl-C  test_ctrl_c_is_one_line_and_status_130 (the command);
#       test_workers_start_with_ctrl_c_ignored_and_are_ended_with_their_pool (the workers' own tracebacks);
#       test_ctrl_c_in_a_command_with_worker_processes_is_one_line (slow: a real SIGINT to the group)
#   an interrupted paper leaves no mark
#       paper/test_paper_figures.py::test_an_interrupted_paper_run_is_marked_incomplete_and_a_rerun_redoes_only_what_is_missing
# Messages that name what the user never gave
#   period = 1e300 as storey.stiffness = 0  test_bad_hardware_files_are_one_line_naming_the_field[period 1e300]
#   --ratios nan as RickerPulse: Tp     test_steps_and_sizes_are_refused_before_the_work[--ratios nan]
#   dt = 50 s on T0 = 1e4 s with no --dt    refused where read: [stiffness giving T0 1e4 s] above;
#       a short --duration: test_a_duration_shorter_than_the_output_step_names_the_duration
#   300-digit sample counts     test_steps_and_sizes_are_refused_before_the_work (no 12-digit number)
#   "lower the timestep" where the tool chose 5e-8 s    [Tp=1e-9 on mujoco] (names the motion's step)
# Usage errors
#   --stages 0, --duration abc, --points 0      test_usage_errors_end_in_one_line_naming_the_option
#   inerter with no command     test_no_command_lists_the_commands

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import mujoco
import numpy as np
import pytest

from inerter.cli import main as cli  # the module
from inerter.cli.main import main
from inerter.hardware.description import MAX_DAMPING_RATIO, MAX_LENGTH, MAX_PERIOD, MIN_LENGTH, MIN_PERIOD
from inerter.hardware.files import load_hardware, parse_hardware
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
    "rerun": ("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--duration", "1", "--rerun"),
    "design": ("design", "--period", "1", "--sigma", "0.5", "-o"),
    "build": ("build", "sys.toml", "-o"),
    "loads": ("loads", "sys.toml", "--motion", SINE, "--duration", "1", "-o"),
}
OUTPUTS = {
    "directory": ("adir", r"(-o|--rerun) adir: is not a regular file"),
    "read-only folder": ("ro/out.txt", r"(-o|--rerun) ro/out\.txt: folder ro is not writable"),
    "under a file": ("afile/out.txt", r"(-o|--rerun) afile/out\.txt: afile is not a folder"),
}


def _read_only_even_as_root(monkeypatch) -> None:
    """Root writes anywhere: there the folder `ro` says it is not writable."""
    if os.geteuid() == 0:
        real_access = os.access
        monkeypatch.setattr(os, "access", lambda p, mode, **kw: False if Path(p).name == "ro" else real_access(p, mode, **kw))


@pytest.mark.parametrize("output", OUTPUTS)
@pytest.mark.parametrize("command", OUTPUT_COMMANDS)
def test_unusable_output_paths_are_refused_in_one_line(folder, capsys, monkeypatch, command, output):
    _make_targets(folder)
    path, pattern = OUTPUTS[output]
    if output == "read-only folder":
        _read_only_even_as_root(monkeypatch)
    before = snapshot(folder)
    status, out, err = run(capsys, *OUTPUT_COMMANDS[command], path)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: ", pattern)
    assert leftovers(folder, before) == []  # no output, no .NAME.XXXX.tmp
    no_mujoco_log(folder)


def test_an_os_error_while_writing_is_one_line_naming_the_path(folder, capsys, monkeypatch):
    import inerter.io.tables

    def refuse(self):
        raise PermissionError(13, "Permission denied", str(self.path))

    monkeypatch.setattr(inerter.io.tables.write_atomically, "__enter__", refuse)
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
    "period 1e-4": (lambda f: _with(f, r"^stiffness = .*$", "period = 1e-4"),
                    r"storey\.period = 0\.0001 s: allowed 0\.001 to 1000 s"),
    "a named pipe": (lambda f: os.mkfifo(f / "bad.toml"), r"bad\.toml: not valid TOML|bad\.toml: .*missing"),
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
                          r"motion 'ricker:ap=0\.5g,Tp=1e-9,t0=1e-8': Tp = 1e-9: allowed 0\.0001 to 1000 s"),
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
                                 r"--duration 1e\+300 s: gives [0-9.]+e\+302 samples at the output step 0\.0025 s "
                                 r"\(T0/200 or the motion's step\), beyond the 2e\+07 allowed"),
    "a default duration of 1e5 s": (("simulate", "sys.toml", "--motion", "sine:ap=0.5g,Tp=1000,t0=1e5"),
                                    r"^inerter: error: the default duration 1\.01e\+05 s \(the motion and 3 periods "
                                    r"of the slowest mode\): gives 2\.02e\+07 samples"),
    "ap 1e300": (("simulate", "sys.toml", "--motion", "sine:ap=1e300,Tp=0.5", "--engine", "mujoco"),
                 r"ap = 1e300: allowed up to 100 g"),
    "--fps 1e-300": (("simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--rerun", "out.rrd", "--fps",
                      "1e-300"), r"--fps 1e-300: allowed 0\.001 frames per simulated second and more"),
    "--periods n 1e8": (("spectrum", "--motion", SINE, "--design", "bare", "--periods", "0.1:10:100000000"),
                        r"--periods '0\.1:10:100000000': n = 100000000: allowed 1 to 10000 periods"),
    "--periods 1e-300": (("spectrum", "--motion", SINE, "--design", "bare", "--periods", "1e-300,1"),
                         r"period 1e-300 s: allowed 0\.001 to 1000 s"),
    "--points 1e9": (("paper", "--points", "1000000000", "-o", "res"), r"--points 1000000000: allowed 1 to 1000"),
    "--repeats 1e6": (("bench", "--repeats", "1000000"), r"--repeats 1000000: allowed 1 to 100"),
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


def test_a_diverging_mujoco_run_leaves_no_log(folder, capsys, monkeypatch):
    import inerter.motions.specs
    from inerter.motions.pulses import SinePulse

    # a ground acceleration of 1e11 g, beyond what a motion spec may give (100 g), diverges
    monkeypatch.setattr(inerter.motions.specs, "parse_motion", lambda spec: SinePulse(1e12, 0.5))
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
    import inerter.reduced.dop853
    from scipy.integrate._ivp.ivp import OdeResult

    def failing(fun, span, y0, **options):
        return OdeResult(t=np.empty(0), y=np.empty((len(y0), 0)), status=-1, t_events=None, y_events=None,
                         message="Required step size is less than spacing between numbers.")

    monkeypatch.setattr(inerter.reduced.dop853, "solve_ivp", failing)
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--method", "dop853")
    assert status == 1
    assert_one_line(err, r"^inerter: numerical trouble: .*the integrator failed after t = 0 s \(Required step size")


# ------------------------------------------------------------------------- outputs that are not files


def _special_target(folder: Path, kind: str) -> tuple[Path, object]:
    """A pipe, a symbolic link to a file, or a character device in `folder`, and what it is."""
    if kind == "pipe":
        path = folder / "pipe"
        os.mkfifo(path)
    elif kind == "symlink":
        (folder / "target.txt").write_text("keep me\n")
        path = folder / "link"
        path.symlink_to("target.txt")
    else:
        if os.geteuid() != 0:  # a user cannot replace /dev/null, nor make a device node
            return Path("/dev/null"), os.stat("/dev/null").st_rdev
        path = folder / "null"
        os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    return path, None


def _kind_of(path: Path) -> str:
    mode = os.lstat(path).st_mode
    return "pipe" if stat.S_ISFIFO(mode) else "symlink" if stat.S_ISLNK(mode) else \
        "device" if stat.S_ISCHR(mode) else "file" if stat.S_ISREG(mode) else "other"


@pytest.mark.parametrize("kind", ["pipe", "symlink", "device"])
@pytest.mark.parametrize("command", ["simulate", "rerun", "design", "build", "loads"])
def test_an_output_that_is_a_pipe_a_link_or_a_device_is_left_as_it_was(folder, capsys, command, kind):
    path, _ = _special_target(folder, kind)
    before = snapshot(folder)
    status, out, err = run(capsys, *OUTPUT_COMMANDS[command], path)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: ", r"is not a regular file|is a symbolic link")
    assert _kind_of(path) == kind  # not replaced by a regular file
    if kind == "symlink":
        assert (folder / "target.txt").read_text() == "keep me\n"
    assert leftovers(folder, before) == []


OUTPUTS_ON_THE_RECORD = {
    "simulate -o": ("simulate", "sys.toml", "--motion", "rec.csv", "-o", "rec.csv"),
    "simulate -o ./": ("simulate", "sys.toml", "--motion", "rec.csv", "-o", "./rec.csv"),
    "simulate --rerun": ("simulate", "sys.toml", "--motion", "rec.csv", "--engine", "mujoco", "--rerun", "rec.csv"),
    "loads --csv": ("loads", "sys.toml", "--motion", "rec.csv", "--csv", "rec.csv"),
    "spectrum -o": ("spectrum", "--motion", "rec.csv", "--design", "bare", "--periods", "1", "-o", "rec.csv"),
    "fit-pulse --plot": ("fit-pulse", "rec.csv", "--plot", "rec.csv"),
}


@pytest.mark.parametrize("case", OUTPUTS_ON_THE_RECORD)
def test_an_output_that_is_the_motion_csv_is_refused_and_the_record_kept(folder, capsys, case):
    t = np.arange(200) * 0.01
    record = folder / "rec.csv"
    record.write_text("time [s],acceleration [g]\n" + "".join(f"{x:.2f},{0.3 * np.sin(6 * x):.6f}\n" for x in t))
    before = record.read_bytes()
    status, out, err = run(capsys, *OUTPUTS_ON_THE_RECORD[case])
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: (-o|--rerun|--csv|--plot) (\./)?rec\.csv: is an input of this run")
    assert record.read_bytes() == before


FOLDER_COMMANDS = {
    "meshes": ("meshes", "sys.toml", "-o"),
    "paper": ("paper", "-o"),
    "paper --recordings": ("paper", "--recordings"),
    "sweep": ("sweep", "study.toml", "-o"),
}
FOLDERS = {
    "a file": ("afile", r"afile: is a file, not a folder"),
    "read-only folder": ("ro/out", r"ro/out: folder ro is not writable"),
    "under a file": ("afile/out", r"afile/out: afile is not a folder"),
    "an input": ("sys.toml", r"sys\.toml: is an input of this run|sys\.toml: is a file, not a folder"),
}


@pytest.mark.parametrize("output", FOLDERS)
@pytest.mark.parametrize("command", FOLDER_COMMANDS)
def test_unusable_output_folders_are_refused_in_one_line(folder, capsys, monkeypatch, command, output):
    """meshes, paper and sweep write folders: refused before any work, like a file output."""
    _make_targets(folder)
    (folder / "study.toml").write_text('records = ["ricker:ap=0.5g,Tp=0.5,t0=1.5"]\nperiods = [1.0]\n'
                                       'designs = ["bare"]\n')
    path, pattern = FOLDERS[output]
    if output == "read-only folder":
        _read_only_even_as_root(monkeypatch)
    hardware_bytes = (folder / "sys.toml").read_bytes()
    before = snapshot(folder)
    status, out, err = run(capsys, *FOLDER_COMMANDS[command], path)
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: (-o|--recordings) " + pattern)
    assert out == ""  # nothing started
    assert leftovers(folder, before) == []
    assert (folder / "sys.toml").read_bytes() == hardware_bytes


# ------------------------------------------------------------------------- steps too fine or too coarse


def test_a_record_step_too_fine_for_mujoco_is_refused_before_the_run(folder, capsys):
    (folder / "fine.AT2").write_text("PEER NGA STRONG MOTION DATABASE RECORD\nfine\n"
                                     "ACCELERATION TIME SERIES IN UNITS OF G\nNPTS= 5, DT= 1e-9 SEC,\n0 .1 .2 .1 0\n")
    before = snapshot(folder)
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", "fine.AT2", "--engine", "mujoco")
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: the MuJoCo timestep would be 2e-10 s, below the 1e-07 s allowed: it "
                         r"resolves the motion's step 1e-09 s .*--timestep 1e-07 or longer")
    assert leftovers(folder, before) == []


def test_a_frame_too_stiff_for_mujoco_names_the_frame_rule_with_the_locks_20_steps(folder, capsys):
    """The command once retyped the rules and said 80 steps, the viscous clutch's, for locks."""
    assert main(["design", "--period", "0.1", "--sigma", "1", "--mass", "1", "--pair", "--lambda-ratio", "1e-5",
                 "--tau-ratio", "0.01", "-o", "stiff.toml"]) == 0
    capsys.readouterr()
    before = snapshot(folder)
    status, out, err = run(capsys, "simulate", "stiff.toml", "--motion", "ricker:ap=0.1g,Tp=0.1,t0=0.2", "--engine",
                           "mujoco")
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: the MuJoCo timestep would be 5e-08 s, below the 1e-07 s allowed: it "
                         r"resolves the frame's retardation time lambda = 1e-06 s with 20 steps; give a softer frame")
    assert leftovers(folder, before) == []


@pytest.mark.parametrize("timestep", ["0.5", "1"])
def test_a_step_too_coarse_for_a_bare_storey_is_refused_before_the_run(folder, capsys, timestep):
    """No mesh constraint to violate: the step itself is checked against T0 (it reported a
    peak u of 0.852 m at 0.5 s, and 8.64 m at 1 s, for the reduced engine's 0.0857 m)."""
    assert main(["design", "--period", "1", "--sigma", "0", "--zeta", "0.05", "-o", "bare.toml"]) == 0
    capsys.readouterr()
    status, out, err = run(capsys, "simulate", "bare.toml", "--motion", SINE, "--engine", "mujoco", "--timestep",
                           timestep)
    assert status == 2, err
    assert out == ""
    assert_one_line(err, rf"timestep = {timestep} s: resolves the storey period T0 = 1 s with [0-9.]+ steps; the "
                         r"multibody engine needs 20 or more")


def test_a_duration_shorter_than_the_output_step_names_the_duration(folder, capsys):
    """Both engines named a dt = 0.005 s that the user never gave."""
    for engine, step in (("reduced", "0.0025"), ("mujoco", "0.005")):
        status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--engine", engine,
                               "--duration", "0.001")
        assert status == 2, err
        assert_one_line(err, rf"^inerter: error: --duration 0\.001 s: shorter than the output step {step} s "
                             r"\(T0/200.*\); give a longer --duration, or --dt 0\.001 or shorter$")


# ------------------------------------------------------------------------- the sources


def test_no_mujoco_log_is_in_the_sources():
    """The repository tracked a MUJOCO_LOG.TXT in src/ (and so shipped it in the package)."""
    import shutil
    import subprocess

    root = Path(__file__).resolve().parent.parent
    assert [p for p in (root / "src").rglob("*") if p.name.upper() == "MUJOCO_LOG.TXT"] == []
    if shutil.which("git") and (root / ".git").exists():
        tracked = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True).stdout
        assert [line for line in tracked.splitlines() if line.upper().endswith("MUJOCO_LOG.TXT")] == []


# ------------------------------------------------------------------------- long work shows progress


class _Bar:
    """A stand-in for tqdm that keeps its arguments and stops the work at the first update."""

    made: list[dict] = []

    def __init__(self, iterable=None, **options):
        self.iterable = iterable
        _Bar.made.append(options)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def __iter__(self):
        for item in self.iterable:
            yield item
            self.update()

    def update(self, n=1):
        if _Bar.made[-1].get("disable") is not True:
            raise KeyboardInterrupt


def test_a_long_mujoco_run_shows_a_progress_bar_with_its_step_count(folder, capsys, monkeypatch):
    """--duration 1e4 s ran for minutes with nothing on the screen: 2e7 steps, within the
    bounds, so it runs, with a bar (on a terminal) that knows the step count."""
    import inerter.multibody.engine

    _Bar.made = []
    monkeypatch.setattr(inerter.multibody.engine, "tqdm", _Bar)
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--engine", "mujoco", "--duration", "1e4")
    assert status == 130 and err == "inerter: interrupted\n"
    (bar,) = _Bar.made
    assert bar["total"] == pytest.approx(1e4 / 5e-4, rel=1e-6)  # T0/2000 steps
    assert bar["disable"] is None  # shown when stderr is a terminal
    assert bar["delay"] == pytest.approx(2.0)


def test_a_long_dop853_run_shows_a_progress_bar_of_the_simulated_time(folder, capsys, monkeypatch):
    """--method dop853 --duration 1e4 ran for a minute with nothing on the screen; its bar
    (on a terminal) counts simulated seconds, each integrator call at most 100 T0 long."""
    import inerter.reduced.dop853

    _Bar.made = []
    monkeypatch.setattr(inerter.reduced.dop853, "tqdm", _Bar)
    status, out, err = run(capsys, "simulate", "sys.toml", "--motion", SINE, "--method", "dop853", "--duration", "1e4")
    assert status == 130 and err == "inerter: interrupted\n"
    (bar,) = _Bar.made
    assert bar["total"] == pytest.approx(1e4, rel=1e-6) and bar["unit"] == "s"
    assert bar["disable"] is None and bar["delay"] == pytest.approx(2.0)


def test_a_long_table_is_written_with_a_progress_bar_and_the_bytes_of_the_csv_module(tmp_path, monkeypatch):
    """Writing the CSV of a 1e4 s reduced run (2e6 rows) took two minutes with nothing on the
    screen; it is written a chunk at a time, twice as fast, with a bar on a terminal, and
    gives the bytes the csv module gave."""
    import csv
    import io as text_io

    import tqdm

    import inerter.io.tables

    rng = np.random.default_rng(7)
    n = 2 * inerter.io.tables._CHUNK_ROWS + 17
    columns = {"t": np.arange(n) * 0.01, "big": rng.standard_normal(n) * 10.0 ** rng.integers(-300, 300, n),
               "whole": np.arange(n), "flag": np.arange(n) % 3 == 0}
    columns["big"][:5] = [np.nan, np.inf, -np.inf, 0.0, -0.0]
    made = []
    real = tqdm.tqdm

    def recorded(*args, **options):
        made.append(options)
        return real(*args, **{**options, "disable": True})

    monkeypatch.setattr(tqdm, "tqdm", recorded)
    inerter.io.tables.write_table(tmp_path / "t.csv", columns, {k: "-" for k in columns}, comments=["a, \"quoted\" line"])
    expected = text_io.StringIO()
    writer = csv.writer(expected, lineterminator="\n")
    for row in zip(*columns.values()):
        writer.writerow([inerter.io.tables._cell(v) for v in row])
    text = (tmp_path / "t.csv").read_text()
    assert text.split("\n", 3)[3] == expected.getvalue()
    assert made and made[0]["total"] == n and made[0]["disable"] is None
    back = inerter.io.tables.read_table(tmp_path / "t.csv")
    assert back.columns["big"].tobytes() == columns["big"].tobytes()
    # a text column still goes through the csv module, quoted where it must be
    inerter.io.tables.write_table(tmp_path / "s.csv", {"name": ["a,b", 'c"d'], "x": np.array([1.0, 2.0])},
                           {"name": "-", "x": "m"})
    assert inerter.io.tables.read_table(tmp_path / "s.csv").columns["name"] == ["a,b", 'c"d']


def test_a_pulse_fit_on_a_long_record_shows_a_progress_bar(monkeypatch):
    """fit-pulse took a minute on a million-sample record with nothing on the screen."""
    import inerter.analysis.pulsefit
    from inerter.motions.records import Record

    _Bar.made = []
    monkeypatch.setattr(inerter.analysis.pulsefit, "tqdm", _Bar)
    t = np.arange(2000) * 0.01
    record = Record("r", 0.01, np.exp(-((t - 8.0) / 1.0) ** 2) * np.cos(3.0 * (t - 8.0)))
    with pytest.raises(KeyboardInterrupt):
        inerter.analysis.pulsefit.fit_pulse(record, "ricker", progress=True)
    (bar,) = _Bar.made
    assert bar["disable"] is None and bar["delay"] == pytest.approx(2.0)
    assert inerter.analysis.pulsefit.fit_pulse(record, "ricker").Tp > 0  # without progress, no bar is asked for
    assert _Bar.made[1]["disable"] is True


# ------------------------------------------------------------------------- long records


CSV_TEXTS = {
    "plain": "time [s],acceleration [g]\n0,0\n0.01,0.1\n0.02,-0.2\n0.03,0\n",
    "comments and CRLF": "# a record\r\n\r\n# more\r\ntime [s], acc [m/s^2]\r\n0, 1\r\n0.01 ,2\r\n0.02,  3\r\n",
    "no final newline": "time [s],acceleration [g]\n0,0\n0.01,0.1\n0.02,0.3",
    "a comment among the rows": "time [s],acceleration [g]\n0,0\n# here\n0.01,0.1\n0.02,0.3\n",
    "a blank line among the rows": "time [s],acceleration [g]\n0,0\n   \n0.01,0.1\n0.02,0.3\n",
    "Fortran exponents": "time [s],acceleration [g]\n0,0\n0.01,1D-1\n0.02,3d-1\n",
    "underscores": "time [s],acceleration [g]\n0,0\n0.01,1_0\n0.02,3\n",
    "a nan": "time [s],acceleration [g]\n0,0\n0.01,nan\n0.02,3\n",
    "uneven": "time [s],acceleration [g]\n0,0\n0.01,1\n0.025,3\n",
    "not from zero": "time [s],acceleration [g]\n1,0\n1.01,1\n1.02,3\n",
    "three columns": "time [s],acceleration [g]\n0,0,1\n0.01,1,1\n",
    "one row": "time [s],acceleration [g]\n0,0\n",
    "no unit": "time,acceleration [g]\n0,0\n0.01,1\n",
    "1e300 g": "time [s],acceleration [g]\n0,0\n0.01,1e300\n0.02,3\n",
    "a vertical tab": "time [s],acceleration [g]\n0,0\n0.01,1\x0b0.02,3\n",
}


@pytest.mark.parametrize("case", CSV_TEXTS)
def test_the_csv_fast_reader_gives_what_the_line_reader_gives(tmp_path, monkeypatch, case):
    """The C-parsed path (`_load_csv_fast`) accepts no more than the line-by-line reader, and
    what it accepts comes back to the bit as that reader gives it."""
    import inerter.motions.records
    from inerter.motions.records import load_csv

    path = tmp_path / "r.csv"
    path.write_bytes(CSV_TEXTS[case].encode())

    def read():
        try:
            r = load_csv(path)
            return r.time_step, r.samples.tobytes()
        except InputError as error:
            return str(error)

    fast = read()
    monkeypatch.setattr(inerter.motions.records, "_load_csv_fast", lambda text: None)
    assert read() == fast


def test_the_csv_reader_reads_a_long_record_fast_and_as_the_line_reader_does(tmp_path, monkeypatch):
    """A 10-million-row CSV took minutes: each row went through Python. The rows are parsed
    by numpy's C reader now, several times faster than line by line, to the same doubles."""
    import time

    import inerter.motions.records
    from inerter.motions.records import load_csv

    n = 200_000
    t = np.arange(n) * 0.001
    path = tmp_path / "long.csv"
    body = np.char.add(np.char.add(np.char.mod("%.3f", t), ","), np.char.mod("%.6g", 0.1 * np.sin(t)))
    path.write_text("time [s],acceleration [g]\n" + "\n".join(body.tolist()) + "\n")

    def timed():
        start = time.perf_counter()
        record = load_csv(path)
        return time.perf_counter() - start, record

    fast, record = timed()
    monkeypatch.setattr(inerter.motions.records, "_load_csv_fast", lambda text: None)
    slow, reference = timed()
    assert record.samples.tobytes() == reference.samples.tobytes() and record.time_step == reference.time_step
    assert record.samples.size == n
    assert fast < slow / 2, (fast, slow)


def test_a_record_file_larger_than_any_record_is_refused_by_size(tmp_path, monkeypatch, capsys):
    import inerter.motions.records

    monkeypatch.setattr(inerter.motions.records, "MAX_RECORD_FILE_SIZE", 1000)
    path = tmp_path / "big.csv"
    path.write_text("time [s],acceleration [g]\n" + "".join(f"{k * 0.01:.2f},0.1\n" for k in range(200)))
    with pytest.raises(InputError, match=r"^record big\.csv: is larger than 0 MiB, more than any record"):
        inerter.motions.records.load_csv(path)
    assert inerter.motions.records.MAX_RECORD_FILE_SIZE == 1000
    monkeypatch.undo()
    assert inerter.motions.records.load_csv(path).samples.size == 200


@pytest.mark.parametrize("what", ["hardware", "record", "study"])
def test_a_named_pipe_without_a_writer_reads_as_empty_instead_of_hanging(tmp_path, what):
    """open() of a named pipe blocks until a writer comes: `inerter info PIPE` never ended."""
    import threading

    from inerter.motions.records import load_csv
    from inerter.analysis.sweep import load_study

    path = tmp_path / {"hardware": "p.toml", "record": "p.csv", "study": "s.toml"}[what]
    os.mkfifo(path)
    reader = {"hardware": load_hardware, "record": load_csv, "study": load_study}[what]
    outcome = []

    def read():
        try:
            reader(path)
            outcome.append("read")
        except InputError as error:
            outcome.append(str(error))

    thread = threading.Thread(target=read, daemon=True)
    thread.start()
    thread.join(10.0)
    assert outcome, "the reader is still waiting for a writer"
    assert outcome[0] != "read" and "\n" not in outcome[0]


def test_a_named_pipe_with_a_writer_is_read(tmp_path):
    """`inerter info <(cat sys.toml)`: a pipe whose writer is there reads as usual."""
    import threading

    text = (Path(__file__).parent / "data" / "hardware" / "valid_two_stage.toml").read_text()
    path = tmp_path / "p.toml"
    os.mkfifo(path)

    def write():
        with open(path, "w") as handle:  # blocks until the reader opens the pipe
            handle.write(text)

    threading.Thread(target=write, daemon=True).start()
    import time

    time.sleep(0.5)  # the writer waits in open() for a reader: with none yet, the pipe has no writer
    assert load_hardware(path) == parse_hardware(text, default_name="p")


# ------------------------------------------------------------------------- extreme values, named


DESIGN_CASES = {  # (options beside --period 1 --sigma 1, or replacing them; the line)
    "--lambda-ratio 1e-6": (["--lambda-ratio", "1e-6"], r"--lambda-ratio 1e-06: gives a frame stiffness .* allowed "
                                                       r"--lambda-ratio >= 3\.16e-06 here \(or a rigid frame: no --lambda-ratio\)$"),
    "--lambda-ratio 1e-6 --pair": (["--lambda-ratio", "1e-6", "--pair"], r"--lambda-ratio 1e-06: gives a frame "
                                                                         r"stiffness"),
    "--lambda-ratio 1e300": (["--lambda-ratio", "1e300"], r"--lambda-ratio 1e\+300: allowed > 0 and up to 100"),
    "--lambda-ratio 1e-300": (["--lambda-ratio", "1e-300"], r"--lambda-ratio 1e-300: gives a frame stiffness "
                                                            r"kf = M_R / lambda\^2 = inf N/m"),
    "--period 1e-300": (["--period", "1e-300"], r"--period 1e-300 s: allowed 0\.001 to 1000 s"),
    "--period 1e300": (["--period", "1e300"], r"--period 1e\+300 s: allowed 0\.001 to 1000 s"),
    "--zeta 1e300": (["--zeta", "1e300"], r"--zeta 1e\+300: allowed 0 to 100"),
    "--mass 1e300": (["--mass", "1e300"], r"--mass 1e\+300 kg: allowed > 0 and up to 1e\+09 kg"),
    "--braking-ratio 1e-300": (["--pair", "--generator", "idle", "--braking-ratio", "1e-300"],
                               r"--braking-ratio 1e-300: gives a generator damping .* allowed --braking-ratio >= "),
    "--design-acceleration 1e-3": (["--sigma", "10", "--stages", "1", "--design-acceleration", "1e-3"],
                                   r"--design-acceleration 0\.001 m/s\^2: the smallest gears that carry it need a "
                                   r"flywheel [0-9.]+ m thick for sigma = 10, above the 100 m allowed; give a larger "
                                   r"--design-acceleration \(default 0\.5 g\) or more --stages$"),
}


@pytest.mark.parametrize("case", DESIGN_CASES)
def test_an_extreme_design_is_refused_naming_the_option(folder, capsys, case):
    """These were a ZeroDivisionError or an OverflowError (status 1), or named a field of the
    file (stage.generator_damping, stage.flywheel_thickness) that the user never gave."""
    extra, pattern = DESIGN_CASES[case]
    argv = ["design"] + [a for option in ("--period", "--sigma") if option not in extra for a in (option, "1")] + extra
    before = snapshot(folder)
    status, out, err = run(capsys, *argv, "-o", "new.toml")
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: " + pattern)
    assert leftovers(folder, before) == []


@pytest.mark.parametrize("argv, pattern", [
    (("design", "--period", "1", "--sigma", "1", "--stages", "0", "-o", "x.toml"), r"argument --stages: 0: must be >= 1"),
    (("simulate", "sys.toml", "--motion", SINE, "--duration", "abc"), r"argument --duration: 'abc': expected a number"),
    (("paper", "--points", "0"), r"argument --points: 0: must be >= 1"),
], ids=["--stages 0", "--duration abc", "--points 0"])
def test_usage_errors_end_in_one_line_naming_the_option(folder, capsys, argv, pattern):
    with pytest.raises(SystemExit) as exit_:
        main(list(argv))
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: inerter ")
    assert re.fullmatch(rf"inerter {argv[0]}: error: {pattern}", err.splitlines()[-1]), err


@pytest.mark.parametrize("text, pattern", [
    (bytes(range(256)), r"not a UTF-8 text file \(byte 0x80 at offset 128\)"),
    ('name = "caf\xe9"\n'.encode("latin-1"), r"not a UTF-8 text file \(byte 0xe9"),
    (b'records = ["sine:ap=1,Tp=1"]\nperiods = [1e300]\ndesigns = ["bare"]\n',
     r"periods\[0\] = 1e\+300 s: allowed 0\.001 to 1000 s"),
    (b'records = ["sine:ap=1,Tp=1"]\nperiods = "0.1:10:1000000000"\ndesigns = ["bare"]\n',
     r"periods '0\.1:10:1000000000': n = 1000000000: allowed 1 to 10000 periods"),
    (b'records = ["sine:ap=1,Tp=1"]\nperiods = [1]\ndesigns = ["bare"]\nzeta = 1e300\n', r"zeta = 1e\+300: allowed 0 to 100"),
], ids=["binary", "latin-1", "period 1e300", "1e9 periods", "zeta 1e300"])
def test_a_bad_study_file_is_one_line_before_any_case_runs(folder, capsys, text, pattern):
    """A binary study was an internal error; out-of-range values ran every case into an error row."""
    (folder / "s.toml").write_bytes(text)
    before = snapshot(folder)
    status, out, err = run(capsys, "sweep", "s.toml", "-o", "out", "--workers", "1", "--quiet")
    assert status == 2, err
    assert_one_line(err, r"^inerter: error: study s\.toml: " + pattern)
    assert leftovers(folder, before) == []


def test_an_unreachable_scheduler_leaves_no_dataset_folder(folder, capsys):
    (folder / "s.toml").write_text('records = ["sine:ap=1,Tp=1"]\nperiods = [1.0]\ndesigns = ["bare"]\n')
    status, out, err = run(capsys, "sweep", "s.toml", "-o", "out", "--scheduler", "nowhere")
    assert status == 2, err
    assert_one_line(err, r"--scheduler 'nowhere': cannot reach the scheduler")
    assert not (folder / "out").exists()


def test_a_closed_stdout_ends_the_command_quietly(folder):
    """`inerter info X | head -1`: the reader went away; this printed 'error: Broken pipe;
    choose another path' (status 2) or Python's complaint at exit."""
    import subprocess
    import sys

    code = "import sys; from inerter.cli.main import main; sys.exit(main(['info', 'sys.toml']))"
    process = subprocess.Popen([sys.executable, "-c", code], cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()  # no one reads
    err = process.stderr.read().decode()
    assert process.wait(timeout=60) == 141, err
    assert err == ""


# ------------------------------------------------------------------------- Ctrl-C and worker processes


def test_workers_start_with_ctrl_c_ignored_and_are_ended_with_their_pool():
    """Ctrl-C reaches every process of the terminal's group: each worker printed its own
    KeyboardInterrupt traceback under the command's one line. The workers start with SIGINT
    ignored, and leaving the pool by an exception ends them at once, not after their runs."""
    import signal
    import time

    from inerter.analysis.spectra import _pool

    start = time.perf_counter()
    with pytest.raises(RuntimeError, match="stop"):
        with _pool(1) as pool:
            assert pool.submit(signal.getsignal, signal.SIGINT).result(timeout=60) == signal.SIG_IGN
            workers = list(pool._processes.values())
            pool.submit(time.sleep, 600)
            raise RuntimeError("stop")
    assert all(not w.is_alive() for w in workers)
    assert time.perf_counter() - start < 60  # not the 600 s of the run in the worker
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the parent's is put back


@pytest.mark.slow
def test_ctrl_c_in_a_command_with_worker_processes_is_one_line(folder):
    """A real Ctrl-C (SIGINT to the process group) in `inerter spectrum --engine mujoco --jobs 2`."""
    import signal
    import subprocess
    import sys
    import time

    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from inerter.cli.main import main; sys.exit(main(['spectrum', '--motion', 'sine:ap=0.5g,Tp=0.5', '--engine', "
            "'mujoco', '--jobs', '2', '--periods', '0.5:2:5000', '--design', 'inerter:sigma=1']))")
    process = subprocess.Popen([sys.executable, "-c", code], cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               start_new_session=True)
    time.sleep(12.0)  # the workers are up and running (the 5000 periods take minutes, whatever the machine)
    assert process.poll() is None, process.stderr.read().decode()
    os.killpg(process.pid, signal.SIGINT)
    err = process.communicate(timeout=60)[1].decode()
    assert process.returncode == 130, err
    assert err == "inerter: interrupted\n"


@pytest.mark.parametrize("delay", [0.0, 0.05, 0.2])
def test_ctrl_c_while_the_command_line_still_imports_is_one_line(folder, delay):
    """A Ctrl-C within the first second of `inerter` (numpy, scipy and the parser's modules
    loading) through the console entry, `inerter.cli.main` not yet imported. The signal goes
    once the entry is imported (it prints 'ready'): earlier, Python itself is still starting,
    and a Ctrl-C there is the interpreter's own fatal error, before any of inerter runs."""
    import signal
    import subprocess
    import sys
    import time

    code = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from inerter.cli.console import main; print('ready', flush=True); "
            "sys.exit(main(['spectrum', '--motion', 'sine:ap=0.5g,Tp=0.5', '--periods', '0.5:2:50', '--design', 'bare']))")
    process = subprocess.Popen([sys.executable, "-c", code], cwd=folder, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert process.stdout.readline() == b"ready\n"
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err.decode()
    assert err.decode() == "inerter: interrupted\n" and out == b""


@pytest.mark.slow
def test_ctrl_c_in_a_sweep_is_one_line_and_status_130_without_dasks_tracebacks(tmp_path):
    """A real Ctrl-C (SIGINT to the process group) in `inerter sweep` on its local cluster,
    once the workers are computing: the workers spawned with SIGINT ignored, dask's loggers
    quiet (it printed about 40 lines of tracebacks and warnings)."""
    import signal
    import subprocess
    import sys
    import time

    records = ", ".join(f'"ricker:ap=0.5g,Tp=0.5,t0={t0}"' for t0 in (1.0, 1.5, 2.0, 2.5, 3.0))
    (tmp_path / "big.toml").write_text(f'name = "big"\nrecords = [{records}]\nperiods = "0.5:1:3"\n'
                                       'designs = ["bare", "pair:sigma=1"]\nengines = ["mujoco"]\n')
    process = subprocess.Popen([sys.executable, "-c", "from inerter.cli.console import main; import sys; "
                                "sys.exit(main(['sweep', 'big.toml', '-o', 'out', '--quiet', '--workers', '2']))"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 90.0
    while not list((tmp_path / "out").glob("part-*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.2)  # until the first case is written: the cluster is up and computing
    assert process.poll() is None, process.stderr.read().decode()
    os.killpg(process.pid, signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err.decode()
    assert err.decode() == "inerter: interrupted\n"

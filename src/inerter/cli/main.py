"""The `inerter` command: a thin layer over the library.

Every failure prints one line on stderr and no traceback (unless `inerter --debug ...`):

- bad input (`InputError`, an unreadable or unwritable path) `inerter: error: ...`, status 2,
  writing nothing;
- numerical trouble (`NumericalError`, an overflow or a singular matrix deep inside, a
  MuJoCo warning) `inerter: numerical trouble: ...` with its advice, status 1;
- Ctrl-C `inerter: interrupted`, status 130;
- anything else `inerter: internal error: ...`, status 1: a bug, to be reported.

MuJoCo's warnings are caught (`inerter.multibody.logs`: never written to MUJOCO_LOG.TXT in
the working folder) and reported in that line. A library message names keyword arguments
(`InputError.option`, advice in backticks); the line names their flags (`_in_flags`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import pathlib
import re
import shlex
import sys
import warnings

import numpy as np

from inerter.cli.parser import MAX_POINTS, MAX_REPEATS, MAX_STATE_BYTES, MAX_STEPS, MIN_FPS, MIN_STEP, build_parser
from inerter.constants import G
from inerter.errors import InputError, NumericalError, one_line
from inerter.multibody.logs import capture_warnings, warning_note

__all__ = ["main"]


def _check_ratios(ratios: list[float], what: str, low: float, high: float) -> None:
    """Refuses a --ratios value that is not a finite number in [low, high]."""
    for ratio in ratios:
        if not (math.isfinite(ratio) and low <= ratio <= high):
            raise InputError(f"--ratios {ratio:g}: allowed {what} from {low:g} to {high:g}")


def _check_steps(args: argparse.Namespace) -> None:
    """Refuses, where the command line is read, a --timestep or --dt that is not a finite
    number of at least MIN_STEP, and a --fps that is not a finite number of at least MIN_FPS."""
    for name in ("timestep", "dt"):
        value = getattr(args, name, None)
        if value is not None and not (math.isfinite(value) and value >= MIN_STEP):
            raise InputError(f"--{name} {value:g} s: allowed {MIN_STEP:g} s and longer")
    fps = getattr(args, "fps", None)
    if fps is not None and not (math.isfinite(fps) and fps >= MIN_FPS):
        raise InputError(f"--fps {fps:g}: allowed {MIN_FPS:g} frames per simulated second and more")


def _check_work(args: argparse.Namespace, work) -> None:
    """Refuses a MuJoCo run sized by `inerter.engines.estimate_work` (`work`) before it
    starts: a chosen timestep below MIN_STEP, and (unless --force) more than MAX_STEPS steps
    or MAX_STATE_BYTES of states, with the estimate and what to change."""
    h = work.timestep
    if args.timestep is None and h < MIN_STEP:
        rule = work.rule
        raise InputError(
            f"the MuJoCo timestep would be {h:.3g} s, below the {MIN_STEP:g} s allowed: it resolves "
            f"{rule.what} with {rule.steps} steps; give {rule.longer}, or --timestep {MIN_STEP:g} or longer"
        )
    if (work.steps > MAX_STEPS or work.state_bytes > MAX_STATE_BYTES) and not getattr(args, "force", False):
        step = f"--timestep {h:g} s" if args.timestep is not None else f"the MuJoCo timestep {h:.3g} s"
        raise InputError(
            f"{_span(args, work)} at {step}: {work.steps:.3g} steps and about {work.state_bytes / 2**30:.3g} GiB of "
            f"states, beyond the {MAX_STEPS:.0e} steps and {MAX_STATE_BYTES >> 30} GiB allowed; shorten --duration"
            + (", lengthen --timestep" if args.timestep is not None else "")
            + " or give --force"
        )


def _span(args: argparse.Namespace, work) -> str:
    """The run's duration in words: the --duration given, or the default."""
    return (f"--duration {work.duration:g} s" if args.duration is not None else
            f"the default duration {work.duration:.3g} s (the motion and 3 periods of the slowest mode)")


def _estimate(args: argparse.Namespace, hardware, motion, *, engine, settings=None, gear_mesh=None,
              runs: tuple[float, ...] = (1.0,)):
    """`inerter.engines.estimate_work` of the run the arguments ask for."""
    from inerter.engines import estimate_work
    from inerter.multibody.mjcf import GearMesh

    return estimate_work(hardware, motion, engine=engine, settings=settings, gear_mesh=gear_mesh or GearMesh.RIGID,
                         duration=args.duration, dt=getattr(args, "dt", None), runs=runs)


def _cmd_design(args: argparse.Namespace) -> int:
    from inerter.hardware.design import design, typical_imperfections
    from inerter.hardware.description import GeneratorMode
    from inerter.hardware.files import to_toml
    from inerter.io.tables import write_atomically

    hardware = design(
        args.period, args.sigma, mass=args.mass, zeta=args.zeta, stages=args.stages,
        lambda_ratio=args.lambda_ratio, tau_ratio=args.tau_ratio, pair=args.pair,
        generator=GeneratorMode(args.generator), braking_ratio=args.braking_ratio,
        design_acceleration=args.design_acceleration, name=args.name,
    )
    command = "inerter " + shlex.join(args.argv)
    header = (
        f"Generated by: {command}\n"
        f"sigma = {hardware.sigma:.12g}, T0 = {hardware.T0:.12g} s"
        + (f", lambda/T0 = {hardware.lambda_ / hardware.T0:.12g}, tau_f/T0 = {hardware.tau_f / hardware.T0:.12g}"
           if args.lambda_ratio is not None else ", rigid frame")
        + "\nSI units throughout (m, kg, s, N); see inerter.hardware.design for the sizing rules.\n"
        + "\n".join(typical_imperfections(hardware))
    )
    with write_atomically(args.output) as handle:
        handle.write(to_toml(hardware, header=header))
    print(f"wrote {args.output}: sigma = {hardware.sigma:.6g}, T0 = {hardware.T0:.6g} s")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from inerter.engines import hardware_info
    from inerter.hardware.files import load_hardware

    info = hardware_info(load_hardware(args.hardware))
    if args.json:
        print(json.dumps(info))
    else:
        width = max(len(k) for k in info)
        for key, value in info.items():
            print(f"{key:<{width}}  {value:.6g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0


def _check_output_step(args: argparse.Namespace, work, rule: str) -> None:
    """With no --dt, refuses a duration that the output step the engine chooses (by `rule`)
    does not fit in, or (the reduced engine) divides into more than MAX_SAMPLES samples,
    naming the duration (the engines would name the dt that the user never gave)."""
    from inerter.sampling import MAX_SAMPLES

    step = work.output_step
    if args.dt is not None or step is None:
        return  # a given --dt the engine names; compliant meshes' step it checks
    if step > work.duration * (1.0 + 1e-9):
        raise InputError(f"{_span(args, work)}: shorter than the output step {step:.3g} s ({rule}); give a "
                         f"longer --duration, or --dt {work.duration:g} or shorter")
    if work.timestep is None and work.samples > MAX_SAMPLES:  # the reduced engine's bound
        raise InputError(f"{_span(args, work)}: gives {work.samples:.3g} samples at the output step {step:.3g} s "
                         f"({rule}), beyond the {MAX_SAMPLES:.0e} allowed; give a shorter --duration or a longer --dt")


def _cmd_simulate(args: argparse.Namespace) -> int:
    from inerter.engines import simulate
    from inerter.hardware.files import load_hardware
    from inerter.motions.specs import parse_motion
    from inerter.response import Engine

    hardware = load_hardware(args.hardware)
    motion = parse_motion(args.motion)
    if args.rerun is not None and Engine(args.engine) is not Engine.MUJOCO:
        raise InputError("--rerun: only the mujoco engine takes it (it records the gears' motion)")
    if Engine(args.engine) is Engine.MUJOCO:
        from inerter.multibody.mjcf import GearMesh

        gear_mesh = GearMesh(args.meshes or GearMesh.RIGID.value)
        work = _estimate(args, hardware, motion, engine=Engine.MUJOCO, settings=_settings(args, hardware, motion,
                                                                                           gear_mesh), gear_mesh=gear_mesh)
        _check_work(args, work)
        _check_output_step(args, work, "T0/200 in whole timesteps")
    else:
        _check_output_step(args, _estimate(args, hardware, motion, engine=Engine.REDUCED), "T0/200 or the motion's step")
    response = simulate(hardware, motion, engine=args.engine, duration=args.duration, dt=args.dt,
                        model=args.model, zeta_d=args.zeta_d, method=args.method, domain=args.domain,
                        timestep=args.timestep, integrator=args.integrator, idealisation=args.idealisation,
                        gear_mesh=args.meshes, progress=True)
    if args.rerun is not None:
        from inerter.multibody.recording import record

        record(response, args.rerun, fps=args.fps)
    if args.output is not None:
        response.to_csv(args.output)
    if args.json:
        print(response.to_json())
    else:
        peaks = response.peaks()
        print(f"{response.model} ({args.engine}, {args.domain or 'time'} domain), {hardware.name}, {motion.label}")
        print(f"  peak u          {peaks['peak_u']:.6g} m")
        print(f"  peak total acc  {peaks['peak_total_acc']:.6g} m/s^2")
        print(f"  peak F1         {peaks['peak_frame_force']:.6g} N")
        if response.engaged is not None:
            print(f"  switches        {response.switches}")
        if args.output is not None:
            print(f"wrote {args.output}")
        if getattr(args, "rerun", None) is not None:
            print(f"wrote {args.rerun}; open it with: rerun {args.rerun}")
    return 0


def _settings(args: argparse.Namespace, hardware, motion, gear_mesh=None):
    """`inerter.engines.resolve_settings` of the arguments (--timestep, --integrator, --clutch)."""
    from inerter.engines import resolve_settings
    from inerter.multibody.mjcf import ClutchModel, GearMesh

    return resolve_settings(hardware, motion, timestep=args.timestep, integrator=getattr(args, "integrator", None),
                            gear_mesh=gear_mesh or GearMesh.RIGID, clutch=getattr(args, "clutch", None) or ClutchModel.LOCK)


def _cmd_build(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.multibody.mjcf import GearMesh, Idealisation, build_spec, to_xml
    from inerter.io.tables import write_atomically

    hardware = load_hardware(args.hardware)
    gear_mesh = GearMesh(args.meshes)
    spec = build_spec(hardware, _settings(args, hardware, None, gear_mesh),
                      idealisation=Idealisation(args.idealisation), gear_mesh=gear_mesh)
    if args.visual == "meshes":
        from inerter.multibody.part_meshes import attach_meshes

        attach_meshes(spec, hardware)
    spec.compile()  # a model that does not compile is never written
    xml = to_xml(spec)  # each element's hardware field as a comment
    source = f"<!-- Generated by: inerter {shlex.join(args.argv)} -->\n"
    with write_atomically(args.output) as handle:
        handle.write(source + xml)
    print(f"wrote {args.output}; view it with: python -m mujoco.viewer --mjcf {args.output}")
    return 0


def _cmd_verify(args: argparse.Namespace) -> int:
    from inerter.analysis.crosscheck import CHANNELS, convergence, explain
    from inerter.hardware.files import load_hardware
    from inerter.multibody.mjcf import Idealisation
    from inerter.motions.specs import parse_motion
    from inerter.response import Engine

    hardware = load_hardware(args.hardware)
    motion = parse_motion(args.motion)
    settings = _settings(args, hardware, motion)
    _check_work(args, _estimate(args, hardware, motion, engine=Engine.MUJOCO, settings=settings, runs=(1.0, 0.5)))
    rows = convergence(hardware, motion, settings=settings,
                       idealisation=Idealisation(args.idealisation), duration=args.duration)
    print(f"{hardware.name} under {motion.label}; multibody ({args.idealisation} masses) against the reduced model")
    for title, key in (("max |difference| / peak:", "difference"),
                       ("the same, a jump taken at different samples shifted by one sample (an event-time difference):",
                        "difference_shifted")):
        print(title)
        print(f"{'timestep [s]':>14}" + "".join(f"{c:>14}" for c in CHANNELS))
        for row in rows:
            print(f"{row.timestep:>14.4g}" + "".join(f"{getattr(row, key)[c]:>14.3e}" for c in CHANNELS))
    row = rows[0]
    print(f"at the timestep {row.timestep:g} s, samples every {row.sample:g} s:")
    _print_peaks(row)
    print("events (jumps, clutch engagements and releases), multibody minus reduced:")
    for name, events in row.events.items():
        print(f"  {name}: {_event_summary(events)}")
    lines = explain(rows)
    if lines:
        print("why:")
        for line in lines:
            print("  " + line)
    return 0


def _print_peaks(row) -> None:
    """The peaks of both engines per channel, their times and relative difference."""
    from inerter.analysis.crosscheck import CHANNELS
    from inerter.response import CORE

    names = {c: f"{c} [{CORE[c][0]}]" for c in CHANNELS}
    width = max(len(n) for n in names.values())
    print(f"  {'peak':<{width}}  {'reduced':>11} {'at [s]':>8}  {'multibody':>11} {'at [s]':>8}  {'difference':>10}")
    for c in CHANNELS:
        print(f"  {names[c]:<{width}}  {row.peak_reduced[c]:>11.4e} {row.peak_time_reduced[c]:>8.3f}  "
              f"{row.peak_multibody[c]:>11.4e} {row.peak_time_multibody[c]:>8.3f}  {row.peak_difference[c]:>+10.2e}")


def _event_summary(events) -> str:
    """One line on one channel's `Events`: counts, pairs by offset, the largest time difference
    (each pair listed where there are at most 4)."""
    left = events.unmatched
    if not (events.reduced or events.multibody):
        return "none in either engine"
    line = f"{len(events.reduced)} reduced, {len(events.multibody)} multibody, {len(events.pairs)} paired"
    if left != (0, 0):
        line += f" ({left[0]} reduced and {left[1]} multibody without a partner)"
    if not events.pairs:
        return line
    if len(events.pairs) <= 4:
        return line + ": " + ", ".join(f"{r.time:.4g} s -> {m.time:.4g} s ({m.index - r.index:+d})"
                                       for r, m in events.matched)
    values, counts = np.unique(events.offsets, return_counts=True)
    line += ": " + ", ".join(f"{c} at {v:+d} sample{'' if abs(v) == 1 else 's'}" if v else f"{c} at the same sample"
                             for v, c in zip(values, counts))
    worst = int(np.argmax(np.abs(events.time_differences)))
    r, m = events.matched[worst]
    return line + f"; largest {m.time - r.time:+.3g} s ({r.time:.4g} s -> {m.time:.4g} s)"


def _cmd_rig(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.io.tables import write_table
    from inerter.motions.strokes import SweptStroke, parse_stroke
    from inerter.rig import rig_test

    hardware = load_hardware(args.hardware)
    stroke = parse_stroke(args.stroke)
    test = rig_test(hardware, stroke, engine=args.engine, gear_mesh=args.gear_mesh)
    print(f"{hardware.name} on the test rig, {stroke.label}, {test.engine.value} engine:")
    print(f"  peak force {np.max(np.abs(test.force)):.6g} N at peak stroke {np.max(np.abs(test.x)):.6g} m")
    if not isinstance(stroke, SweptStroke):
        work = test.work_per_cycle()
        print(f"  work per steady cycle [J]: " + ", ".join(f"{w:.6g}" for w in work))
        w = 2.0 * math.pi * stroke.frequency
        print(f"  ideal inerter force amplitude M_R w^2 X = {hardware.rotational_mass * w**2 * stroke.amplitude:.6g} N")
    if args.output is not None:
        write_table(args.output, {"t": test.t, "x": test.x, "v": test.v, "force": test.force},
                    {"t": "s", "x": "m", "v": "m/s", "force": "N"},
                    comments=[f"{hardware.name} on the test rig, {stroke.label}, {test.engine.value} engine"])
        print(f"wrote {args.output}")
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.identify import PARAMETERS, RigModel, RigRun, identify
    from inerter.io.tables import write_table

    runs = [RigRun.read(path) for path in args.runs]
    guess = RigModel.from_hardware(load_hardware(args.hardware))
    result = identify(runs, guess, fixed=tuple(args.fix))
    print(result.format())
    if args.output is not None:
        names = [p[0] for p in PARAMETERS]
        intervals = [result.interval(n) if result.identified(n) else (math.nan, math.nan) for n in names]
        write_table(args.output, {"parameter": names, "unit": [p[2] for p in PARAMETERS],
                                  "estimate": list(result.estimate.vector()),
                                  "standard_error": list(result.standard_errors),
                                  "low_95": [i[0] for i in intervals], "high_95": [i[1] for i in intervals],
                                  "identified": ["yes" if result.identified(n) else "no" for n in names],
                                  "guess": list(guess.vector())},
                    {"parameter": "-", "unit": "-", "estimate": "(unit)", "standard_error": "(unit)",
                     "low_95": "(unit)", "high_95": "(unit)", "identified": "-", "guess": "(unit)"},
                    comments=[f"inerter identify of {', '.join(str(p) for p in args.runs)} from {args.hardware}"])
        print(f"wrote {args.output}")
    return 0


def _cmd_tolerance(args: argparse.Namespace) -> int:
    from inerter.paper.tolerance import AMPLITUDES, format_limits, plot_map, tolerance_study, write_tables

    if not (math.isfinite(args.backlash_max) and args.backlash_max > 0.0):
        raise InputError(f"--backlash-max {args.backlash_max:g}: must be a number of mm > 0")
    if not (math.isfinite(args.friction_max) and 0.0 < args.friction_max <= 1.0):
        raise InputError(f"--friction-max {args.friction_max:g}: allowed mu > 0 and up to 1")
    if args.points < 2 or args.ratios < 2:
        raise InputError(f"--points {args.points} / --ratios {args.ratios}: allowed 2 or more")
    amplitudes = AMPLITUDES if args.ap is None else tuple(a * G for a in args.ap)
    for a in amplitudes:
        if not (math.isfinite(a) and 0.0 < a <= 5.0 * G):
            raise InputError(f"--ap {a / G:g}: allowed a pulse amplitude > 0 and up to 5 g")
    folder = pathlib.Path(args.output)  # checked with every folder output (`_check_outputs`)
    smallest = 1e-3  # the first step of each log-spaced grid, per its largest
    backlash = np.r_[0.0, np.geomspace(smallest * args.backlash_max, args.backlash_max, args.points - 1)] * 1e-3
    friction = np.r_[0.0, np.geomspace(smallest * args.friction_max, args.friction_max, args.points - 1)]
    study = tolerance_study(args.sigma, backlash=backlash, friction=friction, ratios=np.linspace(0.1, 6.0, args.ratios),
                            amplitudes=amplitudes, progress=True)
    folder.mkdir(parents=True, exist_ok=True)
    paths = write_tables(study, folder) + [folder / "tolerance-map.png"]
    plot_map(study, paths[-1])
    print(format_limits(study))
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _cmd_departure(args: argparse.Namespace) -> int:
    from inerter.paper.experiments import departure_table

    _check_ratios(args.ratios, "T0/Tp", 0.01, 100.0)
    print("| lambda/T0 | T0/Tp | peak u | peak total acc | peak F1 |")
    print("| --- | --- | --- | --- | --- |")
    for d in departure_table(args.ratios):
        print(f"| {d['lambda_ratio']:g} | {d['ratio']:g} | {d['u']:+.1%} | {d['total_acc']:+.1%} "
              f"| {d['frame_force']:+.1%} |")
    return 0


def _cmd_braking(args: argparse.Namespace) -> int:
    from inerter.paper.experiments import braking_approach, braking_motions

    _check_ratios(args.ratios, "tau_g/T0", 1e-3, 10.0)
    rows = braking_approach(args.ratios, braking_motions())
    keys = [k for k in rows[0] if k != "braking_ratio"]
    print("max |u - u(eqs 26-27)| / peak, ratcheted pair with idle generators (T0 = 1 s, sigma = 1):")
    print("| tau_g/T0 | " + " | ".join(keys) + " |")
    print("| --- |" + " --- |" * len(keys))
    for row in rows:
        print(f"| {row['braking_ratio']:g} | " + " | ".join(f"{row[k]:.1e}" for k in keys) + " |")
    return 0


def _cmd_loads(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.analysis.loads import compare_meshes, simulate_loads
    from inerter.multibody.mjcf import GearMesh, Idealisation
    from inerter.motions.specs import parse_motion
    from inerter.io.tables import write_atomically
    from inerter.response import Engine

    hardware = load_hardware(args.hardware)
    motion = parse_motion(args.motion)
    if args.meshes == "both" and args.csv is not None:
        raise InputError("--csv: needs one kind of mesh, --meshes rigid or compliant (not both)")
    kinds = list(GearMesh) if args.meshes == "both" else [GearMesh(args.meshes)]
    settings = {kind: _settings(args, hardware, motion, kind) for kind in kinds}  # the timestep follows the mesh
    tolerance = None if args.no_refine else args.tolerance
    halvings = 0 if tolerance is None else args.max_halvings
    for kind in kinds:  # sized for every halving the refinement may need
        _check_work(args, _estimate(args, hardware, motion, engine=Engine.MUJOCO, settings=settings[kind], gear_mesh=kind,
                                    runs=tuple(0.5**k for k in range(halvings + 1))))

    def report(loads) -> None:  # one line per run of the refinement, on stderr
        if loads.errors is None:
            print(f"loads: {loads.gear_mesh.value} meshes, h = {loads.timesteps[-1]:.3g} s", file=sys.stderr)
        else:
            worst, error = loads.worst_error
            print(f"loads: {loads.gear_mesh.value} meshes, h = {loads.timesteps[-1]:.3g} s: largest change of a peak "
                  f"{100.0 * error:.2f} % ({worst})", file=sys.stderr)

    runs = {}
    for kind in kinds:
        runs[kind] = simulate_loads(hardware, motion, gear_mesh=kind, idealisation=Idealisation(args.idealisation),
                                    settings=settings[kind], duration=args.duration, dt=args.dt,
                                    stresses=not args.no_stresses, tolerance=tolerance,
                                    max_halvings=max(halvings, 1), progress=True,
                                    on_refine=None if args.quiet else report)
    if len(runs) == 1:
        (loads,) = runs.values()
        text, document = loads.table(), loads.to_json()
    else:
        text = compare_meshes(runs[GearMesh.RIGID], runs[GearMesh.COMPLIANT])
        document = json.dumps({kind.value: loads.peaks() for kind, loads in runs.items()}, indent=2)
    if args.output is not None:
        with write_atomically(args.output) as handle:
            handle.write(document + "\n")
    if args.csv is not None:
        loads.to_csv(args.csv)
    if args.plot is not None:
        from inerter.analysis.plots import tooth_forces

        tooth_forces({kind.value: loads for kind, loads in runs.items()}, args.plot)
    print(text)
    for path in (args.output, args.csv, args.plot):
        if path is not None:
            print(f"wrote {path}")
    return 0


def _cmd_meshes(args: argparse.Namespace) -> int:
    from inerter.multibody.part_meshes import export_meshes
    from inerter.hardware.files import load_hardware

    paths = export_meshes(load_hardware(args.hardware), args.output, file_type=args.format)
    print(f"wrote {len(paths)} meshes to {args.output}/ ({', '.join(p.name for p in paths)})")
    return 0


def _harness(module: str, command: str, root: pathlib.Path | None = None):
    """`tools.<module>`, the project's own harness (tables, benchmarks): it lives in the
    repository beside `src/`, not in the installed package, so `inerter <command>` runs
    from a checkout (`root`, else the one this package is installed from, editable)."""
    import importlib

    here = pathlib.Path(__file__).resolve().parents[3]  # src/inerter/cli/main.py -> the checkout
    for folder in ([pathlib.Path(root).resolve()] if root is not None else []) + [here]:
        if (folder / "tools" / f"{module}.py").is_file():
            if str(folder) not in sys.path:
                sys.path.insert(0, str(folder))
            return importlib.import_module(f"tools.{module}")
    raise InputError(f"inerter {command}: needs a checkout of the repository (its tools/{module}.py): "
                     "git clone it and pip install -e '.[test]' there")


def _cmd_bench(args: argparse.Namespace) -> int:
    bench = _harness("bench", "bench")
    repeats = bench.DEFAULT_REPEATS if args.repeats is None else args.repeats
    if repeats > MAX_REPEATS:
        raise InputError(f"--repeats {repeats}: allowed 1 to {MAX_REPEATS} (each repeat runs every benchmark)")

    if args.what in ("all", "multibody"):
        for line in bench.run_benchmarks(repeats=repeats):
            print(line, flush=True)
    if args.what in ("all", "spectra"):
        for line in bench.spectra_benchmark(repeats=repeats):
            print(line, flush=True)
    if args.what in ("all", "multibody-spectrum"):
        for line in bench.multibody_spectrum_benchmark():
            print(line, flush=True)
    if args.what in ("all", "real-gear-train"):
        for line in bench.real_gear_train_benchmark(repeats=repeats):
            print(line, flush=True)
    return 0


def _cmd_tables(args: argparse.Namespace) -> int:
    tables = _harness("doc_tables", "tables", args.root)

    if args.list:
        for table in tables.TABLES.values():
            print(f"{table.name:<26} {table.path:<30} {'timing' if table.timing else 'checked':<8} {table.summary}")
        return 0

    def report(result) -> None:
        if args.check and result.timing:
            state = "timing, not checked"
        else:
            state = ("differs" if args.check else "rewritten") if result.changed else "unchanged"
        print(f"{result.name:<26} {result.path:<30} {result.seconds:7.1f} s  {state}", flush=True)

    results = tables.regenerate(tables.find_root(start=args.root), names=args.names or None, check=args.check,
                                on_table=report)
    stale = [r.name for r in results if args.check and r.changed]
    if stale:
        print(f"out of date: {', '.join(stale)} (run: inerter tables {' '.join(stale)})")
        return 1
    return 0


def _records(args: argparse.Namespace) -> list:
    """The motions of --motion (repeatable), then the records of the --records folder."""
    from inerter.motions.records import load_records
    from inerter.motions.specs import parse_motion

    motions = [parse_motion(m) for m in (args.motion or [])]
    if args.records is not None:
        motions += load_records(args.records)
    if not motions:
        raise InputError("--motion: give a record (--motion REC, repeatable) or a folder of them (--records DIR)")
    return motions


def _cmd_spectrum(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.motions.specs import parse_motion
    from inerter.analysis.spectra import Peaks, parse_design, parse_periods, response_spectrum, rotd_spectrum

    if not args.design and args.hardware is None:
        raise InputError("--design: give at least one design (e.g. --design bare) or --hardware")
    periods = parse_periods(args.periods)
    designs = [parse_design(d, zeta=args.zeta) for d in args.design]
    hardware = load_hardware(args.hardware) if args.hardware is not None else None
    motions = _records(args)
    if args.rotd is not None or args.motion_pair is not None:
        if args.rotd is None or args.motion_pair is None or len(motions) != 1:
            raise InputError("--rotd: needs one --motion H1, its --motion-pair H2 and the percentile (50 or 100)")
        if Peaks(args.peaks) is not Peaks.SAMPLES:
            raise InputError("--peaks continuous: RotD is taken at the record's samples, as PEER does")
        spectrum = rotd_spectrum(motions[0], parse_motion(args.motion_pair), periods, designs=designs, percentile=args.rotd,
                                 hardware=hardware)
    else:
        spectrum = response_spectrum(motions, periods, designs=designs, hardware=hardware, peaks=args.peaks,
                                     engine=args.engine, jobs=args.jobs, progress=True)
    if args.output is not None:
        spectrum.to_csv(args.output)
    if args.plot is not None:
        from inerter.analysis.plots import record_spectrum

        record_spectrum(spectrum, args.plot)
    if args.json:
        print(json.dumps({"records": list(spectrum.records), "designs": list(spectrum.designs),
                          "periods_s": spectrum.periods.tolist(), "component": spectrum.component,
                          "peaks": spectrum.peaks, "zeta": spectrum.zeta,
                          **{f"{k}_{u}": v.tolist() for (k, v), u in zip(spectrum.quantities().items(),
                                                                         ("m", "m_s2", "m_s2", "N"))}}))
        return 0
    print(f"{spectrum.component} spectra of {len(spectrum.records)} record(s), {len(spectrum.designs)} design(s), "
          f"{len(periods)} periods {periods[0]:g}-{periods[-1]:g} s; peaks at the record's {spectrum.peaks}")
    stats = spectrum.statistics()["geomean"] if len(spectrum.records) > 1 else {
        k: v[0] for k, v in spectrum.quantities().items()}
    print(f"{'design':<40} {'peak PSA [g]':>12} {'at T0 [s]':>10} {'peak Sd [m]':>12}")
    for j, design in enumerate(spectrum.designs):
        k = int(np.argmax(stats["psa"][j]))
        print(f"{design:<40} {stats['psa'][j][k] / G:>12.4g} {periods[k]:>10.3g} {np.max(stats['sd'][j]):>12.4g}")
    for path in (args.output, args.plot):
        if path is not None:
            print(f"wrote {path}")
    return 0


def _cmd_fit_pulse(args: argparse.Namespace) -> int:
    from inerter.motions.records import Record
    from inerter.motions.specs import parse_motion
    from inerter.analysis.pulsefit import PulseKind, fit_pulse, plot_fit

    record = parse_motion(str(args.record))
    if not isinstance(record, Record):
        raise InputError(f"{args.record}: fit-pulse needs a record file (.AT2 or .csv)")
    window = None
    if args.window is not None:
        window = tuple(args.window)
    fit = fit_pulse(record, PulseKind(args.kind), window=window, progress=True)
    if args.plot is not None:
        plot_fit(fit, record, args.plot)
    if args.json:
        print(json.dumps({"record": fit.record, "kind": fit.kind.value, "polarity": fit.polarity, "ap_m_s2": fit.ap,
                          "Tp_s": fit.Tp, "t0_s": fit.t0, "residual": fit.residual}))
        return 0
    print(f"{fit.kind.value} pulse fitted to {fit.record}:")
    print(f"  ap        {fit.ap:.6g} m/s^2 ({fit.ap / G:.4g} g), polarity {fit.polarity:+d}")
    print(f"  Tp        {fit.Tp:.6g} s")
    print(f"  t0        {fit.t0:.6g} s")
    print(f"  residual  {fit.residual:.4g}  (||record - wavelet|| / ||record|| over the window)")
    print(f"  a storey of period T0 sits at T0/Tp = T0 / {fit.Tp:.4g} s on the pulse spectra (Figs 6 and 8)")
    if args.plot is not None:
        print(f"wrote {args.plot}")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from inerter.analysis.sweep import run_from_cli

    return run_from_cli(args.study, args.output, scheduler=args.scheduler, workers=args.workers, quiet=args.quiet,
                        keep_errors=args.keep_errors)


def _cmd_paper(args: argparse.Namespace) -> int:
    from inerter.paper.reproduce import reproduce

    if args.points > MAX_POINTS:
        raise InputError(f"--points {args.points}: allowed 1 to {MAX_POINTS} T0/Tp values per spectrum (the paper's "
                         "figures have 60)")

    reproduce(pathlib.Path(args.output), points=args.points, jobs=args.jobs, recordings=pathlib.Path(args.recordings),
              fig8=not args.skip_fig8, log=lambda line: print(line, flush=True))
    return 0


def _handler(command: str):
    """The function that runs `command` (a subcommand of `inerter.cli.parser.build_parser`):
    `_cmd_<command>`, looked up when it runs."""
    return globals()["_cmd_" + command.replace("-", "_")]


_INPUTS = ("hardware", "motion", "motion_pair", "records", "record", "study", "runs")
_FOLDER_OUTPUTS = ("output", "recordings")  # of the _FOLDER_OUTPUT_COMMANDS
_FILE_OUTPUTS = ("output", "csv", "plot", "rerun")
_FOLDER_OUTPUT_COMMANDS = ("paper", "meshes", "sweep", "tolerance")


def _paths(value) -> list[pathlib.Path]:
    values = value if isinstance(value, list) else [value]
    return [pathlib.Path(v) for v in values if v is not None]


def check_outputs(args: argparse.Namespace) -> None:
    """Refuses, before any work, an output that would clobber an input or is not a file
    (`inerter.io.paths`): each output file or folder of the command against its inputs."""
    from inerter.io.paths import check_output_file, check_output_folder

    inputs = [p for name in _INPUTS for p in _paths(getattr(args, name, None))]
    folders = args.command in _FOLDER_OUTPUT_COMMANDS
    for name in _FOLDER_OUTPUTS:
        if folders and getattr(args, name, None) is not None:
            check_output_folder(name, getattr(args, name), inputs=inputs)
    for name in _FILE_OUTPUTS:
        if not (folders and name == "output"):
            for path in _paths(getattr(args, name, None)):
                check_output_file(name, path, inputs=inputs)


# The library's keyword arguments that the command line names by another flag; any other
# keyword is the flag of its name, `--` and `_` -> `-` (`zeta_d` -> `--zeta-d`).
_FLAGS = {
    "designs": "--design",  # response_spectrum(designs=...), one --design each
    "percentile": "--rotd",  # rotd_spectrum(percentile=...)
    "h1": "--motion",  # rotd_spectrum(h1, h2, ...)
    "h2": "--motion-pair",
    "gear_mesh": "--meshes",  # simulate's --gear-mesh is the same flag
    "output": "-o",  # the outputs (inerter.io.paths), a sweep's dataset folder
    "folder": "--records",  # load_records(folder)
    "file_type": "--format",  # export_meshes(file_type=...)
}


def _flag(keyword: str) -> str:
    """The command line's flag for the library's keyword argument `keyword`."""
    return _FLAGS.get(keyword, "--" + keyword.replace("_", "-"))


_ADVICE = re.compile(r"`(?P<name>[a-z_][a-z0-9_]*)(?:=(?P<value>[^`]*))?`")


def _in_flags(error: Exception) -> str:
    """The library's message of `error` in the command line's terms: its leading keyword
    (`InputError.option`) as the flag ("mass = 2 kg: ..." as "--mass 2 kg: ..."), and each
    keyword argument its advice names in backticks (`engine='mujoco'`, `mass`) as the flag
    with the value (--engine mujoco, --mass)."""
    text = str(error)
    option = getattr(error, "option", None)
    if option is not None and text.startswith(option):
        rest = text[len(option):]
        text = _flag(option) + (" " + rest[3:] if rest.startswith(" = ") else rest)  # --mass 2 kg, not --mass = 2 kg

    def flag(match: re.Match) -> str:
        value = match["value"]
        if value is None or value == "True":
            return _flag(match["name"])
        return f"{_flag(match['name'])} {value.strip(chr(39) + chr(34))}"

    return _ADVICE.sub(flag, text)


def _failure(error: Exception, messages: list[str]) -> tuple[int, str]:
    """The exit status and the one line for a failure."""
    mujoco = sys.modules.get("mujoco")
    if isinstance(error, InputError):
        return 2, f"inerter: error: {one_line(_in_flags(error))}"
    if isinstance(error, OSError):  # a path the command could not read or write
        where = f"{error.filename}: " if error.filename is not None else ""
        return 2, f"inerter: error: {where}{error.strerror or one_line(error)}; choose another path"
    if isinstance(error, NumericalError):
        return 1, f"inerter: numerical trouble: {one_line(_in_flags(error))}{warning_note(messages)}"
    if isinstance(error, (ArithmeticError, np.linalg.LinAlgError)):  # overflow, zero division, singular matrix
        return 1, (f"inerter: numerical trouble: {type(error).__name__}: {one_line(error)}{warning_note(messages)}; "
                   "the computation overflowed or met a singular matrix: check the hardware and motion for extreme "
                   "values (run with --debug for the traceback)")
    if isinstance(error, MemoryError):
        return 1, (f"inerter: numerical trouble: out of memory ({one_line(error) or 'MemoryError'}); "
                   "shorten --duration or lengthen the step")
    if mujoco is not None and isinstance(error, mujoco.FatalError):
        return 1, f"inerter: numerical trouble: MuJoCo: {one_line(error)}{warning_note(messages)}"
    return 1, (f"inerter: internal error: {type(error).__name__}: {one_line(error)}{warning_note(messages)} "
               "(run with --debug for the traceback; please report it)")


def main(argv: list[str] | None = None) -> int:
    """Runs the command line `argv` (default sys.argv[1:]); returns the exit status: 0, 1
    (numerical trouble, internal error), 2 (bad input) or 130 (interrupted)."""
    try:
        parser = build_parser()  # imports the engines: seconds in which Ctrl-C is likely too
    except KeyboardInterrupt:
        print("inerter: interrupted", file=sys.stderr)
        return 130
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(argv)  # a usage error exits here, with status 2
    args.argv = argv
    if args.command is None:
        parser.print_help()
        return 2
    messages: list[str] = []

    def run() -> int:
        _check_steps(args)
        check_outputs(args)
        return _handler(args.command)(args)

    if args.debug:
        with capture_warnings(messages):
            return run()
    try:
        with capture_warnings(messages), warnings.catch_warnings(record=True) as caught:
            status = run()
            sys.stdout.flush()  # a closed pipe shows here, not as Python's complaint at exit
    except KeyboardInterrupt:
        print("inerter: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of stdout went away (`inerter info X | head -1`): stop quietly
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, the status a shell tool ends with there
    except Exception as error:  # noqa: BLE001 (every failure becomes one line)
        status, line = _failure(error, messages)
        print(line, file=sys.stderr)
        return status
    for warning in caught:  # the run went through: Python's warnings as they would have shown
        warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno,
                               source=warning.source)
    if messages:
        print("inerter: " + warning_note(messages).removeprefix("; "), file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())

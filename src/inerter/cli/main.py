"""The `inerter` command: a thin layer over the library.

Every failure prints one line on stderr and no traceback (unless `inerter --debug ...`):

- bad input (`InputError`, an unreadable or unwritable path) `inerter: error: ...`, status 2,
  writing nothing;
- numerical trouble (`NumericalError`, an overflow or a singular matrix deep inside, a
  MuJoCo warning) `inerter: numerical trouble: ...` with its advice, status 1;
- Ctrl-C `inerter: interrupted`, status 130;
- anything else `inerter: internal error: ...`, status 1: a bug, to be reported.

MuJoCo's warnings are caught (never written to MUJOCO_LOG.TXT in the working folder) and
reported in that line.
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

from inerter.constants import G
from inerter.errors import InputError, NumericalError

__all__ = ["main"]

# The shortest integration or output step the command takes [s]. Below it one simulated
# second takes more than 1e7 steps, and no dynamics of valid hardware need it (its shortest
# period, MIN_PERIOD = 1e-3 s, gets 2000 steps of 5e-7 s).
MIN_STEP = 1e-7
# The most MuJoCo steps, and the most memory for their states, a run may take without
# --force: 1e8 steps are about an hour at the engine's speed, and the states are kept.
MAX_STEPS = 1e8
MAX_STATE_BYTES = 2 << 30
# The fewest frames per simulated second of a Rerun recording: one per longest storey
# period (MAX_PERIOD = 1000 s) and no fewer.
MIN_FPS = 1e-3
# The most T0/Tp values of `inerter paper`'s spectra and repeats of `inerter bench`: each is
# a run of every curve of every figure, or of every benchmark.
MAX_POINTS = 1000
MAX_REPEATS = 100


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text}: must be >= 1")
    return value


def _e(value: float) -> str:
    """`value` in a help text as 1e5 (not 100000 or 1e+05)."""
    mantissa, _, exponent = f"{value:e}".partition("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None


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
    from inerter.hardware.design import design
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
        + "\nSI units throughout (m, kg, s, N); see inerter.hardware.design for the sizing rules."
    )
    with write_atomically(args.output) as handle:
        handle.write(to_toml(hardware, header=header))
    print(f"wrote {args.output}: sigma = {hardware.sigma:.6g}, T0 = {hardware.T0:.6g} s")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from inerter.hardware.description import ClutchKind
    from inerter.hardware.files import load_hardware

    hardware = load_hardware(args.hardware)
    summary = hardware.summary()
    if hardware.chains and all(c.clutch is ClutchKind.NONE for c in hardware.chains):
        from inerter.multibody.engine import measured_sigma

        summary["sigma measured in MuJoCo [-]"] = measured_sigma(hardware)
    material = hardware.gear_material
    summary["gear material"] = material.name
    for key in ("allowable_bending_stress", "allowable_contact_stress"):
        if getattr(material, key) is not None:
            summary[f"{key} [Pa]"] = getattr(material, key)
    if hardware.chains:
        from inerter.multibody.mjcf import mesh_modes

        try:
            for mode in mesh_modes(hardware):
                summary[f"{mode.name} stiffness [N/m], compliant"] = mode.stiffness
                summary[f"{mode.name} period [s], compliant"] = mode.period
        except InputError as error:  # e.g. a clutch pinion without inertia: rigid meshes only
            summary["compliant meshes"] = f"not available: {error}"
    if args.json:
        print(json.dumps(summary))
    else:
        width = max(len(k) for k in summary)
        for key, value in summary.items():
            print(f"{key:<{width}}  {value:.6g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    return 0


def _check_output_step(args: argparse.Namespace, work, rule: str) -> None:
    """With no --dt, refuses a duration that the output step the engine chooses (by `rule`)
    does not fit in, or (the reduced engine) divides into more than MAX_SAMPLES samples,
    naming the duration (the engines would name the dt that the user never gave)."""
    from inerter.response import Engine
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
    from inerter.motions.records import parse_motion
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
    from inerter.analysis.crosscheck import CHANNELS, convergence
    from inerter.hardware.files import load_hardware
    from inerter.multibody.mjcf import Idealisation
    from inerter.motions.records import parse_motion
    from inerter.response import Engine

    hardware = load_hardware(args.hardware)
    motion = parse_motion(args.motion)
    settings = _settings(args, hardware, motion)
    _check_work(args, _estimate(args, hardware, motion, engine=Engine.MUJOCO, settings=settings, runs=(1.0, 0.5)))
    rows = convergence(hardware, motion, settings=settings,
                       idealisation=Idealisation(args.idealisation), duration=args.duration)
    print(f"{hardware.name} under {motion.label}; multibody ({args.idealisation} masses) against the reduced model")
    print("max |difference| / peak:")
    print(f"{'timestep [s]':>14}" + "".join(f"{c:>14}" for c in CHANNELS))
    for row in rows:
        print(f"{row.timestep:>14.4g}" + "".join(f"{row.difference[c]:>14.3e}" for c in CHANNELS))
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
    from inerter.motions.records import parse_motion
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
    return 0


def _cmd_tables(args: argparse.Namespace) -> int:
    tables = _harness("tables", "tables", args.root)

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
    from inerter.motions.records import parse_motion

    motions = [parse_motion(m) for m in (args.motion or [])]
    if args.records is not None:
        folder = pathlib.Path(args.records)
        if not folder.is_dir():
            raise InputError(f"--records {folder}: not a folder")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".at2", ".csv"))
        if not files:
            raise InputError(f"--records {folder}: holds no records (*.AT2, *.csv)")
        motions += [parse_motion(str(p)) for p in files]
    if not motions:
        raise InputError("--motion: give a record (--motion REC, repeatable) or a folder of them (--records DIR)")
    return motions


def _cmd_spectrum(args: argparse.Namespace) -> int:
    from inerter.hardware.files import load_hardware
    from inerter.motions.records import parse_motion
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
    from inerter.motions.records import Record, parse_motion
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


def _add_force(p: argparse.ArgumentParser) -> None:
    """The --force option of the commands that size MuJoCo work (`_check_work`)."""
    p.add_argument("--force", action="store_true",
                   help=f"mujoco: run even beyond {MAX_STEPS:.0e} steps or {MAX_STATE_BYTES >> 30} GiB of states")


def _parser() -> argparse.ArgumentParser:
    # The defaults and choices come from the library; recording.py and paper/reproduce.py
    # import Rerun and Matplotlib, so theirs are read from constants.py and paper/experiments.py.
    from inerter.constants import DEFAULT_FPS, MESH_FILE_TYPES
    from inerter.hardware.design import (DEFAULT_BRAKING_RATIO, DEFAULT_DESIGN_ACCELERATION, DEFAULT_MASS, DEFAULT_STAGES,
                                DEFAULT_ZETA)
    from inerter.engines import Domain
    from inerter.hardware.description import GeneratorMode
    from inerter.analysis.loads import LOADS_TOLERANCE, MAX_HALVINGS
    from inerter.multibody.mjcf import DEFAULT_INTEGRATOR, ClutchModel, GearMesh, Idealisation, Integrator
    from inerter.paper.experiments import BRAKING_RATIOS, DEPARTURE_RATIOS, REPRODUCE_JOBS, REPRODUCE_POINTS
    from inerter.analysis.pulsefit import PulseKind
    from inerter.reduced.models import Method, ReducedModel
    from inerter.response import Engine
    from inerter.analysis.spectra import DEFAULT_ZETA as SPECTRUM_ZETA
    from inerter.analysis.spectra import Peaks

    parser = argparse.ArgumentParser(
        prog="inerter",
        description="Seismic protection with supplemental rotational inertia (Makris & Kampas 2016).",
    )
    parser.add_argument("--debug", action="store_true",
                        help="let a failure raise, with its traceback (for a bug report)")
    sub = parser.add_subparsers(dest="command", title="commands", metavar="COMMAND")

    p = sub.add_parser("paper", help="reproduce the paper's Figs. 4, 5, 6, 8 and check its findings")
    p.add_argument("-o", "--output", default="results/paper", help="output folder (default results/paper)")
    p.add_argument("--points", type=_positive_int, default=REPRODUCE_POINTS,
                   help=f"T0/Tp points per spectrum (default {REPRODUCE_POINTS})")
    p.add_argument("--jobs", type=_positive_int, default=REPRODUCE_JOBS,
                   help=f"processes for the spectra (default {REPRODUCE_JOBS})")
    p.add_argument("--skip-fig8", action="store_true", help="leave out the flexible-frame spectra")
    p.add_argument("--recordings", default="recordings", help="folder for the Rerun recordings (default recordings)")
    p.set_defaults(run=_cmd_paper)

    p = sub.add_parser("design", help="hardware file from the paper's nondimensional parameters")
    p.add_argument("--period", type=_number, required=True, help="T0 [s]")
    p.add_argument("--sigma", type=_number, required=True, help="sigma = M_R / m [-]")
    p.add_argument("--mass", type=_number, default=DEFAULT_MASS, help=f"storey mass [kg] (default {_e(DEFAULT_MASS)})")
    p.add_argument("--zeta", type=_number, default=DEFAULT_ZETA,
                   help=f"storey damping ratio [-] (default {DEFAULT_ZETA:g})")
    p.add_argument("--stages", type=_positive_int, default=DEFAULT_STAGES,
                   help=f"stages per chain (default {DEFAULT_STAGES})")
    p.add_argument("--lambda-ratio", type=_number, help="lambda/T0 of a flexible frame [-]")
    p.add_argument("--tau-ratio", type=_number, help="tau_f/T0 of a flexible frame [-]")
    p.add_argument("--pair", action="store_true", help="ratcheted pair of one-way chains")
    p.add_argument("--generator", choices=[g.value for g in GeneratorMode], default=GeneratorMode.NONE.value,
                   help="generator on each flywheel shaft: always on, or only while its clutch is free")
    p.add_argument("--braking-ratio", type=_number, default=DEFAULT_BRAKING_RATIO,
                   help=f"braking time of a free chain per T0 [-] (default {DEFAULT_BRAKING_RATIO:g})")
    p.add_argument("--design-acceleration", type=_number, default=DEFAULT_DESIGN_ACCELERATION,
                   help="relative acceleration that sizes the gears [m/s^2] "
                        f"(default {DEFAULT_DESIGN_ACCELERATION / G:g} g)")
    p.add_argument("--name", help="name written in the file")
    p.add_argument("-o", "--output", type=pathlib.Path, required=True, help="hardware TOML to write")
    p.set_defaults(run=_cmd_design)

    p = sub.add_parser("info", help="derived quantities of a hardware file (sigma, lambda, tau_f, ...)")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_cmd_info)

    p = sub.add_parser("simulate", help="response of a hardware file to a ground motion")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--motion", required=True,
                   help="ricker:ap=0.5g,Tp=0.5,t0=1.5 | ricker-anti:... | sine:ap=..,Tp=.. | FILE.AT2 | FILE.csv")
    p.add_argument("--engine", choices=[e.value for e in Engine], default=Engine.REDUCED.value,
                   help="reduced: the paper's equations; mujoco: the multibody model")
    p.add_argument("--idealisation", choices=[e.value for e in Idealisation],
                   help="mujoco: real masses on the frame (hardware, the default), or the paper's massless frame")
    p.add_argument("--timestep", type=_number, help="mujoco: integration step [s] (default: from the hardware)")
    p.add_argument("--integrator", choices=[e.value for e in Integrator], help=f"mujoco: integrator (default {DEFAULT_INTEGRATOR.value})")
    p.add_argument("--gear-mesh", "--meshes", dest="meshes", choices=[e.value for e in GearMesh],
                   help="mujoco: gear meshes as constraints (rigid, the default) or as springs of the hardware's "
                        "mesh stiffness")
    p.add_argument("--rerun", type=pathlib.Path, help="mujoco: write a Rerun recording (.rrd) of the run")
    p.add_argument("--fps", type=_number, default=DEFAULT_FPS, help="frames per simulated second in the recording")
    p.add_argument("--model", choices=[m.value for m in ReducedModel],
                   help="reduced model (default: the one that describes the hardware)")
    p.add_argument("--zeta-d", type=_number, help="added damping ratio of the damper models [-]")
    p.add_argument("--domain", choices=[d.value for d in Domain],
                   help="reduced: time (the default) or frequency: eqs 49-51 by FFT (linear models only)")
    p.add_argument("--method", choices=[m.value for m in Method],
                   help="reduced, time domain: exact (discrete-time, the default) or dop853 (adaptive, the check)")
    p.add_argument("--duration", type=_number, help="simulated time [s]")
    p.add_argument("--dt", type=_number, help="output time step [s]")
    p.add_argument("-o", "--output", type=pathlib.Path, help="CSV of the time histories")
    p.add_argument("--json", action="store_true", help="print the peaks as JSON")
    _add_force(p)
    p.set_defaults(run=_cmd_simulate)

    p = sub.add_parser("build", help="write the MuJoCo model (MJCF) of a hardware file")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("-o", "--output", type=pathlib.Path, required=True, help="MJCF XML to write")
    p.add_argument("--idealisation", choices=[e.value for e in Idealisation], default=Idealisation.HARDWARE.value)
    p.add_argument("--meshes", choices=[e.value for e in GearMesh], default=GearMesh.RIGID.value,
                   help="gear meshes as constraints or as springs of the hardware's mesh stiffness (default rigid)")
    p.add_argument("--visual", choices=["primitives", "meshes"], default="primitives",
                   help="visual geoms: cylinders and boxes, or the involute gear, rack and flywheel meshes "
                        "of `inerter meshes` (default primitives)")
    p.add_argument("--timestep", type=_number, help="integration step [s] (default: from the hardware)")
    p.set_defaults(run=_cmd_build)

    p = sub.add_parser("verify", help="both engines side by side, at the timestep and half of it")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--motion", required=True)
    p.add_argument("--idealisation", choices=[e.value for e in Idealisation], default=Idealisation.PAPER.value)
    p.add_argument("--timestep", type=_number, help="integration step [s] (default: from the hardware)")
    p.add_argument("--integrator", choices=[e.value for e in Integrator])
    p.add_argument("--duration", type=_number, help="simulated time [s]")
    _add_force(p)
    p.set_defaults(run=_cmd_verify)

    p = sub.add_parser("departure", help="how the real masses on the frame move the Fig. 8 peaks (a table)")
    p.add_argument("--ratios", type=_number, nargs="+", default=list(DEPARTURE_RATIOS), help="T0/Tp values")
    p.set_defaults(run=_cmd_departure)

    p = sub.add_parser("braking", help="how the multibody pair approaches eqs 26-27 as idle braking grows")
    p.add_argument("--ratios", type=_number, nargs="+", default=list(BRAKING_RATIOS), help="braking times tau_g/T0")
    p.set_defaults(run=_cmd_braking)

    p = sub.add_parser("loads", help="peak tooth, shaft, clutch and frame loads, stresses and safety factors")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--motion", required=True, help="ground motion (as for simulate)")
    p.add_argument("--meshes", choices=[e.value for e in GearMesh] + ["both"], default=GearMesh.RIGID.value,
                   help="gear meshes as constraints or as springs of the hardware's mesh stiffness, or both "
                        "side by side (default rigid)")
    p.add_argument("--idealisation", choices=[e.value for e in Idealisation], default=Idealisation.HARDWARE.value)
    p.add_argument("--timestep", type=_number, help="integration step [s] (default: from the hardware)")
    p.add_argument("--duration", type=_number, help="simulated time [s]")
    p.add_argument("--dt", type=_number, help="output time step [s]")
    p.add_argument("--no-stresses", action="store_true", help="forces only (no Lewis/Hertz stresses)")
    p.add_argument("--tolerance", type=_number, default=LOADS_TOLERANCE,
                   help=f"halve the step until every peak changes by less than this fraction of itself "
                        f"(default {LOADS_TOLERANCE:g})")
    p.add_argument("--clutch", choices=[c.value for c in ClutchModel], default=ClutchModel.LOCK.value,
                   help=f"one-way clutches as switched locks ({ClutchModel.LOCK.value}, the default) or "
                        f"{ClutchModel.VISCOUS.value} sprags, whose slip "
                        "makes the first meshes' loads converge only to first order in the step")
    p.add_argument("--max-halvings", type=int, default=MAX_HALVINGS,
                   help=f"at most this many halvings, each doubling the cost of the run before (default {MAX_HALVINGS})")
    p.add_argument("--no-refine", action="store_true", help="one run at the step, with no error estimate")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("-o", "--output", type=pathlib.Path, help="JSON of the peaks")
    p.add_argument("--csv", type=pathlib.Path, help="CSV of the load histories")
    p.add_argument("--plot", type=pathlib.Path, help="PNG of the tooth forces against time")
    _add_force(p)
    p.set_defaults(run=_cmd_loads)

    p = sub.add_parser("meshes", help="export the gear, rack and flywheel meshes for CAD")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("-o", "--output", type=pathlib.Path, required=True, help="folder to write")
    p.add_argument("--format", choices=list(MESH_FILE_TYPES), default=MESH_FILE_TYPES[0])
    p.set_defaults(run=_cmd_meshes)

    p = sub.add_parser("spectrum", help="response spectra of records for designs (Sd, PSA, Sa, frame force vs T0)")
    p.add_argument("--motion", action="append", help="a record (.AT2, .csv) or pulse spec; repeat for an ensemble")
    p.add_argument("--records", type=pathlib.Path, help="a folder of records (*.AT2, *.csv), each used")
    p.add_argument("--motion-pair", help="the second horizontal component of --motion, for --rotd")
    p.add_argument("--rotd", type=_number, help="RotD percentile over rotation angles (Boore 2010): 50 or 100")
    p.add_argument("--periods", default="0.05:10:100",
                   help="a:b:n for n log-spaced periods, or T1,T2,... [s] (default 0.05:10:100)")
    p.add_argument("--zeta", type=_number, default=SPECTRUM_ZETA,
                   help=f"storey damping ratio of the designs [-] (default {SPECTRUM_ZETA:g})")
    p.add_argument("--design", action="append", default=[],
                   help="bare | inerter:sigma=S | pair:sigma=S | damper:zeta_d=Z | flexible:sigma=S,lambda=L,tau=T "
                        "| flexible-pair:... | maxwell:zeta_d=Z,sigma=S,lambda=L,tau=T (lambda, tau per T0); repeat")
    p.add_argument("--hardware", type=pathlib.Path, help="also this hardware file, its storey stiffness varied")
    p.add_argument("--engine", choices=[e.value for e in Engine], default=Engine.REDUCED.value,
                   help="reduced: the paper's equations (all periods at once); mujoco: the multibody model")
    p.add_argument("--jobs", type=_positive_int, default=os.cpu_count() or 1,
                   help="processes for --engine mujoco (default: the cores)")
    p.add_argument("--peaks", choices=[k.value for k in Peaks], default=Peaks.SAMPLES.value,
                   help="peaks at the record's samples (PEER's convention, default) or between them too")
    p.add_argument("-o", "--output", type=pathlib.Path, help="tidy CSV: record,design,period,sd,psa,sa_total,frame_force")
    p.add_argument("--plot", type=pathlib.Path, help="PNG of the spectra")
    p.add_argument("--json", action="store_true", help="print the spectra as JSON")
    p.set_defaults(run=_cmd_spectrum)

    p = sub.add_parser("sweep", help="records x designs x periods x engines of a study file, on Dask (resumable)")
    p.add_argument("study", type=pathlib.Path, help="study TOML: records, periods, zeta, designs, engines")
    p.add_argument("-o", "--output", type=pathlib.Path, required=True,
                   help="Parquet dataset folder; a rerun skips the cases already in it")
    p.add_argument("--scheduler", help="address of a running dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=_positive_int, help="LocalCluster worker processes (default: the cores)")
    p.add_argument("--keep-errors", action="store_true", help="do not retry cases that failed in an earlier run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=_cmd_sweep)

    p = sub.add_parser("fit-pulse", help="fit a Ricker pulse (ap, Tp, t0) to a record (the paper's Fig. 5)")
    p.add_argument("record", type=pathlib.Path)
    p.add_argument("--kind", choices=[k.value for k in PulseKind], default=PulseKind.RICKER.value)
    p.add_argument("--window", type=_number, nargs=2, metavar=("START", "END"), help="fit over this window [s]")
    p.add_argument("--plot", type=pathlib.Path, help="PNG of the record with the wavelet")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_cmd_fit_pulse)

    p = sub.add_parser("bench", help="speed of the engines, as ratios measured in one run")
    p.add_argument("what", nargs="?", choices=["all", "multibody", "spectra", "multibody-spectrum"], default="all",
                   help="which benchmarks (default all)")
    p.add_argument("--repeats", type=_positive_int, help="runs of each, the best kept (default: the benchmark's, 3)")
    p.set_defaults(run=_cmd_bench)

    p = sub.add_parser("tables", help="regenerate the tables of measured figures in README.md and docs/")
    p.add_argument("names", nargs="*", metavar="NAME", help="which tables (default all; --list names them)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if a deterministic table differs from its page (timing tables are skipped)")
    p.add_argument("--list", action="store_true", help="list the tables, their pages and kinds")
    p.add_argument("--root", type=pathlib.Path, help="the repository (default: the working folder or a parent "
                                                     "holding README.md and docs/)")
    p.set_defaults(run=_cmd_tables)
    for command in sub.choices.values():  # `inerter simulate ... --debug` as well as `inerter --debug simulate ...`
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    return parser


_INPUTS = ("hardware", "motion", "motion_pair", "records", "record", "study")
_FOLDER_OUTPUTS = ("output", "recordings")  # of the _FOLDER_OUTPUT_COMMANDS
_FILE_OUTPUTS = ("output", "csv", "plot", "rerun")
_FOLDER_OUTPUT_COMMANDS = ("paper", "meshes", "sweep")


def _paths(value) -> list[pathlib.Path]:
    values = value if isinstance(value, list) else [value]
    return [pathlib.Path(v) for v in values if v is not None]


def _check_folder_output(option: str, value, inputs: list[pathlib.Path]) -> None:
    """Refuses an output folder that is empty text, an existing file (or pipe, device), an
    input of the run, or under a file or in a folder that is not writable."""
    if not str(value).strip():
        raise InputError(f"{option} '': an empty path; give the path of a folder")
    path = pathlib.Path(value)
    if any(path.resolve() == source.resolve() for source in inputs):
        raise InputError(f"{option} {path}: is an input of this run; choose another folder")
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: is a file, not a folder; give the path of a folder")
    existing = next((p for p in (path, *path.parents) if p.exists()), pathlib.Path("."))
    if not existing.is_dir():
        raise InputError(f"{option} {path}: {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: folder {existing} is not writable")


def check_outputs(args: argparse.Namespace) -> None:
    """Refuses, before any work, an output that would clobber an input or is not a file.

    An output file may not be one of the run's input files (hardware, motion record),
    nor a directory, pipe, device or symbolic link; its folder must be writable.
    """
    inputs = [p for name in _INPUTS for p in _paths(getattr(args, name, None)) if p.exists()]
    for name in _FOLDER_OUTPUTS:
        value = getattr(args, name, None)
        if args.command in _FOLDER_OUTPUT_COMMANDS and value is not None:
            _check_folder_output("-o" if name == "output" else f"--{name}", value, inputs)
    for name in _FILE_OUTPUTS:
        if args.command in _FOLDER_OUTPUT_COMMANDS and name == "output":
            continue
        for path in _paths(getattr(args, name, None)):
            option = "-o" if name == "output" else f"--{name}"
            for source in inputs:
                if path.exists() and os.path.samefile(path, source) or path.resolve() == source.resolve():
                    raise InputError(f"{option} {path}: is an input of this run ({source}); "
                                     "choose another output path")
            if path.is_symlink():
                raise InputError(f"{option} {path}: is a symbolic link; give the path of a regular file")
            if path.exists() and not path.is_file():
                raise InputError(f"{option} {path}: is not a regular file (a directory, pipe or device); "
                                 "give the path of a file")
            parent = path.parent if str(path.parent) else pathlib.Path(".")
            existing = next((p for p in (parent, *parent.parents) if p.exists()), pathlib.Path("."))
            if not existing.is_dir():
                raise InputError(f"{option} {path}: {existing} is not a folder")
            if not os.access(existing, os.W_OK | os.X_OK):
                raise InputError(f"{option} {path}: folder {existing} is not writable")


_MUJOCO_LOG = "MUJOCO_LOG.TXT"  # where MuJoCo's default handler logs, in the working folder


def _one_line(text: object) -> str:
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


@contextlib.contextmanager
def _mujoco_warnings(messages: list[str]):
    """Collects MuJoCo's warnings into `messages` instead of its log file and the console.

    MuJoCo's default handler appends each warning to MUJOCO_LOG.TXT in the working folder
    and prints it. Here its file logging is switched off (`mujoco.MjLogConfig`) and a warning
    handler (`mujoco.set_mju_user_warning`, which the default handler calls instead of
    printing) keeps the text for the one line the command prints. Both are restored on the
    way out. Worker processes (spawned, so without these settings) may still write the log:
    a log that was not there before the command is read into `messages` and removed.
    """
    import mujoco

    log = pathlib.Path(_MUJOCO_LOG)
    existed = log.exists()
    config = mujoco.MjLogConfig.get()
    quiet = mujoco.MjLogConfig.get()
    quiet.logto_file = False
    quiet.set()
    previous = mujoco.get_mju_user_warning()

    def on_warning(text: str) -> None:
        if len(messages) < 1000:
            messages.append(_one_line(text))

    mujoco.set_mju_user_warning(on_warning)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)
        config.set()
        if not existed and log.is_file():
            with contextlib.suppress(OSError):
                lines = log.read_text(errors="replace").splitlines()
                log.unlink()
                messages.extend(_one_line(line.partition(": ")[2]) for line in lines if ": " in line)


def _mujoco_note(messages: list[str]) -> str:
    if not messages:
        return ""
    more = f" (and {len(messages) - 1} more)" if len(messages) > 1 else ""
    return f"; MuJoCo warned: {messages[0]}{more}"


# The library's keyword arguments that the command line names by another flag; any other
# keyword is the flag of its name, `--` and `_` -> `-` (`zeta_d` -> `--zeta-d`).
_FLAGS = {
    "designs": "--design",  # response_spectrum(designs=...), one --design each
    "percentile": "--rotd",  # rotd_spectrum(percentile=...)
    "h1": "--motion",  # rotd_spectrum(h1, h2, ...)
    "h2": "--motion-pair",
    "gear_mesh": "--meshes",  # simulate's --gear-mesh is the same flag
    "output": "-o",
    "file_type": "--format",  # export_meshes(file_type=...)
}


def _flag(keyword: str) -> str:
    """The command line's flag for the library's keyword argument `keyword`."""
    return _FLAGS.get(keyword, "--" + keyword.replace("_", "-"))


_ADVICE = re.compile(r"`(?P<name>[a-z_][a-z0-9_]*)(?:=(?P<value>[^`]*))?`")


def _in_flags(error: Exception) -> str:
    """The library's message of `error` in the command line's terms: its leading keyword
    (`InputError.option`) as the flag ("mass = 2 kg: ..." as "--mass 2 kg: ..."), and each keyword argument its advice names in
    backticks (`engine='mujoco'`, `mass`) as the flag with the value (--engine mujoco, --mass)."""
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
        return 2, f"inerter: error: {_one_line(_in_flags(error))}"
    if isinstance(error, OSError):  # a path the command could not read or write
        where = f"{error.filename}: " if error.filename is not None else ""
        return 2, f"inerter: error: {where}{error.strerror or _one_line(error)}; choose another path"
    if isinstance(error, NumericalError):
        return 1, f"inerter: numerical trouble: {_one_line(_in_flags(error))}{_mujoco_note(messages)}"
    if isinstance(error, (ArithmeticError, np.linalg.LinAlgError)):  # overflow, zero division, singular matrix
        return 1, (f"inerter: numerical trouble: {type(error).__name__}: {_one_line(error)}{_mujoco_note(messages)}; "
                   "the computation overflowed or met a singular matrix: check the hardware and motion for extreme "
                   "values (run with --debug for the traceback)")
    if isinstance(error, MemoryError):
        return 1, (f"inerter: numerical trouble: out of memory ({_one_line(error) or 'MemoryError'}); "
                   "shorten --duration or lengthen the step")
    if mujoco is not None and isinstance(error, mujoco.FatalError):
        return 1, f"inerter: numerical trouble: MuJoCo: {_one_line(error)}{_mujoco_note(messages)}"
    return 1, (f"inerter: internal error: {type(error).__name__}: {_one_line(error)}{_mujoco_note(messages)} "
               "(run with --debug for the traceback; please report it)")


def main(argv: list[str] | None = None) -> int:
    """Runs the command line `argv` (default sys.argv[1:]); returns the exit status: 0, 1
    (numerical trouble, internal error), 2 (bad input) or 130 (interrupted)."""
    try:
        parser = _parser()  # imports the engines: seconds in which Ctrl-C is likely too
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
        return args.run(args)

    if args.debug:
        with _mujoco_warnings(messages):
            return run()
    try:
        with _mujoco_warnings(messages), warnings.catch_warnings(record=True) as caught:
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
        print(f"inerter: MuJoCo warned: {messages[0]}" + (f" (and {len(messages) - 1} more)" if len(messages) > 1
                                                          else ""), file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())

"""The `inerter` command's arguments: one parser with a subcommand each, its defaults and
choices the library's own."""

from __future__ import annotations

import argparse
import os
import pathlib

from inerter.constants import G

__all__ = ["MAX_POINTS", "MAX_REPEATS", "MAX_STATE_BYTES", "MAX_STEPS", "MIN_FPS", "MIN_STEP", "build_parser"]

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


def _as_power_of_ten(value: float) -> str:
    """`value` in a help text as 1e5 (not 100000 or 1e+05)."""
    mantissa, _, exponent = f"{value:e}".partition("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None


def _add_force(p: argparse.ArgumentParser) -> None:
    """The --force option of the commands that size MuJoCo work (`inerter.engines.estimate_work`)."""
    p.add_argument("--force", action="store_true",
                   help=f"mujoco: run even beyond {MAX_STEPS:.0e} steps or {MAX_STATE_BYTES >> 30} GiB of states")


def build_parser() -> argparse.ArgumentParser:
    """The `inerter` command's parser: a subcommand each (`args.command`), their options
    with the library's defaults and choices."""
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
    from inerter.reduced.equations import ReducedModel
    from inerter.reduced.simulate import Method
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

    p = sub.add_parser("design", help="hardware file from the paper's nondimensional parameters")
    p.add_argument("--period", type=_number, required=True, help="T0 [s]")
    p.add_argument("--sigma", type=_number, required=True, help="sigma = M_R / m [-]")
    p.add_argument("--mass", type=_number, default=DEFAULT_MASS,
                   help=f"storey mass [kg] (default {_as_power_of_ten(DEFAULT_MASS)})")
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

    p = sub.add_parser("info", help="derived quantities of a hardware file (sigma, lambda, tau_f, ...)")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--json", action="store_true")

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

    p = sub.add_parser("verify", help="both engines side by side, at the timestep and half of it")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--motion", required=True)
    p.add_argument("--idealisation", choices=[e.value for e in Idealisation], default=Idealisation.PAPER.value)
    p.add_argument("--timestep", type=_number, help="integration step [s] (default: from the hardware)")
    p.add_argument("--integrator", choices=[e.value for e in Integrator])
    p.add_argument("--duration", type=_number, help="simulated time [s]")
    _add_force(p)

    p = sub.add_parser("departure", help="how the real masses on the frame move the Fig. 8 peaks (a table)")
    p.add_argument("--ratios", type=_number, nargs="+", default=list(DEPARTURE_RATIOS), help="T0/Tp values")

    p = sub.add_parser("braking", help="how the multibody pair approaches eqs 26-27 as idle braking grows")
    p.add_argument("--ratios", type=_number, nargs="+", default=list(BRAKING_RATIOS), help="braking times tau_g/T0")

    p = sub.add_parser("rig", help="the device on a test rig: a prescribed rack stroke, the force, the work per cycle")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("--stroke", required=True, help="sine:X=<m or mm>,f=<Hz>[,cycles=8][,ramp=1] or "
                                                   "swept:X=..,f0=<Hz>,f1=<Hz>[,cycles=..]")
    p.add_argument("--engine", choices=[e.value for e in Engine], default=Engine.REDUCED.value,
                   help="reduced (closed form, rigid meshes) or mujoco (default reduced)")
    p.add_argument("--gear-mesh", choices=[m.value for m in GearMesh], default=GearMesh.RIGID.value,
                   help="mujoco: rigid or compliant meshes (a mesh with backlash is compliant either way)")
    p.add_argument("-o", "--output", type=pathlib.Path, help="CSV of t, x, x', F")

    p = sub.add_parser("identify", help="inertance, mesh stiffness and damping, backlash and friction fitted to "
                                        "rig runs (stroke and force), with 95 %% intervals")
    p.add_argument("runs", type=pathlib.Path, nargs="+", help="CSV files of t [s], x [m], force [N] "
                                                              "(as `inerter rig -o` writes), from rest")
    p.add_argument("--hardware", type=pathlib.Path, required=True,
                   help="the nominal design: where the fit starts (one chain without a clutch)")
    p.add_argument("--fix", action="append", default=[], choices=["inertance", "stiffness", "damping", "backlash",
                                                                  "friction"],
                   help="hold a parameter at the nominal design's value (repeatable)")
    p.add_argument("-o", "--output", type=pathlib.Path, help="CSV of the estimates, standard errors and intervals")

    p = sub.add_parser("tolerance", help="how much backlash and tooth friction a design tolerates (Fig. 6 findings)")
    p.add_argument("--sigma", type=_number, default=1.0, help="sigma of Fig. 6's single chain (default 1)")
    p.add_argument("--backlash-max", type=_number, default=2.0,
                   help="largest backlash of the rack-pinion mesh [mm] (default 2)")
    p.add_argument("--friction-max", type=_number, default=0.2, help="largest tooth friction mu [-] (default 0.2)")
    p.add_argument("--points", type=_positive_int, default=20,
                   help="values of each, from 0 and then log-spaced up to the largest (default 20)")
    p.add_argument("--ratios", type=_positive_int, default=60,
                   help="T0/Tp points of each spectrum, 0.1 to 6 (default 60)")
    p.add_argument("--ap", type=_number, action="append",
                   help="pulse amplitude [g], repeatable (default 0.1, 0.3 and 0.5)")
    p.add_argument("-o", "--output", default="results/tolerance", help="output folder (default results/tolerance)")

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

    p = sub.add_parser("meshes", help="export the gear, rack and flywheel meshes for CAD")
    p.add_argument("hardware", type=pathlib.Path)
    p.add_argument("-o", "--output", type=pathlib.Path, required=True, help="folder to write")
    p.add_argument("--format", choices=list(MESH_FILE_TYPES), default=MESH_FILE_TYPES[0])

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

    p = sub.add_parser("sweep", help="records x designs x periods x engines of a study file, on Dask (resumable)")
    p.add_argument("study", type=pathlib.Path, help="study TOML: records, periods, zeta, designs, engines")
    p.add_argument("-o", "--output", type=pathlib.Path, required=True,
                   help="Parquet dataset folder; a rerun skips the cases already in it")
    p.add_argument("--scheduler", help="address of a running dask scheduler (default: a LocalCluster)")
    p.add_argument("--workers", type=_positive_int, help="LocalCluster worker processes (default: the cores)")
    p.add_argument("--keep-errors", action="store_true", help="do not retry cases that failed in an earlier run")
    p.add_argument("--quiet", action="store_true", help="no progress bar")

    p = sub.add_parser("fit-pulse", help="fit a Ricker pulse (ap, Tp, t0) to a record (the paper's Fig. 5)")
    p.add_argument("record", type=pathlib.Path)
    p.add_argument("--kind", choices=[k.value for k in PulseKind], default=PulseKind.RICKER.value)
    p.add_argument("--window", type=_number, nargs=2, metavar=("START", "END"), help="fit over this window [s]")
    p.add_argument("--plot", type=pathlib.Path, help="PNG of the record with the wavelet")
    p.add_argument("--json", action="store_true")

    p = sub.add_parser("bench", help="speed of the engines, as ratios measured in one run")
    p.add_argument("what", nargs="?", choices=["all", "multibody", "spectra", "multibody-spectrum", "real-gear-train"], default="all",
                   help="which benchmarks (default all)")
    p.add_argument("--repeats", type=_positive_int, help="runs of each, the best kept (default: the benchmark's, 3)")

    p = sub.add_parser("tables", help="regenerate the tables of measured figures in README.md and docs/")
    p.add_argument("names", nargs="*", metavar="NAME", help="which tables (default all; --list names them)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if a deterministic table differs from its page (timing tables are skipped)")
    p.add_argument("--list", action="store_true", help="list the tables, their pages and kinds")
    p.add_argument("--root", type=pathlib.Path, help="the repository (default: the working folder or a parent "
                                                     "holding README.md and docs/)")
    for command in sub.choices.values():  # `inerter simulate ... --debug` as well as `inerter --debug simulate ...`
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    return parser

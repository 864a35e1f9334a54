"""Benchmarks: speeds reported as ratios measured in the same run (`inerter bench`)."""

from __future__ import annotations

import dataclasses
import functools
import time

import mujoco
from mujoco import rollout

from inerter.constants import G
from inerter.hardware.design import design
from inerter.multibody.mjcf import Idealisation, choose_settings
from inerter.motions.pulses import RickerPulse
from inerter.multibody.engine import Multibody
from inerter.sampling import SAMPLES_PER_PERIOD

__all__ = ["DEFAULT_REPEATS", "real_gear_train_benchmark", "run_benchmarks"]

# Runs of each multibody benchmark, of which the fastest counts (`run_benchmarks`, `inerter bench --repeats`).
DEFAULT_REPEATS = 3


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def engine_overhead(hardware, *, repeats: int = DEFAULT_REPEATS, duration: float = 10.0) -> dict[str, float]:
    """The MuJoCo engine (controls, stepping, checks, measured outputs) against raw
    `mujoco.rollout` of the same compiled model with the same controls."""
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    settings = choose_settings(hardware, max_step=motion.max_step)
    body = Multibody.build(hardware, settings, Idealisation.HARDWARE)
    n_steps = int(round(duration / settings.timestep))
    stride = max(1, int(round(hardware.T0 / SAMPLES_PER_PERIOD / settings.timestep)))
    data = mujoco.MjData(body.model)
    state0 = body.initial_state()
    controls = body.controls(motion, n_steps)[None]

    def raw():
        rollout.rollout(body.model, data, state0, controls)

    def engine():
        states, switching = body.step_with_harvest(motion, n_steps)
        body.measure(motion, states, stride=stride, switching=switching)

    raw()  # warm up
    t_raw = _best(raw, repeats)
    t_engine = _best(engine, repeats)
    return {"steps": n_steps, "raw_steps_per_s": n_steps / t_raw, "engine_steps_per_s": n_steps / t_engine,
            "overhead": t_engine / t_raw}


CASES = {
    "Fig. 8 single chain (sigma = 1, lambda/T0 = 0.02)":
        dict(period=1.0, sigma=1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01),
    "ratcheted pair, clutch locks, no generators (chunked rollout, locks switched where their torque map calls)":
        dict(period=1.0, sigma=1.0, zeta=0.02, pair=True),
    "ratcheted pair, clutch locks, idle generators (chunked rollout, locks and generators switched between chunks)":
        dict(period=1.0, sigma=1.0, zeta=0.02, pair=True, generator="idle"),
    "ratcheted pair, 1000-tooth ratchets, idle generators (chunked rollout, switched between chunks)":
        dict(period=1.0, sigma=1.0, zeta=0.02, pair=True, generator="idle", ratchet_teeth=1000),
}


def _hardware(kwargs: dict):
    kwargs = dict(kwargs)
    teeth = kwargs.pop("ratchet_teeth", None)
    hardware = design(**kwargs)
    if teeth is None:
        return hardware
    return dataclasses.replace(hardware, chains=tuple(dataclasses.replace(c, ratchet_teeth=teeth)
                                                      for c in hardware.chains))


def recording_overhead(*, repeats: int = DEFAULT_REPEATS, duration: float = 10.0) -> dict[str, float]:
    """A simulation with a Rerun recording at the default frame rate against the same
    simulation without it (the ratcheted pair with idle generators)."""
    import tempfile

    from inerter.multibody.engine import simulate_mujoco
    from inerter.multibody.recording import record

    hardware = design(1.0, 1.0, zeta=0.02, pair=True, generator="idle")
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    with tempfile.TemporaryDirectory() as folder:
        path = f"{folder}/bench.rrd"

        def plain():
            simulate_mujoco(hardware, motion, duration=duration)

        def recorded():
            record(simulate_mujoco(hardware, motion, duration=duration), path)

        plain()
        t_plain = _best(plain, repeats)
        t_recorded = _best(recorded, repeats)
    return {"plain_s": t_plain, "recorded_s": t_recorded, "overhead": t_recorded / t_plain - 1.0}


def run_benchmarks(*, repeats: int = DEFAULT_REPEATS) -> list[str]:
    """Runs every benchmark; returns the report lines."""
    lines = ["multibody engine against raw mujoco.rollout of the same model (real masses, RK4, 10 s):"]
    for label, kwargs in CASES.items():
        e = engine_overhead(_hardware(kwargs), repeats=repeats)
        lines += [
            f"  {label}:",
            f"    raw mujoco.rollout   {e['raw_steps_per_s']:>12,.0f} steps/s ({e['steps']} steps)",
            f"    inerter engine       {e['engine_steps_per_s']:>12,.0f} steps/s (controls, stepping, checks, outputs)",
            f"    overhead             {e['overhead']:>12.3f} x  (target <= 1.5)",
        ]
    r = recording_overhead(repeats=repeats)
    lines += [
        "Rerun recording at 60 frames per simulated second (pair with idle generators, 10 s):",
        f"    simulation alone     {r['plain_s']:>12.3f} s",
        f"    with the recording   {r['recorded_s']:>12.3f} s",
        f"    slowdown             {r['overhead']:>12.1%}  (target <= 20 %)",
    ]
    return lines


# -------------------------------------------------------------------- spectra

SPECTRUM_DESIGNS = {
    "bare storey (eq 28 with zeta_d = 0)": "bare",
    "single inerter sigma = 1 (eq 15)": "inerter:sigma=1",
    "flexible frame sigma = 1, lambda/T0 = 0.02, tau_f/T0 = 0.01 (eqs 38-43)": "flexible:sigma=1,lambda=0.02,tau=0.01",
    "ratcheted pair sigma = 1 (eqs 26-27)": "pair:sigma=1",
}


def _lfilter_psa(record, periods, zeta: float):
    """The bare storey's spectrum by scipy.signal.lfilter: the same exact first-order-hold
    map per period as a discrete transfer function (z = x - G1 ag, so that x(k+1) = Phi x +
    G0 ag(k) + G1 ag(k+1) is a standard state-space), one filter call per period."""
    import numpy as np
    from scipy.signal import lfilter, ss2tf

    from inerter.reduced.maps import StateSpace, first_order_hold

    out = np.empty(len(periods))
    for i, T in enumerate(periods):
        w = 2 * np.pi / T
        system = StateSpace(np.array([[0.0, 1.0], [-w * w, -2 * zeta * w]]), np.array([0.0, -1.0]),
                            np.array([[1.0, 0.0]]), np.zeros(1))
        step = first_order_hold(system, record.time_step)
        b, a = ss2tf(step.phi, (step.phi @ step.g1 + step.g0)[:, None], system.C, system.C @ step.g1[:, None])
        out[i] = w * w * np.max(np.abs(lfilter(b[0], a, record.samples)))
    return out


def spectra_benchmark(*, repeats: int = 5, dop853_periods: int = 3):
    """Response spectra of El Centro 1940 and of a 100 000-sample synthetic record over 100
    log-spaced periods 0.05-10 s at 5 %: the tools a user would otherwise pick (eqsig,
    pyrotd, dvars), this engine for each kind of design, scipy's lfilter with the same
    exact maps, and the DOP853 path (timed on a few periods, one on the long record, scaled
    to 100). Yields the report's lines as they are measured."""
    import importlib.resources
    import tracemalloc

    import numpy as np

    from tools.bench_tools import TOOLS, synthetic_record, time_tool
    from inerter.motions.records import load_at2
    from inerter.reduced.simulate import Method, simulate_reduced
    from inerter.analysis.spectra import parse_design, response_spectrum

    elcentro = load_at2(importlib.resources.files("inerter") / "data" / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2")
    synthetic = synthetic_record()
    periods = np.geomspace(0.05, 10.0, 100)
    yield ("response spectra, 100 log-spaced periods 0.05-10 s, zeta = 5 %, best of "
           f"{repeats} (one warm-up call each):")
    for record in (elcentro, synthetic):
        label = f"{record.name} ({record.npts} samples, dt = {record.time_step:g} s)"
        yield f"  {label}:"
        row = {}

        def measured(name, seconds):
            row[name] = seconds
            return f"    {name:<92} {seconds * 1e3:>10.2f} ms"

        for name, fn in TOOLS.items():
            try:
                yield measured(name, time_tool(fn, record, periods, 0.05, repeats=repeats))
            except ImportError:
                yield measured(name, float("nan"))
        yield measured("lfilter (exact maps)", time_tool(_lfilter_psa, record, periods, 0.05, repeats=repeats))
        for design_label, spec in SPECTRUM_DESIGNS.items():
            family = parse_design(spec, zeta=0.05)
            yield measured(f"inerter: {design_label}",
                           time_tool(functools.partial(response_spectrum, designs=[family]), record, periods,
                                     repeats=repeats))
        bare = parse_design("bare", zeta=0.05)
        if record.npts < 20_000:
            few = periods[:: max(1, len(periods) // dop853_periods)][:dop853_periods]
            start = time.perf_counter()
            for T in few:
                simulate_reduced(bare.hardware(T), record, dt=record.time_step, duration=record.end_time,
                                 method=Method.DOP853)
            per_sample = (time.perf_counter() - start) / len(few) / record.npts
            yield measured(f"inerter DOP853 path, bare (timed on {len(few)} periods, scaled to 100)",
                           per_sample * record.npts * len(periods))
        else:  # minutes per period: estimated from the shorter record's cost per sample
            yield measured("inerter DOP853 path, bare (estimated: El Centro's time per sample x samples)",
                           per_sample * record.npts * len(periods))
        ours = row["inerter: bare storey (eq 28 with zeta_d = 0)"]
        yield (f"    -> eqsig / inerter bare: {row['eqsig'] / ours:.1f}x (target >= 10); "
                     f"inerter bare / dvars: {ours / row['dvars']:.2f}x (target <= 2); "
                     f"single / bare {row['inerter: single inerter sigma = 1 (eq 15)'] / ours:.2f}x, "
                     f"flexible / bare {row[next(k for k in row if 'flexible' in k)] / ours:.2f}x (targets <= 3); "
               f"lfilter / inerter bare {row['lfilter (exact maps)'] / ours:.1f}x")
    tracemalloc.start()
    response_spectrum(synthetic, np.geomspace(0.05, 10.0, 200), designs=[parse_design("flexible:sigma=1,lambda=0.02,tau=0.01")])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    yield (f"  memory: 200-period flexible-frame spectrum of the synthetic record: {peak / 2**20:.1f} MiB "
           "traced at peak (target < 1 GiB)")


def multibody_spectrum_benchmark(*, points: int = 60, jobs: int = 2) -> list[str]:
    """The multibody spectrum of Fig. 6 right (the braked pair, idle generators, real masses)
    over `points` ratios T0/Tp on `jobs` processes, against raw `mujoco.rollout` of the same
    compiled models for the same steps with the same controls, one after another, divided
    by `jobs` (both cores, ideally shared)."""
    import numpy as np

    from inerter.hardware.description import GeneratorMode
    from inerter.sampling import default_duration
    from inerter.response import Engine
    from inerter.analysis.spectra import DesignFamily, _pulse, pulse_spectra

    family = DesignFamily(1.0, pair=True, engine=Engine.MUJOCO, generator=GeneratorMode.IDLE)
    ratios = np.linspace(0.1, 6.0, points)
    Tp = 1.0
    start = time.perf_counter()
    pulse_spectra({"idle": family}, ratios, Tp=Tp, jobs=jobs)
    t_engine = time.perf_counter() - start
    motion = _pulse("ricker", 0.5 * G, Tp)
    t_raw = 0.0
    steps = 0
    for ratio in ratios:
        hardware = family.hardware(ratio * Tp)
        settings = choose_settings(hardware, max_step=motion.max_step)
        body = Multibody.build(hardware, settings, Idealisation.HARDWARE)
        n_steps = int(round(default_duration(hardware, motion) / settings.timestep))
        data = mujoco.MjData(body.model)
        state0 = body.initial_state()
        controls = body.controls(motion, n_steps)[None]
        begin = time.perf_counter()
        rollout.rollout(body.model, data, state0, controls)
        t_raw += time.perf_counter() - begin
        steps += n_steps
    return [
        f"multibody spectrum, Fig. 6 right (braked pair, idle generators), {points} ratios, {jobs} processes:",
        f"    inerter pulse_spectra        {t_engine:>10.2f} s  ({steps:,} steps in all)",
        f"    raw mujoco.rollout / {jobs}       {t_raw / jobs:>10.2f} s  (same models and steps, {t_raw:.2f} s in turn)",
        f"    ratio                        {t_engine / (t_raw / jobs):>10.2f} x  (target <= 2)",
    ]


# ------------------------------------------------------------ the real gear train

def real_gear_train_benchmark(*, repeats: int = DEFAULT_REPEATS) -> list[str]:
    """Issue 19's speed targets, measured in one run:

    - the multibody run of the Fig. 4 single chain with 1 mm of rack backlash and bearing
      drag against the ideal device with the same (compliant) mesh model, each at its
      default step, with the accuracy of each (peak u and peak rack tooth force against a
      run at half the step; target: within 2x at 1e-3);
    - the tolerance map of `inerter tolerance` at one amplitude (20 backlash x 20 mu, 60
      T0/Tp points; target 60 s on 2 cores).
    """
    import numpy as np

    from inerter.paper.tolerance import tolerance_study
    from inerter.hardware.files import load_hardware
    from inerter.multibody.engine import simulate_mujoco
    from inerter.multibody.mjcf import GearMesh

    hardware = load_hardware("models/fig4-single/fig4-single.toml")
    chain = hardware.chains[0]
    stages = (dataclasses.replace(chain.stages[0], backlash=1e-3, bearing_drag=200.0),) + chain.stages[1:]
    real = dataclasses.replace(hardware, chains=(dataclasses.replace(chain, stages=stages),))
    motion = RickerPulse(0.3 * G, 0.5, 1.0)
    lines = ["the real gear train (Fig. 4 single chain, Ricker 0.3 g, Tp = 0.5 s, 4 s; compliant meshes):"]
    times = {}
    for label, hw in (("ideal", hardware), ("1 mm backlash, drag", real)):
        settings = choose_settings(hw, max_step=motion.max_step, gear_mesh=GearMesh.COMPLIANT)

        def run(s=settings, hw=hw):
            return simulate_mujoco(hw, motion, duration=4.0, settings=s, gear_mesh=GearMesh.COMPLIANT)

        first = run()
        times[label] = _best(run, repeats)
        half = simulate_mujoco(hw, motion, duration=4.0, settings=settings.halved(), gear_mesh=GearMesh.COMPLIANT)
        du = abs(np.max(np.abs(first.u)) / np.max(np.abs(half.u)) - 1.0)
        force = "chain_mesh1_force"
        df = abs(np.max(np.abs(first[force])) / np.max(np.abs(half[force])) - 1.0)
        lines.append(f"    {label:<22} {times[label]:>8.3f} s at h = {settings.timestep:.3g} s; against h/2: "
                     f"peak u {du:.1e}, peak rack tooth force {df:.1e}")
    lines.append(f"    ratio                  {times['1 mm backlash, drag'] / times['ideal']:>8.2f} x  (target <= 2)")
    start = time.perf_counter()
    tolerance_study(1.0, backlash=np.r_[0.0, np.geomspace(2e-6, 2e-3, 19)],
                    friction=np.r_[0.0, np.geomspace(2e-4, 0.2, 19)], ratios=np.linspace(0.1, 6.0, 60),
                    amplitudes=(0.5 * G,))
    lines.append(f"  tolerance map, 20 x 20 x 60 runs at 0.5 g: {time.perf_counter() - start:.1f} s  (target <= 60 s)")
    return lines

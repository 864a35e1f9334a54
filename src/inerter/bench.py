"""Benchmarks: speeds reported as ratios measured in the same run (`inerter bench`)."""

from __future__ import annotations

import dataclasses
import time

import mujoco
from mujoco import rollout

from inerter.design import STANDARD_GRAVITY, design
from inerter.mjcf import Idealisation, choose_settings
from inerter.motions import RickerPulse
from inerter.multibody import Multibody, _outputs

__all__ = ["run_benchmarks"]


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def engine_overhead(hardware, *, repeats: int = 3, duration: float = 10.0) -> dict[str, float]:
    """The MuJoCo engine (controls, stepping, checks, measured outputs) against raw
    `mujoco.rollout` of the same compiled model with the same controls."""
    motion = RickerPulse(0.5 * STANDARD_GRAVITY, 0.5, 1.5)
    settings = choose_settings(hardware, max_step=motion.max_step)
    body = Multibody.build(hardware, settings, Idealisation.HARDWARE)
    n_steps = int(round(duration / settings.timestep))
    stride = max(1, int(round(hardware.T0 / 200.0 / settings.timestep)))
    data = mujoco.MjData(body.model)
    state0 = body.initial_state()
    controls = body.controls(motion, n_steps)[None]

    def raw():
        rollout.rollout(body.model, data, state0, controls)

    def engine():
        states, switching = body.step_with_harvest(motion, n_steps)
        _outputs(body, motion, states, stride, switching)

    raw()  # warm up
    t_raw = _best(raw, repeats)
    t_engine = _best(engine, repeats)
    return {"steps": n_steps, "raw_steps_per_s": n_steps / t_raw, "engine_steps_per_s": n_steps / t_engine,
            "overhead": t_engine / t_raw}


CASES = {
    "Fig. 8 single chain (sigma = 1, lambda/T0 = 0.02)":
        dict(period=1.0, sigma=1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01),
    "ratcheted pair, clutches, no generators (rollout)":
        dict(period=1.0, sigma=1.0, zeta=0.02, pair=True),
    "ratcheted pair, clutches, idle generators (chunked rollout, switched between chunks)":
        dict(period=1.0, sigma=1.0, zeta=0.02, pair=True, generator="idle"),
    "ratcheted pair, 1000-tooth ratchets, idle generators (chunked rollout)":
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


def recording_overhead(*, repeats: int = 3, duration: float = 10.0) -> dict[str, float]:
    """A simulation with a Rerun recording at the default frame rate against the same
    simulation without it (the ratcheted pair with idle generators)."""
    import tempfile

    from inerter.multibody import simulate_mujoco
    from inerter.record import record

    hardware = design(1.0, 1.0, zeta=0.02, pair=True, generator="idle")
    motion = RickerPulse(0.5 * STANDARD_GRAVITY, 0.5, 1.5)
    with tempfile.TemporaryDirectory() as folder:
        path = f"{folder}/bench.rrd"

        def plain():
            simulate_mujoco(hardware, motion, duration=duration)

        def recorded():
            record(simulate_mujoco(hardware, motion, duration=duration), hardware, path)

        plain()
        t_plain = _best(plain, repeats)
        t_recorded = _best(recorded, repeats)
    return {"plain_s": t_plain, "recorded_s": t_recorded, "overhead": t_recorded / t_plain - 1.0}


def run_benchmarks(*, repeats: int = 3) -> list[str]:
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

"""The two engines side by side: how far the full mechanics is from the paper's equations."""

from __future__ import annotations

import dataclasses

import numpy as np

from inerter.constants import G
from inerter.hardware import Hardware
from inerter.mjcf import Idealisation, SolverSettings, choose_settings
from inerter.motions import GroundMotion, RickerPulse
from inerter.multibody import IdleRule, simulate_mujoco
from inerter.reduced import simulate_reduced
from inerter.response import Response

__all__ = ["Comparison", "braking_approach", "compare", "convergence", "departure"]

CHANNELS = ("u", "total_acc", "frame_force")


@dataclasses.dataclass(frozen=True)
class Comparison:
    """max |multibody - reduced| / max |reduced| per channel, and the peaks of both.

    Attributes:
        timestep: MuJoCo timestep of the run [s].
        difference: per channel name, the relative difference [-].
        peak_reduced: per channel, the reduced model's peak (SI).
        peak_multibody: per channel, the multibody model's peak (SI).
    """

    timestep: float
    difference: dict[str, float]
    peak_reduced: dict[str, float]
    peak_multibody: dict[str, float]


def _channels(r: Response) -> dict[str, np.ndarray]:
    return {"u": r.u, "total_acc": r.total_acc, "frame_force": r.frame_force}


def compare(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.PAPER,
    duration: float | None = None,
) -> Comparison:
    """Runs both engines on the same samples and compares u, total acceleration and F1."""
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    multibody = simulate_mujoco(hardware, motion, duration=duration, settings=settings, idealisation=idealisation)
    dt = float(multibody.t[1] - multibody.t[0])
    reduced = simulate_reduced(hardware, motion, duration=float(multibody.t[-1]), dt=dt)
    n = min(len(reduced.t), len(multibody.t))
    a, b = _channels(multibody), _channels(reduced)
    return Comparison(
        timestep=settings.timestep,
        difference={k: float(np.max(np.abs(a[k][:n] - b[k][:n])) / np.max(np.abs(b[k][:n]))) for k in CHANNELS},
        peak_reduced={k: float(np.max(np.abs(b[k]))) for k in CHANNELS},
        peak_multibody={k: float(np.max(np.abs(a[k]))) for k in CHANNELS},
    )


def convergence(
    hardware: Hardware, motion: GroundMotion, *, settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.PAPER, duration: float | None = None,
) -> list[Comparison]:
    """`compare` at the chosen timestep and at half of it."""
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    return [compare(hardware, motion, settings=s, idealisation=idealisation, duration=duration)
            for s in (settings, settings.halved())]


def departure(hardware: Hardware, motion: GroundMotion) -> dict[str, float]:
    """How much the real masses on the frame move the peaks: peak(hardware masses) /
    peak(paper's massless frame) - 1, per channel."""
    settings = choose_settings(hardware, max_step=motion.max_step)
    paper = simulate_mujoco(hardware, motion, settings=settings, idealisation=Idealisation.PAPER)
    real = simulate_mujoco(hardware, motion, settings=settings, idealisation=Idealisation.HARDWARE)
    a, b = _channels(real), _channels(paper)
    return {k: float(np.max(np.abs(a[k])) / np.max(np.abs(b[k])) - 1.0) for k in CHANNELS}


def fig8_pulse(period: float, ratio: float) -> RickerPulse:
    """The Fig. 8 pulse for T0/Tp = `ratio`: symmetric Ricker, ap = 0.5 g."""
    Tp = period / ratio
    return RickerPulse(0.5 * G, Tp, 2.0 * Tp)


def braking_approach(braking_ratios, motions: dict[str, GroundMotion]) -> list[dict[str, float]]:
    """For each braking time tau_g/T0 of `idle` generators, max |u - u(eqs 26-27)| / peak
    of the multibody pair (T0 = 1 s, sigma = 1, rigid frame, paper masses), per motion and
    per switching rule: rows of {"braking_ratio": .., "<motion>, <rule>": ..}."""
    from inerter.design import design

    rows = []
    for ratio in braking_ratios:
        row = {"braking_ratio": float(ratio)}
        hardware = design(1.0, 1.0, pair=True, generator="idle", braking_ratio=ratio)
        for name, motion in motions.items():
            for rule in IdleRule:
                r = simulate_mujoco(hardware, motion, idealisation=Idealisation.PAPER, idle_rule=rule)
                reduced = simulate_reduced(hardware, motion, duration=float(r.t[-1]), dt=float(r.t[1] - r.t[0]))
                n = min(len(r.t), len(reduced.t))
                row[f"{name}, {rule.value}"] = float(np.max(np.abs(r.u[:n] - reduced.u[:n])) / np.max(np.abs(reduced.u)))
        rows.append(row)
    return rows

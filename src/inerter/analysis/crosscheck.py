"""The two engines side by side: how far the full mechanics is from the paper's equations."""

from __future__ import annotations

import dataclasses

import numpy as np

from inerter.hardware.description import Hardware
from inerter.multibody.mjcf import Idealisation, SolverSettings, choose_settings
from inerter.motions.base import GroundMotion
from inerter.multibody.engine import simulate_mujoco
from inerter.reduced.simulate import simulate_reduced

__all__ = ["CHANNELS", "Comparison", "compare", "convergence"]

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


def compare(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.PAPER,
    duration: float | None = None,
) -> Comparison:
    """Runs both engines on the same samples and compares u, total acceleration and F1;
    `duration` [s] by default the motion and 3 periods of the slowest mode (`inerter.sampling`)."""
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    multibody = simulate_mujoco(hardware, motion, duration=duration, settings=settings, idealisation=idealisation)
    dt = float(multibody.t[1] - multibody.t[0])
    reduced = simulate_reduced(hardware, motion, duration=float(multibody.t[-1]), dt=dt)
    n = min(len(reduced.t), len(multibody.t))
    a, b = ({k: r[k] for k in CHANNELS} for r in (multibody, reduced))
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
    """`compare` at the chosen timestep and at half of it (`duration` [s] as there)."""
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    return [compare(hardware, motion, settings=s, idealisation=idealisation, duration=duration)
            for s in (settings, settings.halved())]

"""The paper's set-ups run on the full mechanics: how far real masses on the frame move
the Fig. 8 peaks (`departure`), and how the braked pair of idle generators approaches eqs
26-27 (`braking_approach`)."""

from __future__ import annotations

import numpy as np

from inerter.constants import G
from inerter.analysis.crosscheck import CHANNELS
from inerter.hardware.design import design
from inerter.hardware.description import Hardware
from inerter.multibody.mjcf import Idealisation, choose_settings
from inerter.motions.pulses import RickerPulse, SinePulse
from inerter.motions.base import GroundMotion
from inerter.multibody.engine import IdleRule, simulate_mujoco
from inerter.reduced.simulate import simulate_reduced

__all__ = ["BRAKING_RATIOS", "DEPARTURE_RATIOS", "REPRODUCE_JOBS", "REPRODUCE_POINTS", "braking_approach",
           "braking_motions", "departure", "departure_table", "fig8_pulse"]

# The T0/Tp values [-] of `inerter departure` and of the documentation's departure table.
DEPARTURE_RATIOS = (1.0, 2.0, 4.0)
# The braking times tau_g/T0 [-] of `inerter braking` and of the documentation's braking table.
BRAKING_RATIOS = (0.5, 0.2, 0.1, 0.05, 0.02, 0.01)
# The defaults of `inerter.paper.reproduce.reproduce` (and of `inerter paper`, whose parser
# reads them here: that module imports Rerun and Matplotlib): T0/Tp values per spectrum
# (the paper's figures have 60) and processes for the spectra.
REPRODUCE_POINTS = 60
REPRODUCE_JOBS = 2


def departure(hardware: Hardware, motion: GroundMotion) -> dict[str, float]:
    """How much the real masses on the frame move the peaks: peak(hardware masses) /
    peak(paper's massless frame) - 1, per channel."""
    settings = choose_settings(hardware, max_step=motion.max_step)
    paper = simulate_mujoco(hardware, motion, settings=settings, idealisation=Idealisation.PAPER)
    real = simulate_mujoco(hardware, motion, settings=settings, idealisation=Idealisation.HARDWARE)
    return {k: float(np.max(np.abs(real[k])) / np.max(np.abs(paper[k])) - 1.0) for k in CHANNELS}


def departure_table(ratios, *, lambda_ratios=(0.01, 0.02, 0.04), period: float = 1.0, sigma: float = 1.0,
                    zeta: float = 0.02, tau_ratio: float = 0.01) -> list[dict[str, float]]:
    """`departure` of the Fig. 8 set-up (T0 = `period` [s], `sigma`, storey `zeta`, frames of
    lambda/T0 in `lambda_ratios` and tau_f/T0 = `tau_ratio`; the paper: 1 s, 1, 0.02, 0.01)
    under the Fig. 8 pulse at each T0/Tp in `ratios`: rows of {"lambda_ratio", "ratio",
    "u", "total_acc", "frame_force"} (the departures, fractions)."""
    rows = []
    for lam in lambda_ratios:
        hardware = design(period, sigma, zeta=zeta, lambda_ratio=lam, tau_ratio=tau_ratio)
        for ratio in ratios:
            rows.append({"lambda_ratio": float(lam), "ratio": float(ratio),
                         **departure(hardware, fig8_pulse(period, ratio))})
    return rows


def braking_motions(*, ap: float = 0.5 * G, Tp: float = 0.5) -> dict[str, GroundMotion]:
    """The pulses of `inerter braking`: Fig. 4 right's one-sine and Fig. 6 right's Ricker at
    T0/Tp = 2 for T0 = 1 s (amplitude `ap` [m/s^2], period `Tp` [s]; the paper: 0.5 g, 0.5 s)."""
    return {"Fig. 4 right (one-sine)": SinePulse(ap, Tp), "Fig. 6 right, T0/Tp = 2": RickerPulse(ap, Tp, 2.0 * Tp)}


def fig8_pulse(period: float, ratio: float, *, ap: float = 0.5 * G) -> RickerPulse:
    """The Fig. 8 pulse for a storey of period T0 = `period` [s] at T0/Tp = `ratio` [-]: the
    symmetric Ricker of eq 29 of amplitude `ap` [m/s^2] (Fig. 8: 0.5 g), centred at 2 Tp."""
    Tp = period / ratio
    return RickerPulse(ap, Tp, 2.0 * Tp)


def braking_approach(braking_ratios, motions: dict[str, GroundMotion], *, period: float = 1.0,
                     sigma: float = 1.0) -> list[dict[str, float]]:
    """For each braking time tau_g/T0 [-] of `idle` generators, max |u - u(eqs 26-27)| /
    peak [-] of the multibody pair (storey period `period` [s], `sigma` [-]; Figs. 4 and 6
    right: T0 = 1 s, sigma = 1; rigid frame, paper masses), per motion and per switching
    rule: rows of {"braking_ratio": .., "<motion>, <rule>": ..}."""
    rows = []
    for ratio in braking_ratios:
        row = {"braking_ratio": float(ratio)}
        hardware = design(period, sigma, pair=True, generator="idle", braking_ratio=ratio)
        for name, motion in motions.items():
            for rule in IdleRule:
                r = simulate_mujoco(hardware, motion, idealisation=Idealisation.PAPER, idle_rule=rule)
                reduced = simulate_reduced(hardware, motion, duration=float(r.t[-1]), dt=float(r.t[1] - r.t[0]))
                n = min(len(r.t), len(reduced.t))
                row[f"{name}, {rule.value}"] = float(np.max(np.abs(r.u[:n] - reduced.u[:n])) / np.max(np.abs(reduced.u)))
        rows.append(row)
    return rows

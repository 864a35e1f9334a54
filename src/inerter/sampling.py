"""How long a run lasts and how finely it is sampled, from the hardware and the motion: the
one source of both engines' defaults.

- `default_duration`: the motion, then 3 periods of the slowest mode, T0 sqrt(1 + sigma);
- `default_step`: the reduced engine's output step, T0 / SAMPLES_PER_PERIOD or the motion's;
- `multibody_output_step`: the multibody engine's, about T0 / SAMPLES_PER_PERIOD in whole
  MuJoCo timesteps;
- `MAX_SAMPLES`: the most output steps a reduced run may have.
"""

from __future__ import annotations

import math

from inerter.hardware.description import Configuration, Hardware
from inerter.motions.records import GroundMotion, Record

__all__ = ["MAX_SAMPLES", "SAMPLES_PER_PERIOD", "default_duration", "default_step", "multibody_output_step"]

# The default output step resolves the storey period T0 with this many samples.
SAMPLES_PER_PERIOD = 200
# The most output steps of a reduced run, duration / dt [-] (its samples after t = 0, so
# MAX_SAMPLES + 1 with it): 2e7 samples of its channels fill a few GB.
MAX_SAMPLES = 20_000_000


def default_duration(hardware: Hardware, motion: GroundMotion) -> float:
    """The motion plus 3 periods of the slowest mode, T0 sqrt(1 + sigma) [s]: long enough
    for the free vibration after the motion to reach its peak."""
    sigma = hardware.sigma if hardware.configuration is not Configuration.OTHER else 0.0
    return motion.end_time + 3.0 * hardware.T0 * math.sqrt(1.0 + sigma)


def default_step(hardware: Hardware, motion: GroundMotion) -> float:
    """T0 / SAMPLES_PER_PERIOD or the motion's step, whichever is smaller; for a record, its
    step divided by the smallest whole number that reaches T0 / SAMPLES_PER_PERIOD [s]."""
    target = hardware.T0 / SAMPLES_PER_PERIOD
    if isinstance(motion, Record):
        return motion.time_step / max(1, math.ceil(motion.time_step / target - 1e-9))
    return min(target, motion.max_step)


def multibody_output_step(hardware: Hardware, timestep: float, *, shortest: float | None = None) -> float:
    """The multibody engine's output step [s]: T0 / SAMPLES_PER_PERIOD, or `shortest` [s]
    where that is shorter (a compliant mesh's ringing), in a whole number of MuJoCo
    timesteps `timestep` [s], at least one."""
    target = hardware.T0 / SAMPLES_PER_PERIOD
    if shortest is not None:
        target = min(target, shortest)
    return timestep * max(1, int(round(target / timestep)))

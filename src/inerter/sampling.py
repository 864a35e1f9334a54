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

import numpy as np

from inerter.errors import InputError, check_positive
from inerter.hardware.description import Configuration, Hardware
from inerter.motions.records import Record
from inerter.motions.base import GroundMotion

__all__ = ["MAX_SAMPLES", "SAMPLES_PER_PERIOD", "default_duration", "default_step", "first_motion_time",
           "last_motion_time", "multibody_output_step", "multibody_steps", "output_grid", "time_grid"]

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


def time_grid(hardware: Hardware, motion: GroundMotion, duration: float | None, dt: float | None) -> np.ndarray:
    """The output times t = 0, dt, 2 dt, ... up to the duration, (n,) [s]."""
    dt, n = output_grid(hardware, motion, duration, dt)
    return np.arange(n) * dt


def output_grid(hardware: Hardware, motion: GroundMotion, duration: float | None, dt: float | None) -> tuple[float, int]:
    """(dt [s], number of samples n) of the output grid, validated."""
    if duration is None:
        duration = default_duration(hardware, motion)
    duration = check_positive("duration", duration)
    if dt is None:
        dt = default_step(hardware, motion)
    dt = check_positive("dt", dt)
    if dt > duration:
        raise InputError(f"dt = {dt:g} s: must not exceed the duration {duration:g} s")
    n = int(math.floor(duration / dt + 1e-9)) + 1
    if n > MAX_SAMPLES + 1:
        raise InputError(f"dt = {dt:g} s: gives {n:.3g} samples over {duration:g} s; allowed up to 2e7")
    return dt, n


def _significant(motion: GroundMotion) -> tuple[np.ndarray, np.ndarray]:
    """A pulse's window from t = 0 on 20001 points [s], and the indices where |ag| reaches
    1e-9 of its peak."""
    start = max(0.0, motion.start_time)
    grid = np.linspace(start, max(start, motion.end_time), 20001)
    return grid, np.flatnonzero(np.abs(motion.acceleration(grid)) >= 1e-9 * motion.peak)


def first_motion_time(motion: GroundMotion) -> float:
    """Where the response starts [s]; before it the storey is at rest.

    A record starts at its first non-zero sample. An analytic pulse starts where |ag|
    first reaches 1e-9 of its peak: before that the response is far below the
    integrator's tolerance, and the switching rule of the pair must not be decided on
    numbers that are only noise (a Ricker tail is 1e-36 of its peak at t = 0).
    """
    if isinstance(motion, Record):
        nonzero = np.flatnonzero(motion.samples)
        if nonzero.size == 0:
            raise InputError(f"record {motion.name}: all samples are zero")
        return max(0.0, (nonzero[0] - 1) * motion.time_step)
    grid, significant = _significant(motion)
    return float(grid[max(significant[0] - 1, 0)]) if significant.size else grid[0]


def last_motion_time(motion: GroundMotion) -> float:
    """Where an analytic pulse's |ag| last reaches 1e-9 of its peak [s] (its end beyond which
    the output step samples it well enough: there |ag''| is as small), or a kink after it."""
    grid, significant = _significant(motion)
    last = float(grid[min(significant[-1] + 1, len(grid) - 1)]) if significant.size else grid[-1]
    kinks = [float(b) for b in np.asarray(motion.breakpoints, dtype=float) if b > last]
    return max([last, *kinks])


def multibody_steps(duration: float, dt: float, h: float) -> tuple[int, int]:
    """The multibody run's (number of MuJoCo steps of `h` [s] over `duration` [s], output
    stride in steps for the output step `dt` [s], a whole multiple of h)."""
    stride = max(1, int(round(dt / h)))
    if abs(stride * h - dt) > 1e-9 * dt:
        raise InputError(
            f"dt = {dt:g} s: must be a whole multiple of the MuJoCo timestep {h:g} s "
            f"(e.g. {stride * h:g} s)"
        )
    n_out = int(math.floor(duration / dt + 1e-9))
    return n_out * stride, stride

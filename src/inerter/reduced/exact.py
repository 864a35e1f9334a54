"""The exact path of one reduced-model run: the motion sampled so that ag is linear between
samples, advanced by the discrete-time kernels (`inerter.reduced.kernels`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import Hardware
from inerter.motions.records import Record
from inerter.motions.base import GroundMotion
from inerter.response import Engine, Response
from inerter.reduced.kernels import propagate_linear, propagate_switched, start_switched
from inerter.reduced.maps import first_order_hold_many
from inerter.reduced.equations import OUTPUTS, ReducedModel, extra_channels, state_space, switched_system
from inerter.sampling import first_motion_time, last_motion_time

__all__ = ['Segment', 'exact_outputs', 'input_segments', 'interpolation_step', 'simulate_exact']

def interpolation_step(motion: GroundMotion, *, tolerance: float = 1e-9) -> float:
    """The sample step at which the analytic pulse joined by straight lines stays within
    `tolerance` of its peak: h^2 max|ag''| / 8 <= tolerance max|ag| [s]."""
    t = np.linspace(motion.start_time, motion.end_time, 40001)
    with np.errstate(all="ignore"):
        curvature = np.max(np.abs(np.gradient(np.asarray(motion.jerk(t), dtype=float), t)))
        step = math.sqrt(8.0 * tolerance * motion.peak / (1.05 * curvature)) if curvature > 0 else motion.max_step
    if not (math.isfinite(step) and step > 0.0):
        raise NumericalError(f"{motion.label}: its curvature is not finite (an amplitude too large for floating "
                             "point?); give an amplitude below 1e100 m/s^2")
    return step


@dataclasses.dataclass(frozen=True)
class Segment:
    """ag (m,) [m/s^2] sampled at step h [s] from t_start [s]; outputs at every stride-th
    sample (not the first if skip_first); at rest up to sample `first`; a step in ag just
    after sample `step_at` (to zero: a record's end), -1 for none."""

    h: float
    ag: np.ndarray
    stride: int
    t_start: float = 0.0
    skip_first: bool = False
    first: int = 0
    step_at: int = -1


def _multiple(a: float, b: float) -> int | None:
    """a / b if it is a whole number >= 1 (to 1e-9), else None."""
    q = a / b
    return int(round(q)) if round(q) >= 1 and abs(q - round(q)) <= 1e-9 * q else None


def input_segments(motion: GroundMotion, t_out: np.ndarray, *, cache: dict | None = None) -> list[Segment]:
    """How the exact engine samples `motion` for outputs at `t_out` ((n,), uniform [s]).

    A record is exact as it is (linear between samples, zero after its end); the output
    step must divide its step or be a whole multiple of it. An analytic pulse is sampled at
    `interpolation_step` (1e-9 of its peak) while it lasts, then at the output step; its
    kinks (a sine pulse's ends) must fall on the output grid. `cache` shares the sampled
    pulse between grids of one step.
    """
    dt = float(t_out[1] - t_out[0]) if len(t_out) > 1 else motion.max_step
    n = len(t_out)
    t_first = first_motion_time(motion)
    if isinstance(motion, Record):
        up, stride, h = _multiple(motion.time_step, dt), 1, dt
        if up is None:
            stride, up, h = _multiple(dt, motion.time_step), 1, motion.time_step
            if stride is None:
                raise InputError(f"dt = {dt:g} s: the exact engine needs an output step that divides the record's "
                                 f"step {motion.time_step:g} s or is a whole multiple of it")
        s = motion.samples
        k = np.arange((len(s) - 1) * up + 1)
        i = np.minimum(k // up, len(s) - 2)
        ag = s[i] + (s[i + 1] - s[i]) * ((k - i * up) / up)  # exact: the record is linear between samples
        m = (n - 1) * stride + 1
        step_at = -1
        if m > len(ag):
            step_at = len(ag) - 1
            ag = np.concatenate([ag, np.zeros(m - len(ag))])
        return [Segment(h, ag[:m], stride, first=max(0, int(math.floor(t_first / h + 1e-9))), step_at=step_at)]
    for b in np.asarray(motion.breakpoints, dtype=float):
        if 0.0 < b < t_out[-1] and _multiple(b, dt) is None:
            raise InputError(f"dt = {dt:g} s: the exact engine needs the pulse's kinks (at t = "
                             f"{', '.join(f'{x:g}' for x in motion.breakpoints)} s) on the output grid; "
                             "give a dt that divides them")
    cache = {} if cache is None else cache
    n1 = min(n - 1, max(1, int(math.ceil(last_motion_time(motion) / dt - 1e-9))))
    if (dt, n1) not in cache:
        q = max(1, int(math.ceil(dt / interpolation_step(motion))))
        h = dt / q
        fine = np.asarray(motion.acceleration(np.arange(n1 * q + 1) * h), dtype=float)
        cache[dt, n1] = Segment(h, fine, q, first=max(0, int(math.floor(t_first / h))))
    segments = [cache[dt, n1]]
    if n1 < n - 1:
        segments.append(Segment(dt, np.asarray(motion.acceleration(t_out[n1:]), dtype=float), 1,
                                t_start=float(t_out[n1]), skip_first=True))
    return segments


def exact_outputs(hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None,
                    t_out: np.ndarray, *, max_events: int = 0):
    """Outputs (n, len(OUTPUTS)) per unit mass, engaged (n,) or None, harvest (n,) [J/kg]
    or None, switches and events [(time [s], kind, new mode)]."""
    segments = input_segments(motion, t_out)
    if model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR):
        system = switched_system(hardware, model)
        first = segments[0]
        k = first.first
        slope = (first.ag[min(k + 1, len(first.ag) - 1)] - first.ag[k]) / first.h
        run = start_switched(system, float(first.ag[k]), slope, len(OUTPUTS))
        pieces = [propagate_switched(system, run, seg.ag, seg.h, t_start=seg.t_start, first=seg.first,
                                     stride=seg.stride, skip_first=seg.skip_first, step_at=seg.step_at,
                                     t_close=1e-12 * motion.max_step, history=True, max_events=max_events)
                  for seg in segments]
        return (np.concatenate([p[0] for p in pieces]), np.concatenate([p[1] for p in pieces]),
                np.concatenate([p[2] for p in pieces]), run.switches, run.events)
    system = state_space(hardware, model, zeta_d=zeta_d)
    X = np.zeros((1, system.A.shape[0]))
    peaks = np.zeros((1, len(OUTPUTS)))
    pieces = []
    for seg in segments:
        _, hist = propagate_linear(first_order_hold_many([system], seg.h), [system], X, seg.ag, stride=seg.stride,
                                   skip_first=seg.skip_first, step_at=seg.step_at, peaks=peaks, history=True)
        pieces.append(hist[0])
    return np.concatenate(pieces), None, None, 0, []


def simulate_exact(hardware: Hardware, motion: GroundMotion, model: ReducedModel, zeta_d: float | None,
                    t_out: np.ndarray) -> Response:
    """The response of `model` (checked against `hardware` by the caller, `check_model`;
    `zeta_d` [-] for the dampers) at the times `t_out` ((n,) [s], from 0), by the exact
    discrete-time kernels."""
    out, engaged, harvested, switches, _ = exact_outputs(hardware, motion, model, zeta_d, t_out)
    if not np.all(np.isfinite(out)):
        raise NumericalError(f"{model.equations}: the response is not finite; check the hardware and motion")
    m = hardware.storey.mass
    f = out[:, 4] * m
    extra = extra_channels(model, out[:, 5] * m if model.flexible else None,
                           harvested * m if engaged is not None else None,
                           uf=out[:, 6] if model is ReducedModel.FLEXIBLE else None)
    return Response(
        t=t_out, u=out[:, 0], v=out[:, 1], a=out[:, 2], ag=np.asarray(motion.acceleration(t_out), dtype=float),
        frame_force=f, model=model.equations, engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f if model.is_damper else None, engaged=engaged, switches=switches, extra=extra,
    )

"""Peaks of many reduced-model runs under one motion, computed together in the compiled
kernels (response spectra and sweeps)."""

from __future__ import annotations

import dataclasses

import numpy as np

from inerter.errors import NumericalError
from inerter.hardware.description import Hardware
from inerter.motions.base import GroundMotion
from inerter.reduced.batch_kernels import SegmentPlan, linear_case_peaks, switched_case_peaks
from inerter.reduced.kernels import SwitchedModes, start_switched
from inerter.reduced.maps import fastest_rate, first_order_hold_many, modal, peak_substeps, substeps
from inerter.reduced.equations import OUTPUTS, ReducedModel, check_model, default_model, state_size, state_space, switched_system
from inerter.reduced.exact import Segment, input_segments
from inerter.sampling import output_grid

__all__ = ['BatchCase', 'peak_responses']

@dataclasses.dataclass(frozen=True)
class BatchCase:
    """One reduced-model run of a batch: its hardware, model and output grid.

    Attributes:
        hardware: the storey and its device.
        model: the reduced model; None for the one that describes the hardware.
        zeta_d: added damping ratio of the comparison dampers [-].
        dt: output step [s] (peaks are taken on it); None for `default_step`.
        duration: simulated time [s]; None for `default_duration`.
    """

    hardware: Hardware
    model: ReducedModel | None = None
    zeta_d: float | None = None
    dt: float | None = None
    duration: float | None = None


def peak_responses(cases: list[BatchCase], motion: GroundMotion, *, continuous: bool = False) -> np.ndarray:
    """Peaks over the output samples of many cases under one motion, computed together.

    All cases advance through the motion at once in compiled loops (linear models in
    parallel over the cores; the ratcheted pairs each with their located switches), by the
    exact engine of `simulate_reduced`, which gives the same peaks one case at a time.
    With `continuous`, peaks between the samples count too, to 1e-6 of themselves
    (`inerter.reduced.kernels.peak_substeps`); by default they are taken at the output samples (for a
    record, its own: PEER's convention).

    Returns:
        (N, 3): peak |u| [m], peak |u'' + ag| [m/s^2], peak |F| [N] (F1, or Fd of a damper).
    """
    rows = [OUTPUTS.index(k) for k in ("u", "total_acc", "frame_force")]
    resolved = []
    for case in cases:
        model = default_model(case.hardware) if case.model is None else ReducedModel(case.model)
        check_model(case.hardware, model, case.zeta_d)
        resolved.append(model)
    grids: dict[tuple[float, int], list[Segment]] = {}
    shared: dict = {}
    plans = []
    for case in cases:
        key = output_grid(case.hardware, motion, case.duration, case.dt)
        if key not in grids:
            grids[key] = input_segments(motion, np.arange(key[1]) * key[0], cache=shared)
        plans.append(grids[key])
    offsets = {}
    chunks = []
    total = 0
    for segments in grids.values():
        for seg in segments:
            if id(seg) not in offsets:
                offsets[id(seg)] = total
                chunks.append(seg.ag)
                total += len(seg.ag)
    ag_all = np.ascontiguousarray(np.concatenate(chunks)) if chunks else np.zeros(0)
    out = np.zeros((len(cases), 3))
    switching = [i for i, m in enumerate(resolved) if m in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR)]
    linear = sorted(set(range(len(cases))) - set(switching))
    by_size: dict[int, list[int]] = {}
    for i in linear:
        by_size.setdefault(state_size(resolved[i]), []).append(i)
    for group in by_size.values():
        out[group] = _linear_peaks([cases[i] for i in group], [resolved[i] for i in group],
                                   [plans[i] for i in group], offsets, ag_all, rows, continuous)
    by_size = {}
    for i in switching:
        by_size.setdefault(state_size(resolved[i]), []).append(i)
    for group in by_size.values():
        out[group] = _switched_peaks([cases[i] for i in group], [resolved[i] for i in group],
                                     [plans[i] for i in group], offsets, ag_all, motion, continuous)[:, rows]
    out[:, 2] *= np.array([c.hardware.storey.mass for c in cases])
    if not np.all(np.isfinite(out)):
        raise NumericalError("peak_responses: a response is not finite (it overflows); check the hardware and "
                             "the motion's amplitude")
    return out


def _linear_peaks(cases, models, plans, offsets, ag_all, rows, continuous) -> np.ndarray:
    """Peaks (N, len(rows)) per unit mass of linear cases with one state size (the kernels
    take 2 or 4 states: the Maxwell damper's 3 are padded with a state that stays zero)."""
    systems = [state_space(case.hardware, model, zeta_d=case.zeta_d) for case, model in zip(cases, models)]
    if systems[0].A.shape[0] == 3:
        systems = [system.padded(4) for system in systems]
    n = systems[0].A.shape[0]
    segs = [(j, seg) for j, segments in enumerate(plans) for seg in segments]
    rates = [fastest_rate(s) for s in systems] if continuous else None
    sub = np.array([peak_substeps(rates[j], seg.h) if continuous and seg.stride == 1 else 1 for j, seg in segs],
                   dtype=np.int64)
    by_h: dict[float, list[int]] = {}
    for s, (j, seg) in enumerate(segs):
        by_h.setdefault(seg.h / sub[s], []).append(s)
    phi = np.zeros((len(segs), n, n))
    g0 = np.zeros((len(segs), n))
    g1 = np.zeros((len(segs), n))
    for h, members in by_h.items():
        p, a, b = first_order_hold_many([systems[segs[s][0]] for s in members], h)
        phi[members], g0[members], g1[members] = p, a, b
    case_seg = np.zeros(len(cases) + 1, dtype=np.int64)
    for j, _ in segs:
        case_seg[j + 1] += 1
    C = np.array([s.C[rows] for s in systems])
    d = np.array([s.d[rows] for s in systems])
    live = np.flatnonzero(np.any(C != 0.0, axis=(0, 2)) | np.any(d != 0.0, axis=0))  # e.g. no force: bare
    peaks = np.zeros((len(cases), len(rows)))
    found = np.zeros((len(cases), len(live)))
    plan = _plan(segs, offsets, case_seg, sub)
    linear_case_peaks((phi, g0, g1), np.ascontiguousarray(C[:, live]), np.ascontiguousarray(d[:, live]), plan,
                      ag_all, found)
    peaks[:, live] = found
    return peaks


def _switched_peaks(cases, models, plans, offsets, ag_all, motion, continuous) -> np.ndarray:
    """Peaks (N, len(OUTPUTS)) per unit mass of switched cases, in parallel over cases."""
    N = len(cases)
    systems = [switched_system(c.hardware, m) for c, m in zip(cases, models)]
    modal_data = [[modal(mode, what=s.what) for mode in s.modes] for s in systems]
    segs = [(j, seg) for j, segments in enumerate(plans) for seg in segments]
    n_sub = np.array([substeps(systems[j], seg.h, continuous=continuous and seg.stride == 1) for j, seg in segs],
                     dtype=np.int64)
    n = systems[0].modes[0].A.shape[0]
    phi = np.zeros((len(segs), 2, n, n))
    g0 = np.zeros((len(segs), 2, n))
    g1 = np.zeros((len(segs), 2, n))
    for mode in range(2):
        by_h: dict[float, list[int]] = {}
        for s, (j, seg) in enumerate(segs):
            by_h.setdefault(seg.h / n_sub[s], []).append(s)
        for hs, members in by_h.items():
            p, a, b = first_order_hold_many([systems[segs[s][0]].modes[mode] for s in members], hs)
            phi[members, mode], g0[members, mode], g1[members, mode] = p, a, b
    state0 = np.zeros((N, 4))  # [mode, sign u', sign u'', harvested]
    for j, segments in enumerate(plans):
        first = segments[0]
        k = first.first
        slope = (first.ag[min(k + 1, len(first.ag) - 1)] - first.ag[k]) / first.h
        state0[j] = start_switched(systems[j], float(first.ag[k]), slope, len(OUTPUTS)).state
    case_seg = np.zeros(N + 1, dtype=np.int64)
    for j, _ in segs:
        case_seg[j + 1] += 1
    stack = lambda f: np.ascontiguousarray([[f(j, mode) for mode in range(2)] for j in range(N)])  # noqa: E731
    peaks = np.zeros((N, len(OUTPUTS)))
    counters = np.zeros((N, 4), dtype=np.int64)
    modes = SwitchedModes(None, None, None, stack(lambda j, m: modal_data[j][m].lam),
                          stack(lambda j, m: modal_data[j][m].V), stack(lambda j, m: modal_data[j][m].W),
                          stack(lambda j, m: modal_data[j][m].wb), stack(lambda j, m: systems[j].modes[m].A),
                          stack(lambda j, m: systems[j].modes[m].b), stack(lambda j, m: systems[j].modes[m].C),
                          stack(lambda j, m: systems[j].modes[m].d), np.ascontiguousarray([s.energy for s in systems]),
                          np.ascontiguousarray([s.restart for s in systems]))
    switched_case_peaks((phi, g0, g1), modes, np.array([s.restart_on_release for s in systems], dtype=np.bool_),
                        _plan(segs, offsets, case_seg, n_sub), ag_all, state0, peaks, counters,
                        t_close=1e-12 * motion.max_step, continuous=continuous)
    for j in np.flatnonzero(counters[:, 2]):
        what = {1: "switching accumulates (Zeno behaviour)", 2: "u', u'' and u''' all vanish",
                3: "it chatters"}[int(counters[j, 2])]
        raise NumericalError(f"{systems[j].what}, T0 = {cases[j].hardware.T0:.6g} s: {what}; "
                             "the pair cannot be resolved there")
    return peaks


def _plan(segs: list, offsets: dict, case_seg: np.ndarray, substeps: np.ndarray) -> SegmentPlan:
    """The kernels' `SegmentPlan` of segments [(case, Segment)] whose samples lie in the
    concatenated motion at `offsets` (by id), `case_seg` (N + 1,) counting each case's."""
    return SegmentPlan(
        np.array([offsets[id(seg)] for _, seg in segs], dtype=np.int64),
        np.array([len(seg.ag) for _, seg in segs], dtype=np.int64),
        np.array([seg.stride for _, seg in segs], dtype=np.int64),
        np.array([seg.skip_first for _, seg in segs], dtype=np.bool_),
        np.array([seg.step_at for _, seg in segs], dtype=np.int64),
        np.array([seg.first for _, seg in segs], dtype=np.int64),
        substeps, np.array([seg.h for _, seg in segs]), np.array([seg.t_start for _, seg in segs]),
        np.cumsum(case_seg))

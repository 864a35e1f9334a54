"""The two engines side by side: how far the full mechanics is from the paper's equations.

`compare` runs both on the same samples and measures, per channel, the pointwise
difference, the peaks and their times, and the events (`inerter.analysis.events`): the
jumps of each history and, for a ratcheted pair, the clutches' engagements, paired by time.
A jump taken at neighbouring samples is a difference of event time, not of value; the
shifted difference counts it so. `explain` says in words what the numbers account for.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inerter.analysis.events import Event, Events, find_jumps, pair_events, shifted_difference, state_changes
from inerter.hardware.description import Hardware
from inerter.multibody.mjcf import Idealisation, SolverSettings, choose_settings
from inerter.motions.base import GroundMotion
from inerter.multibody.engine import simulate_mujoco
from inerter.reduced.imperfect import simulate_imperfect
from inerter.reduced.simulate import simulate_reduced
from inerter.response import Response

__all__ = ["CHANNELS", "DISAGREEMENT", "Comparison", "clutch_state", "compare", "convergence", "explain"]

CHANNELS = ("u", "total_acc", "frame_force")
# A channel whose pointwise difference is above this fraction of its peak is a disagreement
# that `explain` accounts for (the paper-mass cross-checks agree to 5e-3 or better).
DISAGREEMENT = 5e-3
# `Comparison.free_mass` is given only where F1 = m u'' fits the multibody F1 while every
# clutch is free to this rms fraction of it (measured 2e-4 on the braked Fig. 4 pair).
FREE_FIT = 1e-2


@dataclasses.dataclass(frozen=True)
class Comparison:
    """The two engines on the same samples, per channel of CHANNELS: pointwise, at the
    peaks, and at the events. Differences are multibody minus reduced; a relative one is
    over the reduced model's peak max |x| on the common samples.

    Attributes:
        timestep: MuJoCo timestep of the run [s].
        sample: the output sample step of both histories [s].
        difference: per channel name, max_k |mb[k] - reduced[k]| / peak [-].
        difference_shifted: per channel, max_k of `shifted_difference` / peak [-]: within
            one sample of each jump paired in `events[channel]`, either engine's sample may
            be shifted by one, so that a jump taken at different samples counts as an
            event-time difference, not a value one; elsewhere as `difference`. Without
            paired jumps it equals `difference`.
        worst_time: per channel, the time of the largest shifted difference [s].
        peak_reduced: per channel, the reduced model's peak max |x| (SI).
        peak_multibody: per channel, the multibody model's peak (SI).
        peak_difference: per channel, (peak_multibody - peak_reduced) / peak_reduced [-].
        peak_time_reduced: per channel, the time of the reduced model's peak [s].
        peak_time_multibody: per channel, the time of the multibody model's peak [s].
        events: per channel, the jumps of each engine's history (`find_jumps`) paired by
            time (`pair_events`); and, where both engines have clutches (`clutch_state`),
            under "engaged" the changes of "some clutch engaged" (`state_changes`), each of
            size +1 (an engagement) or -1 (a release).
        free_mass: where there are clutches, the mass m [kg] of the least-squares fit
            F1 = m u'' to the multibody F1 over the samples where every clutch is free in
            both engines (the reduced model's F1 is 0 there, eps = 0 of eq 26); None
            without such samples or where the fit misses by more than FREE_FIT (rms).
        free_force: max |multibody F1| over those samples, over the reduced F1's peak [-]
            (0 where there are none).
        agreement_time: per channel, the last sample time up to which |mb - reduced| stays
            within DISAGREEMENT of the peak [s] (the run's end where it always does).
        first_contact: where a mesh has backlash, the time its gap first closes in the
            reduced model [s]; None without backlash (or if it never closes).
    """

    timestep: float
    sample: float
    difference: dict[str, float]
    difference_shifted: dict[str, float]
    worst_time: dict[str, float]
    peak_reduced: dict[str, float]
    peak_multibody: dict[str, float]
    peak_difference: dict[str, float]
    peak_time_reduced: dict[str, float]
    peak_time_multibody: dict[str, float]
    events: dict[str, Events]
    free_mass: float | None = None
    free_force: float = 0.0
    agreement_time: dict[str, float] = dataclasses.field(default_factory=dict)
    first_contact: float | None = None


def clutch_state(response: Response) -> np.ndarray | None:
    """Where some clutch of `response` is engaged, (n,) 0/1 [-]: the reduced engine's
    `engaged`, or the largest of the multibody engine's `<chain>_engaged` channels; None
    for a response without clutches."""
    if response.engaged is not None:
        return response.engaged.astype(float)
    names = [f"{chain.name}_engaged" for chain in response.hardware.chains if f"{chain.name}_engaged" in response]
    return np.max([response[name] for name in names], axis=0) if names else None


def _events(reduced: np.ndarray, multibody: np.ndarray, t: np.ndarray, at_reduced: np.ndarray,
            at_multibody: np.ndarray) -> Events:
    """The Events of two histories (n,) on the samples t (n,) [s], found at those indices."""
    def listed(x: np.ndarray, found: np.ndarray) -> tuple[Event, ...]:
        return tuple(Event(int(k), float(t[k]), float(x[k] - x[k - 1])) for k in found)

    return Events(listed(reduced, at_reduced), listed(multibody, at_multibody),
                  tuple(pair_events(at_reduced, at_multibody)), float(t[1] - t[0]))


def compare(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.PAPER,
    duration: float | None = None,
) -> Comparison:
    """Runs both engines on the same samples and compares u, total acceleration and F1
    (`Comparison`): the paper's reduced model for the ideal device, the imperfect one
    (`inerter.reduced.imperfect`) for a real gear train; `duration` [s] by default the motion and 3 periods of the slowest mode
    (`inerter.sampling`)."""
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    multibody = simulate_mujoco(hardware, motion, duration=duration, settings=settings, idealisation=idealisation)
    dt = float(multibody.t[1] - multibody.t[0])
    if hardware.is_ideal:
        reduced = simulate_reduced(hardware, motion, duration=float(multibody.t[-1]), dt=dt)
    else:  # a real gear train: the paper's inerter made imperfect, event by event
        reduced = simulate_imperfect(hardware, motion, duration=float(multibody.t[-1]), dt=dt)
    n = min(len(reduced.t), len(multibody.t))
    t = multibody.t[:n]
    a, b = ({k: r[k][:n] for k in CHANNELS} for r in (multibody, reduced))
    events = {k: _events(b[k], a[k], t, find_jumps(b[k]), find_jumps(a[k])) for k in CHANNELS}
    peak = {k: float(np.max(np.abs(b[k]))) for k in CHANNELS}
    shifted = {k: shifted_difference(a[k], b[k], [(m.index, r.index) for r, m in events[k].matched])
               for k in CHANNELS}
    free_mass, free_force = None, 0.0
    states = [clutch_state(r) for r in (reduced, multibody)]
    if states[0] is not None and states[1] is not None:
        sr, sm = states[0][:n], states[1][:n]
        events["engaged"] = _events(sr, sm, t, state_changes(sr), state_changes(sm))
        free = (sr == 0.0) & (sm == 0.0)
        if free.any():
            f1, acc = a["frame_force"][free], multibody.a[:n][free]
            free_force = float(np.max(np.abs(f1)) / peak["frame_force"])
            mass = float(np.dot(f1, acc) / np.dot(acc, acc)) if np.any(acc) else 0.0
            if np.sqrt(np.mean((f1 - mass * acc) ** 2)) <= FREE_FIT * np.sqrt(np.mean(f1 ** 2)):
                free_mass = mass
    peak_a = {k: float(np.max(np.abs(multibody[k]))) for k in CHANNELS}
    peak_b = {k: float(np.max(np.abs(reduced[k]))) for k in CHANNELS}
    agreement = {}
    for k in CHANNELS:
        beyond = np.flatnonzero(np.abs(a[k] - b[k]) > DISAGREEMENT * peak[k])
        agreement[k] = float(t[beyond[0] - 1] if beyond.size and beyond[0] > 0 else (t[0] if beyond.size else t[-1]))
    first_contact = None
    if "contact" in reduced:
        touching = np.flatnonzero(reduced["contact"][:n] != 0)
        first_contact = float(t[touching[0]]) if touching.size else None
    return Comparison(
        timestep=settings.timestep,
        sample=float(t[1] - t[0]),
        difference={k: float(np.max(np.abs(a[k] - b[k])) / peak[k]) for k in CHANNELS},
        difference_shifted={k: float(np.max(shifted[k]) / peak[k]) for k in CHANNELS},
        worst_time={k: float(t[np.argmax(shifted[k])]) for k in CHANNELS},
        peak_reduced=peak_b,
        peak_multibody=peak_a,
        peak_difference={k: (peak_a[k] - peak_b[k]) / peak_b[k] for k in CHANNELS},
        peak_time_reduced={k: float(reduced.t[np.argmax(np.abs(reduced[k]))]) for k in CHANNELS},
        peak_time_multibody={k: float(multibody.t[np.argmax(np.abs(multibody[k]))]) for k in CHANNELS},
        events=events,
        free_mass=free_mass,
        free_force=free_force,
        agreement_time=agreement,
        first_contact=first_contact,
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


_WORDS = {"u": "the displacement u", "total_acc": "the total acceleration", "frame_force": "the frame force F1"}


def _samples(offsets: np.ndarray) -> str:
    """Nonzero offsets [samples] in words, with how many: '4 by +1 sample, 3 by +2 samples'."""
    values, counts = np.unique(offsets, return_counts=True)
    return ", ".join(f"{c} by {v:+d} sample{'' if abs(v) == 1 else 's'}" for v, c in zip(values, counts) if v)


def _at_engagement(event: Event, engaged: tuple[Event, ...]) -> bool:
    """Whether `event` is within one sample of an engagement (a change of size +1)."""
    return any(abs(e.index - event.index) <= 1 and e.size > 0 for e in engaged)


def _jumps(row: Comparison, half: Comparison | None, c: str) -> str:
    """The clause on channel c's paired jumps: where they fall, and the shifted difference."""
    events, engaged = row.events[c], row.events.get("engaged")
    words = f"it jumps at {len(events.pairs)} events in both engines"
    if engaged is not None:
        near = sum(1 for r, m in events.matched
                   if _at_engagement(r, engaged.reduced) and _at_engagement(m, engaged.multibody))
        words += (", each at a clutch engagement" if near == len(events.pairs)
                  else f", {near} of them at clutch engagements" if near else "")
    offsets = events.offsets
    moved = int(np.count_nonzero(offsets))
    if not moved:
        return words + (f", at the same samples; with either sample shifted by one there it is "
                        f"{row.difference_shifted[c]:.2g}")
    side = "all later" if np.all(offsets >= 0) else "all earlier" if np.all(offsets <= 0) else "some earlier"
    words += (f"; the multibody model takes {moved} of them at another sample ({_samples(offsets)}; {side}, "
              f"by up to {float(np.max(np.abs(events.time_differences))):.3g} s)")
    if half is not None and np.array_equal(half.events[c].offsets, offsets):
        words += (", the same at half the timestep (not the clutch lock's decision at the end of a step, "
                  f"which moves with the step: at most {row.timestep:g} s late, {half.timestep:g} s there)")
    return words + (f": a jump taken at different samples is an event-time difference, not a value difference; "
                    f"with either sample shifted by one at the jumps the difference is "
                    f"{row.difference_shifted[c]:.2g}")


def explain(rows: list[Comparison], *, tolerance: float = DISAGREEMENT) -> list[str]:
    """Sentences on what remains different in rows[0] and why, as far as its numbers say;
    rows[1], if given, is the same run at half the timestep (`convergence`).

    One sentence per channel whose pointwise difference is above `tolerance` [-] of its
    peak, and one on the clutches where both engines have them. Each part is said only
    where its numbers hold:

    - the jumps, where they are paired in both engines and the shifted difference is below
      half the pointwise one: how many fall at a clutch engagement (within one sample of
      an engagement in each engine), how many the multibody model takes at another sample
      and by how much, whether those offsets are the same at half the timestep, and the
      shifted difference;
    - what remains (the shifted difference, if above `tolerance`) and when it is largest;
      with rows[1], that it stays within 20 % at half the timestep (the models differ, not
      the step) or falls below 0.6 of it (an error of the step);
    - the clutches, where they differ (events without a partner or at other samples, or a
      free F1): how many engagements and releases each engine has and pairs, the
      range of their time differences (first to last), at half the timestep too; and,
      where `Comparison.free_mass` is given and the free F1 above `tolerance`, the mass
      the multibody F1 carries while every clutch is free, where the reduced F1 is 0.
    """
    row = rows[0]
    half = rows[1] if len(rows) > 1 else None
    out = []
    for c in CHANNELS:
        d, s = row.difference[c], row.difference_shifted[c]
        if d <= tolerance:
            continue
        words = [f"{c}: {_WORDS[c]} differs by {d:.2g} of its peak"]
        explained = bool(row.events[c].pairs) and s < 0.5 * d
        if explained:
            words.append(_jumps(row, half, c))
        if s > tolerance:
            what = "what remains" if explained else "the difference"
            at_jump = any(abs(e.time - row.worst_time[c]) <= 1.5 * row.sample for pair in row.events[c].matched
                          for e in pair)
            words.append(f"{what} ({s:.2g}) is largest at {row.worst_time[c]:.4g} s"
                         + (", at a jump" if at_jump else ""))
            if row.first_contact is not None and row.agreement_time[c] > row.first_contact:
                words.append(f"it stays within {tolerance:g} of the peak up to {row.agreement_time[c]:.4g} s, past the "
                             f"first impact at {row.first_contact:.4g} s: the impacts in the gap are spikes as short as "
                             "the teeth's contact, where a small shift in time is a large difference, and the rattle "
                             "amplifies small differences (the reduced model alone, with the motion changed by a part "
                             "in 1e9, departs by 1e-4 within 3 s: tests/reduced/test_imperfect.py), so the histories "
                             f"part while the peaks agree ({row.peak_difference[c]:+.1e})")
            elif half is not None:
                again = half.difference_shifted[c]
                if abs(again - s) <= 0.2 * s:
                    words.append(f"it is {again:.2g} at half the timestep: the two models differ, not the step")
                elif again < 0.6 * s:
                    words.append(f"it falls to {again:.2g} at half the timestep: an error of the step")
        out.append("; ".join(words) + ".")
    engaged = row.events.get("engaged")
    free = row.free_mass is not None and row.free_force > tolerance
    if engaged is not None and (free or engaged.unmatched != (0, 0) or np.any(engaged.offsets)):
        n_red, n_mb = len(engaged.reduced), len(engaged.multibody)
        words = [(f"clutches: {n_red} engagements and releases in the reduced model, {n_mb} in the multibody one, "
                  f"{len(engaged.pairs)} paired")]
        if engaged.pairs:
            lags = engaged.time_differences
            words.append(f"the multibody ones fall {float(np.min(lags)):+.3g} to {float(np.max(lags)):+.3g} s from the "
                         f"reduced ones ({lags[0]:+.3g} s at {engaged.matched[0][0].time:.4g} s, {lags[-1]:+.3g} s at "
                         f"{engaged.matched[-1][0].time:.4g} s)")
            again = half.events.get("engaged") if half is not None else None
            if again is not None and again.pairs:
                lags2 = again.time_differences
                words.append(f"at half the timestep {float(np.min(lags2)):+.3g} to {float(np.max(lags2)):+.3g} s")
        if free:
            words.append(f"while every clutch is free, the multibody F1 is {row.free_mass:.4g} kg x u'' (up to "
                         f"{row.free_force:.2g} of its peak) where the reduced F1 is 0 (eps = 0 of eq 26): "
                         "the multibody device keeps that mass on the storey while its clutches are free")
        out.append("; ".join(words) + ".")
    return out

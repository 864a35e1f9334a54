"""A measured trial of the engine's two one-way clutch formulations (`inerter tables clutch-trial`).

`inerter.multibody.mjcf.ClutchModel` (a field of `SolverSettings`):

- VISCOUS, the engine's first clutch: a bias-only actuator on c = theta_pinion - theta_1
  pulling with -b c', b = CLUTCH_RATE I / h, one-sided by its force range. It slips by
  torque / b = O(h) while it drives, so the loads of the first meshes converge only to
  first order in the step.
- LOCK, the default since this trial: a joint equality `<chain>_clutch` (theta_pinion =
  theta_1 + offset) with the meshes' softness, switched at step boundaries by the engine
  (`inerter.multibody.locks.LockStepper`): it engages when the free pinion catches up
  with the gearwheel (slip rate above `inerter.multibody.locks.SLIP_FLOOR` and growing), seated
  at the shafts' relative angle with the velocities projected onto the locked motion (a
  plastic impact), and releases when the torque it transmits in the chain's sense turns
  negative.

`clutch_trial` runs both at h0, h0/2, ... (h0 = `choose_settings`' step for each; the
viscous sprag's is lambda/80 on a flexible frame, the lock's lambda/20) and tabulates the
peaks: `trial_table`. Both go through `Multibody.simulate`'s own stepping, energy balance
and outputs, so the table is the engine's.

Measured (the braked three-stage pair on its flexible frame, `inerter design --period 1
--sigma 1 --stages 3 --zeta 0.02 --lambda-ratio 0.02 --tau-ratio 0.01 --pair --generator
idle`, Ricker ap = 0.5 g, Tp = 1 s, t0 = 2 s, 5 s; `clutch_trial(..., halvings=1)`): with
rigid meshes the lock's peak front_mesh1 W_t is 474.44 kN at its h0 = 5e-4 s and 474.46 kN
at h0/2 (back_mesh1 323.02, 323.04 kN), where the viscous sprag gives 464.76 and 469.59 kN
at its h0 = 2.5e-4 s and h0/2 (back_mesh1 315.96, 319.45 kN; first order, its Richardson
limit 474.47 kN); with compliant meshes (h0 = 3.88e-5 s for both) the lock gives 483.62 kN
at h0 and h0/2 (back_mesh1 329.60), the sprag 438.43 and 457.97 kN (back_mesh1 295.13,
310.05). Locked slip rate 1.1e-5 (rigid) and 1e-7 (compliant) of the pinion's peak speed at
h0, against 1.3e-2 and 5.8e-2 for the sprag; energy residuals 3e-5 and 2e-7. The lock's
third meshes still change by 0.5 % per halving (rigid): the idle generators' switching.
"""

from __future__ import annotations

import dataclasses
import math
import time

import mujoco
import numpy as np

from inerter.hardware.description import Hardware
from inerter.analysis.loads import Loads, compute_loads
from inerter.multibody.mjcf import ClutchModel, GearMesh, Idealisation, SolverSettings, choose_settings
from inerter.motions.pulses import SinePulse
from inerter.motions.base import GroundMotion
from inerter.multibody.engine import IdleRule, Multibody
from inerter.multibody.switching import STATE_SPEC
from inerter.sampling import default_duration, multibody_steps
from inerter.response import Response

__all__ = ["ClutchRun", "ClutchStats", "QUIET", "clutch_trial", "free_start", "simulate_clutch", "trial_table"]

# A motion that never starts: free vibration from `free_start`.
QUIET = SinePulse(1.0, 1.0, 1e9)


class _Started(Multibody):
    """A Multibody whose runs start from a given state (`free_start`) instead of rest."""

    def initial_state(self) -> np.ndarray:
        return self._state.copy()


def free_start(body: Multibody, velocity: float) -> Multibody:
    """`body`, its runs starting at rest but for the storey moving at u' = `velocity` [m/s]:
    both pinions turn with the rack, the chain whose sense the motion is driven with it (its
    clutch locked), the other at rest (its clutch free)."""
    model = body.model
    data = mujoco.MjData(model)
    data.qvel[body.dof("u")] = velocity
    for chain in body.clutches:
        ratios = chain.shaft_speed_ratios * chain.shaft_senses * velocity
        data.qvel[body.dof(f"{chain.name}_pinion")] = ratios[0]
        if chain.sense.sign * velocity > 0.0:
            for j, w in enumerate(ratios):
                data.qvel[body.dof(f"{chain.name}_theta{j + 1}")] = w
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, state, STATE_SPEC)
    started = _Started(body.hardware, body.settings, body.idealisation, model, body.idle_rule, body.gear_mesh)
    object.__setattr__(started, "_state", state)
    return started


@dataclasses.dataclass(frozen=True)
class ClutchStats:
    """What one run's clutches did, measured at every step.

    Attributes:
        steps: integration steps.
        wall_time: seconds of stepping [s] (indicative: shared cores).
        engagements, releases: lock switches (0 for the viscous clutch).
        locked_slip: largest |s| while engaged (locked, or the viscous clutch transmitting,
            c' > 0 in its sense), per the largest pinion speed [-].
        lock_error: largest |c - offset| while locked [rad] (the lock's softness; nan for
            the viscous clutch).
        impact_loss: kinetic energy the engagements' velocity projections took [J].
        energy_residual: the engine's energy balance, `EnergyBalance.relative` [-].
    """

    steps: int
    wall_time: float
    engagements: int = 0
    releases: int = 0
    locked_slip: float = 0.0
    lock_error: float = math.nan
    impact_loss: float = 0.0
    energy_residual: float = math.nan


@dataclasses.dataclass(frozen=True, eq=False)
class ClutchRun:
    """One run of one clutch formulation.

    Attributes:
        clutch: the formulation.
        body: the compiled model that ran.
        response: its Response (`Multibody.simulate`'s channels).
        loads: `compute_loads(body, response)`.
        stats: `ClutchStats`.
    """

    clutch: ClutchModel
    body: Multibody
    response: Response
    loads: Loads
    stats: ClutchStats

    def peaks(self) -> dict[str, float]:
        """Peak |W_t| per mesh [N], |clutch torque| per clutch [N m], |u| [m]."""
        out = {m.name: float(np.max(np.abs(m.tangential))) for m in self.loads.meshes}
        out |= {c.name: float(np.max(np.abs(c.torque))) for c in self.loads.clutches}
        out["u"] = float(np.max(np.abs(self.response.u)))
        return out


def _stats(body: Multibody, states: np.ndarray, switching, balance, wall: float) -> ClutchStats:
    """`ClutchStats` of a run from its states after each step, (n_steps, nstate)."""
    nq = body.model.nq
    full = np.vstack([body.initial_state()[None], states])
    slip, scale, error = 0.0, 1e-300, 0.0
    engagements = releases = 0
    locked = {lock.pinion_dof: i for i, lock in enumerate(body.locks)}
    for chain in body.clutches:
        p, g = body.dof(f"{chain.name}_pinion"), body.dof(f"{chain.name}_theta1")
        s = chain.sense.sign * (full[:, 1 + nq + p] - full[:, 1 + nq + g])
        scale = max(scale, float(np.max(np.abs(full[:, 1 + nq + p]))))
        if p in locked:
            i = locked[p]
            on = switching.locks_on[:, i]
            lock = body.locks[i]
            c = full[:, 1 + lock.pinion_qpos] - full[:, 1 + lock.gear_qpos]
            if on.any():
                error = max(error, float(np.max(np.abs(c - switching.lock_offsets[:, i])[on])))
            switches = np.diff(on.astype(int))
            engagements += int(np.sum(switches > 0))
            releases += int(np.sum(switches < 0))
        else:
            on = s > 0.0  # the viscous clutch transmits
        if on.any():
            slip = max(slip, float(np.max(np.abs(s[on]))))
    losses = float(np.sum(switching.impact_losses)) if switching is not None else 0.0
    return ClutchStats(steps=len(states), wall_time=wall, engagements=engagements, releases=releases,
                       locked_slip=slip / scale, lock_error=error if body.locks else math.nan, impact_loss=losses,
                       energy_residual=balance.relative)


def simulate_clutch(hardware: Hardware, motion: GroundMotion, *, clutch: ClutchModel = ClutchModel.LOCK,
                    settings: SolverSettings | None = None, duration: float | None = None, dt: float | None = None,
                    idealisation: Idealisation = Idealisation.HARDWARE, idle_rule: IdleRule = IdleRule.DIRECTION,
                    gear_mesh: GearMesh = GearMesh.RIGID, initial_velocity: float = 0.0) -> ClutchRun:
    """One run of one clutch formulation by the engine (`Multibody.simulate`'s steps, energy
    check and outputs), with its clutch statistics.

    Args:
        hardware, motion: as for `inerter.multibody.engine.simulate_mujoco`.
        clutch: the formulation; it replaces `settings.clutch`.
        settings: solver settings; by default `choose_settings(hardware, clutch=clutch)`
            for the motion.
        duration: simulated time [s]; dt: output step [s] (the engine's defaults).
        idealisation, idle_rule, gear_mesh: as for the engine.
        initial_velocity: the storey's u' at t = 0 [m/s] (`free_start`); 0: from rest.

    Returns:
        A ClutchRun (its response, loads, and clutch statistics).
    """
    clutch = ClutchModel(clutch)
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh, clutch=clutch)
    settings = dataclasses.replace(settings, clutch=clutch)
    body = Multibody.build(hardware, settings, idealisation, idle_rule, gear_mesh)
    if initial_velocity:
        body = free_start(body, initial_velocity)
    if duration is None:
        duration = default_duration(hardware, motion)
    h = body.model.opt.timestep
    n_steps, stride = multibody_steps(duration, body.output_step() if dt is None else dt, h)
    tic = time.perf_counter()
    states, switching = body.step_with_harvest(motion, n_steps)
    wall = time.perf_counter() - tic
    balance = body.energy_balance(motion, states, switching)
    response = body.measure(motion, states, stride=stride, switching=switching, balance=balance)
    balance.check(h)
    return ClutchRun(clutch, body, response, compute_loads(body, response, stresses=False),
                     _stats(body, states, switching, balance, wall))


def _change(values: list[float]) -> list[str]:
    """Relative change per halving, as text (first entry '-')."""
    return ["-"] + [f"{(b - a) / a:+.2%}" if a else "-" for a, b in zip(values[:-1], values[1:])]


def clutch_trial(hardware: Hardware, motion: GroundMotion, *, gear_mesh: GearMesh = GearMesh.RIGID,
                 halvings: int = 3, duration: float | None = None,
                 idealisation: Idealisation = Idealisation.HARDWARE,
                 clutches: tuple[ClutchModel, ...] = (ClutchModel.VISCOUS, ClutchModel.LOCK)) -> tuple[str, dict]:
    """Each clutch formulation at h0, h0/2, ... h0/2^halvings (h0 = `choose_settings`' step
    for that formulation): a Markdown table (`trial_table`) of the peak tangential tooth
    force of every mesh [kN], the peak clutch torques [kN m] and the peak storey drift u
    [mm], each with its relative change per halving, with steps and wall time [s]; and the
    runs by clutch and step (a dict: {clutch: [(h [s], peaks, ClutchStats), ...]})."""
    results: dict[ClutchModel, list] = {ClutchModel(clutch): [] for clutch in clutches}
    for clutch in results:
        settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh, clutch=clutch)
        for _ in range(halvings + 1):
            run = simulate_clutch(hardware, motion, clutch=clutch, settings=settings, duration=duration,
                                  gear_mesh=gear_mesh, idealisation=idealisation)
            results[clutch].append((settings.timestep, run.peaks(), run.stats))
            settings = settings.halved()
    return trial_table(results, title=f"{hardware.name} under {motion.label}, {gear_mesh.value} meshes"), results


def trial_table(results: dict, *, title: str = "") -> str:
    """The Markdown table of `clutch_trial`'s runs, {clutch: [(h [s], peaks, ClutchStats), ...]}
    (peaks as `ClutchRun.peaks`, SI units): kN, kN m and mm, each with its change per
    halving."""
    names = list(next(iter(results.values()))[0][1])
    lines = [title, "",
             "| clutch | h [s] | steps | wall [s] | " + " | ".join(
                 (f"{n} [kN]" if "mesh" in n else f"{n} [kN m]" if "clutch" in n else "u [mm]") for n in names) + " |",
             "| --- | --- | --- | --- |" + " --- |" * len(names)]
    for clutch, rows in results.items():
        changes = {n: _change([p[n] for _, p, _ in rows]) for n in names}
        for i, (h, peaks, stats) in enumerate(rows):
            cells = []
            for n in names:
                value = peaks[n] * (1e3 if n == "u" else 1e-3)
                cells.append(f"{value:.2f} ({changes[n][i]})" if i else f"{value:.2f}")
            lines.append(f"| {ClutchModel(clutch).value} | {h:.4g} | {stats.steps} | {stats.wall_time:.2f} | "
                         + " | ".join(cells) + " |")
    return "\n".join(lines)

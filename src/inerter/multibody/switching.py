"""What a run of the multibody model switches, and the runs without clutch locks.

The compiled `inerter.multibody.engine.Multibody` indexes what its hardware switches once
(`SwitchedParts`: its `IdleGenerator`s, `Ratchet`s and `Lock`s); a run switches them on its
own copy of the model (`SwitchedModel`), so runs that share a Multibody (in threads, one
after the other) do not interfere, and records what it switched (`SwitchLog`):

- nothing switched: chunks of `mujoco.rollout` (`step_plain`);
- idle generators and ratchet pawls (viscous clutches): chunks of `rollout` cut where a
  chunk's states call for a switch (`step_switched`);
- clutch locks (`ClutchModel.LOCK`, the default): `inerter.multibody.locks`.
"""

from __future__ import annotations

import copy
import dataclasses
import enum
from typing import NamedTuple, Protocol

import mujoco
import numpy as np
from mujoco import rollout

from inerter.errors import InputError, NumericalError
from inerter.motions.base import GroundMotion

__all__ = ["CHUNK_STEPS", "STATE_SPEC", "Contact", "IdleGenerator", "IdleRule", "Lock", "Mechanism", "Pawl", "Ratchet", "SwitchLog",
           "SwitchedModel", "SwitchedParts", "check_run", "constraint_jacobian", "contact_share", "model_contacts", "rest_state", "next_contact_chunk", "next_pawl_chunk", "next_reversal_chunk", "pawl_changes",
           "pawl_track", "step_plain", "step_switched"]

# The state a run records and restores (mj_getState / mj_setState, rollout's states).
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Steps per call of mujoco.rollout, which does not return to Python (nor hear Ctrl-C) until
# it is done: a few tenths of a second of stepping, so an interrupt is heard at once and a
# progress bar moves. The chunks give the same steps to the bit as one call (tested).
CHUNK_STEPS = 20_000


class IdleRule(enum.Enum):
    """When an `idle` generator is switched on. Both keep it off while its clutch drives.

    DIRECTION: while the storey moves against the chain's sense (its pinion turns backwards),
        so a chain released while the storey decelerates coasts, and is braked to rest
        during the half cycle in which the other chain resists. This is the hardware that
        reproduces eqs 26-27 (measured: `tests/multibody/test_engine.py`).
    CLUTCH_FREE: whenever the clutch is free. A chain released at u'' = 0 is then braked
        below the pinion's speed at once and the pinion catches it again: the chain slides
        on the edge of release. With clutch locks (`ClutchModel.LOCK`) the brake then takes
        the share of its damping that leaves the clutch no torque (`inerter.multibody.locks`), the
        storey moves as if the chain were free, and the pair approaches eqs 26-27 as the
        braking grows (1.4e-2 at tau_g = 0.01 T0 under Fig. 4's pulse, measured). A viscous
        sprag (`ClutchModel.VISCOUS`) instead chatters about that edge, passing the brake's
        torque to the storey through its O(h) slip: chain and brake ride the decelerating
        storey as a damper, the stronger the braking the further from eqs 26-27 (0.60 at
        tau_g = 0.01 T0): an artefact of the sprag's regularisation of the sliding.
    """

    DIRECTION = "direction"
    CLUTCH_FREE = "clutch-free"


class IdleGenerator(NamedTuple):
    """Where an `idle` generator sits in the model, and what it does when on."""

    pinion_dof: int  # the clutch pinion's hinge
    gear_dof: int  # gearwheel 1's hinge
    sense: float  # +1 / -1: the chain's `Sense.sign`
    dofs: np.ndarray  # the chain's shaft hinges, (n_stages,)
    damping: np.ndarray  # their generator damping when on, (n_stages,) [N m s/rad]
    lock: int = -1  # the chain's index in `SwitchedParts.locks`, -1 for a viscous clutch


class Lock(NamedTuple):
    """Where a locking one-way clutch (`ClutchModel.LOCK`) sits in the model."""

    equality: int  # the joint equality `<chain>_clutch`: theta_pinion = theta_1 + eq_data[0]
    pinion_qpos: int
    gear_qpos: int  # gearwheel 1
    pinion_dof: int
    gear_dof: int
    sense: float  # +1 / -1: the chain's `Sense.sign`


class Pawl(NamedTuple):
    """A ratchet pawl's state during a run (`step_switched`): whether it sits on a tooth,
    the relative angle c of that tooth [rad], and the lowest c reached while lifted [rad]."""

    seated: bool
    lock: float
    low: float


class Ratchet(NamedTuple):
    """Where a ratchet clutch sits in the model."""

    actuator: int  # the clutch's actuator id
    pinion_qpos: int
    gear_qpos: int  # gearwheel 1
    sense: float  # +1 / -1: the chain's `Sense.sign`
    pitch: float  # tooth pitch [rad]
    rate: float  # clutch rate b while the pawl sits on a tooth [N m s/rad]
    pinion_dof: int
    gear_dof: int


class Contact(NamedTuple):
    """A mesh with backlash: its spring's dead band, and the damper the engine switches on
    while the teeth touch."""

    tendon: int  # the mesh's fixed tendon delta (pitch travel of the driver less the driven) [m]
    coefficients: np.ndarray  # d delta / d qpos, (nq,) [m/rad, m/m]
    half_gap: float  # b/2 [m]: the teeth touch where |delta| > b/2
    damping: float  # the contact's damping while they touch [N s/m]


def rest_state(model: mujoco.MjModel) -> np.ndarray:
    """The model's state at rest (qpos0, zero velocities) after `mj_forward`, as
    `mj_getState` gives it under STATE_SPEC: (nstate,) [time s, qpos, qvel in SI, ...]."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, state, STATE_SPEC)
    return state


def check_run(model: mujoco.MjModel, data: mujoco.MjData, states: np.ndarray) -> None:
    """Raises NumericalError if MuJoCo warned during a run on `data` or its `states` are
    not finite, with the advice to lower the model's timestep."""
    if any(w.number for w in data.warning):
        warnings = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
        raise NumericalError(
            f"MuJoCo warned during the run ({warnings}); the model diverged or hit a limit: "
            f"lower the timestep (now {model.opt.timestep:g} s)"
        )
    if not np.all(np.isfinite(states)):
        raise NumericalError(f"the multibody state is not finite; lower the timestep (now {model.opt.timestep:g} s)")


def model_contacts(model: mujoco.MjModel) -> list[Contact]:
    """The meshes with backlash of a compiled model (spring tendons with a dead band), in
    tendon order, their dampers as compiled (`inerter.multibody.mjcf._add_mesh_spring`)."""
    out = []
    for t in range(model.ntendon):
        low, high = model.tendon_lengthspring[t]
        if high > low:
            coefficients = np.zeros(model.nq)
            for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
                coefficients[model.jnt_qposadr[model.wrap_objid[w]]] += model.wrap_prm[w]
            out.append(Contact(t, coefficients, 0.5 * float(high - low), float(model.tendon_damping[t])))
    return out


def contact_share(contact: Contact, qpos: np.ndarray, qvel: np.ndarray, h: float) -> np.ndarray:
    """The share of a step of `h` [s] from each state (qpos, qvel: (..., nq), (..., nv))
    during which the teeth of `contact` touch, predicting delta linearly over the step:
    1 in contact, 0 in the gap, the fraction of the step past the crossing where the gap
    closes or opens within it, (...,) [-]."""
    delta = qpos @ contact.coefficients
    rate = qvel @ contact.coefficients
    end = delta + rate * h
    touching = []
    for edge in (contact.half_gap, -contact.half_gap):
        sign = 1.0 if edge > 0.0 else -1.0
        a, b = sign * (delta - edge), sign * (end - edge)  # > 0: pressed on this flank
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = np.clip(a / (a - b), 0.0, 1.0)
        share = np.where((a > 0.0) & (b > 0.0), 1.0, np.where((a <= 0.0) & (b <= 0.0), 0.0,
                                                             np.where(a > 0.0, cross, 1.0 - cross)))
        touching.append(share)
    return touching[0] + touching[1]


@dataclasses.dataclass(frozen=True)
class SwitchLog:
    """What the engine switched.

    Attributes:
        harvest: what each idle generator has taken after each step [J], (n_idle, n_steps),
            cumulative.
        generators_on: idle generators on during each step, (n_steps, n_idle): bool, or (with
            clutch locks) each one's share of its damping, 0 or 1 but a fraction in (0, 1)
            while a CLUTCH_FREE brake holds a locked chain at zero clutch torque.
        pawls_seated: ratchet pawls seated during each step, (n_steps, n_ratchet).
        locks_on: clutch locks (`SwitchedParts.locks`) on, as decided at the start (row 0) and
            at the end of each step (row k: the end of step k, in force during step k + 1
            and when state k is measured), (n_steps + 1, n_lock).
        lock_offsets: each lock's offset theta_pinion - theta_1 when locked [rad], rows as
            `locks_on`, (n_steps + 1, n_lock).
        impact_losses: the kinetic energy each engagement's velocity projection took [J],
            rows as `locks_on` (0 where no lock engaged), (n_steps + 1, n_lock).
        contacts_on: each backlash mesh's damper share during each step (`contact_share`),
            (n_steps, n_contact), or None without backlash.
    """

    harvest: np.ndarray
    generators_on: np.ndarray
    pawls_seated: np.ndarray
    locks_on: np.ndarray
    lock_offsets: np.ndarray
    impact_losses: np.ndarray
    contacts_on: np.ndarray | None = None




@dataclasses.dataclass(frozen=True, eq=False)
class SwitchedParts:
    """What a compiled model switches, indexed in it once (`Multibody.parts`).

    Attributes:
        idle_generators: the chains' `idle` generators, in chain order.
        ratchets: the chains' ratchet clutches, in chain order.
        locks: the chains' locking one-way clutches (`ClutchModel.LOCK`), in chain order.
        idle_rule: when an idle generator is on.
        contacts: the meshes with backlash, whose dampers act only while the teeth touch.
    """

    idle_generators: tuple[IdleGenerator, ...]
    ratchets: tuple[Ratchet, ...]
    locks: tuple[Lock, ...]
    idle_rule: IdleRule = IdleRule.DIRECTION
    contacts: tuple[Contact, ...] = ()

    @property
    def any(self) -> bool:
        """Whether a run switches anything."""
        return bool(self.idle_generators or self.ratchets or self.locks or self.contacts)

    def contact_shares(self, qpos: np.ndarray, qvel: np.ndarray, h: float) -> np.ndarray:
        """Each contact's damper share over a step of `h` [s] from each state, (..., n_contact)
        (`contact_share`)."""
        if not self.contacts:
            return np.zeros(np.shape(qpos)[:-1] + (0,))
        return np.stack([contact_share(c, qpos, qvel, h) for c in self.contacts], axis=-1)

    def gating(self, qvel: np.ndarray, locked: np.ndarray | None = None) -> np.ndarray:
        """Whether each idle generator is on for velocities `qvel`, (..., nv) [rad/s, m/s] ->
        (..., n_idle), with the clutch locks `locked` (..., n_lock) where there are locks
        (CLUTCH_FREE: a locked clutch is not free whatever its slip, which is only the
        constraint's softness)."""
        on = []
        for g in self.idle_generators:
            if self.idle_rule is IdleRule.DIRECTION:
                on.append(g.sense * qvel[..., g.pinion_dof] < 0.0)
            elif g.lock >= 0:
                if locked is None:
                    raise InputError("locked = None: a CLUTCH_FREE generator on a clutch lock needs the locks' states",
                                     option="locked")
                on.append(~np.asarray(locked, dtype=bool)[..., g.lock])
            else:
                on.append(g.sense * (qvel[..., g.pinion_dof] - qvel[..., g.gear_dof]) <= 0.0)
        if not on:
            return np.zeros(np.shape(qvel)[:-1] + (0,), dtype=bool)
        return np.stack(on, axis=-1)


class Mechanism(Protocol):
    """What a run needs of the compiled model (`inerter.multibody.engine.Multibody` is one)."""

    model: mujoco.MjModel

    @property
    def parts(self) -> SwitchedParts: ...

    def controls(self, motion: GroundMotion, n_steps: int) -> np.ndarray: ...

    def initial_state(self) -> np.ndarray: ...

    def check_states(self, data: mujoco.MjData, states: np.ndarray) -> None: ...

    def slip_floor(self, motion: GroundMotion) -> float: ...

    def lock_torque_scale(self, motion: GroundMotion) -> float: ...


class SwitchedModel:
    """The run's own copy of a compiled model (`mechanism.model` itself where nothing is
    switched), and the switches a run makes on it."""

    def __init__(self, mechanism: Mechanism) -> None:
        self.mechanism = mechanism
        self.parts = mechanism.parts
        self.model = copy.copy(mechanism.model) if self.parts.any else mechanism.model

    def set_generators(self, on) -> None:
        """Switches the idle generators: `on`, (n_idle,), each generator's share of its
        damping (bool, or a fraction in [0, 1])."""
        for flag, g in zip(on, self.parts.idle_generators):
            self.model.dof_damping[g.dofs] = float(flag) * g.damping


    def set_contacts(self, shares) -> None:
        """Sets each backlash mesh's damper to its share of the step in contact: `shares`,
        (n_contact,) in [0, 1]."""
        for share, c in zip(shares, self.parts.contacts):
            self.model.tendon_damping[c.tendon] = float(share) * c.damping

    def seat_pawls(self, seated) -> None:
        """Lets each ratchet's clutch act only while its pawl sits on a tooth: `seated`,
        (n_ratchet,) bool."""
        for flag, r in zip(seated, self.parts.ratchets):
            self.model.actuator_biasprm[r.actuator, 2] = r.rate if flag else 0.0


    def harvest(self, states: np.ndarray, gates: np.ndarray) -> np.ndarray:
        """What each idle generator has taken after each step [J], (n_idle, n_steps),
        cumulative: c (w_start^2 + w_end^2) h / 2 per step with that step's generators
        (`gates`, (n_steps, n_idle))."""
        h = self.model.opt.timestep
        vel = slice(1 + self.model.nq, 1 + self.model.nq + self.model.nv)
        start = np.vstack([self.mechanism.initial_state()[None, vel], states[:-1, vel]])
        end = states[:, vel]
        harvest = []
        for i, g in enumerate(self.parts.idle_generators):
            piece = 0.5 * h * ((start[:, g.dofs] ** 2 + end[:, g.dofs] ** 2) @ g.damping)
            harvest.append(np.cumsum(piece * gates[:, i]))
        return np.array(harvest).reshape(len(self.parts.idle_generators), len(states))


def step_plain(run: SwitchedModel, motion: GroundMotion, n_steps: int, data: mujoco.MjData, bar) -> np.ndarray:
    """The states after each of `n_steps` steps from rest of a run that switches nothing,
    (n_steps, nstate) (MuJoCo's full physics state: time [s], qpos, qvel, ... in SI), in chunks of CHUNK_STEPS steps of `mujoco.rollout`; `bar` a progress
    bar (tqdm) to update."""
    controls = run.mechanism.controls(motion, n_steps)
    states = np.empty((n_steps, mujoco.mj_stateSize(run.model, STATE_SPEC)))
    state = run.mechanism.initial_state()
    runner = rollout.Rollout(nthread=0)
    try:
        warmstart = None
        for k in range(0, n_steps, CHUNK_STEPS):
            m = min(CHUNK_STEPS, n_steps - k)
            out, _ = runner.rollout(run.model, data, state, controls[k:k + m][None], initial_warmstart=warmstart)
            warmstart = data.qacc_warmstart.copy()  # the constraint solver's start, as one call carries it
            states[k:k + m] = out[0]
            state = out[0, -1]
            bar.update(m)
    finally:
        runner.close()
    return states


def step_switched(run: SwitchedModel, motion: GroundMotion, n_steps: int, data: mujoco.MjData,
                  bar) -> tuple[np.ndarray, SwitchLog]:
    """The states after each of `n_steps` steps from rest, (n_steps, nstate) (MuJoCo's full
    physics state: time [s], qpos, qvel, ... in SI), and the `SwitchLog`, with idle generators and ratchet pawls decided on the state at the start of
    every step (no clutch locks); `bar` a progress bar (tqdm) to update.

    Switching is rare (a few times a cycle), so the model runs in chunks of
    `mujoco.rollout` with everything switched held fixed; where a chunk's states call
    for a switch, the chunk is cut after that state and the next one starts switched.
    This gives the same steps as deciding before every step, without Python in the loop.

    A ratchet's pawl (relative angle c = s (theta_pinion - theta_1), teeth every `pitch`)
    sits on the tooth at `lock` while the pinion drives, following it as the clutch slips
    forward. When the chain overruns (c < lock) the pawl lifts and clicks back over the
    teeth down to the lowest c reached; when the pinion catches up it drops on the first
    tooth above that, so engagement lags by up to one tooth.
    """
    body, parts, model = run.mechanism, run.parts, run.model
    controls = body.controls(motion, n_steps)
    states = np.empty((n_steps, mujoco.mj_stateSize(model, STATE_SPEC)))
    state = body.initial_state()
    pos = slice(1, 1 + model.nq)
    vel = slice(1 + model.nq, 1 + model.nq + model.nv)
    h = model.opt.timestep
    on = parts.gating(state[vel])
    gates = np.empty((n_steps, len(on)), dtype=bool)  # the idle generators during each step
    touch = parts.contact_shares(state[pos], state[vel], h)
    touch_log = np.empty((n_steps, len(touch)))
    pawls = [Pawl(True, 0.0, 0.0) for _ in parts.ratchets]
    seated_log = np.empty((n_steps, len(pawls)), dtype=bool)
    k = 0
    chunk = 64
    pinions = [g.pinion_dof for g in parts.idle_generators]
    runner = rollout.Rollout(nthread=0)  # one for all chunks
    while k < n_steps:
        run.set_generators(on)
        run.seat_pawls([p.seated for p in pawls])
        run.set_contacts(touch)
        m = min(chunk, n_steps - k)
        out, _ = runner.rollout(model, data, state, controls[k:k + m][None])
        out = out[0]
        body.check_states(data, out)
        wanted = parts.gating(out[:, vel])
        change = np.any(wanted != on, axis=1)
        touch_wanted = parts.contact_shares(out[:, pos], out[:, vel], h)
        change |= np.any(touch_wanted != touch, axis=1)
        tracks = [pawl_track(out[:, pos], ratchet, pawl) for ratchet, pawl in zip(parts.ratchets, pawls)]
        if tracks:
            change |= pawl_changes(tracks, pawls)
        changed = np.flatnonzero(change)
        j = int(changed[0]) + 1 if changed.size else m
        states[k:k + j] = out[:j]
        gates[k:k + j] = on
        touch_log[k:k + j] = touch
        seated_log[k:k + j] = [p.seated for p in pawls]
        state = out[j - 1]
        on = wanted[j - 1]
        touch = touch_wanted[j - 1]
        pawls = [Pawl(bool(seated[j - 1]), *memory(j - 1)) for seated, memory in tracks]
        k += j
        bar.update(j)
        # run to just past the next pinion reversal (an idle switch); pawls switch where
        # chains overrun, so with ratchets the chunk also restarts short after a switch
        chunk = next_reversal_chunk(out[max(j - 2, 0):j, vel][:, pinions]) if pinions else 512
        if parts.contacts:  # to just past the next gap edge the last state heads for
            chunk = min(chunk, next_contact_chunk(parts.contacts, out[j - 1, pos], out[j - 1, vel], h))
        if parts.ratchets:  # a call costs little, a cut chunk is run twice: keep them short
            chunk = min(chunk, next_pawl_chunk(parts.ratchets, model.nq, out[max(j - 2, 0):j], pawls, h=model.opt.timestep))
    runner.close()
    empty = np.zeros((n_steps + 1, 0))
    return states, SwitchLog(run.harvest(states, gates), gates, seated_log, empty.astype(bool), empty, empty,
                             touch_log if parts.contacts else None)


def next_contact_chunk(contacts, qpos: np.ndarray, qvel: np.ndarray, h: float) -> int:
    """Steps until a backlash mesh's delta, moving at its present rate, next reaches a gap
    edge (qpos (nq,), qvel (nv,), step h [s]): run a little past it, so little is run twice."""
    steps = 512.0
    for c in contacts:
        delta, rate = qpos @ c.coefficients, qvel @ c.coefficients
        for edge in (c.half_gap, -c.half_gap):
            if rate != 0.0 and (edge - delta) / rate > 0.0:
                steps = min(steps, (edge - delta) / rate / h)
    return int(np.clip(steps * 1.1 + 4, 16, 512))


def next_reversal_chunk(pinion_speeds: np.ndarray) -> int:
    """Steps until a pinion may next reverse (where a DIRECTION switch falls), from the
    last two states' speeds (2, n): run to just past it, so little is run twice."""
    if len(pinion_speeds) < 2:
        return 64
    speed, rate = pinion_speeds[-1], np.diff(pinion_speeds, axis=0)[0]
    closing = speed * rate < 0.0
    if not closing.any():
        return 512
    steps = np.min(np.abs(speed[closing] / rate[closing]))
    return int(np.clip(steps * 1.1 + 4, 16, 512))


def next_pawl_chunk(ratchets, nq: int, last: np.ndarray, pawls, *, h: float) -> int:
    """Steps until a pawl may next lift or seat, from the last two states (2, nstate) of a
    model with `nq` positions, `h` its timestep [s]:
    a seated pawl lifts where the slip s (w_pinion - w_1) crosses zero, a lifted one
    seats where c reaches the next tooth."""
    if len(last) < 2:
        return 32
    steps = [512.0]
    for r, (seated, lock, low) in zip(ratchets, pawls):
        slip = r.sense * (last[:, 1 + nq + r.pinion_dof] - last[:, 1 + nq + r.gear_dof])
        if seated:
            rate = slip[1] - slip[0]
            if slip[1] * rate < 0.0:
                steps.append(abs(slip[1] / rate))
        else:
            c = r.sense * (last[1, 1 + r.pinion_qpos] - last[1, 1 + r.gear_qpos])
            tooth = lock + r.pitch * (np.floor((min(low, c) - lock) / r.pitch) + 1.0)
            if slip[1] > 0.0:
                steps.append((tooth - c) / (slip[1] * h))
    return int(np.clip(min(steps) * 1.1 + 4, 16, 128))


def pawl_changes(tracks, pawls) -> np.ndarray:
    """Rows where a pawl would seat or lift, (m,) bool [-], from the chunk's `pawl_track`s."""
    return np.any([seated != pawl.seated for (seated, _), pawl in zip(tracks, pawls)], axis=0)


def pawl_track(qpos: np.ndarray, ratchet: Ratchet, pawl: Pawl):
    """For the chunk's states (m, nq): whether the pawl would sit on a tooth after each,
    with its state held from the chunk's start, and the (lock, lowest) after row r."""
    pitch = ratchet.pitch
    seated, lock, low = pawl
    c = ratchet.sense * (qpos[:, ratchet.pinion_qpos] - qpos[:, ratchet.gear_qpos])
    tolerance = 1e-9 * pitch
    if seated:
        locks = np.maximum.accumulate(np.maximum(c, lock))
        stays = c >= locks - tolerance
        return stays, lambda r: (float(locks[r]), float(c[r]))
    lows = np.minimum.accumulate(np.minimum(c, low))
    tooth = lock + pitch * (np.floor((lows - lock) / pitch) + 1.0)
    seats = c >= tooth
    return seats, lambda r: (float(tooth[r]) if seats[r] else lock, float(lows[r]))


def constraint_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The constraint Jacobian efc_J as a dense (nefc, nv) array [-, m or rad per dof], whether MuJoCo keeps it
    dense or (60 dofs and more) sparse."""
    if mujoco.mj_isSparse(model):
        jac = np.zeros((data.nefc, model.nv))
        mujoco.mju_sparse2dense(jac, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind)
        return jac
    return data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)

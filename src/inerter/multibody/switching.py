"""How a run of the multibody model switches what the hardware switches: idle generators,
ratchet pawls and clutch locks, on the run's own copy of the compiled MjModel.

`Run(body).step(motion, n_steps, data, bar)` steps a compiled `inerter.multibody.engine.Multibody`
(its model, its typed name index: `IdleGenerator`, `Lock`, `Ratchet`, and its scales) from
rest and returns the states and the `Switching` record:

- nothing switched: chunks of `mujoco.rollout` (`Run._step_plain`);
- idle generators and ratchet pawls (viscous clutches): chunks of `rollout` cut where a
  chunk's states call for a switch (`Run._step_switched`);
- clutch locks (`ClutchModel.LOCK`, the default): chunks of `rollout` between the steps
  where the locks' decisions fall, the locks' torques from an affine map of the states
  (`Run._step_locked`).

Runs that share a Multibody (in threads, one after the other) do not interfere: each
switches its own model.
"""

from __future__ import annotations

import copy
import dataclasses
import enum
from typing import NamedTuple

import mujoco
import numpy as np
from mujoco import rollout

from inerter.errors import NumericalError
from inerter.motions.records import GroundMotion

__all__ = ["IdleGenerator", "IdleRule", "Lock", "Pawl", "Ratchet", "Run", "Switching"]

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Steps per call of mujoco.rollout, which does not return to Python (nor hear Ctrl-C) until
# it is done: a few tenths of a second of stepping, so an interrupt is heard at once and a
# progress bar moves. The chunks give the same steps to the bit as one call (tested).
CHUNK_STEPS = 20_000
# A free clutch lock engages only where its slip rate is above this fraction of the pinion's
# speed scale (the ground's peak velocity ag_peak T0 / 2 pi over rho_1): at rest, before a
# pulse, the constraint solver's round-off (slip ~1e-13 rad/s, torque ~1e-3 N m against a
# peak of 1.5e5) otherwise locks and releases a clutch every few steps (measured: 190 such
# switches in 0.3 s at h0/4, none once the motion is on).
SLIP_FLOOR = 1e-9
# A clutch lock lets go only where the torque it transmits is below minus this fraction of
# the torque scale (`Multibody.lock_torque_scale`, the storey's mass at the ground's peak
# acceleration on rho_1): at rest the constraint solver leaves torques of ~1e-3 N m against
# a scale of 2.5e4 (4e-8 of it, measured), whose sign is noise. A torque varying over T0
# falls through 1e-5 of its scale in about 2e-6 T0, a three-hundredth of a default step.
RELEASE_FLOOR = 1e-5
# Largest difference accepted between the torques a decision solves for and those the
# chunk's affine map predicted, as a fraction of the torque scale: the map misses by 2.3e-8
# at most on the Fig. 4 and three-stage pairs, 4.4e-7 with compliant meshes (measured;
# the constraint solver's own inexactness). A chunk is cut wherever a torque could be
# below the release floor within this tolerance, so no release is missed.
LOCK_MAP_TOLERANCE = 1e-6
# The longest chunk of `mujoco.rollout` between two lock decisions [steps]: a chunk cut
# early is stepped twice from the cut, so chunks run only a little past the next event.
# At 1, every step is decided in a loop of `mj_forward` and `mj_RungeKutta` (the reference
# the chunks are tested against).
LOCK_CHUNK_STEPS = 512


class IdleRule(enum.Enum):
    """When an `idle` generator is switched on. Both keep it off while its clutch drives.

    DIRECTION: while the storey moves against the chain's sense (its pinion turns backwards),
        so a chain released while the storey decelerates coasts, and is braked to rest
        during the half cycle in which the other chain resists. This is the hardware that
        reproduces eqs 26-27 (measured: `tests/multibody/test_engine.py`).
    CLUTCH_FREE: whenever the clutch is free. A chain released at u'' = 0 is then braked
        below the pinion's speed at once and the pinion catches it again: the chain slides
        on the edge of release. With clutch locks (`ClutchModel.LOCK`) the brake then takes
        the share of its damping that leaves the clutch no torque (`_step_locked`), the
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
    lock: int = -1  # the chain's index in `Multibody.locks`, -1 for a viscous clutch


class Lock(NamedTuple):
    """Where a locking one-way clutch (`ClutchModel.LOCK`) sits in the model."""

    equality: int  # the joint equality `<chain>_clutch`: theta_pinion = theta_1 + eq_data[0]
    pinion_qpos: int
    gear_qpos: int  # gearwheel 1
    pinion_dof: int
    gear_dof: int
    sense: float  # +1 / -1: the chain's `Sense.sign`


class Pawl(NamedTuple):
    """A ratchet pawl's state during a run (`Run._step_switched`): whether it sits on a tooth,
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


@dataclasses.dataclass(frozen=True)
class Switching:
    """What the engine switched.

    Attributes:
        harvest: what each idle generator has taken after each step [J], (n_idle, n_steps),
            cumulative.
        generators_on: idle generators on during each step, (n_steps, n_idle): bool, or (with
            clutch locks) each one's share of its damping, 0 or 1 but a fraction in (0, 1)
            while a CLUTCH_FREE brake holds a locked chain at zero clutch torque.
        pawls_seated: ratchet pawls seated during each step, (n_steps, n_ratchet).
        locks_on: clutch locks (`Multibody.locks`) on, as decided at the start (row 0) and
            at the end of each step (row k: the end of step k, in force during step k + 1
            and when state k is measured), (n_steps + 1, n_lock).
        lock_offsets: each lock's offset theta_pinion - theta_1 when locked [rad], rows as
            `locks_on`, (n_steps + 1, n_lock).
        impact_losses: the kinetic energy each engagement's velocity projection took [J],
            rows as `locks_on` (0 where no lock engaged), (n_steps + 1, n_lock).
    """

    harvest: np.ndarray
    generators_on: np.ndarray
    pawls_seated: np.ndarray
    locks_on: np.ndarray
    lock_offsets: np.ndarray
    impact_losses: np.ndarray


class Run:
    """One run of a compiled `inerter.multibody.engine.Multibody` (`body`): the switching strategy
    acting on the run's own `model`, a copy of `body.model` where anything is switched
    (`body.model` itself where nothing is)."""

    def __init__(self, body) -> None:
        self.body = body
        switched = bool(body.idle_generators or body.ratchets or body.locks)
        self.model = copy.copy(body.model) if switched else body.model

    def step(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, bar) -> tuple[np.ndarray, Switching | None]:
        """The states after each of `n_steps` steps from rest, (n_steps, nstate), and what
        was switched (None where nothing is); `bar` a progress bar (tqdm) to update."""
        if self.body.locks:
            return self._step_locked(motion, n_steps, data, self.model, bar)
        if self.body.idle_generators or self.body.ratchets:
            return self._step_switched(motion, n_steps, data, self.model, bar)
        return self._step_plain(motion, n_steps, data, bar), None

    @staticmethod
    def _next_chunk(pinion_speeds: np.ndarray) -> int:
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

    def _apply(self, model: mujoco.MjModel, on: np.ndarray) -> None:
        """Switches the idle generators of a run's `model` (a copy of `self.model`): `on`,
        (n_idle,), each generator's share of its damping (bool, or a fraction)."""
        for flag, g in zip(on, self.body.idle_generators):
            model.dof_damping[g.dofs] = float(flag) * g.damping

    def _seat(self, model: mujoco.MjModel, seated: list[bool]) -> None:
        """Lets each ratchet's clutch act only while its pawl sits on a tooth (in a run's
        `model`, a copy of `self.model`)."""
        for flag, r in zip(seated, self.body.ratchets):
            model.actuator_biasprm[r.actuator, 2] = r.rate if flag else 0.0

    def _step_plain(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, bar) -> np.ndarray:
        """The states after each of `n_steps` steps, (n_steps, nstate), in chunks of
        CHUNK_STEPS steps of `mujoco.rollout`."""
        controls = self.body.controls(motion, n_steps)
        states = np.empty((n_steps, mujoco.mj_stateSize(self.model, _STATE)))
        state = self.body.initial_state()
        runner = rollout.Rollout(nthread=0)
        try:
            warmstart = None
            for k in range(0, n_steps, CHUNK_STEPS):
                m = min(CHUNK_STEPS, n_steps - k)
                out, _ = runner.rollout(self.model, data, state, controls[k:k + m][None], initial_warmstart=warmstart)
                warmstart = data.qacc_warmstart.copy()  # the constraint solver's start, as one call carries it
                states[k:k + m] = out[0]
                state = out[0, -1]
                bar.update(m)
        finally:
            runner.close()
        return states

    def _step_switched(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, model: mujoco.MjModel,
                       bar):
        """Steps with idle generators and ratchet pawls decided on the state at the start of
        every step.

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
        controls = self.body.controls(motion, n_steps)
        states = np.empty((n_steps, mujoco.mj_stateSize(model, _STATE)))
        state = self.body.initial_state()
        pos = slice(1, 1 + model.nq)
        vel = slice(1 + model.nq, 1 + model.nq + model.nv)
        on = self.body.gating(state[vel])
        gates = np.empty((n_steps, len(on)), dtype=bool)  # the idle generators during each step
        pawls = [Pawl(True, 0.0, 0.0) for _ in self.body.ratchets]
        seated_log = np.empty((n_steps, len(pawls)), dtype=bool)
        k = 0
        chunk = 64
        pinions = [g.pinion_dof for g in self.body.idle_generators]
        runner = rollout.Rollout(nthread=0)  # one for all chunks
        while k < n_steps:
            self._apply(model, on)
            self._seat(model, [p.seated for p in pawls])
            m = min(chunk, n_steps - k)
            out, _ = runner.rollout(model, data, state, controls[k:k + m][None])
            out = out[0]
            self.body._check(data, out)
            wanted = self.body.gating(out[:, vel])
            change = np.any(wanted != on, axis=1)
            tracks = [self._pawl_track(out[:, pos], ratchet, pawl) for ratchet, pawl in zip(self.body.ratchets, pawls)]
            if tracks:
                change |= self._pawl_changes(tracks, pawls)
            changed = np.flatnonzero(change)
            j = int(changed[0]) + 1 if changed.size else m
            states[k:k + j] = out[:j]
            gates[k:k + j] = on
            seated_log[k:k + j] = [p.seated for p in pawls]
            state = out[j - 1]
            on = wanted[j - 1]
            pawls = [Pawl(bool(seated[j - 1]), *memory(j - 1)) for seated, memory in tracks]
            k += j
            bar.update(j)
            # run to just past the next pinion reversal (an idle switch); pawls switch where
            # chains overrun, so with ratchets the chunk also restarts short after a switch
            chunk = self._next_chunk(out[max(j - 2, 0):j, vel][:, pinions]) if pinions else 512
            if self.body.ratchets:  # a call costs little, a cut chunk is run twice: keep them short
                chunk = min(chunk, self._next_pawl_chunk(out[max(j - 2, 0):j], pawls, h=model.opt.timestep))
        runner.close()
        empty = np.zeros((n_steps + 1, 0))
        return states, Switching(self._harvest(states, gates), gates, seated_log, empty.astype(bool), empty, empty)

    def _harvest(self, states: np.ndarray, gates: np.ndarray) -> np.ndarray:
        """What each idle generator has taken after each step [J], (n_idle, n_steps),
        cumulative: c (w_start^2 + w_end^2) h / 2 per step with that step's generators
        (`gates`, (n_steps, n_idle))."""
        h = self.model.opt.timestep
        vel = slice(1 + self.model.nq, 1 + self.model.nq + self.model.nv)
        start = np.vstack([self.body.initial_state()[None, vel], states[:-1, vel]])
        end = states[:, vel]
        harvest = []
        for i, g in enumerate(self.body.idle_generators):
            piece = 0.5 * h * ((start[:, g.dofs] ** 2 + end[:, g.dofs] ** 2) @ g.damping)
            harvest.append(np.cumsum(piece * gates[:, i]))
        return np.array(harvest).reshape(len(self.body.idle_generators), len(states))

    def _step_locked(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, model: mujoco.MjModel, bar):
        """Steps with clutch locks (`locks`), idle generators and ratchet pawls decided on
        the state at the end of every step, as a loop of `mj_forward` and
        `mj_RungeKutta(model, data, 4)` (the steps of `mj_step` under RK4) would.

        At each step end (and at the start), on the run's own `model`:

        - release: a lock whose transmitted torque in the chain's sense, -sense f (f its
          `efc_force`; J = [+1 on the pinion, -1 on gearwheel 1]), is negative (below
          -RELEASE_FLOOR of `Multibody.lock_torque_scale`) lets go (the chain overruns the
          pinion). A lock's force depends on the others', so the locks are released one at
          a time, the most negative first, solving again after each.
        - engage: a free lock (not released at this step) whose slip rate in the chain's
          sense, s = sense (w_pinion - w_1), is above `slip_floor` and grows (it crossed zero
          from below: the pinion catches up with the chain) locks. Its offset
          `eq_data[e, 0]` is rewritten to the shafts' relative angle, so the lock starts
          where the shafts are, and the velocities are projected onto the locked motion in
          the mass metric, keeping every other equality's constraint velocity (a plastic
          impact of the O(h) slip rate left at the step end: `_project`); the kinetic
          energy this takes is the impact loss.
        - idle generators by `gating` (DIRECTION: on the state as projected). Under
          CLUTCH_FREE a locked chain's brake is off, but before its lock lets go the brake
          is tried fully on: if the braked chain would then still need the lock's torque,
          the brake takes the share of its damping (linear in it) that leaves the lock no
          torque, and the chain rides with the pinion on its brake alone (the sliding
          motion, with the clutch on the edge of release, about which a brake switched
          fully on at each release chatters at every step, with an impact at each: the
          balance then misses 2.4e-2 of the energy at tau_g = 0.01 T0, measured);
        - ratchet pawls (viscous, as in `_step_switched`) on the positions.

        Between decisions the model runs in chunks of `mujoco.rollout` with everything
        switched held. While nothing switches the mechanism is linear (constant inertia;
        linear springs, dampers and joint equalities; constant constraint impedance), so a
        lock's torque is an affine function of the state and the shaker's control
        (`_lock_torques`). At each of a chunk's states that may call for a decision (a
        lock's torque within LOCK_MAP_TOLERANCE of the release floor, a free lock's slip
        rising above the slip floor, a generator to switch) the decisions are taken, in
        turn; where one switches something, the chunk is cut there and the next starts
        from the state as switched. Each decision checks the torques it solves for against
        the map's. With ratchets (their clutches' one-sided force limits are not linear),
        and while decisions switch step after step, every step is decided. Chunks run to
        just past the next crossing foreseen and at most twice the steps since the last
        switch, so few steps are run twice (1.1x on the compliant three-stage pair, where
        mesh ringing switches a generator every 20 steps). The states are those of the
        loop, to 2e-6 of their peaks (the release floor).

        At the start, a lock is on where its two shafts turn together (at rest: all).
        Returns the states after each step, with the end-of-step decisions applied (the
        states the next step starts from), (n_steps, nstate), and the `Switching`.
        """
        locks, ratchets = self.body.locks, self.body.ratchets
        n_lock = len(locks)
        eq = [lock.equality for lock in locks]
        first_row = model.neq - n_lock  # the locks are the last equalities, every other one is always on
        if eq != list(range(first_row, model.neq)) or not np.all(model.eq_active0[:first_row]):
            raise NumericalError("the clutch locks are not the last equalities; report this as a bug")
        sense = [lock.sense for lock in locks]
        shafts = [(lock.sense, lock.pinion_dof, lock.gear_dof) for lock in locks]
        controls = self.body.controls(motion, n_steps)
        ag = controls[:, 0].tolist()
        floor = self.body.slip_floor(motion)
        torque_scale = self.body.lock_torque_scale(motion)
        release_below = -RELEASE_FLOOR * torque_scale
        states = np.empty((n_steps, mujoco.mj_stateSize(model, _STATE)))
        mujoco.mj_setState(model, data, self.body.initial_state(), _STATE)
        qpos, qvel = data.qpos, data.qvel
        n_idle = len(self.body.idle_generators)
        gates = np.empty((n_steps, n_idle))
        pawls = [Pawl(True, 0.0, 0.0) for _ in ratchets]
        seated_log = np.empty((n_steps, len(pawls)), dtype=bool)
        locks_on = np.empty((n_steps + 1, n_lock), dtype=bool)
        offsets = np.empty((n_steps + 1, n_lock))
        losses = np.zeros((n_steps + 1, n_lock))
        slip = [lock.sense * (qvel[lock.pinion_dof] - qvel[lock.gear_dof]) for lock in locks]
        active = [bool(abs(x) <= floor) for x in slip]
        for i, lock in enumerate(locks):
            model.eq_data[lock.equality, 0] = qpos[lock.pinion_qpos] - qpos[lock.gear_qpos]
            data.eq_active[lock.equality] = active[i]
        idle, direction = self.body.idle_generators, self.body.idle_rule is IdleRule.DIRECTION
        # CLUTCH_FREE: the generator of lock i, brake[i] (-1: none, or DIRECTION)
        brake = [-1] * n_lock
        if not direction:
            for j, g in enumerate(idle):
                if g.lock >= 0:
                    brake[g.lock] = j

        def lock_torques(active: list[bool]) -> list[float]:
            """Torque each active lock transmits in its chain's sense [N m] (0 if off)."""
            out, row, efc_force = [0.0] * n_lock, first_row, data.efc_force
            for i in range(n_lock):
                if active[i]:
                    out[i] = -sense[i] * float(efc_force[row])
                    row += 1
            return out

        def plain(active: list[bool]) -> list[bool]:
            """`gating`, on scalars (CLUTCH_FREE: a locked clutch's brake off, until the
            lock would let go without it)."""
            out = []
            for g in idle:
                if direction:
                    out.append(bool(g.sense * qvel[g.pinion_dof] < 0.0))
                elif g.lock >= 0:
                    out.append(not active[g.lock])
                else:
                    out.append(bool(g.sense * (qvel[g.pinion_dof] - qvel[g.gear_dof]) <= 0.0))
            return out

        on = plain(active)
        eq_data = model.eq_data
        self._apply(model, on)
        self._seat(model, [p.seated for p in pawls])
        forward, ctrl = mujoco.mj_forward, data.ctrl

        def decide(k: int, predicted: np.ndarray | None = None) -> bool:
            """The decisions at the end of step k (k = 0: the start) on `data`, which holds
            the state after step k, recorded; `predicted`: the active locks' torques the
            chunk's map gave for this state, to check. Returns whether anything switched."""
            nonlocal on, slip
            switched = False
            if k and ratchets:
                for i, (ratchet, pawl) in enumerate(zip(ratchets, pawls)):
                    seated, memory = self._pawl_track(qpos[None], ratchet, pawl)
                    switched |= bool(seated[0]) != pawl.seated
                    pawls[i] = Pawl(bool(seated[0]), *memory(0))
                if switched:
                    self._seat(model, [p.seated for p in pawls])
            ctrl[0] = ag[min(k, n_steps - 1)]
            wanted = plain(active)
            if wanted != on:
                on = wanted
                self._apply(model, on)
                switched = True
            forward(model, data)
            if predicted is not None and not switched:
                mask = np.array(active, dtype=bool)
                _check_lock_torques(predicted[mask], np.array(lock_torques(active))[mask], torque_scale)
            before = slip
            slip = [s_ * float(qvel[p] - qvel[g]) for s_, p, g in shafts]
            released = [False] * n_lock
            held = [False] * n_lock
            while True in active:  # releases, one at a time, the most negative torque first
                worst, which = release_below, -1
                torques = lock_torques(active)
                for i in range(n_lock):
                    if active[i] and not held[i] and torques[i] < worst:
                        worst, which = torques[i], i
                if which < 0:
                    break
                switched = True
                g = brake[which]
                if g >= 0 and not on[g]:  # CLUTCH_FREE: the brake, fully on, may hold the chain back
                    on[g] = 1.0
                    self._apply(model, on)
                    forward(model, data)
                    braked = lock_torques(active)[which]
                    if braked >= 0.0:  # it does: the share of it that leaves the clutch no torque
                        on[g] = worst / (worst - braked)
                        held[which] = True
                        self._apply(model, on)
                        forward(model, data)
                    continue
                active[which] = False  # nothing holds the chain back: the lock lets go
                released[which] = True
                data.eq_active[eq[which]] = 0
                forward(model, data)
            engaged = [i for i in range(n_lock)
                       if not active[i] and not released[i] and slip[i] > floor and slip[i] > before[i]]
            if engaged:
                switched = True
                for i in engaged:
                    lock = locks[i]
                    eq_data[lock.equality, 0] = qpos[lock.pinion_qpos] - qpos[lock.gear_qpos]
                    active[i] = True
                    data.eq_active[lock.equality] = 1
                    if brake[i] >= 0:  # CLUTCH_FREE: the clutch is no longer free
                        on[brake[i]] = 0.0
                self._apply(model, on)
                forward(model, data)
                for i in engaged:
                    losses[k, i] = _project(model, data, first_row + sum(active[:i]))
                    forward(model, data)
                if direction:  # DIRECTION: on the projected velocities
                    wanted = plain(active)
                    if wanted != on:
                        on = wanted
                        self._apply(model, on)
                        forward(model, data)
            locks_on[k] = active
            offsets[k] = eq_data[eq, 0]
            if k:
                mujoco.mj_getState(model, data, states[k - 1], _STATE)
            if k < n_steps:
                gates[k] = on
                seated_log[k] = [p.seated for p in pawls]
            return switched

        nq, nv = model.nq, model.nv
        pos, vel = slice(1, 1 + nq), slice(1 + nq, 1 + nq + nv)
        pinion_dofs, gear_dofs = [lock.pinion_dof for lock in locks], [lock.gear_dof for lock in locks]
        gated = [g.pinion_dof for g in idle]  # DIRECTION: switched where these pinions reverse
        lock_sense = np.array(sense)
        spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_EQ_ACTIVE
        start = np.empty(states.shape[1])
        maps: dict = {}  # the torque maps of the switched states met so far
        runner = rollout.Rollout(nthread=0)
        try:
            decide(0)
            k, chunk, quiet = 0, 1, 0
            while k < n_steps:
                if ratchets or chunk == 1:
                    mujoco.mj_RungeKutta(model, data, 4)
                    k += 1
                    chunk = 1 if (decide(k) or ratchets) else min(16, LOCK_CHUNK_STEPS)
                    bar.update(1)
                    continue
                m = min(chunk, n_steps - k)
                mujoco.mj_getState(model, data, start, _STATE)
                key = (tuple(active), tuple(on), tuple(offsets[k]))
                if key not in maps:
                    maps[key] = self._lock_torques(model, data, start, first_row, lock_sense * active)
                torque_map = maps[key]
                inputs = np.hstack([controls[k:k + m], np.broadcast_to(data.eq_active, (m, model.neq))])
                out, _ = runner.rollout(model, data, start, inputs[None], control_spec=spec,
                                        initial_warmstart=data.qacc_warmstart.copy())
                out = out[0]
                # what the decisions would find at each state of the chunk, nothing switched since its start
                v = out[:, vel]
                s = lock_sense * (v[:, pinion_dofs] - v[:, gear_dofs])
                on_now = np.array(active, dtype=bool)
                rising = s > np.vstack([np.array(slip)[None], s[:-1]])
                call = np.any(~on_now & (s > floor) & rising, axis=1)
                a_next = controls[np.minimum(np.arange(k + 1, k + m + 1), n_steps - 1), 0]
                torque = torque_map(out[:, pos], v, a_next)
                if on_now.any():
                    call |= np.any(on_now & (torque < (LOCK_MAP_TOLERANCE - RELEASE_FLOOR) * torque_scale), axis=1)
                if idle:
                    call |= np.any(self.body.gating(v, np.broadcast_to(on_now, (m, n_lock))) != np.array(on), axis=1)
                # decide at each such state in turn, and at the chunk's last: a decision that
                # switches nothing leaves the chunk's later states as they are
                done, switched = 0, False
                for c in np.flatnonzero(call[:-1]).tolist() + [m - 1]:
                    states[k + done:k + c] = out[done:c]
                    gates[k + 1 + done:k + 1 + c] = on
                    locks_on[k + 1 + done:k + 1 + c] = active
                    offsets[k + 1 + done:k + 1 + c] = offsets[k]
                    if c:
                        slip = s[c - 1].tolist()
                    mujoco.mj_setState(model, data, out[c], _STATE)
                    switched = decide(k + 1 + c, torque[c] if on_now.any() else None)
                    done = c + 1
                    if switched:
                        break
                k += done
                bar.update(done)
                quiet = 0 if switched else quiet + done  # steps since the last decision that switched
                if switched and done == 1:
                    chunk = 1
                else:  # to just past the next crossing foreseen, and at most twice the quiet run so far
                    last = slice(max(done - 2, 0), done)
                    free = ~np.array(active, dtype=bool)
                    speeds = v[last][:, gated] if direction else v[last][:, :0]
                    chunk = min(2 * quiet + 16, LOCK_CHUNK_STEPS,
                                _steps_to_crossing([torque[last][:, ~free], s[last][:, free] - floor, speeds]))
        finally:
            runner.close()
        return states, Switching(self._harvest(states, gates), gates, seated_log, locks_on, offsets, losses)

    def _lock_torques(self, model: mujoco.MjModel, data: mujoco.MjData, state: np.ndarray, first_row: int,
                      signs: np.ndarray):
        """The active locks' torques as an affine function of the state, for the switched
        state now set on `model` and `data` (locks, generators, offsets): returns
        f(qpos (m, nq), qvel (m, nv), ag (m,)) -> (m, n_lock) [N m], the torque in each
        chain's sense (-sign f, f the lock's `efc_force`; 0 for a lock that is off, `signs`
        0). From `mj_forward` at `state` and at a unit step of each coordinate: exact for
        this linear mechanism (checked at every decision, `_check_lock_torques`)."""
        nq, nv = model.nq, model.nv
        if not np.any(signs):
            return lambda q, v, a: np.zeros((len(q), len(signs)))
        scratch = mujoco.MjData(model)
        scratch.eq_active[:] = data.eq_active
        rows = first_row + np.cumsum(signs != 0.0) - 1  # the efc row of each lock that is on

        def torques(q, v, a):
            scratch.qpos[:], scratch.qvel[:], scratch.ctrl[0] = q, v, a
            mujoco.mj_forward(model, scratch)
            return np.where(signs != 0.0, -signs * scratch.efc_force[np.maximum(rows, 0)], 0.0)

        q0, v0, a0 = state[1:1 + nq].copy(), state[1 + nq:1 + nq + nv].copy(), float(data.ctrl[0])
        base = torques(q0, v0, a0)
        eye_q, eye_v = np.eye(nq), np.eye(nv)
        a_q = np.array([torques(q0 + eye_q[i], v0, a0) - base for i in range(nq)])
        a_v = np.array([torques(q0, v0 + eye_v[i], a0) - base for i in range(nv)])
        a_a = torques(q0, v0, a0 + 1.0) - base
        return lambda q, v, a: base + (q - q0) @ a_q + (v - v0) @ a_v + np.outer(a - a0, a_a)

    def _next_pawl_chunk(self, last: np.ndarray, pawls, *, h: float) -> int:
        """Steps until a pawl may next lift or seat, from the last two states (2, nstate):
        a seated pawl lifts where the slip s (w_pinion - w_1) crosses zero, a lifted one
        seats where c reaches the next tooth."""
        if len(last) < 2:
            return 32
        nq = self.model.nq
        steps = [512.0]
        for r, (seated, lock, low) in zip(self.body.ratchets, pawls):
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

    @staticmethod
    def _pawl_changes(tracks, pawls) -> np.ndarray:
        """Rows where a pawl would seat or lift, (m,) bool."""
        return np.any([seated != pawl.seated for (seated, _), pawl in zip(tracks, pawls)], axis=0)

    @staticmethod
    def _pawl_track(qpos: np.ndarray, ratchet, pawl):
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


def _constraint_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The constraint Jacobian efc_J as a dense (nefc, nv) array, whether MuJoCo keeps it
    dense or (60 dofs and more) sparse."""
    if mujoco.mj_isSparse(model):
        jac = np.zeros((data.nefc, model.nv))
        mujoco.mju_sparse2dense(jac, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind)
        return jac
    return data.efc_J[: data.nefc * model.nv].reshape(data.nefc, model.nv)


def _project(model: mujoco.MjModel, data: mujoco.MjData, row: int) -> float:
    """Removes the velocity of equality row `row` (a lock just engaged) in the mass metric,
    keeping every other equality row's velocity: the plastic impact
    q' -= M^-1 J^T (J M^-1 J^T)^-1 r, J the equality rows (ne, nv), r = (0, .., J_row q',
    .., 0) [rad/s]. Needs `mj_forward` done with the lock on. Returns the kinetic energy it
    takes [J] (>= 0)."""
    ne = int(data.ne)
    jac = np.ascontiguousarray(_constraint_jacobian(model, data)[:ne])
    minv_jt = np.empty_like(jac)
    mujoco.mj_solveM(model, data, minv_jt, jac)  # rows: M^-1 J_i^T
    r = np.zeros(ne)
    r[row] = float(jac[row] @ data.qvel)
    lam = np.linalg.solve(jac @ minv_jt.T, r)
    dq = -minv_jt.T @ lam
    # M dq = -J^T lam, so the kinetic energy falls by -(v.M dq + dq.M dq / 2)
    loss = float(lam @ (jac @ data.qvel) + 0.5 * lam @ (jac @ dq))
    data.qvel[:] += dq
    return loss


def _steps_to_crossing(pairs: list[np.ndarray]) -> int:
    """Steps of `_step_locked`'s next chunk: until the first of the quantities whose last
    two values are given ((2, n) each: lock torques, free locks' slip above the floor,
    gated pinions' speeds) would cross zero at its last rate, and a little more, within
    16 and LOCK_CHUNK_STEPS."""
    steps = [float(LOCK_CHUNK_STEPS)]
    for pair in pairs:
        if len(pair) < 2 or not pair.shape[1]:
            continue
        now, rate = pair[-1], pair[-1] - pair[-2]
        closing = now * rate < 0.0
        if closing.any():
            steps.append(float(np.min(np.abs(now[closing] / rate[closing]))))
    return int(np.clip(min(steps) * 1.1 + 4, min(16, LOCK_CHUNK_STEPS), LOCK_CHUNK_STEPS))


def _check_lock_torques(predicted: np.ndarray, solved: np.ndarray, scale: float) -> None:
    """Raises NumericalError where the torques a decision solves for, (n_on,) [N m] for the
    locks that are on, differ from those the chunk's affine map predicted (`Run._lock_torques`) by more than
    LOCK_MAP_TOLERANCE of `scale` [N m] (the run's: `Multibody.lock_torque_scale`): the
    mechanism was not linear between decisions."""
    worst = float(np.max(np.abs(predicted - solved), initial=0.0))
    if worst > LOCK_MAP_TOLERANCE * scale:
        raise NumericalError(f"the clutch locks' torques departed from their affine map by {worst / scale:.2e} of "
                             f"their scale (more than {LOCK_MAP_TOLERANCE:g}); report this as a bug, and run with "
                             "--clutch viscous meanwhile")

"""The clutch locks of a multibody run (`ClutchModel.LOCK`, the default): when a lock lets
go and when it takes hold (`LockRules`, decisions on numbers alone), and the run that steps
between those decisions in chunks of `mujoco.rollout` (`LockStepper`).

A lock is a joint equality theta_pinion = theta_1 + offset, switched on and off in the
run's own model (`inerter.multibody.switching.SwitchedModel`). While nothing switches the
mechanism is linear, so a lock's torque is an affine function of the state and the
shaker's control (`lock_torque_map`), which tells within a chunk where a decision falls.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
from mujoco import rollout

from inerter.errors import NumericalError
from inerter.motions.base import GroundMotion
from inerter.multibody.switching import (STATE_SPEC, IdleRule, Pawl, SwitchedModel, SwitchLog, constraint_jacobian,
                                         pawl_track)

__all__ = ["LOCK_CHUNK_STEPS", "LOCK_MAP_TOLERANCE", "RELEASE_FLOOR", "SLIP_FLOOR", "LockRules", "LockStepper",
           "check_lock_torques", "lock_torque_map", "project_impact", "steps_to_crossing"]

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


@dataclasses.dataclass(frozen=True)
class LockRules:
    """The clutch locks' decisions, on numbers alone: which lock lets go, which take hold,
    which of a chunk's states call for a decision, and how long the next chunk runs.

    Torques are those each lock transmits in its chain's sense [N m] (negative: the chain
    overruns the pinion), slips the slip rate s = sense (w_pinion - w_1) [rad/s].

    Attributes:
        slip_floor: a free lock takes hold only above this slip rate [rad/s]
            (`Multibody.slip_floor`).
        torque_scale: the run's torque scale [N m] (`Multibody.lock_torque_scale`): a lock
            lets go below -RELEASE_FLOOR of it.
    """

    slip_floor: float
    torque_scale: float

    @property
    def release_below(self) -> float:
        """A lock lets go where its torque is below this [N m]."""
        return -RELEASE_FLOOR * self.torque_scale

    def release(self, active: list[bool], torques: list[float], held: list[bool]) -> tuple[int, float]:
        """The lock that lets go next, of those `active` and not `held` (by a brake that
        takes its torque): the one whose torque (n_lock,) [N m] is the most negative below
        `release_below`. Returns (its index, its torque [N m]), (-1, `release_below`) if none.
        A lock's torque depends on the others', so they are released one at a time."""
        worst, which = self.release_below, -1
        for i in range(len(active)):
            if active[i] and not held[i] and torques[i] < worst:
                worst, which = torques[i], i
        return which, worst

    def engage(self, active: list[bool], released: list[bool], slip: list[float], before: list[float]) -> list[int]:
        """The free locks that take hold: not `released` at this decision, their slip
        (n_lock,) [rad/s] above the floor and above `before`, its value at the decision
        before (it crossed zero from below: the pinion catches up with the chain)."""
        return [i for i in range(len(active))
                if not active[i] and not released[i] and slip[i] > self.slip_floor and slip[i] > before[i]]

    def decision_rows(self, active: list[bool], slip: np.ndarray, before: list[float], torque: np.ndarray,
                      generators: np.ndarray | None = None) -> np.ndarray:
        """Which of a chunk's m states call for a decision, (m,) bool: a free lock's slip
        (m, n_lock) [rad/s] rising (from `before` at the chunk's start) above the floor, a
        lock's torque (m, n_lock) [N m] (from the map) within LOCK_MAP_TOLERANCE of the
        release floor, or, where `generators` (m,) bool is given, an idle generator to switch."""
        on_now = np.array(active, dtype=bool)
        rising = slip > np.vstack([np.array(before)[None], slip[:-1]])
        call = np.any(~on_now & (slip > self.slip_floor) & rising, axis=1)
        if on_now.any():
            call |= np.any(on_now & (torque < (LOCK_MAP_TOLERANCE - RELEASE_FLOOR) * self.torque_scale), axis=1)
        if generators is not None:
            call |= generators
        return call

    def next_chunk(self, *, switched: bool, done: int, quiet: int, active: list[bool], torque: np.ndarray,
                   slip: np.ndarray, speeds: np.ndarray) -> int:
        """Steps of the next chunk after one that ran `done` steps: 1 where its decision
        switched after a single step; else to just past the next crossing foreseen from its
        last two states ((2, .) each: `torque` [N m] and `slip` [rad/s] (2, n_lock), the
        gated pinions' `speeds` [rad/s]) and at most twice the `quiet` steps since the last
        switch, so few steps are run twice."""
        if switched and done == 1:
            return 1
        free = ~np.array(active, dtype=bool)
        return min(2 * quiet + 16, LOCK_CHUNK_STEPS,
                   steps_to_crossing([torque[:, ~free], slip[:, free] - self.slip_floor, speeds]))


def steps_to_crossing(pairs: list[np.ndarray]) -> int:
    """Steps until the first of the quantities whose last two values are given ((2, n)
    each: lock torques, free locks' slip above the floor, gated pinions' speeds) would
    cross zero at its last rate, and a little more, within 16 and LOCK_CHUNK_STEPS."""
    steps = [float(LOCK_CHUNK_STEPS)]
    for pair in pairs:
        if len(pair) < 2 or not pair.shape[1]:
            continue
        now, rate = pair[-1], pair[-1] - pair[-2]
        closing = now * rate < 0.0
        if closing.any():
            steps.append(float(np.min(np.abs(now[closing] / rate[closing]))))
    return int(np.clip(min(steps) * 1.1 + 4, min(16, LOCK_CHUNK_STEPS), LOCK_CHUNK_STEPS))


def check_lock_torques(predicted: np.ndarray, solved: np.ndarray, scale: float) -> None:
    """Raises NumericalError where the torques a decision solves for, (n_on,) [N m] for the
    locks that are on, differ from those the chunk's affine map predicted (`lock_torque_map`)
    by more than LOCK_MAP_TOLERANCE of `scale` [N m] (the run's: `Multibody.lock_torque_scale`):
    the mechanism was not linear between decisions."""
    worst = float(np.max(np.abs(predicted - solved), initial=0.0))
    if worst > LOCK_MAP_TOLERANCE * scale:
        raise NumericalError(f"the clutch locks' torques departed from their affine map by {worst / scale:.2e} of "
                             f"their scale (more than {LOCK_MAP_TOLERANCE:g}); report this as a bug, and run with "
                             "`clutch='viscous'` meanwhile")


def project_impact(model: mujoco.MjModel, data: mujoco.MjData, row: int) -> float:
    """Removes the velocity of equality row `row` (a lock just engaged) in the mass metric,
    keeping every other equality row's velocity: the plastic impact
    q' -= M^-1 J^T (J M^-1 J^T)^-1 r, J the equality rows (ne, nv), r = (0, .., J_row q',
    .., 0) [rad/s]. Needs `mj_forward` done with the lock on. Returns the kinetic energy it
    takes [J] (>= 0)."""
    ne = int(data.ne)
    jac = np.ascontiguousarray(constraint_jacobian(model, data)[:ne])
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


def lock_torque_map(model: mujoco.MjModel, data: mujoco.MjData, state: np.ndarray, first_row: int,
                    signs: np.ndarray):
    """The active locks' torques as an affine function of the state, for the switched
    state now set on `model` and `data` (locks, generators, offsets): returns
    f(qpos (m, nq), qvel (m, nv), ag (m,)) -> (m, n_lock) [N m], the torque in each
    chain's sense (-sign f, f the lock's `efc_force`; 0 for a lock that is off, `signs`
    0). From `mj_forward` at `state` and at a unit step of each coordinate: exact for
    this linear mechanism (checked at every decision, `check_lock_torques`)."""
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


class LockStepper:
    """One run with clutch locks, idle generators and ratchet pawls decided on the state at
    the end of every step, as a loop of `mj_forward` and `mj_RungeKutta(model, data, 4)`
    (the steps of `mj_step` under RK4) would, on the run's own model (`run`).

    At each step end (and at the start), `decide`:

    - release (`LockRules.release`): a lock whose transmitted torque in the chain's sense,
      -sense f (f its `efc_force`; J = [+1 on the pinion, -1 on gearwheel 1]), is below
      -RELEASE_FLOOR of the torque scale lets go (the chain overruns the pinion), one at a
      time, the most negative first, solving again after each.
    - engage (`LockRules.engage`): a free lock (not released at this step) whose slip rate
      in the chain's sense, s = sense (w_pinion - w_1), is above the slip floor and grows
      (it crossed zero from below: the pinion catches up with the chain) locks. Its offset
      `eq_data[e, 0]` is rewritten to the shafts' relative angle, so the lock starts where
      the shafts are, and the velocities are projected onto the locked motion in the mass
      metric, keeping every other equality's constraint velocity (a plastic impact of the
      O(h) slip rate left at the step end: `project_impact`); the kinetic energy this takes
      is the impact loss.
    - idle generators by `gating` (DIRECTION: on the state as projected). Under
      CLUTCH_FREE a locked chain's brake is off, but before its lock lets go the brake is
      tried fully on: if the braked chain would then still need the lock's torque, the
      brake takes the share of its damping (linear in it) that leaves the lock no torque,
      and the chain rides with the pinion on its brake alone (the sliding motion, with the
      clutch on the edge of release, about which a brake switched fully on at each release
      chatters at every step, with an impact at each: the balance then misses 2.4e-2 of the
      energy at tau_g = 0.01 T0, measured);
    - ratchet pawls (viscous, as in `step_switched`) on the positions.

    Between decisions the model runs in chunks of `mujoco.rollout` with everything switched
    held. While nothing switches the mechanism is linear (constant inertia; linear springs,
    dampers and joint equalities; constant constraint impedance), so a lock's torque is an
    affine function of the state and the shaker's control (`lock_torque_map`). At each of a
    chunk's states that may call for a decision (`LockRules.decision_rows`) the decisions
    are taken, in turn; where one switches something, the chunk is cut there and the next
    starts from the state as switched. Each decision checks the torques it solves for
    against the map's. With ratchets (their clutches' one-sided force limits are not
    linear), and while decisions switch step after step, every step is decided. Chunks run
    to just past the next crossing foreseen and at most twice the steps since the last
    switch (`LockRules.next_chunk`), so few steps are run twice (1.1x on the compliant
    three-stage pair, where mesh ringing switches a generator every 20 steps). The states
    are those of the loop, to 2e-6 of their peaks (the release floor).

    At the start, a lock is on where its two shafts turn together (at rest: all).
    """

    def __init__(self, run: SwitchedModel, motion: GroundMotion, n_steps: int, data: mujoco.MjData) -> None:
        body, parts, model = run.mechanism, run.parts, run.model
        self.run, self.model, self.data, self.n_steps = run, model, data, n_steps
        self.locks, self.ratchets, self.idle = parts.locks, parts.ratchets, parts.idle_generators
        n_lock = len(self.locks)
        self.eq = [lock.equality for lock in self.locks]
        self.first_row = model.neq - n_lock  # the locks are the last equalities, every other one is always on
        if self.eq != list(range(self.first_row, model.neq)) or not np.all(model.eq_active0[:self.first_row]):
            raise NumericalError("the clutch locks are not the last equalities; report this as a bug")
        self.sense = [lock.sense for lock in self.locks]
        self.shafts = [(lock.sense, lock.pinion_dof, lock.gear_dof) for lock in self.locks]
        self.controls = body.controls(motion, n_steps)
        self.ag = self.controls[:, 0].tolist()
        self.rules = LockRules(body.slip_floor(motion), body.lock_torque_scale(motion))
        self.states = np.empty((n_steps, mujoco.mj_stateSize(model, STATE_SPEC)))
        mujoco.mj_setState(model, data, body.initial_state(), STATE_SPEC)
        qpos, qvel = data.qpos, data.qvel
        self.gates = np.empty((n_steps, len(self.idle)))
        self.pawls = [Pawl(True, 0.0, 0.0) for _ in self.ratchets]
        self.seated_log = np.empty((n_steps, len(self.pawls)), dtype=bool)
        self.locks_on = np.empty((n_steps + 1, n_lock), dtype=bool)
        self.offsets = np.empty((n_steps + 1, n_lock))
        self.losses = np.zeros((n_steps + 1, n_lock))
        self.slip = [lock.sense * (qvel[lock.pinion_dof] - qvel[lock.gear_dof]) for lock in self.locks]
        self.active = [bool(abs(x) <= self.rules.slip_floor) for x in self.slip]
        for i, lock in enumerate(self.locks):
            model.eq_data[lock.equality, 0] = qpos[lock.pinion_qpos] - qpos[lock.gear_qpos]
            data.eq_active[lock.equality] = self.active[i]
        self.direction = parts.idle_rule is IdleRule.DIRECTION
        # CLUTCH_FREE: the generator of lock i, brake[i] (-1: none, or DIRECTION)
        self.brake = [-1] * n_lock
        if not self.direction:
            for j, g in enumerate(self.idle):
                if g.lock >= 0:
                    self.brake[g.lock] = j
        self.on = self.wanted_generators()
        run.set_generators(self.on)
        run.seat_pawls([p.seated for p in self.pawls])

    def lock_torques(self) -> list[float]:
        """Torque each active lock transmits in its chain's sense [N m] (0 if off), as the
        last `mj_forward` solved it."""
        out, row, efc_force = [0.0] * len(self.locks), self.first_row, self.data.efc_force
        for i in range(len(self.locks)):
            if self.active[i]:
                out[i] = -self.sense[i] * float(efc_force[row])
                row += 1
        return out

    def wanted_generators(self) -> list[bool]:
        """`gating` on the run's velocities now (CLUTCH_FREE: a locked clutch's brake off,
        until the lock would let go without it)."""
        out, qvel = [], self.data.qvel
        for g in self.idle:
            if self.direction:
                out.append(bool(g.sense * qvel[g.pinion_dof] < 0.0))
            elif g.lock >= 0:
                out.append(not self.active[g.lock])
            else:
                out.append(bool(g.sense * (qvel[g.pinion_dof] - qvel[g.gear_dof]) <= 0.0))
        return out

    def decide(self, k: int, predicted: np.ndarray | None = None) -> bool:
        """The decisions at the end of step k (k = 0: the start) on `data`, which holds the
        state after step k, recorded; `predicted`: the active locks' torques [N m] the
        chunk's map gave for this state, to check. Returns whether anything switched."""
        model, data, rules, active = self.model, self.data, self.rules, self.active
        qpos, qvel, forward = data.qpos, data.qvel, mujoco.mj_forward
        n_lock = len(self.locks)
        switched = False
        if k and self.ratchets:
            for i, (ratchet, pawl) in enumerate(zip(self.ratchets, self.pawls)):
                seated, memory = pawl_track(qpos[None], ratchet, pawl)
                switched |= bool(seated[0]) != pawl.seated
                self.pawls[i] = Pawl(bool(seated[0]), *memory(0))
            if switched:
                self.run.seat_pawls([p.seated for p in self.pawls])
        data.ctrl[0] = self.ag[min(k, self.n_steps - 1)]
        wanted = self.wanted_generators()
        if wanted != self.on:
            self.on = wanted
            self.run.set_generators(self.on)
            switched = True
        forward(model, data)
        if predicted is not None and not switched:
            mask = np.array(active, dtype=bool)
            check_lock_torques(predicted[mask], np.array(self.lock_torques())[mask], rules.torque_scale)
        before = self.slip
        self.slip = [s_ * float(qvel[p] - qvel[g]) for s_, p, g in self.shafts]
        released = [False] * n_lock
        held = [False] * n_lock
        while True in active:  # releases, one at a time, the most negative torque first
            which, worst = rules.release(active, self.lock_torques(), held)
            if which < 0:
                break
            switched = True
            g = self.brake[which]
            if g >= 0 and not self.on[g]:  # CLUTCH_FREE: the brake, fully on, may hold the chain back
                self.on[g] = 1.0
                self.run.set_generators(self.on)
                forward(model, data)
                braked = self.lock_torques()[which]
                if braked >= 0.0:  # it does: the share of it that leaves the clutch no torque
                    self.on[g] = worst / (worst - braked)
                    held[which] = True
                    self.run.set_generators(self.on)
                    forward(model, data)
                continue
            active[which] = False  # nothing holds the chain back: the lock lets go
            released[which] = True
            data.eq_active[self.eq[which]] = 0
            forward(model, data)
        engaged = rules.engage(active, released, self.slip, before)
        if engaged:
            switched = True
            for i in engaged:
                lock = self.locks[i]
                model.eq_data[lock.equality, 0] = qpos[lock.pinion_qpos] - qpos[lock.gear_qpos]
                active[i] = True
                data.eq_active[lock.equality] = 1
                if self.brake[i] >= 0:  # CLUTCH_FREE: the clutch is no longer free
                    self.on[self.brake[i]] = 0.0
            self.run.set_generators(self.on)
            forward(model, data)
            for i in engaged:
                self.losses[k, i] = project_impact(model, data, self.first_row + sum(active[:i]))
                forward(model, data)
            if self.direction:  # DIRECTION: on the projected velocities
                wanted = self.wanted_generators()
                if wanted != self.on:
                    self.on = wanted
                    self.run.set_generators(self.on)
                    forward(model, data)
        self.locks_on[k] = active
        self.offsets[k] = model.eq_data[self.eq, 0]
        if k:
            mujoco.mj_getState(model, data, self.states[k - 1], STATE_SPEC)
        if k < self.n_steps:
            self.gates[k] = self.on
            self.seated_log[k] = [p.seated for p in self.pawls]
        return switched

    def step(self, bar) -> tuple[np.ndarray, SwitchLog]:
        """Runs the `n_steps` steps: the states after each step, with the end-of-step
        decisions applied (the states the next step starts from), (n_steps, nstate), and the
        `SwitchLog`; `bar` a progress bar (tqdm) to update."""
        model, data, rules, n_steps = self.model, self.data, self.rules, self.n_steps
        nq, nv = model.nq, model.nv
        pos, vel = slice(1, 1 + nq), slice(1 + nq, 1 + nq + nv)
        pinion_dofs, gear_dofs = [lock.pinion_dof for lock in self.locks], [lock.gear_dof for lock in self.locks]
        gated = [g.pinion_dof for g in self.idle]  # DIRECTION: switched where these pinions reverse
        lock_sense = np.array(self.sense)
        n_lock = len(self.locks)
        spec = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_EQ_ACTIVE
        start = np.empty(self.states.shape[1])
        maps: dict = {}  # the torque maps of the switched states met so far
        runner = rollout.Rollout(nthread=0)
        try:
            self.decide(0)
            k, chunk, quiet = 0, 1, 0
            while k < n_steps:
                if self.ratchets or chunk == 1:
                    mujoco.mj_RungeKutta(model, data, 4)
                    k += 1
                    chunk = 1 if (self.decide(k) or self.ratchets) else min(16, LOCK_CHUNK_STEPS)
                    bar.update(1)
                    continue
                m = min(chunk, n_steps - k)
                mujoco.mj_getState(model, data, start, STATE_SPEC)
                active = self.active
                key = (tuple(active), tuple(self.on), tuple(self.offsets[k]))
                if key not in maps:
                    maps[key] = lock_torque_map(model, data, start, self.first_row, lock_sense * active)
                torque_map = maps[key]
                inputs = np.hstack([self.controls[k:k + m], np.broadcast_to(data.eq_active, (m, model.neq))])
                out, _ = runner.rollout(model, data, start, inputs[None], control_spec=spec,
                                        initial_warmstart=data.qacc_warmstart.copy())
                out = out[0]
                # what the decisions would find at each state of the chunk, nothing switched since its start
                v = out[:, vel]
                s = lock_sense * (v[:, pinion_dofs] - v[:, gear_dofs])
                on_now = np.array(active, dtype=bool)
                a_next = self.controls[np.minimum(np.arange(k + 1, k + m + 1), n_steps - 1), 0]
                torque = torque_map(out[:, pos], v, a_next)
                generators = None
                if self.idle:
                    generators = np.any(self.run.parts.gating(v, np.broadcast_to(on_now, (m, n_lock)))
                                        != np.array(self.on), axis=1)
                call = rules.decision_rows(active, s, self.slip, torque, generators)
                # decide at each such state in turn, and at the chunk's last: a decision that
                # switches nothing leaves the chunk's later states as they are
                done, switched = 0, False
                for c in np.flatnonzero(call[:-1]).tolist() + [m - 1]:
                    self.states[k + done:k + c] = out[done:c]
                    self.gates[k + 1 + done:k + 1 + c] = self.on
                    self.locks_on[k + 1 + done:k + 1 + c] = active
                    self.offsets[k + 1 + done:k + 1 + c] = self.offsets[k]
                    if c:
                        self.slip = s[c - 1].tolist()
                    mujoco.mj_setState(model, data, out[c], STATE_SPEC)
                    switched = self.decide(k + 1 + c, torque[c] if on_now.any() else None)
                    done = c + 1
                    if switched:
                        break
                k += done
                bar.update(done)
                quiet = 0 if switched else quiet + done  # steps since the last decision that switched
                last = slice(max(done - 2, 0), done)
                speeds = v[last][:, gated] if self.direction else v[last][:, :0]
                chunk = rules.next_chunk(switched=switched, done=done, quiet=quiet, active=self.active,
                                         torque=torque[last], slip=s[last], speeds=speeds)
        finally:
            runner.close()
        return self.states, SwitchLog(self.run.harvest(self.states, self.gates), self.gates, self.seated_log,
                                      self.locks_on, self.offsets, self.losses)

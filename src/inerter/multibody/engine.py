"""The MuJoCo engine: the multibody model of the hardware, shaken by its base.

`simulate_mujoco(hardware, motion)` compiles the model of `inerter.multibody.mjcf`, steps it with
`mujoco.rollout` (no Python in the loop) or, where one-way clutches are switched locks
(`ClutchModel.LOCK`, the default), in chunks of `mujoco.rollout` between the steps where
the locks' decisions fall (`inerter.multibody.locks.LockStepper`), and measures every output from
the multibody state: u and uf from their joints, the total acceleration from the storey's
absolute acceleration, F1 from the constraint force the rack-pinion mesh puts on the storey.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import mujoco
import numpy as np
import scipy.linalg
from tqdm import tqdm

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import ClutchKind, FrameKind, GeneratorMode, Hardware
from inerter.multibody.mjcf import (SAMPLES_PER_MESH_PERIOD, GearMesh, Idealisation, SolverSettings, choose_settings,
                          compile_model, locked_clutches, mesh_modes)
from inerter.motions.records import Record
from inerter.motions.base import GroundMotion
from inerter.multibody.locks import SLIP_FLOOR, LockStepper
from inerter.multibody.switching import (STATE_SPEC, Contact, IdleGenerator, check_run, model_contacts, rest_state, IdleRule, Lock, Ratchet, SwitchedModel, SwitchedParts,
                                         SwitchLog, constraint_jacobian, step_plain, step_switched)
from inerter.sampling import default_duration, multibody_output_step, multibody_steps
from inerter.response import Channel, Engine, Response

__all__ = ["EnergyBalance", "IdleRule", "Multibody", "measured_sigma", "quiet_worker", "simulate_mujoco"]

# The fewest steps per storey period T0 accepted (RK4: 0.4 % off in peak u at 20 on the Fig. 4
# storey, 7 % at 10; the default takes 2000); and a step may not be longer than a record's.
MIN_STEPS_PER_PERIOD = 20
# Largest mesh violation accepted, as rim travel per peak rack travel.
MESH_TOLERANCE = 1e-4
# Largest energy residual accepted (`Multibody.energy_balance`), as a fraction of the
# energy held and taken: a run beyond it is an error. Measured under a Ricker pulse
# (ap = 0.5 g, Tp = T0) at the default steps, clutch locks: 3.1e-5 for the braked Fig. 4
# pair and 2.8e-5 for the braked three-stage pair on a frame (idle generators switched at
# step ends), 8e-7 or less without them, 2.3e-7 or less with compliant meshes; the pair with
# 48-tooth ratchets (viscous, every engagement an impact the quadrature of the clutch's
# power follows to 2 %) 7e-3. A bare storey under the first-order implicitfast at T0/40
# gives 8e-2 (tested), and the braked pair at 10 times its default step 2.7e-3.
ENERGY_TOLERANCE = 1e-2
@dataclasses.dataclass(frozen=True, eq=False)
class Multibody:
    """A compiled model of one hardware description, with its joint addresses.

    The compiled `model` is never changed: a run that switches idle generators, ratchet
    pawls or clutch locks does so on its own copy of it, so runs that share a Multibody (in
    threads, one after the other) do not interfere.
    """

    hardware: Hardware
    settings: SolverSettings
    idealisation: Idealisation
    model: mujoco.MjModel
    idle_rule: IdleRule = IdleRule.DIRECTION
    gear_mesh: GearMesh = GearMesh.RIGID

    @classmethod
    def build(cls, hardware: Hardware, settings: SolverSettings, idealisation: Idealisation,
              idle_rule: IdleRule = IdleRule.DIRECTION, gear_mesh: GearMesh = GearMesh.RIGID) -> "Multibody":
        model = compile_model(hardware, settings, idealisation=idealisation, gear_mesh=gear_mesh)
        return cls(hardware, settings, idealisation, model, idle_rule, gear_mesh)

    def simulate(self, motion: GroundMotion, *, duration: float | None = None, dt: float | None = None,
                 progress: bool = False) -> Response:
        """The response to `motion` from rest (see `simulate_mujoco` for the arguments)."""
        h = self.model.opt.timestep
        if h > self.hardware.T0 / MIN_STEPS_PER_PERIOD:
            raise InputError(f"timestep = {h:g} s: resolves the storey period T0 = {self.hardware.T0:g} s with "
                             f"{self.hardware.T0 / h:.3g} steps; the multibody engine needs {MIN_STEPS_PER_PERIOD} or "
                             f"more (timestep <= {self.hardware.T0 / MIN_STEPS_PER_PERIOD:.3g} s; the default is "
                             f"{choose_settings(self.hardware, max_step=motion.max_step).timestep:.3g} s)")
        if isinstance(motion, Record) and h > motion.time_step * (1.0 + 1e-9):
            raise InputError(f"timestep = {h:g} s: longer than the record's step {motion.time_step:g} s, so it would "
                             f"skip samples of the motion that shakes it; give a timestep <= {motion.time_step:g} s")
        if duration is None:
            duration = default_duration(self.hardware, motion)
        if not (math.isfinite(duration) and duration > 0.0):
            raise InputError(f"duration = {duration!r}: must be a finite number > 0 s")
        if dt is None:
            dt = self.output_step()
        if not (math.isfinite(dt) and dt > 0.0):
            raise InputError(f"dt = {dt!r}: must be a finite number > 0 s")
        n_steps, stride = multibody_steps(duration, dt, h)
        if n_steps == 0:
            raise InputError(f"dt = {dt:g} s: longer than the duration {duration:g} s")
        states, switching = self.step_with_harvest(motion, n_steps, progress=progress)
        balance = self.energy_balance(motion, states, switching)
        response = self.measure(motion, states, stride=stride, switching=switching, balance=balance)
        balance.check(self.model.opt.timestep)  # after the meshes' check in `measure`
        return response

    def measure(self, motion: GroundMotion, states: np.ndarray, *, stride: int = 1,
                switching: "SwitchLog | None" = None, balance: "EnergyBalance | None" = None) -> Response:
        """The Response measured from a run's states, (n_steps, nstate) as `step_with_harvest`
        returns them with its `switching`, at t = 0 and every `stride`-th state: u and uf
        from their joints, accelerations and constraint forces from `mj_forward` on each
        sample with what was switched during the step it starts, tooth, shaft and clutch
        loads, the energy residual of `balance` (`energy_balance`). Checks the mesh
        constraints' violation (MESH_TOLERANCE)."""
        return _outputs(self, motion, states, stride, switching, balance)

    def output_step(self) -> float:
        """The default output step [s]: about T0/200 (with compliant meshes, a tenth of the
        fastest mesh period, so the peaks of their ringing are sampled), in whole timesteps."""
        h = self.model.opt.timestep
        springs = mesh_modes(self.hardware, only_backlash=self.gear_mesh is not GearMesh.COMPLIANT)
        if springs:  # sample the meshes' ringing, not just the storey
            fastest = min(m.period for m in springs) / SAMPLES_PER_MESH_PERIOD
            return multibody_output_step(self.hardware, h, shortest=fastest)
        return multibody_output_step(self.hardware, h)

    def qpos(self, joint: str) -> int:
        return int(self.model.joint(joint).qposadr[0])

    def dof(self, joint: str) -> int:
        return int(self.model.joint(joint).dofadr[0])

    @property
    def flexible(self) -> bool:
        return self.hardware.frame.kind is FrameKind.FLEXIBLE

    @property
    def shaft_joints(self) -> list[str]:
        return [f"{c.name}_theta{j + 1}" for c in self.hardware.chains for j in range(len(c.stages))]

    @property
    def clutches(self) -> list:
        """The chains with one-way clutches."""
        return [c for c in self.hardware.chains if c.clutch is ClutchKind.ONE_WAY]

    def initial_state(self) -> np.ndarray:
        return rest_state(self.model)

    def controls(self, motion: GroundMotion, n_steps: int) -> np.ndarray:
        """Controls, (n_steps, nu): the shaker's is ag at the middle of each step [m/s^2], the
        best constant over a step; the clutches take none (zeros)."""
        h = self.model.opt.timestep
        controls = np.zeros((n_steps, self.model.nu))
        controls[:, 0] = motion.acceleration((np.arange(n_steps) + 0.5) * h)
        return controls

    @functools.cached_property
    def idle_generators(self) -> list[IdleGenerator]:
        """The chains' `idle` generators, in chain order."""
        out = []
        for chain in self.clutches:
            if chain.generator is GeneratorMode.IDLE:
                dofs = np.array([self.dof(f"{chain.name}_theta{j + 1}") for j in range(len(chain.stages))])
                damping = np.array([s.generator_damping for s in chain.stages])
                sense = chain.sense.sign
                locked = [c.name for c in locked_clutches(self.hardware, self.settings.clutch)]
                out.append(IdleGenerator(self.dof(f"{chain.name}_pinion"), self.dof(f"{chain.name}_theta1"), sense,
                                         dofs, damping, locked.index(chain.name) if chain.name in locked else -1))
        return out

    @functools.cached_property
    def locks(self) -> list[Lock]:
        """The chains' locking one-way clutches (`ClutchModel.LOCK`: every sprag, no
        ratchet), in chain order; the engine switches them (`inerter.multibody.locks.LockStepper`)."""
        out = []
        for chain in locked_clutches(self.hardware, self.settings.clutch):
            c = chain.name
            out.append(Lock(int(self.model.equality(f"{c}_clutch").id), self.qpos(f"{c}_pinion"),
                            self.qpos(f"{c}_theta1"), self.dof(f"{c}_pinion"), self.dof(f"{c}_theta1"),
                            chain.sense.sign))
        return out

    @functools.cached_property
    def contacts(self) -> list[Contact]:
        """The meshes with backlash (a spring tendon with a dead band), in chain order."""
        return model_contacts(self.model)

    @functools.cached_property
    def parts(self) -> SwitchedParts:
        """What a run switches, indexed in the model once: idle generators, ratchets, locks,
        the dampers of meshes with backlash."""
        return SwitchedParts(tuple(self.idle_generators), tuple(self.ratchets), tuple(self.locks), self.idle_rule,
                             tuple(self.contacts))

    def gating(self, qvel: np.ndarray, locked: np.ndarray | None = None) -> np.ndarray:
        """Whether each idle generator is on for velocities `qvel`, (..., nv) -> (..., n_idle)
        (`SwitchedParts.gating`)."""
        return self.parts.gating(qvel, locked)

    def step(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData | None = None) -> np.ndarray:
        """The states after each of `n_steps` steps from rest, (n_steps, nstate).

        The model steps in chunks of `mujoco.rollout`, switched between them on the run's
        own copy of the model (`inerter.multibody.switching`, `inerter.multibody.locks`). Idle generators are decided on
        the state at the start of each step (an error of order h).
        """
        return self.step_with_harvest(motion, n_steps, data)[0]

    def step_with_harvest(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData | None = None, *,
                          progress: bool = False):
        """`step`, and the record of what was switched (`SwitchLog`, None without idle
        generators, ratchets or clutch locks). With `progress`, a bar on stderr for runs
        longer than 2 s (none when stderr is not a terminal)."""
        data = mujoco.MjData(self.model) if data is None else data
        switching = None
        with tqdm(total=n_steps, unit="step", unit_scale=True, desc="multibody", delay=2.0, leave=False,
                  disable=None if progress else True) as bar:
            run = SwitchedModel(self)
            if self.locks:
                states, switching = LockStepper(run, motion, n_steps, data).step(bar)
            elif self.idle_generators or self.ratchets or self.contacts:
                states, switching = step_switched(run, motion, n_steps, data, bar)
            else:
                states = step_plain(run, motion, n_steps, data, bar)
        self.check_states(data, states)
        return states, switching

    @functools.cached_property
    def ratchets(self) -> list[Ratchet]:
        """The chains' ratchet clutches, in chain order."""
        out = []
        for chain in self.clutches:
            if chain.ratchet_teeth is not None:
                act = self.model.actuator(f"{chain.name}_clutch").id
                sense = chain.sense.sign
                out.append(Ratchet(act, self.qpos(f"{chain.name}_pinion"), self.qpos(f"{chain.name}_theta1"), sense,
                                   2.0 * math.pi / chain.ratchet_teeth, float(self.model.actuator_biasprm[act, 2]),
                                   self.dof(f"{chain.name}_pinion"), self.dof(f"{chain.name}_theta1")))
        return out

    def check_states(self, data: mujoco.MjData, states: np.ndarray) -> None:
        """Raises NumericalError if MuJoCo warned or the states are not finite (`check_run`)."""
        check_run(self.model, data, states)

    def energy_balance(self, motion: GroundMotion, states: np.ndarray, switching: "SwitchLog | None" = None,
                       ) -> "EnergyBalance":
        """The energy balance of a run from rest, after each step: the residual E(t) - E(0)
        + D(t) - W(t), which is zero for exact mechanics.

        In the base's frame: E is the kinetic energy of the motion relative to the base,
        1/2 v' M v' (M the inertia matrix without the base, constant for this mechanism:
        every part turns about its own axis) plus the springs' (joints, mesh tendons); W is
        the work of the ground motion's inertia forces, -a_b M_b.(q - q0) a step at a time
        (a_b the base's acceleration over the step); D is what the dampers, idle
        generators, mesh dampers and viscous clutches took, by the trapezoidal rule on each
        step's end states, with what was switched during the step, and the impact losses of
        the clutch locks' engagements (`SwitchLog.impact_losses`, the kinetic energy each
        velocity projection took; a locked clutch itself takes no power). What the soft mesh
        constraints and locks hold and lose is not in E nor D: it is part of the residual.
        `states` and `switching` as `step_with_harvest` returns them.
        """
        model, h = self.model, self.model.opt.timestep
        if model.nq != model.nv:
            raise NumericalError("the energy balance needs one position per velocity; report this as a bug")
        nq = model.nq
        start = self.initial_state()[None]  # the rest state, then the states after each step
        q = np.concatenate([start[:, 1:1 + nq], states[:, 1:1 + nq]])
        v = np.concatenate([start[:, 1 + nq:1 + 2 * nq], states[:, 1 + nq:1 + 2 * nq]])
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        inertia = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, inertia)
        base = self.dof("base")
        rest = np.delete(np.arange(model.nv), base)
        m_oo, m_bo = inertia[np.ix_(rest, rest)], inertia[base, rest]
        kinetic = 0.5 * np.sum((v[:, rest] @ m_oo) * v[:, rest], axis=1)
        stiff = model.jnt_stiffness  # every joint has one dof here
        spring = 0.5 * ((q - model.qpos_spring) ** 2) @ stiff
        jacobian = np.zeros((model.ntendon, model.nv))  # fixed tendons: sum of coef x joint, constant
        for t in range(model.ntendon):
            for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
                if model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT:
                    raise NumericalError("the energy balance needs fixed tendons; report this as a bug")
                jacobian[t, model.jnt_dofadr[model.wrap_objid[w]]] += model.wrap_prm[w]
        lengths = data.ten_length + (q - q[0]) @ jacobian.T
        speeds = v @ jacobian.T
        if model.ntendon:
            low, high = model.tendon_lengthspring[:, 0], model.tendon_lengthspring[:, 1]
            stretch = np.where(lengths < low, lengths - low, np.where(lengths > high, lengths - high, 0.0))
            spring = spring + 0.5 * (stretch**2) @ model.tendon_stiffness
        energy = kinetic + spring
        a_base = np.diff(v[:, base]) / h
        work = np.cumsum(-a_base * (np.diff(q[:, rest], axis=0) @ m_bo))
        # the dampers of each step: the model's, with idle generators switched as in the run
        n = len(states)
        damping = np.broadcast_to(model.dof_damping, (n, model.nv)).copy()
        for i, g in enumerate(self.idle_generators):
            damping[:, g.dofs] = switching.generators_on[:, i, None] * g.damping
        power = np.sum(damping * v[:-1] ** 2, axis=1), np.sum(damping * v[1:] ** 2, axis=1)
        if self.contacts:  # a backlash mesh's damper, as switched in the run
            tendon_damping = np.broadcast_to(model.tendon_damping, (n, model.ntendon)).copy()
            for i, c in enumerate(self.contacts):
                tendon_damping[:, c.tendon] = switching.contacts_on[:, i] * c.damping
            power = [p + np.sum(speeds[sl] ** 2 * tendon_damping, axis=1)
                     for p, sl in zip(power, (slice(0, -1), slice(1, None)))]
        else:
            power = [p + (speeds[sl] ** 2) @ model.tendon_damping for p, sl in zip(power, (slice(0, -1), slice(1, None)))]
        if np.any(model.dof_frictionloss):  # the bearings' drag
            power = [p + np.abs(v[sl]) @ model.dof_frictionloss for p, sl in zip(power, (slice(0, -1), slice(1, None)))]
        dissipated = 0.5 * h * (power[0] + power[1])  # per step
        for a in range(1, model.nu):  # the clutches (actuator 0 is the shaker, on the base)
            rate = np.full(n, model.actuator_biasprm[a, 2])
            for i, r in enumerate(self.ratchets):
                if r.actuator == a:
                    rate = np.where(switching.pawls_seated[:, i], r.rate, 0.0)
            tendon = int(model.actuator_trnid[a, 0])
            gear = model.actuator_gear[a, 0]
            ends = []
            for sl in (slice(0, -1), slice(1, None)):
                velocity = gear * speeds[sl, tendon]
                force = rate * velocity
                if model.actuator_forcelimited[a]:
                    force = np.clip(force, *model.actuator_forcerange[a])
                ends.append(-force * velocity)
            dissipated = dissipated + _clutch_quadrature(ends[0], ends[1], h)
        if switching is not None and switching.impact_losses.size:  # the locks' engagements, at each step's end
            dissipated = dissipated + switching.impact_losses[1:].sum(axis=1)
        dissipated = np.cumsum(dissipated)
        return EnergyBalance(energy[1:] - energy[0] + dissipated - work, energy[1:] + dissipated, dissipated)

    @property
    def _rack_radius(self) -> float:
        """The smallest rack pinion radius rho_1 of the one-way chains [m] (1 without any)."""
        return min((c.stages[0].pinion_radius for c in self.clutches), default=1.0)

    def slip_floor(self, motion: GroundMotion) -> float:
        """The slip rate a free lock must exceed to engage [rad/s]: SLIP_FLOOR of the
        pinions' speed scale, the ground's peak velocity ag_peak T0 / 2 pi over the
        smallest rack pinion radius rho_1."""
        return SLIP_FLOOR * float(motion.peak) * self.hardware.T0 / (2.0 * math.pi) / self._rack_radius

    def lock_torque_scale(self, motion: GroundMotion) -> float:
        """The torque scale of a lock [N m]: the storey's mass at the ground's peak
        acceleration on the smallest rack pinion radius rho_1 (what a lock transmits where
        the chains hold the storey back)."""
        return self.hardware.storey.mass * float(motion.peak) * self._rack_radius


def _clutch_quadrature(start: np.ndarray, end: np.ndarray, h: float) -> np.ndarray:
    """The energy a viscous clutch takes over each step [J], from its power at the step's
    two ends [W], (n,) each.

    Its rate b = I/h makes its slip relax within a step or two (an engagement is an
    impact), where the power falls geometrically: the integral of such a power is h times
    the logarithmic mean of its ends, exact for an exponential and, like the trapezoid,
    second order for a smooth power. Where an end is zero (the clutch free), the trapezoid.
    """
    both = (start > 0.0) & (end > 0.0) & (start != end)
    ratio = np.log(np.where(both, start, 1.0) / np.where(both, end, 1.0))
    logarithmic = np.where(both, (start - end) / np.where(both, ratio, 1.0), 0.0)
    return h * np.where(both, logarithmic, 0.5 * (start + end))


@dataclasses.dataclass(frozen=True, eq=False)
class EnergyBalance:
    """The energy balance of a multibody run (`Multibody.energy_balance`), after each step.

    Attributes:
        residual: E(t) - E(0) + D(t) - W(t) [J], (n_steps,).
        through: E(t) + D(t) [J], (n_steps,): the energy held and taken so far.
        dissipated: D(t) [J], (n_steps,): what dampers, generators and clutches took.
    """

    residual: np.ndarray
    through: np.ndarray
    dissipated: np.ndarray

    @property
    def relative(self) -> float:
        """The largest |residual| as a fraction of the largest energy held and taken [-]."""
        scale = float(np.max(self.through)) if len(self.through) else 0.0
        return float(np.max(np.abs(self.residual))) / scale if scale > 0.0 else 0.0

    def check(self, timestep: float) -> None:
        """Raises NumericalError if `relative` exceeds ENERGY_TOLERANCE."""
        if self.relative > ENERGY_TOLERANCE:
            raise NumericalError(
                f"the multibody run's energy balance is off by {self.relative:.2g} of the energy that passed "
                f"through it ({ENERGY_TOLERANCE:g} allowed): lower the timestep (now {timestep:g} s)")


def quiet_worker() -> None:
    """For a worker process (a process pool's initializer): MuJoCo neither logs to the
    working folder nor prints. A warning there still fails the run (`NumericalError`,
    naming the warnings), which the parent reports in its one line."""
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.logto_console = False
    config.set()


def simulate_mujoco(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    duration: float | None = None,
    dt: float | None = None,
    settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.HARDWARE,
    idle_rule: IdleRule = IdleRule.DIRECTION,
    gear_mesh: GearMesh = GearMesh.RIGID,
    progress: bool = False,
) -> Response:
    """The response of the multibody model.

    Args:
        hardware: the hardware description.
        motion: the ground motion (the shaker's acceleration).
        duration: simulated time [s]; by default the motion plus 3 T0 sqrt(1 + sigma).
        dt: output step [s], a whole multiple of the timestep; default about T0/200 (with
            compliant meshes, a tenth of the fastest mesh period, so the peaks of their
            ringing are sampled).
        settings: solver settings; by default `choose_settings(hardware)`. Their `clutch`
            (`ClutchModel`: LOCK, the default, or VISCOUS) is how one-way sprags are modelled.
        idealisation: HARDWARE (real masses) or PAPER (massless frame and shaft translation).
        idle_rule: how `idle` generators are switched.
        gear_mesh: rigid meshes (equality constraints) or compliant ones (mesh springs).
        progress: a progress bar on stderr for runs longer than 2 s (if it is a terminal).

    Returns:
        A Response with, besides u, v, total_acc and F1, the frame deflection uf, its rate,
        the support force kf uf + cf uf', each shaft's angle, speed and angular
        acceleration, and each mesh's tangential tooth force in `extra` (see `_outputs`).
    """
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh)
    body = Multibody.build(hardware, settings, idealisation, idle_rule, gear_mesh)
    return body.simulate(motion, duration=duration, dt=dt, progress=progress)


def _outputs(body: Multibody, motion: GroundMotion, states: np.ndarray, stride: int,
             switching: "SwitchLog | None" = None, balance: "EnergyBalance | None" = None) -> Response:
    """Measures the outputs at every `stride`-th state (and at t = 0)."""
    run = SwitchedModel(body)  # its model switched below, sample by sample, as during the steps
    model = run.model
    data = mujoco.MjData(model)
    samples = np.vstack([body.initial_state()[None], states[stride - 1::stride]])
    n = len(samples)
    t = samples[:, 0].copy()
    base, u = body.dof("base"), body.dof("u")
    qpos = samples[:, 1:1 + model.nq]
    qvel = samples[:, 1 + model.nq:1 + model.nq + model.nv]
    acc = np.empty((n, model.nv))
    qfrc = np.empty((n, model.nv))
    clutch_force = np.empty((n, model.nu))
    damping_used = np.empty((n, model.nv))
    ctrl = np.asarray(motion.acceleration(t), dtype=float)
    index = np.r_[0, np.arange(1, n) * stride]  # each sample's state: after that many steps
    lock_ids = [lock.equality for lock in body.locks]
    if body.locks:  # the locks as decided on each sample's state, as the next step ran
        locks_on = switching.locks_on[index]
        offsets = switching.lock_offsets[index]
        gates = body.gating(qvel, locks_on).astype(float)  # the last sample's (no step follows it)
        inside = index < len(states)
        gates[inside] = switching.generators_on[index[inside]]  # as decided with the locks
    else:
        gates = body.gating(qvel)  # the idle generators at each sample, as during the steps
    if body.ratchets:
        # the pawls in force for the step that starts at each sample
        seated = switching.pawls_seated[np.minimum(index, len(states) - 1)]
    n_eq = model.neq  # every equality here is one row (none where a lock is off); MuJoCo puts them first
    positions = np.zeros((n, n_eq))
    eq_force = np.zeros((n, n_eq))
    ten_length = np.zeros((n, model.ntendon))
    ten_velocity = np.zeros((n, model.ntendon))
    touching = body.parts.contact_shares(qpos, qvel, 0.0)  # 1 where a backlash mesh's teeth touch at the sample
    switched = ([gates] + ([seated] if body.ratchets else []) + ([locks_on, offsets] if body.locks else [])
                + ([touching] if body.contacts else []))
    change = np.zeros(n, dtype=bool)  # where what is switched differs from the sample before
    change[0] = True
    for column in switched:
        change[1:] |= np.any(column[1:] != column[:-1], axis=tuple(range(1, column.ndim)))
    ids = np.zeros(0, dtype=int)
    for k in range(n):
        mujoco.mj_setState(model, data, samples[k], STATE_SPEC)
        data.ctrl[0] = ctrl[k]
        if change[k]:  # the switched state of this sample's step, set only where it changes
            run.set_generators(gates[k])
            if body.ratchets:
                run.seat_pawls(seated[k])
            if body.locks:
                data.eq_active[lock_ids] = locks_on[k]
                model.eq_data[lock_ids, 0] = offsets[k]
            if body.contacts:
                run.set_contacts(touching[k])
            damping = model.dof_damping.copy()
        damping_used[k] = damping
        mujoco.mj_forward(model, data)
        acc[k] = data.qacc
        qfrc[k] = data.qfrc_constraint
        clutch_force[k] = data.actuator_force
        ne = int(data.ne)
        if change[k]:
            ids = data.efc_id[:ne].copy()  # the equality of each row: a lock that is off has none
            if not (np.all(data.efc_type[:ne] == mujoco.mjtConstraint.mjCNSTR_EQUALITY)
                    and np.array_equal(ids, np.flatnonzero(data.eq_active))):
                raise NumericalError("the constraint rows are not one per active equality, first; report this as a bug")
        positions[k, ids] = data.efc_pos[:ne]
        eq_force[k, ids] = data.efc_force[:ne]
        ten_length[k] = data.ten_length
        ten_velocity[k] = data.ten_velocity
    teeth = _tooth_forces(body, eq_force, ten_length, ten_velocity, touching)
    springs = {mode.name for mode in mesh_modes(body.hardware, only_backlash=body.gear_mesh is not GearMesh.COMPLIANT)}
    rack_springs = [chain.name for chain in body.hardware.chains if f"{chain.name}_mesh1" in springs]
    if body.gear_mesh is GearMesh.COMPLIANT:  # the rack meshes' springs push the storey back
        f1 = sum(teeth[f"{chain.name}_mesh1_force"] for chain in body.hardware.chains) + np.zeros(n)
    elif rack_springs:  # some rack meshes rigid (their constraint force on u), the others with backlash
        f1 = -qfrc[:, u] + sum(teeth[f"{name}_mesh1_force"] for name in rack_springs)
    else:
        f1 = -qfrc[:, u]  # eq 24/35: the mesh force the storey pushes into the chains
    meshes = np.setdiff1d(np.arange(n_eq), lock_ids)  # a lock's violation is its slip, not a mesh's
    violation = float(np.max(np.abs(positions[:, meshes]))) if meshes.size else 0.0
    hardware = body.hardware
    u_pos = qpos[:, body.qpos("u")]
    extra: list[Channel] = []

    def add(name: str, unit: str, description: str, values: np.ndarray) -> None:
        extra.append(Channel(name, unit, description, values))

    if body.flexible:
        uf = qpos[:, body.qpos("uf")]
        uf_rate = qvel[:, body.dof("uf")]
        add("uf", "m", "frame deflection (the support's travel relative to the ground)", uf)
        add("uf_rate", "m/s", "uf', the frame's deflection rate", uf_rate)
        add("uf_acc", "m/s^2", "uf'', the frame's deflection acceleration", acc[:, body.dof("uf")])
        add("support_force", "N", "kf uf + cf uf', the force in the frame (eq 33)",
            hardware.frame.stiffness * uf + hardware.frame.damping * uf_rate)
    for name in body.shaft_joints:
        add(name, "rad", f"angle of shaft {name}", qpos[:, body.qpos(name)])
        add(name.replace("theta", "omega"), "rad/s", f"angular speed of shaft {name}", qvel[:, body.dof(name)])
        add(name.replace("theta", "alpha"), "rad/s^2", f"angular acceleration of shaft {name}", acc[:, body.dof(name)])
        drag = float(model.dof_frictionloss[body.dof(name)])
        if drag > 0.0:  # its bearings' drag (hinge frictionloss, from stage.bearing_drag)
            add(name.replace("theta", "drag_power"), "W", f"power the bearings' drag of shaft {name} takes, "
                f"{drag:.6g} N m x |omega|", drag * np.abs(qvel[:, body.dof(name)]))
    for name, force in teeth.items():
        add(name, "N", "tangential tooth force at the pitch point of mesh " + name.removesuffix("_force")
            + ", positive when the driver pushes the driven pinion the way it turns for u' > 0", force)
    for i, contact in enumerate(body.contacts):  # the meshes with backlash
        mesh = model.tendon(contact.tendon).name
        delta = ten_length[:, contact.tendon]
        add(f"{mesh}_gap", "m", f"delta of mesh {mesh}: the driver's pitch travel less the driven's, in its play "
            f"while |delta| <= b/2 = {contact.half_gap:.4g} m", delta)
        add(f"{mesh}_contact", "-", f"which flank of mesh {mesh} carries load: +1, -1, or 0 in the gap",
            np.sign(delta) * touching[:, i])
        add(f"{mesh}_damping_power", "W", f"power the teeth's damping of mesh {mesh} takes while they touch "
            f"(c delta'^2, c = {contact.damping:.6g} N s/m from mesh_damping_ratio)",
            contact.damping * ten_velocity[:, contact.tendon] ** 2 * touching[:, i])
    locked_chains = [chain.name for chain in locked_clutches(hardware, body.settings.clutch)]
    for chain in body.clutches:
        sense = chain.sense.sign
        c = chain.name
        # Torque the pinion passes to gearwheel 1, positive in the chain's sense (>= 0): a
        # lock's constraint force (J = [+1 pinion, -1 gearwheel 1]), or the viscous actuator's.
        if c in locked_chains:
            i = locked_chains.index(c)
            torque = -sense * eq_force[:, lock_ids[i]]
            engaged = locks_on[:, i].astype(float)
        else:
            torque = -sense * clutch_force[:, model.actuator(f"{c}_clutch").id]
            engaged = (torque > 0.0).astype(float)
        add(f"{c}_pinion", "rad", f"angle of the clutch pinion of chain {c}", qpos[:, body.qpos(f"{c}_pinion")])
        add(f"{c}_pinion_omega", "rad/s", f"angular speed of the clutch pinion of chain {c}",
            qvel[:, body.dof(f"{c}_pinion")])
        add(f"{c}_pinion_alpha", "rad/s^2", f"angular acceleration of the clutch pinion of chain {c}",
            acc[:, body.dof(f"{c}_pinion")])
        add(f"{c}_clutch_torque", "N m", f"torque the pinion passes to gearwheel 1 of chain {c}, in its sense",
            torque)
        add(f"{c}_engaged", "-", f"1 where the clutch of chain {c} is engaged (locked, or transmitting torque), "
            "else 0", engaged)
        if chain.generator is not GeneratorMode.NONE:
            dofs = [body.dof(f"{c}_theta{j + 1}") for j in range(len(chain.stages))]
            power = np.sum(damping_used[:, dofs] * qvel[:, dofs] ** 2, axis=1)
            add(f"{c}_generator_on", "-", f"1 where the generator of chain {c} is on, else 0",
                (damping_used[:, dofs[-1]] > 0.0).astype(float))
            add(f"{c}_generator_power", "W", f"power the generator of chain {c} takes from its flywheel", power)
            if chain.generator is GeneratorMode.IDLE:
                i = [x for x in body.clutches if x.generator is GeneratorMode.IDLE].index(chain)
                energy = np.r_[0.0, switching.harvest[i][stride - 1::stride]]
            else:
                energy = _cumulative_trapezoid(power, t)
            add(f"{c}_harvested_energy", "J", f"energy the generator of chain {c} has taken", energy)
    if balance is not None:
        add("energy_residual", "J", "energy balance E - E0 + dissipated - ground work (zero for exact mechanics; "
            "the soft mesh constraints and the quadrature of switched dampers leave a small part)",
            np.r_[0.0, balance.residual[stride - 1::stride]])
    scale = max(float(np.max(np.abs(u_pos))), 1e-300)
    radius = min((s.pinion_radius for c in hardware.chains for s in c.stages), default=1.0)
    if violation * radius / scale > MESH_TOLERANCE and violation > 0.0:
        raise NumericalError(
            f"a mesh constraint was violated by {violation:.3g} (rad or m) against a peak rack travel "
            f"of {scale:.3g} m; lower the timestep (now {model.opt.timestep:g} s)"
        )
    return Response(
        t=t, u=u_pos, v=qvel[:, u], a=acc[:, u], ag=acc[:, base], frame_force=f1,
        model=f"multibody ({body.idealisation.value} masses, {body.gear_mesh.value} meshes, "
              + (f"{body.settings.clutch.value} clutches, " if body.clutches else "")
              + f"{body.settings.integrator.value}, h = {model.opt.timestep:g} s)",
        engine=Engine.MUJOCO, hardware=hardware, motion=motion.label, extra=tuple(extra),
    )


def _tooth_forces(body: Multibody, eq_force: np.ndarray, ten_length: np.ndarray,
                  ten_velocity: np.ndarray, touching: np.ndarray) -> dict[str, np.ndarray]:
    """`<chain>_mesh<j>_force` [N] per mesh: the tangential tooth force W_t at the pitch
    point, positive when the driver (the rack, or gearwheel j-1) pushes the driven pinion j
    the way it turns for u' > 0, from the mesh's constraint force f (rigid) or its spring
    (compliant: W_t = k delta + c delta', delta the tendon `<chain>_mesh<j>`; with backlash
    b, W_t = k (delta -+ b/2) + c delta' while the teeth touch, `touching` (n, n_contact),
    and 0 in the gap).

    Rigid, per equality row (MuJoCo's generalised force on a joint is J^T f):
    theta_in = u / rho_1 puts f on theta_in, so W_t = f / rho_1; the tendon
    u - uf - rho_1 theta_in = 0 puts -rho_1 f on it, so W_t = -f; theta_{j} = -(R/rho_j)
    theta_{j-1} puts f on theta_j, so W_t = s_j f / rho_j (s_j = +-1 the forward sense).
    """
    model = body.model
    out = {}
    contact_of = {model.tendon(c.tendon).name: i for i, c in enumerate(body.contacts)}  # mesh name -> contact
    for chain in body.hardware.chains:
        for j, (stage, sense) in enumerate(zip(chain.stages, chain.shaft_senses)):
            name = f"{chain.name}_mesh{j + 1}"
            if name in contact_of:
                i = contact_of[name]
                tendon = body.contacts[i].tendon
                low, high = model.tendon_lengthspring[tendon]
                length = ten_length[:, tendon]
                stretch = length - np.clip(length, low, high)
                force = (model.tendon_stiffness[tendon] * stretch
                         + touching[:, i] * body.contacts[i].damping * ten_velocity[:, tendon])
            elif body.gear_mesh is GearMesh.COMPLIANT:
                tendon = model.tendon(name).id
                force = (model.tendon_stiffness[tendon] * ten_length[:, tendon]
                         + model.tendon_damping[tendon] * ten_velocity[:, tendon])
            else:
                f = eq_force[:, model.equality(name).id]
                if j > 0:
                    force = sense * f / stage.pinion_radius
                elif body.flexible:
                    force = -f
                else:
                    force = f / stage.pinion_radius
            out[f"{name}_force"] = force
    return out


def _cumulative_trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def measured_sigma(hardware: Hardware, *, idealisation: Idealisation = Idealisation.HARDWARE) -> float:
    """sigma [-] read off the compiled model: its mass matrix on the null space of the mesh
    constraints, per storey mass, less one (eq 20 counts the chain's inertia only)."""
    body = Multibody.build(hardware, choose_settings(hardware), idealisation)
    model, data = body.model, mujoco.MjData(body.model)
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    cols = [body.dof("u")] + [body.dof(j) for j in body.shaft_joints]
    rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    jac = constraint_jacobian(model, data)[rows][:, cols]
    if not len(cols) > 1:
        return 0.0
    basis = scipy.linalg.null_space(jac)
    if basis.shape[1] != 1:
        raise NumericalError(f"the mesh constraints leave {basis.shape[1]} free motions of the chains, expected 1")
    basis = basis[:, 0] / basis[0, 0]  # u' = 1
    reduced = basis @ mass[np.ix_(cols, cols)] @ basis
    return float(reduced / hardware.storey.mass - 1.0)

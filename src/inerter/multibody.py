"""The MuJoCo engine: the multibody model of the hardware, shaken by its base.

`simulate_mujoco(hardware, motion)` compiles the model of `inerter.mjcf`, steps it with
`mujoco.rollout` (no Python in the loop) or, where one-way clutches are switched locks
(`ClutchModel.LOCK`, the default), in chunks of `mujoco.rollout` between the steps where
the locks' decisions fall (`Multibody._step_locked`), and measures every output from
the multibody state: u and uf from their joints, the total acceleration from the storey's
absolute acceleration, F1 from the constraint force the rack-pinion mesh puts on the storey.
"""

from __future__ import annotations

import copy
import dataclasses
import enum
import functools
import math
from typing import NamedTuple

import mujoco
import numpy as np
import scipy.linalg
from mujoco import rollout
from tqdm import tqdm

from inerter.errors import InputError, NumericalError
from inerter.hardware import ClutchKind, FrameKind, GeneratorMode, Hardware
from inerter.mjcf import (SAMPLES_PER_MESH_PERIOD, GearMesh, Idealisation, SolverSettings, choose_settings,
                          compile_model, locked_clutches, mesh_modes)
from inerter.motions import GroundMotion, Record
from inerter.timing import default_duration, multibody_output_step
from inerter.response import Channel, Engine, Response

__all__ = ["EnergyBalance", "IdleRule", "Multibody", "measured_sigma", "quiet_worker", "simulate_mujoco"]

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Steps per call of mujoco.rollout, which does not return to Python (nor hear Ctrl-C) until
# it is done: a few tenths of a second of stepping, so an interrupt is heard at once and a
# progress bar moves. The chunks give the same steps to the bit as one call (tested).
CHUNK_STEPS = 20_000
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
        reproduces eqs 26-27 (measured: `tests/test_multibody.py`).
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
        n_steps, stride = _time_grid(duration, dt, h)
        if n_steps == 0:
            raise InputError(f"dt = {dt:g} s: longer than the duration {duration:g} s")
        states, switching = self.step_with_harvest(motion, n_steps, progress=progress)
        balance = self.energy_balance(motion, states, switching)
        response = self.measure(motion, states, stride=stride, switching=switching, balance=balance)
        balance.check(self.model.opt.timestep)  # after the meshes' check in `measure`
        return response

    def measure(self, motion: GroundMotion, states: np.ndarray, *, stride: int = 1,
                switching: "Switching | None" = None, balance: "EnergyBalance | None" = None) -> Response:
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
        if self.gear_mesh is GearMesh.COMPLIANT:  # sample the meshes' ringing, not just the storey
            fastest = min(m.period for m in mesh_modes(self.hardware)) / SAMPLES_PER_MESH_PERIOD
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
        data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, data)
        state = np.empty(mujoco.mj_stateSize(self.model, _STATE))
        mujoco.mj_getState(self.model, data, state, _STATE)
        return state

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
        ratchet), in chain order; the engine switches them (`_step_locked`)."""
        out = []
        for chain in locked_clutches(self.hardware, self.settings.clutch):
            c = chain.name
            out.append(Lock(int(self.model.equality(f"{c}_clutch").id), self.qpos(f"{c}_pinion"),
                            self.qpos(f"{c}_theta1"), self.dof(f"{c}_pinion"), self.dof(f"{c}_theta1"),
                            chain.sense.sign))
        return out

    def gating(self, qvel: np.ndarray, locked: np.ndarray | None = None) -> np.ndarray:
        """Whether each idle generator is on for velocities `qvel`, (..., nv) -> (..., n_idle),
        with the clutch locks `locked` (..., n_lock) where there are locks (CLUTCH_FREE: a
        locked clutch is not free whatever its slip, which is only the constraint's
        softness)."""
        on = []
        for g in self.idle_generators:
            if self.idle_rule is IdleRule.DIRECTION:
                on.append(g.sense * qvel[..., g.pinion_dof] < 0.0)
            elif g.lock >= 0:
                if locked is None:
                    raise InputError("gating: a CLUTCH_FREE generator on a clutch lock needs the locks' states")
                on.append(~np.asarray(locked, dtype=bool)[..., g.lock])
            else:
                on.append(g.sense * (qvel[..., g.pinion_dof] - qvel[..., g.gear_dof]) <= 0.0)
        if not on:
            return np.zeros(np.shape(qvel)[:-1] + (0,), dtype=bool)
        return np.stack(on, axis=-1)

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
        for flag, g in zip(on, self.idle_generators):
            model.dof_damping[g.dofs] = float(flag) * g.damping

    def run_model(self) -> mujoco.MjModel:
        """The MjModel a run steps and switches: `self.model` itself where nothing is
        switched, else a copy of it of its own."""
        return copy.copy(self.model) if (self.idle_generators or self.ratchets or self.locks) else self.model

    def step(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData | None = None) -> np.ndarray:
        """The states after each of `n_steps` steps from rest, (n_steps, nstate).

        The model steps in `mujoco.rollout`, with no Python in the loop, or with clutch
        locks in `_step_locked`. Idle generators are decided on the state at the start of
        each step (an error of order h), see `_step_switched`.
        """
        return self.step_with_harvest(motion, n_steps, data)[0]

    def step_with_harvest(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData | None = None, *,
                          progress: bool = False):
        """`step`, and the record of what was switched (`Switching`, None without idle
        generators, ratchets or clutch locks). With `progress`, a bar on stderr for runs
        longer than 2 s (none when stderr is not a terminal)."""
        data = mujoco.MjData(self.model) if data is None else data
        switching = None
        with tqdm(total=n_steps, unit="step", unit_scale=True, desc="multibody", delay=2.0, leave=False,
                  disable=None if progress else True) as bar:
            if self.locks:
                states, switching = self._step_locked(motion, n_steps, data, self.run_model(), bar)
            elif self.idle_generators or self.ratchets:
                states, switching = self._step_switched(motion, n_steps, data, self.run_model(), bar)
            else:
                states = self._step_plain(motion, n_steps, data, bar)
        self._check(data, states)
        return states, switching

    def _step_plain(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, bar) -> np.ndarray:
        """The states after each of `n_steps` steps, (n_steps, nstate), in chunks of
        CHUNK_STEPS steps of `mujoco.rollout`."""
        controls = self.controls(motion, n_steps)
        states = np.empty((n_steps, mujoco.mj_stateSize(self.model, _STATE)))
        state = self.initial_state()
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

    def _seat(self, model: mujoco.MjModel, seated: list[bool]) -> None:
        """Lets each ratchet's clutch act only while its pawl sits on a tooth (in a run's
        `model`, a copy of `self.model`)."""
        for flag, r in zip(seated, self.ratchets):
            model.actuator_biasprm[r.actuator, 2] = r.rate if flag else 0.0

    def _check(self, data: mujoco.MjData, states: np.ndarray) -> None:
        """Raises NumericalError if MuJoCo warned or the states are not finite."""
        if any(w.number for w in data.warning):
            warnings = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
            raise NumericalError(
                f"MuJoCo warned during the run ({warnings}); the model diverged or hit a limit: "
                f"lower the timestep (now {self.model.opt.timestep:g} s)"
            )
        if not np.all(np.isfinite(states)):
            raise NumericalError(
                f"the multibody state is not finite; lower the timestep (now {self.model.opt.timestep:g} s)"
            )

    def energy_balance(self, motion: GroundMotion, states: np.ndarray, switching: "Switching | None" = None,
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
        the clutch locks' engagements (`Switching.impact_losses`, the kinetic energy each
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
        power = [p + (speeds[sl] ** 2) @ model.tendon_damping for p, sl in zip(power, (slice(0, -1), slice(1, None)))]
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
        controls = self.controls(motion, n_steps)
        states = np.empty((n_steps, mujoco.mj_stateSize(model, _STATE)))
        state = self.initial_state()
        pos = slice(1, 1 + model.nq)
        vel = slice(1 + model.nq, 1 + model.nq + model.nv)
        on = self.gating(state[vel])
        gates = np.empty((n_steps, len(on)), dtype=bool)  # the idle generators during each step
        pawls = [[True, 0.0, 0.0] for _ in self.ratchets]  # seated, lock, lowest c while lifted
        seated_log = np.empty((n_steps, len(pawls)), dtype=bool)
        k = 0
        chunk = 64
        pinions = [g.pinion_dof for g in self.idle_generators]
        runner = rollout.Rollout(nthread=0)  # one for all chunks
        while k < n_steps:
            self._apply(model, on)
            self._seat(model, [p[0] for p in pawls])
            m = min(chunk, n_steps - k)
            out, _ = runner.rollout(model, data, state, controls[k:k + m][None])
            out = out[0]
            self._check(data, out)
            wanted = self.gating(out[:, vel])
            change = np.any(wanted != on, axis=1)
            tracks = [self._pawl_track(out[:, pos], ratchet, pawl) for ratchet, pawl in zip(self.ratchets, pawls)]
            if tracks:
                change |= self._pawl_changes(tracks, pawls)
            changed = np.flatnonzero(change)
            j = int(changed[0]) + 1 if changed.size else m
            states[k:k + j] = out[:j]
            gates[k:k + j] = on
            seated_log[k:k + j] = [p[0] for p in pawls]
            state = out[j - 1]
            on = wanted[j - 1]
            for pawl, (seated, memory) in zip(pawls, tracks):
                pawl[:] = [bool(seated[j - 1]), *memory(j - 1)]
            k += j
            bar.update(j)
            # run to just past the next pinion reversal (an idle switch); pawls switch where
            # chains overrun, so with ratchets the chunk also restarts short after a switch
            chunk = self._next_chunk(out[max(j - 2, 0):j, vel][:, pinions]) if pinions else 512
            if self.ratchets:  # a call costs little, a cut chunk is run twice: keep them short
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
        start = np.vstack([self.initial_state()[None, vel], states[:-1, vel]])
        end = states[:, vel]
        harvest = []
        for i, g in enumerate(self.idle_generators):
            piece = 0.5 * h * ((start[:, g.dofs] ** 2 + end[:, g.dofs] ** 2) @ g.damping)
            harvest.append(np.cumsum(piece * gates[:, i]))
        return np.array(harvest).reshape(len(self.idle_generators), len(states))

    def slip_floor(self, motion: GroundMotion) -> float:
        """The slip rate a free lock must exceed to engage [rad/s]: SLIP_FLOOR of the
        pinions' speed scale, the ground's peak velocity ag_peak T0 / 2 pi over the
        smallest rack pinion radius rho_1."""
        rho = min((c.stages[0].pinion_radius for c in self.clutches), default=1.0)
        return SLIP_FLOOR * float(motion.peak) * self.hardware.T0 / (2.0 * math.pi) / rho

    def lock_torque_scale(self, motion: GroundMotion) -> float:
        """The torque scale of a lock [N m]: the storey's mass at the ground's peak
        acceleration on the smallest rack pinion radius rho_1 (what a lock transmits where
        the chains hold the storey back)."""
        rho = min((c.stages[0].pinion_radius for c in self.clutches), default=1.0)
        return self.hardware.storey.mass * float(motion.peak) * rho

    def _step_locked(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData, model: mujoco.MjModel, bar):
        """Steps with clutch locks (`locks`), idle generators and ratchet pawls decided on
        the state at the end of every step, as a loop of `mj_forward` and
        `mj_RungeKutta(model, data, 4)` (the steps of `mj_step` under RK4) would.

        At each step end (and at the start), on the run's own `model`:

        - release: a lock whose transmitted torque in the chain's sense, -sense f (f its
          `efc_force`; J = [+1 on the pinion, -1 on gearwheel 1]), is negative (below
          -RELEASE_FLOOR of `lock_torque_scale`) lets go (the chain overruns the pinion). A lock's force depends on the others', so the locks
          are released one at a time, the most negative first, solving again after each.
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
        locks, ratchets = self.locks, self.ratchets
        n_lock = len(locks)
        eq = [lock.equality for lock in locks]
        first_row = model.neq - n_lock  # the locks are the last equalities, every other one is always on
        if eq != list(range(first_row, model.neq)) or not np.all(model.eq_active0[:first_row]):
            raise NumericalError("the clutch locks are not the last equalities; report this as a bug")
        sense = [lock.sense for lock in locks]
        shafts = [(lock.sense, lock.pinion_dof, lock.gear_dof) for lock in locks]
        controls = self.controls(motion, n_steps)
        ag = controls[:, 0].tolist()
        floor = self.slip_floor(motion)
        torque_scale = self.lock_torque_scale(motion)
        release_below = -RELEASE_FLOOR * torque_scale
        states = np.empty((n_steps, mujoco.mj_stateSize(model, _STATE)))
        mujoco.mj_setState(model, data, self.initial_state(), _STATE)
        qpos, qvel = data.qpos, data.qvel
        n_idle = len(self.idle_generators)
        gates = np.empty((n_steps, n_idle))
        pawls = [[True, 0.0, 0.0] for _ in ratchets]  # seated, lock, lowest c while lifted (_step_switched)
        seated_log = np.empty((n_steps, len(pawls)), dtype=bool)
        locks_on = np.empty((n_steps + 1, n_lock), dtype=bool)
        offsets = np.empty((n_steps + 1, n_lock))
        losses = np.zeros((n_steps + 1, n_lock))
        slip = [lock.sense * (qvel[lock.pinion_dof] - qvel[lock.gear_dof]) for lock in locks]
        active = [bool(abs(x) <= floor) for x in slip]
        for i, lock in enumerate(locks):
            model.eq_data[lock.equality, 0] = qpos[lock.pinion_qpos] - qpos[lock.gear_qpos]
            data.eq_active[lock.equality] = active[i]
        idle, direction = self.idle_generators, self.idle_rule is IdleRule.DIRECTION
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
        self._seat(model, [p[0] for p in pawls])
        forward, ctrl = mujoco.mj_forward, data.ctrl

        def decide(k: int, predicted: np.ndarray | None = None) -> bool:
            """The decisions at the end of step k (k = 0: the start) on `data`, which holds
            the state after step k, recorded; `predicted`: the active locks' torques the
            chunk's map gave for this state, to check. Returns whether anything switched."""
            nonlocal on, slip
            switched = False
            if k and ratchets:
                for ratchet, pawl in zip(ratchets, pawls):
                    seated, memory = self._pawl_track(qpos[None], ratchet, pawl)
                    switched |= bool(seated[0]) != pawl[0]
                    pawl[:] = [bool(seated[0]), *memory(0)]
                if switched:
                    self._seat(model, [p[0] for p in pawls])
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
                seated_log[k] = [p[0] for p in pawls]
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
                    call |= np.any(self.gating(v, np.broadcast_to(on_now, (m, n_lock))) != np.array(on), axis=1)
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
                    chunk = min(2 * quiet + 16, LOCK_CHUNK_STEPS, _steps_to_crossing(
                        [torque[last][:, ~free], s[last][:, free] - floor, v[last][:, gated] if direction else v[last][:, :0]]))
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
        for r, (seated, lock, low) in zip(self.ratchets, pawls):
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
        return np.any([seated != pawl[0] for (seated, _), pawl in zip(tracks, pawls)], axis=0)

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
    locks that are on, differ from those the chunk's affine map predicted (`Multibody._lock_torques`) by more than
    LOCK_MAP_TOLERANCE of `scale` [N m] (the run's: `Multibody.lock_torque_scale`): the
    mechanism was not linear between decisions."""
    worst = float(np.max(np.abs(predicted - solved), initial=0.0))
    if worst > LOCK_MAP_TOLERANCE * scale:
        raise NumericalError(f"the clutch locks' torques departed from their affine map by {worst / scale:.2e} of "
                             f"their scale (more than {LOCK_MAP_TOLERANCE:g}); report this as a bug, and run with "
                             "--clutch viscous meanwhile")


def _time_grid(duration: float, dt: float, h: float) -> tuple[int, int]:
    """(number of steps, output stride in steps)."""
    stride = max(1, int(round(dt / h)))
    if abs(stride * h - dt) > 1e-9 * dt:
        raise InputError(
            f"dt = {dt:g} s: must be a whole multiple of the MuJoCo timestep {h:g} s "
            f"(e.g. {stride * h:g} s)"
        )
    n_out = int(math.floor(duration / dt + 1e-9))
    return n_out * stride, stride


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
             switching: "Switching | None" = None, balance: "EnergyBalance | None" = None) -> Response:
    """Measures the outputs at every `stride`-th state (and at t = 0)."""
    model = body.run_model()  # switched below, sample by sample, as during the steps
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
    switched = [gates] + ([seated] if body.ratchets else []) + ([locks_on, offsets] if body.locks else [])
    change = np.zeros(n, dtype=bool)  # where what is switched differs from the sample before
    change[0] = True
    for column in switched:
        change[1:] |= np.any(column[1:] != column[:-1], axis=tuple(range(1, column.ndim)))
    ids = np.zeros(0, dtype=int)
    for k in range(n):
        mujoco.mj_setState(model, data, samples[k], _STATE)
        data.ctrl[0] = ctrl[k]
        if change[k]:  # the switched state of this sample's step, set only where it changes
            body._apply(model, gates[k])
            if body.ratchets:
                body._seat(model, seated[k])
            if body.locks:
                data.eq_active[lock_ids] = locks_on[k]
                model.eq_data[lock_ids, 0] = offsets[k]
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
    teeth = _tooth_forces(body, eq_force, ten_length, ten_velocity)
    if body.gear_mesh is GearMesh.COMPLIANT:  # the rack meshes' springs push the storey back
        f1 = sum(teeth[f"{chain.name}_mesh1_force"] for chain in body.hardware.chains) + np.zeros(n)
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
    for name, force in teeth.items():
        add(name, "N", "tangential tooth force at the pitch point of mesh " + name.removesuffix("_force")
            + ", positive when the driver pushes the driven pinion the way it turns for u' > 0", force)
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
                  ten_velocity: np.ndarray) -> dict[str, np.ndarray]:
    """`<chain>_mesh<j>_force` [N] per mesh: the tangential tooth force W_t at the pitch
    point, positive when the driver (the rack, or gearwheel j-1) pushes the driven pinion j
    the way it turns for u' > 0, from the mesh's constraint force f (rigid) or its spring
    (compliant: W_t = k delta + c delta', delta the tendon `<chain>_mesh<j>`).

    Rigid, per equality row (MuJoCo's generalised force on a joint is J^T f):
    theta_in = u / rho_1 puts f on theta_in, so W_t = f / rho_1; the tendon
    u - uf - rho_1 theta_in = 0 puts -rho_1 f on it, so W_t = -f; theta_{j} = -(R/rho_j)
    theta_{j-1} puts f on theta_j, so W_t = s_j f / rho_j (s_j = +-1 the forward sense).
    """
    model = body.model
    out = {}
    for chain in body.hardware.chains:
        for j, (stage, sense) in enumerate(zip(chain.stages, chain.shaft_senses)):
            name = f"{chain.name}_mesh{j + 1}"
            if body.gear_mesh is GearMesh.COMPLIANT:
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
    jac = _constraint_jacobian(model, data)[rows][:, cols]
    if not len(cols) > 1:
        return 0.0
    basis = scipy.linalg.null_space(jac)
    if basis.shape[1] != 1:
        raise NumericalError(f"the mesh constraints leave {basis.shape[1]} free motions of the chains, expected 1")
    basis = basis[:, 0] / basis[0, 0]  # u' = 1
    reduced = basis @ mass[np.ix_(cols, cols)] @ basis
    return float(reduced / hardware.storey.mass - 1.0)

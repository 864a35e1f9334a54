"""The MuJoCo engine: the multibody model of the hardware, shaken by its base.

`simulate_mujoco(hardware, motion)` compiles the model of `inerter.mjcf`, steps it with
`mujoco.rollout` (no Python in the loop), and measures every output from the multibody
state: u and uf from their joints, the total acceleration from the storey's absolute
acceleration, F1 from the constraint force the rack-pinion mesh puts on the storey.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import scipy.linalg
from mujoco import rollout

from inerter.errors import InputError, NumericalError
from inerter.hardware import ClutchKind, FrameKind, Hardware, Sense
from inerter.mjcf import Idealisation, SolverSettings, choose_settings, compile_model
from inerter.motions import GroundMotion
from inerter.reduced import default_duration
from inerter.response import Engine, Response

__all__ = ["Multibody", "measured_sigma", "simulate_mujoco"]

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Largest mesh violation accepted, as rim travel per peak rack travel.
MESH_TOLERANCE = 1e-4


@dataclasses.dataclass(frozen=True, eq=False)
class Multibody:
    """A compiled model of one hardware description, with its joint addresses."""

    hardware: Hardware
    settings: SolverSettings
    idealisation: Idealisation
    model: mujoco.MjModel

    @classmethod
    def build(cls, hardware: Hardware, settings: SolverSettings, idealisation: Idealisation) -> "Multibody":
        return cls(hardware, settings, idealisation, compile_model(hardware, settings, idealisation=idealisation))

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

    def step(self, motion: GroundMotion, n_steps: int, data: mujoco.MjData | None = None) -> np.ndarray:
        """The states after each of `n_steps` steps from rest, (n_steps, nstate)."""
        data = mujoco.MjData(self.model) if data is None else data
        state, _ = rollout.rollout(self.model, data, self.initial_state(), self.controls(motion, n_steps)[None])
        warnings = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}
        if warnings:
            raise NumericalError(
                f"MuJoCo warned during the run ({warnings}); the model diverged or hit a limit: "
                f"lower the timestep (now {self.model.opt.timestep:g} s)"
            )
        if not np.all(np.isfinite(state)):
            raise NumericalError(
                f"the multibody state is not finite; lower the timestep (now {self.model.opt.timestep:g} s)"
            )
        return state[0]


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


def simulate_mujoco(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    duration: float | None = None,
    dt: float | None = None,
    settings: SolverSettings | None = None,
    idealisation: Idealisation = Idealisation.HARDWARE,
) -> Response:
    """The response of the multibody model.

    Args:
        hardware: the hardware description.
        motion: the ground motion (the shaker's acceleration).
        duration: simulated time [s]; by default the motion plus 3 T0 sqrt(1 + sigma).
        dt: output step [s], a whole multiple of the timestep; default about T0/200.
        settings: solver settings; by default `choose_settings(hardware)`.
        idealisation: HARDWARE (real masses) or PAPER (massless frame and shaft translation).

    Returns:
        A Response with, besides u, v, total_acc and F1, the frame deflection uf, its rate,
        the support force kf uf + cf uf', and each shaft's angle and speed in `extra`.
    """
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step)
    body = Multibody.build(hardware, settings, idealisation)
    h = body.model.opt.timestep
    if duration is None:
        duration = default_duration(hardware, motion)
    if not (math.isfinite(duration) and duration > 0.0):
        raise InputError(f"duration = {duration!r}: must be a finite number > 0 s")
    if dt is None:
        dt = h * max(1, int(round(hardware.T0 / 200.0 / h)))
    if not (math.isfinite(dt) and dt > 0.0):
        raise InputError(f"dt = {dt!r}: must be a finite number > 0 s")
    n_steps, stride = _time_grid(duration, dt, h)
    if n_steps == 0:
        raise InputError(f"dt = {dt:g} s: longer than the duration {duration:g} s")
    states = body.step(motion, n_steps)
    return _outputs(body, motion, states, stride)


def _outputs(body: Multibody, motion: GroundMotion, states: np.ndarray, stride: int) -> Response:
    """Measures the outputs at every `stride`-th state (and at t = 0)."""
    model = body.model
    data = mujoco.MjData(model)
    samples = np.vstack([body.initial_state()[None], states[stride - 1::stride]])
    n = len(samples)
    t = samples[:, 0].copy()
    base, u = body.dof("base"), body.dof("u")
    qpos = samples[:, 1:1 + model.nq]
    qvel = samples[:, 1 + model.nq:1 + model.nq + model.nv]
    acc = np.empty((n, model.nv))
    f1 = np.empty(n)
    clutch_force = np.empty((n, model.nu))
    violation = 0.0
    equality_rows = mujoco.mjtConstraint.mjCNSTR_EQUALITY
    for k in range(n):
        mujoco.mj_setState(model, data, samples[k], _STATE)
        data.ctrl[0] = float(motion.acceleration(t[k]))
        mujoco.mj_forward(model, data)
        acc[k] = data.qacc
        clutch_force[k] = data.actuator_force
        f1[k] = -data.qfrc_constraint[u]  # eq 24/35: the mesh force the storey pushes into the chains
        rows = data.efc_type[: data.nefc] == equality_rows
        if rows.any():
            violation = max(violation, float(np.max(np.abs(data.efc_pos[: data.nefc][rows]))))
    hardware = body.hardware
    u_pos = qpos[:, body.qpos("u")]
    extra: dict[str, np.ndarray] = {}
    if body.flexible:
        uf = qpos[:, body.qpos("uf")]
        uf_rate = qvel[:, body.dof("uf")]
        extra["uf [m]"] = uf
        extra["uf_rate [m/s]"] = uf_rate
        extra["uf_acc [m/s^2]"] = acc[:, body.dof("uf")]
        extra["support_force [N]"] = hardware.frame.stiffness * uf + hardware.frame.damping * uf_rate
    for name in body.shaft_joints:
        extra[f"{name} [rad]"] = qpos[:, body.qpos(name)]
        extra[f"{name.replace('theta', 'omega')} [rad/s]"] = qvel[:, body.dof(name)]
    for chain in body.clutches:
        sense = 1.0 if chain.sense is Sense.POSITIVE else -1.0
        # Torque the pinion passes to gearwheel 1, positive in the chain's sense (>= 0).
        torque = -sense * clutch_force[:, model.actuator(f"{chain.name}_clutch").id]
        extra[f"{chain.name}_pinion_omega [rad/s]"] = qvel[:, body.dof(f"{chain.name}_pinion")]
        extra[f"{chain.name}_clutch_torque [N m]"] = torque
        extra[f"{chain.name}_engaged [-]"] = (torque > 0.0).astype(float)
        if chain.generator.value == "always":
            power = sum(s.generator_damping * qvel[:, body.dof(f"{chain.name}_theta{j + 1}")] ** 2
                        for j, s in enumerate(chain.stages))
            extra[f"{chain.name}_generator_power [W]"] = power
            extra[f"{chain.name}_harvested_energy [J]"] = _cumulative_trapezoid(power, t)
    scale = max(float(np.max(np.abs(u_pos))), 1e-300)
    radius = min((s.pinion_radius for c in hardware.chains for s in c.stages), default=1.0)
    if violation * radius / scale > MESH_TOLERANCE and violation > 0.0:
        raise NumericalError(
            f"a mesh constraint was violated by {violation:.3g} (rad or m) against a peak rack travel "
            f"of {scale:.3g} m; lower the timestep (now {model.opt.timestep:g} s)"
        )
    return Response(
        t=t, u=u_pos, v=qvel[:, u], a=acc[:, u], ag=acc[:, base], frame_force=f1,
        model=f"multibody ({body.idealisation.value} masses, {body.settings.integrator.value}, "
              f"h = {model.opt.timestep:g} s)",
        engine=Engine.MUJOCO, hardware=hardware.name, motion=motion.label, extra=extra,
    )


def _cumulative_trapezoid(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))
    return out


def measured_sigma(hardware: Hardware, *, idealisation: Idealisation = Idealisation.HARDWARE) -> float:
    """sigma read off the compiled model: its mass matrix on the null space of the mesh
    constraints, per storey mass, less one (eq 20 counts the chain's inertia only)."""
    body = Multibody.build(hardware, choose_settings(hardware), idealisation)
    model, data = body.model, mujoco.MjData(body.model)
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    cols = [body.dof("u")] + [body.dof(j) for j in body.shaft_joints]
    rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    jac = data.efc_J.reshape(data.nefc, model.nv)[rows][:, cols]
    if not len(cols) > 1:
        return 0.0
    basis = scipy.linalg.null_space(jac)
    if basis.shape[1] != 1:
        raise NumericalError(f"the mesh constraints leave {basis.shape[1]} free motions of the chains, expected 1")
    basis = basis[:, 0] / basis[0, 0]  # u' = 1
    reduced = basis @ mass[np.ix_(cols, cols)] @ basis
    return float(reduced / hardware.storey.mass - 1.0)

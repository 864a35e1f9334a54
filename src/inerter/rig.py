"""The test rig, in both engines: the frame fixed to the ground, the rack driven through a
prescribed stroke x(t) (`inerter.motions.strokes`), the force F(t) read where the rack
meets the device. This is how inerters are characterised (Papageorgiou, Houghton & Smith
2009), and what `identify` fits.

    import inerter
    from inerter.rig import rig_test
    from inerter.motions.strokes import parse_stroke
    hw = inerter.load_hardware("models/fig4-single/fig4-single.toml")
    test = rig_test(hw, parse_stroke("sine:X=20mm,f=1,cycles=4"), engine="mujoco")
    test.work_per_cycle()      # [J], one per steady cycle

The reduced engine gives F in closed form for rigid meshes (`rigid_chain_force`); the
multibody engine measures it on the model of `inerter.multibody.mjcf` built with `rig=True`.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from mujoco import rollout

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import ClutchKind, GeneratorMode, Hardware
from inerter.motions.strokes import Stroke
from inerter.multibody.mjcf import GearMesh, Idealisation, SolverSettings, choose_settings, compile_model, mesh_modes
from inerter.multibody.switching import STATE_SPEC
from inerter.response import Engine

__all__ = ["RigTest", "STEPS_PER_STROKE_PERIOD", "rig_test", "rigid_chain_force"]

# MuJoCo steps per period of the stroke's highest frequency, and output samples per period.
STEPS_PER_STROKE_PERIOD = 4000
SAMPLES_PER_STROKE_PERIOD = 400


@dataclasses.dataclass(frozen=True, eq=False)
class RigTest:
    """A test-rig run: arrays of shape (n,) at the times `t`.

    Attributes:
        t: time [s].
        x: the rack's stroke [m] (prescribed; the multibody carriage's measured travel).
        v: x' [m/s].
        force: F, the force the rig pushes the rack into the device with [N].
        engine: the engine that computed it.
        hardware: the hardware on the rig.
        stroke: the prescribed stroke.
    """

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    engine: Engine
    hardware: Hardware
    stroke: Stroke

    def work_per_cycle(self) -> np.ndarray:
        """The work the rig does on the device over each steady cycle of a sine stroke,
        the integral of F dx = F x' dt (trapezoidal rule on the samples) [J], (cycles,)."""
        edges = self.stroke.steady_cycles()
        power = self.force * self.v
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(self.t) * (power[1:] + power[:-1]))])
        at = np.interp(edges, self.t, cumulative)
        if edges[-1] > self.t[-1] * (1.0 + 1e-12):
            raise InputError(f"duration: the run ends at {self.t[-1]:g} s, before the stroke's last cycle")
        return np.diff(at)


def _check_rig(hardware: Hardware) -> None:
    if not hardware.chains:
        raise InputError("chains: the test rig needs a device; this hardware has no [[chain]]")
    for chain in hardware.chains:
        if chain.clutch is ClutchKind.ONE_WAY:
            raise InputError(f"chain '{chain.name}'.clutch = 'one-way': the test rig takes chains without "
                             "one-way clutches (clutch = 'none')")


def rigid_chain_force(hardware: Hardware, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """F [N], (n,): the force that drives rigid chains without play at the rack's speed v
    [m/s] and acceleration a [m/s^2], both (n,).

    For each chain, from its last shaft back to the rack: shaft j (speed ratio n_j =
    |d theta_j / du|, inertia I_j, bearing drag tau_j, bearing damping and an `always`
    generator's c_j) needs, as a force at the rack, L_j = I_j n_j^2 a + c_j n_j^2 v +
    tau_j n_j sign(v) + Q_{j+1}, Q_{j+1} what the next mesh's input needs. Mesh j passes
    power with its efficiency eta_j (`Chain.mesh_efficiencies`) in the direction it flows:
    Q_j = L_j / eta_j where L_j v > 0 (the rack drives), L_j eta_j where the chain gives
    power back. F = sum over chains of Q_1. At v = 0 the drags are taken as 0 (a
    stroke passes through it in an instant).
    """
    _check_rig(hardware)
    for chain in hardware.chains:
        if any(s.backlash > 0.0 for s in chain.stages):
            raise InputError(f"chain '{chain.name}'.stage.backlash: the closed-form rig force holds for meshes "
                             "without play; use engine 'mujoco' for backlash")
    v = np.asarray(v, dtype=float)
    a = np.asarray(a, dtype=float)
    total = np.zeros_like(v)
    sign = np.sign(v)
    for chain in hardware.chains:
        ratios = chain.shaft_speed_ratios
        generator = chain.generator is GeneratorMode.ALWAYS
        demand = np.zeros_like(v)
        for stage, n, eta in reversed(list(zip(chain.stages, ratios, chain.mesh_efficiencies))):
            damping = stage.bearing_damping + (stage.generator_damping if generator else 0.0)
            load = stage.shaft_total_inertia * n**2 * a + damping * n**2 * v + stage.bearing_drag * n * sign + demand
            demand = np.where(load * v > 0.0, load / eta, load * eta)
        total = total + demand
    return total


def rig_test(hardware: Hardware, stroke: Stroke, *, engine: Engine | str = Engine.REDUCED, dt: float | None = None,
             timestep: float | None = None, gear_mesh: GearMesh | str = GearMesh.RIGID) -> RigTest:
    """The rig's run of `hardware` through `stroke`, from rest, over the stroke's duration.

    Args:
        hardware: chains without one-way clutches (the frame is taken as fixed).
        stroke: the prescribed x(t).
        engine: 'reduced' (`rigid_chain_force`, at the output samples) or 'mujoco'.
        dt: the output step [s]; default the period of the stroke's highest frequency
            over SAMPLES_PER_STROKE_PERIOD (a whole number of MuJoCo steps).
        timestep: MuJoCo's step [s]; default the smallest of `choose_settings`' and the
            stroke's period over STEPS_PER_STROKE_PERIOD.
        gear_mesh: MuJoCo's meshes, 'rigid' or 'compliant' (backlash needs 'compliant').
    """
    _check_rig(hardware)
    try:
        engine = Engine(engine.value if isinstance(engine, Engine) else engine)
        gear_mesh = GearMesh(gear_mesh.value if isinstance(gear_mesh, GearMesh) else gear_mesh)
    except ValueError as error:
        raise InputError(f"{error}") from None
    period = 1.0 / stroke.peak_frequency
    if engine is Engine.REDUCED:
        if dt is None:
            dt = period / SAMPLES_PER_STROKE_PERIOD
        t = np.arange(int(math.floor(stroke.duration / dt + 1e-9)) + 1) * dt
        x, v, a = stroke.motion(t)
        return RigTest(t, x, v, rigid_chain_force(hardware, v, a), engine, hardware, stroke)
    return _multibody_rig(hardware, stroke, dt, timestep, gear_mesh)


def _multibody_rig(hardware: Hardware, stroke: Stroke, dt: float | None, timestep: float | None,
                   gear_mesh: GearMesh) -> RigTest:
    period = 1.0 / stroke.peak_frequency
    if any(s.backlash > 0.0 for c in hardware.chains for s in c.stages) and gear_mesh is not GearMesh.COMPLIANT:
        raise InputError("gear_mesh = 'rigid': a mesh with backlash needs gear_mesh 'compliant' (its stiffness "
                         "and damping are the contact law)", option="gear_mesh")
    if timestep is None:
        timestep = min(choose_settings(hardware, gear_mesh=gear_mesh).timestep, period / STEPS_PER_STROKE_PERIOD)
    settings = SolverSettings(timestep=timestep)
    model = compile_model(hardware, settings, idealisation=Idealisation.HARDWARE, gear_mesh=gear_mesh, rig=True)
    h = model.opt.timestep
    if dt is None:
        dt = period / SAMPLES_PER_STROKE_PERIOD
        if gear_mesh is GearMesh.COMPLIANT:
            dt = min(dt, min(mode.period for mode in mesh_modes(hardware)) / 10.0)
    stride = max(1, int(round(dt / h)))
    n_steps = int(math.ceil(stroke.duration / (stride * h) - 1e-9)) * stride
    controls = stroke.motion((np.arange(n_steps) + 0.5) * h)[2][:, None]  # x'' at each step's middle
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, state, STATE_SPEC)
    first = state.copy()
    states, _ = rollout.rollout(model, data, state, controls[None])
    states = states[0]
    if any(w.number for w in data.warning) or not np.all(np.isfinite(states)):
        raise NumericalError(f"the rig's multibody run diverged or warned; lower the timestep (now {h:g} s)")
    samples = np.vstack([first[None], states[stride - 1::stride]])
    u = int(model.joint("u").dofadr[0])
    force = np.empty(len(samples))
    stroke_acc = stroke.motion(samples[:, 0])[2]
    for k, sample in enumerate(samples):
        mujoco.mj_setState(model, data, sample, STATE_SPEC)
        data.ctrl[0] = stroke_acc[k]  # the chains' accelerations follow the stroke's
        mujoco.mj_forward(model, data)
        force[k] = -(data.qfrc_constraint[u] + data.qfrc_passive[u])  # what the rack's meshes push back with
    t = samples[:, 0]
    x = samples[:, 1 + int(model.joint("u").qposadr[0])]
    v = samples[:, 1 + model.nq + u]
    return RigTest(t, x, v, force, Engine.MUJOCO, hardware, stroke)

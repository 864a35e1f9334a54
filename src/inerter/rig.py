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

The reduced engine gives F in closed form for rigid meshes (`rigid_chain_force`), and for
play in the rack mesh by the piecewise solution (`piecewise_rig_force`: free flight across
the gap, contact, the impact where they meet, each edge located); the multibody engine
measures it on the model of `inerter.multibody.mjcf` built with `rig=True`. A sine
stroke's first harmonic gives the equivalent inertance and damping (`describing_function`).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
from tqdm import tqdm

from inerter.errors import InputError
from inerter.hardware.description import ClutchKind, GeneratorMode, Hardware
from inerter.motions.strokes import SineStroke, Stroke
from inerter.multibody.mjcf import GearMesh, Idealisation, SolverSettings, choose_settings, compile_model, mesh_modes
from inerter.multibody.switching import (STATE_SPEC, SwitchedModel, SwitchedParts, check_run, model_contacts,
                                         rest_state, step_plain, step_switched)
from inerter.response import Engine

__all__ = ["RigTest", "STEPS_PER_STROKE_PERIOD", "describing_function", "piecewise_rig_force", "rig_test",
           "rigid_chain_force"]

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


def piecewise_rig_force(hardware: Hardware, stroke: Stroke, t: np.ndarray, *, rtol: float = 1e-10) -> np.ndarray:
    """F [N] at the times t (n,) [s] of a chain with play in its rack-pinion mesh only (the
    meshes after it rigid, no tooth friction or bearing drag) driven through `stroke`: the
    independent piecewise solution. The chain's rack travel y (inertance M_R, bearing
    damping c_b at the rack) flies free across the gap and is struck where the rack meets
    a flank: contact, f = k (delta -+ b/2) + c delta' with delta = x - y, the rack mesh's
    stiffness and damping (`inerter.hardware.meshes.mesh_modes`); free flight, f = 0. Solved
    by DOP853 at `rtol` from one located gap edge to the next."""
    from scipy.integrate import solve_ivp

    from inerter.hardware.meshes import mesh_modes

    _check_rig(hardware)
    if len(hardware.chains) != 1:
        raise InputError("chains: the piecewise rig solution takes one chain")
    chain = hardware.chains[0]
    stage = chain.stages[0]
    if any(s.backlash > 0.0 for s in chain.stages[1:]) or any(s.mesh_friction > 0.0 or s.bearing_drag > 0.0
                                                              for s in chain.stages):
        raise InputError(f"chain '{chain.name}': the piecewise rig solution takes play in the rack mesh only, "
                         "without tooth friction or bearing drag")
    mode = next(m for m in mesh_modes(hardware, only_backlash=True) if m.name == f"{chain.name}_mesh1") \
        if stage.backlash > 0.0 else None
    if mode is None:
        raise InputError(f"chain '{chain.name}'.stage[0].backlash = 0: no play; use rigid_chain_force")
    M = chain.rotational_mass
    c_b = chain.reflected_bearing_damping + (chain.generator_damping_equivalent
                                             if chain.generator is GeneratorMode.ALWAYS else 0.0)
    k, c, half = mode.stiffness, mode.damping, 0.5 * stage.backlash
    if type(stroke) is SineStroke or type(stroke) is Stroke:  # x and x' in scalars: DOP853 calls them often
        X, w, ramp = stroke.amplitude, 2.0 * math.pi * stroke.frequency, stroke.ramp_time
        rate = 0.5 * math.pi / ramp

        def motion(time):
            if time >= ramp:
                return X * math.sin(w * time), X * w * math.cos(w * time)
            r, r1 = math.sin(rate * time) ** 2, rate * math.sin(2.0 * rate * time)
            return X * r * math.sin(w * time), X * (r1 * math.sin(w * time) + r * w * math.cos(w * time))
    else:
        def motion(time):
            x, v, _ = stroke.motion(time)
            return float(x), float(v)

    def force(time, z, side):
        if side == 0:
            return 0.0
        x, v = motion(time)
        return k * (x - z[0] - side * half) + c * (v - z[1])

    def rhs(time, z, side):
        return [z[1], (force(time, z, side) - c_b * z[1]) / M]


    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    z, side, start = np.zeros(2), 0, 0.0
    period = 1.0 / stroke.peak_frequency
    max_step = min(mode.period / 20.0, period / 200.0)
    while start < t[-1]:
        events = []
        if side == 0:
            events = [lambda time, z, *_: (motion(time)[0] - z[0]) - half,  # the flanks, from the gap
                      lambda time, z, *_: (motion(time)[0] - z[0]) + half]
            events[0].direction, events[1].direction = 1.0, -1.0
        else:
            events = [lambda time, z, *_, s=side: s * (motion(time)[0] - z[0]) - half]  # back into the gap
            events[0].direction = -1.0
        for e in events:
            e.terminal = True
        inside = (t >= start) & (t <= t[-1])
        solution = solve_ivp(rhs, (start, t[-1]), z, method="DOP853", rtol=rtol, atol=1e-14, args=(side,),
                             events=events, dense_output=True, max_step=max_step)
        end = solution.t[-1]
        chosen = inside & (t <= end)
        states = solution.sol(t[chosen])
        out[chosen] = [force(time, states[:, i], side) for i, time in enumerate(t[chosen])]
        z = solution.y[:, -1]
        if solution.status == 1:  # an edge: the teeth meet or part
            x = motion(end)[0]
            side = (1 if x - z[0] > 0 else -1) if side == 0 else 0
        start = end
    return out


def describing_function(test: RigTest) -> tuple[float, float]:
    """The first harmonic of a sine stroke's force over its steady cycles: the equivalent
    inertance b_eq [kg] and damping c_eq [N s/m] with F ~ b_eq x'' + c_eq x' (x = X sin w t):
    b_eq = -a1 / (w^2 X), c_eq = b1 / (w X), a1 and b1 F's sine and cosine coefficients."""
    stroke = test.stroke
    edges = stroke.steady_cycles()
    w = 2.0 * math.pi * stroke.frequency
    inside = (test.t >= edges[0]) & (test.t <= edges[-1])
    t, f = test.t[inside], test.force[inside]
    span = edges[-1] - edges[0]
    weights = np.gradient(t)
    a1 = 2.0 / span * np.sum(f * np.sin(w * t) * weights)
    b1 = 2.0 / span * np.sum(f * np.cos(w * t) * weights)
    return float(-a1 / (w**2 * stroke.amplitude)), float(b1 / (w * stroke.amplitude))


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
        if any(s.backlash > 0.0 for c in hardware.chains for s in c.stages):
            force = piecewise_rig_force(hardware, stroke, t)
        else:
            force = rigid_chain_force(hardware, v, a)
        return RigTest(t, x, v, force, engine, hardware, stroke)
    return _multibody_rig(hardware, stroke, dt, timestep, gear_mesh)


class _RigMechanism:
    """The rig's compiled model as the switched steppers take it
    (`inerter.multibody.switching.Mechanism`): the stroke's x'' as the only control, and the
    dampers of meshes with backlash switched by contact."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.parts = SwitchedParts((), (), (), contacts=tuple(model_contacts(model)))

    def controls(self, stroke: Stroke, n_steps: int) -> np.ndarray:
        h = self.model.opt.timestep
        return stroke.motion((np.arange(n_steps) + 0.5) * h)[2][:, None]  # x'' at each step's middle

    def initial_state(self) -> np.ndarray:
        return rest_state(self.model)

    def check_states(self, data: mujoco.MjData, states: np.ndarray) -> None:
        check_run(self.model, data, states)


def _multibody_rig(hardware: Hardware, stroke: Stroke, dt: float | None, timestep: float | None,
                   gear_mesh: GearMesh) -> RigTest:
    period = 1.0 / stroke.peak_frequency
    if timestep is None:
        timestep = min(choose_settings(hardware, gear_mesh=gear_mesh).timestep, period / STEPS_PER_STROKE_PERIOD)
    settings = SolverSettings(timestep=timestep)
    model = compile_model(hardware, settings, idealisation=Idealisation.HARDWARE, gear_mesh=gear_mesh, rig=True)
    h = model.opt.timestep
    if dt is None:
        dt = period / SAMPLES_PER_STROKE_PERIOD
        springs = mesh_modes(hardware, only_backlash=gear_mesh is not GearMesh.COMPLIANT)
        if springs:
            dt = min(dt, min(mode.period for mode in springs) / 10.0)
    stride = max(1, int(round(dt / h)))
    n_steps = int(math.ceil(stroke.duration / (stride * h) - 1e-9)) * stride
    mechanism = _RigMechanism(model)
    run = SwitchedModel(mechanism)
    data = mujoco.MjData(run.model)
    bar = tqdm(disable=True)
    if mechanism.parts.contacts:
        states, _ = step_switched(run, stroke, n_steps, data, bar)
    else:
        states = step_plain(run, stroke, n_steps, data, bar)
    mechanism.check_states(data, states)
    samples = np.vstack([mechanism.initial_state()[None], states[stride - 1::stride]])
    u = int(model.joint("u").dofadr[0])
    qpos = samples[:, 1:1 + model.nq]
    touching = mechanism.parts.contact_shares(qpos, samples[:, 1 + model.nq:1 + model.nq + model.nv], 0.0)
    force = np.empty(len(samples))
    stroke_acc = stroke.motion(samples[:, 0])[2]
    for k, sample in enumerate(samples):
        mujoco.mj_setState(run.model, data, sample, STATE_SPEC)
        run.set_contacts(touching[k])  # the contact dampers as the teeth touch at the sample
        data.ctrl[0] = stroke_acc[k]  # the chains' accelerations follow the stroke's
        mujoco.mj_forward(run.model, data)
        force[k] = -(data.qfrc_constraint[u] + data.qfrc_passive[u])  # what the rack's meshes push back with
    t = samples[:, 0]
    x = qpos[:, int(model.joint("u").qposadr[0])]
    v = samples[:, 1 + model.nq + u]
    return RigTest(t, x, v, force, Engine.MUJOCO, hardware, stroke)

"""One entry point to both engines: `simulate(hardware, motion, *, engine=..., **options)`,
with the MuJoCo solver settings of a run (`resolve_settings`), its size (`estimate_work`),
and what both engines make of a hardware (`hardware_info`).

The paper's reduced equations (`inerter.reduced`) and the multibody model
(`inerter.multibody.engine`) take different options. They are checked here, in one place, for the
command line and for a notebook alike: an option that the chosen engine does not take is an
`InputError` naming the option, never silently ignored.

    import inerter
    hw = inerter.load_hardware("models/fig4-pair/fig4-pair.toml")
    r = inerter.simulate(hw, "ricker:ap=0.5g,Tp=0.5,t0=1.5")            # reduced, exact
    m = inerter.simulate(hw, "ricker:ap=0.5g,Tp=0.5,t0=1.5", engine="mujoco")
    r.peaks(), m["front_clutch_torque"]
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
from typing import Any

from inerter.errors import InputError, check_positive
from inerter.hardware.description import ClutchKind, FrameKind, Hardware
from inerter.hardware.files import load_hardware
from inerter.motions.specs import parse_motion
from inerter.motions.base import GroundMotion
from inerter.reduced.simulate import Method, simulate_reduced
from inerter.reduced.frequency import simulate_frequency_domain
from inerter.reduced.equations import ReducedModel
from inerter.multibody.mjcf import (ClutchModel, GearMesh, Integrator, SolverSettings, TimestepRule, choose_settings,
                                    mesh_modes, timestep_rules)
from inerter.response import Engine, Response
from inerter.sampling import default_duration, default_step, multibody_output_step

__all__ = ["Domain", "ENGINE_OPTIONS", "WorkEstimate", "estimate_work", "hardware_info", "resolve_settings", "simulate"]


class Domain(enum.Enum):
    """Where the reduced engine solves a linear model."""

    TIME = "time"  # the exact discrete-time maps (or DOP853)
    FREQUENCY = "frequency"  # FFT of the padded motion through H(w) (eq 49)


# The options each engine takes (besides duration and dt, which both take).
ENGINE_OPTIONS: dict[Engine, frozenset[str]] = {
    Engine.REDUCED: frozenset({"model", "zeta_d", "method", "domain"}),
    Engine.MUJOCO: frozenset({"timestep", "integrator", "idealisation", "gear_mesh"}),
}


def _choice(enum_type: type[enum.Enum], value: Any, option: str) -> enum.Enum:
    """`value` as a member of `enum_type` (a member or its value), else InputError."""
    try:
        return enum_type(value.value if isinstance(value, enum.Enum) else value)
    except ValueError:
        allowed = ", ".join(repr(m.value) for m in enum_type)
        raise InputError(f"{option} = {value!r}: allowed {allowed}", option=option) from None


def simulate(
    hardware: Hardware | str | os.PathLike[str],
    motion: GroundMotion | str,
    *,
    engine: Engine | str = Engine.REDUCED,
    duration: float | None = None,
    dt: float | None = None,
    model: ReducedModel | str | None = None,
    zeta_d: float | None = None,
    method: Method | str | None = None,
    domain: Domain | str | None = None,
    timestep: float | None = None,
    integrator: str | None = None,
    idealisation: str | None = None,
    gear_mesh: str | None = None,
    progress: bool = False,
) -> Response:
    """The response of a storey with its device to a ground motion, by either engine.

    Args:
        hardware: the hardware, or the path of its TOML file.
        motion: a ground motion, or its specification as `inerter.parse_motion` reads it
            (e.g. "ricker:ap=0.5g,Tp=0.5,t0=1.5", "sine:ap=3,Tp=1", or a record's path).
        engine: "reduced" (the paper's equations) or "mujoco" (the multibody model).
        duration: simulated time [s]; by default the motion plus the storey's free decay.
        dt: output step [s]; by default the record's step, or about T0/200.
        model: reduced only: which reduced model (`ReducedModel`); by default the one that
            describes the hardware.
        zeta_d: reduced only: the damping ratio [-] of the comparison damper models.
        method: reduced only: "exact" (default) or "dop853" (the independent check).
        domain: reduced only: "time" (default) or "frequency" (linear models).
        timestep: mujoco only: the integration step [s]; by default chosen from the
            hardware (`inerter.multibody.mjcf.choose_settings`).
        integrator: mujoco only: "Euler", "implicitfast" or "RK4".
        idealisation: mujoco only: "hardware" (real masses, default) or "paper".
        gear_mesh: mujoco only: "rigid" (default) or "compliant" meshes.
        progress: a progress bar on stderr for work longer than 2 s (when it is a terminal;
            the exact reduced engine takes well under that on any record).

    Returns:
        A `Response`: time histories at the output samples, with named channels and units.

    Raises:
        InputError: an option the engine does not take, or a value it does not allow.
    """
    engine = _choice(Engine, engine, "engine")
    given = {name for name, value in dict(model=model, zeta_d=zeta_d, method=method, domain=domain,
                                          timestep=timestep, integrator=integrator, idealisation=idealisation,
                                          gear_mesh=gear_mesh).items() if value is not None}
    for other, options in ENGINE_OPTIONS.items():
        if other is not engine:
            for name in sorted(given & options):
                raise InputError(f"{name}: only the {other.value} engine takes it (engine = {engine.value!r})",
                                 option=name)
    if not isinstance(hardware, Hardware):
        hardware = load_hardware(hardware)
    if not isinstance(motion, GroundMotion):
        motion = parse_motion(motion)
    if engine is Engine.MUJOCO:
        from inerter.multibody.mjcf import Idealisation
        from inerter.multibody.engine import simulate_mujoco

        mesh = _choice(GearMesh, gear_mesh or GearMesh.RIGID, "gear_mesh")
        settings = resolve_settings(hardware, motion, timestep=timestep, integrator=integrator, gear_mesh=mesh)
        return simulate_mujoco(hardware, motion, duration=duration, dt=dt, settings=settings,
                               idealisation=_choice(Idealisation, idealisation or Idealisation.HARDWARE,
                                                    "idealisation"), gear_mesh=mesh, progress=progress)
    model = None if model is None else _choice(ReducedModel, model, "model")
    if model is None and not hardware.is_ideal:  # a real gear train: the imperfect inerter, event by event
        from inerter.reduced.imperfect import simulate_imperfect

        for name, value in (("method", method), ("domain", domain)):
            if value is not None:
                raise InputError(f"{name} = {getattr(value, 'value', value)!r}: the imperfect reduced model (this "
                                 "hardware has play, friction or drag) is solved event by event only", option=name)
        return simulate_imperfect(hardware, motion, duration=duration, dt=dt)
    domain = _choice(Domain, domain or Domain.TIME, "domain")
    if domain is Domain.FREQUENCY:
        if method is not None:
            raise InputError(f"method = {getattr(method, 'value', method)!r}: only the time domain takes it",
                             option="method")
        return simulate_frequency_domain(hardware, motion, model=model, zeta_d=zeta_d, duration=duration, dt=dt)
    return simulate_reduced(hardware, motion, model=model, zeta_d=zeta_d, duration=duration, dt=dt,
                            method=_choice(Method, method or Method.EXACT, "method"), progress=progress)


def resolve_settings(
    hardware: Hardware,
    motion: GroundMotion | None,
    *,
    timestep: float | None = None,
    integrator: Integrator | str | None = None,
    gear_mesh: GearMesh | str = GearMesh.RIGID,
    clutch: ClutchModel | str = ClutchModel.LOCK,
) -> SolverSettings:
    """The MuJoCo solver settings of a run: `choose_settings` from the hardware and the
    motion's own step (none for `motion` None: a model built without a motion), with the
    `timestep` [s] and the `integrator` ("Euler", "implicitfast", "RK4") given instead of
    the chosen ones where they are given. `gear_mesh` ("rigid", "compliant") and `clutch`
    ("lock", "viscous") are those of the run: compliant meshes and viscous clutches ask for
    finer steps.

    Raises:
        InputError: a value outside the choices, or a timestep that is not a number > 0 s,
            naming the keyword argument (`InputError.option`).
    """
    mesh = _choice(GearMesh, gear_mesh, "gear_mesh")
    clutch = _choice(ClutchModel, clutch, "clutch")
    settings = choose_settings(hardware, max_step=None if motion is None else motion.max_step, gear_mesh=mesh,
                               clutch=clutch)
    if timestep is None and integrator is None:
        return settings
    return SolverSettings(timestep=settings.timestep if timestep is None else timestep,
                          integrator=settings.integrator if integrator is None else _choice(Integrator, integrator,
                                                                                             "integrator"),
                          clutch=settings.clutch)


@dataclasses.dataclass(frozen=True)
class WorkEstimate:
    """The size of a run, known before it starts (`estimate_work`).

    Attributes:
        duration: simulated time [s], given or the default (`inerter.sampling.default_duration`).
        output_step: the output step [s], given or the engine's default; None where the
            engine chooses it only as it runs (compliant meshes: their ringing).
        samples: output steps, duration / output_step [-] (None with `output_step`).
        timestep: the MuJoCo timestep [s]; None for the reduced engine.
        steps: MuJoCo steps over all the runs [-]; 0 for the reduced engine.
        state_bytes: memory of the states MuJoCo returns for them [bytes]: time, positions
            and velocities, and the controls, 8 bytes each per step; 0 for the reduced engine.
        rule: the time scale the MuJoCo timestep resolves (`timestep_rules`), the one
            nearest to it; None for the reduced engine.
    """

    duration: float
    output_step: float | None
    samples: float | None
    timestep: float | None = None
    steps: float = 0.0
    state_bytes: float = 0.0
    rule: TimestepRule | None = None


def estimate_work(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    engine: Engine | str = Engine.REDUCED,
    settings: SolverSettings | None = None,
    gear_mesh: GearMesh | str = GearMesh.RIGID,
    duration: float | None = None,
    dt: float | None = None,
    runs: tuple[float, ...] = (1.0,),
) -> WorkEstimate:
    """How large a run of `hardware` under `motion` is, before it starts: its duration [s]
    and output samples, and for the mujoco engine its steps and the memory of their states.

    Args:
        engine: "reduced" or "mujoco".
        settings: mujoco: the solver settings (default: `resolve_settings` with `gear_mesh`).
        gear_mesh: mujoco: "rigid" (default) or "compliant" meshes.
        duration: simulated time [s]; by default the motion plus 3 periods of the slowest mode.
        dt: output step [s]; by default the engine's (`inerter.sampling`).
        runs: mujoco: the timesteps of the runs per `settings.timestep` [-], each a run
            over the whole duration (e.g. (1.0, 0.5): at the timestep and at half of it).

    Raises:
        InputError: a duration or dt that is not a number > 0 s, an engine or mesh outside
            the choices, naming the keyword argument (`InputError.option`).
    """
    engine = _choice(Engine, engine, "engine")
    mesh = _choice(GearMesh, gear_mesh, "gear_mesh")
    duration = default_duration(hardware, motion) if duration is None else check_positive(
        "duration", duration, option="duration")
    if dt is not None:
        dt = check_positive("dt", dt, option="dt")
    if engine is Engine.REDUCED:
        step = default_step(hardware, motion) if dt is None else dt
        return WorkEstimate(duration, step, duration / step)
    if settings is None:
        settings = resolve_settings(hardware, motion, gear_mesh=mesh)
    h = settings.timestep
    if dt is not None:
        step = dt
    elif mesh is GearMesh.RIGID:
        step = multibody_output_step(hardware, h)
    else:
        step = None  # compliant meshes are sampled finer, as they ring: the engine chooses it
    steps = sum(duration / (h * r) for r in runs)
    # the states MuJoCo returns, 1 + 2 nq each (time, positions, velocities), and the controls
    one_way = sum(c.clutch is ClutchKind.ONE_WAY for c in hardware.chains)
    dofs = 2 + (hardware.frame.kind is FrameKind.FLEXIBLE) + sum(len(c.stages) for c in hardware.chains) + one_way
    memory = 8.0 * steps * (1 + 2 * dofs + 1 + one_way)
    rules = timestep_rules(hardware, max_step=motion.max_step, gear_mesh=mesh, clutch=settings.clutch)
    rule = min(rules, key=lambda rule: abs(math.log(rule.timestep / h)) if rule.timestep > 0.0 else math.inf)
    return WorkEstimate(duration, step, None if step is None else duration / step, h, steps, memory, rule)


def hardware_info(hardware: Hardware) -> dict[str, float | str]:
    """What `inerter info` shows of a hardware: its `Hardware.summary()` (the derived
    quantities, named with their units), then the sigma [-] measured on its MuJoCo model
    where no chain has a clutch (`inerter.multibody.engine.measured_sigma`), its gear
    material's name and allowable bending and contact stresses [Pa] where given, and each
    compliant mesh's stiffness [N/m] and period [s] (`mesh_modes`), or why compliant meshes
    are not available (e.g. a clutch pinion without inertia)."""
    info = hardware.summary()
    if hardware.chains and all(c.clutch is ClutchKind.NONE for c in hardware.chains):
        from inerter.multibody.engine import measured_sigma

        info["sigma measured in MuJoCo [-]"] = measured_sigma(hardware)
    material = hardware.gear_material
    info["gear material"] = material.name
    for key in ("allowable_bending_stress", "allowable_contact_stress"):
        if getattr(material, key) is not None:
            info[f"{key} [Pa]"] = getattr(material, key)
    if hardware.chains:
        try:
            for mode in mesh_modes(hardware):
                info[f"{mode.name} stiffness [N/m], compliant"] = mode.stiffness
                info[f"{mode.name} period [s], compliant"] = mode.period
        except InputError as error:  # e.g. a clutch pinion without inertia: rigid meshes only
            info["compliant meshes"] = f"not available: {error}"
    return info

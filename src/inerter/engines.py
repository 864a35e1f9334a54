"""One entry point to both engines: `simulate(hardware, motion, *, engine=..., **options)`.

The paper's reduced equations (`inerter.reduced.models`) and the multibody model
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

import enum
import os
from typing import Any

from inerter.errors import InputError
from inerter.hardware.description import Hardware
from inerter.hardware.files import load_hardware
from inerter.motions.records import GroundMotion, parse_motion
from inerter.reduced.simulate import Method, simulate_reduced
from inerter.reduced.frequency import simulate_frequency_domain
from inerter.reduced.equations import ReducedModel
from inerter.response import Engine, Response

__all__ = ["Domain", "ENGINE_OPTIONS", "simulate"]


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
        from inerter.multibody.mjcf import GearMesh, Idealisation, Integrator, SolverSettings, choose_settings
        from inerter.multibody.engine import simulate_mujoco

        mesh = _choice(GearMesh, gear_mesh or GearMesh.RIGID, "gear_mesh")
        settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=mesh)
        if timestep is not None or integrator is not None:
            settings = SolverSettings(
                timestep=settings.timestep if timestep is None else timestep,
                integrator=settings.integrator if integrator is None else _choice(Integrator, integrator, "integrator"))
        return simulate_mujoco(hardware, motion, duration=duration, dt=dt, settings=settings,
                               idealisation=_choice(Idealisation, idealisation or Idealisation.HARDWARE,
                                                    "idealisation"), gear_mesh=mesh, progress=progress)
    model = None if model is None else _choice(ReducedModel, model, "model")
    domain = _choice(Domain, domain or Domain.TIME, "domain")
    if domain is Domain.FREQUENCY:
        if method is not None:
            raise InputError(f"method = {getattr(method, 'value', method)!r}: only the time domain takes it",
                             option="method")
        return simulate_frequency_domain(hardware, motion, model=model, zeta_d=zeta_d, duration=duration, dt=dt)
    return simulate_reduced(hardware, motion, model=model, zeta_d=zeta_d, duration=duration, dt=dt,
                            method=_choice(Method, method or Method.EXACT, "method"), progress=progress)

"""From the paper's nondimensional parameters to hardware a machine designer would accept.

`design(period, sigma, ...)` returns a `Hardware` whose derived sigma, lambda/T0 and
tau_f/T0 equal the requested values (to rounding), built by these rules:

1. Every mesh is a spur mesh with a 20-tooth pinion (no undercut at 20 degrees pressure
   angle needs 17 or more) and the same gear ratio z_gear / z_pinion = r, a whole number
   of gear teeth from 40 to 160, so 2 <= r <= 8 (the usual range of a single spur stage).
2. Each mesh's module is the smallest ISO 54 module for which, with face width b = 10 m,
   the pinion's Lewis bending stress stays below 200 MPa (through-hardened steel; the
   20-tooth pinion, Y = 0.322, is weaker than the rack or gear it meshes with) and the
   Hertz contact stress below 866 MPa (rule 6), under the tangential force that mesh
   carries when the storey accelerates at `design_acceleration` relative to the ground:
   M_R a at the rack, and at most M_R a / v_j at the mesh after stage j, where
   v_j = (R_1 / rho_1) ... (R_j / rho_j) is that mesh's pitch-line speed per u' (power
   balance; its share of the rotational mass is smaller still, so this is conservative).
   R_j belongs to the next mesh's module, so the modules are chosen in turn along the
   chain. (The speed ratio R_j / rho_j is smaller than the tooth ratio r when the module
   falls along the chain: sizing by r underestimated the later meshes' loads by about
   r / (R_j / rho_j), found with `inerter loads`.)
3. Pinions and intermediate gearwheels are solid steel disks as thick as their face width;
   their inertia is included in sigma (eq 20 with pinions).
4. The last gearwheel is the flywheel: a solid steel disk of radius r times its pinion's,
   whose thickness is solved so that sigma is exact. Of the admissible ratios r, the one
   giving the flywheel closest to a thickness of 1/10 of its diameter is chosen.
5. A flexible frame gets kf = M_R / lambda^2 and cf = tau_f kf (eqs 39-42).
6. The gear material is through-hardened steel whose allowables are the bending stress of
   rule 2 and the AGMA grade-1 contact strength at 300 HB, S_c = 2.22 H_B + 200 MPa =
   866 MPa (Shigley, Fig. 14-5); E = 207 GPa, nu = 0.292.
7. With `generator` = `always` or `idle`, a generator on the flywheel's shaft gets the
   damping c = J / tau_g that stops a free chain with time constant tau_g =
   `braking_ratio` T0 (default 0.05 T0: an idle chain has lost 1 - e^-10 of its speed by
   the time the storey turns back, half a period later). The file can override it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from inerter.constants import G
from inerter.errors import InputError, check_nonnegative, check_positive
from inerter.hardware.gearing import RACK, bending_stress, contact_stress, elastic_coefficient, lewis_form_factor
from inerter.hardware.description import (MATERIALS, MAX_DAMPING_RATIO, MAX_FRAME_DAMPING, MAX_FRAME_STIFFNESS, MAX_GENERATOR_DAMPING, MAX_LENGTH, MAX_MASS, MAX_PERIOD, MIN_PERIOD, Chain, ClutchKind, Frame, FrameKind, GearMaterial, GeneratorMode, Hardware, Sense, Stage, Storey)
from inerter.hardware.files import check_name

__all__ = ["ISO_MODULES", "LUBRICATED_STEEL_MU", "at_period", "design", "minimum_backlash", "typical_imperfections"]


# ISO 54 modules [m], series 1 (then series 2 above 50 mm).
ISO_MODULES = tuple(
    m / 1000.0
    for m in (1, 1.25, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 32, 40, 50, 60, 70, 80, 90, 100)
)
PINION_TEETH = 20
FACE_WIDTH_PER_MODULE = 10.0
LEWIS_FORM_FACTOR = lewis_form_factor(PINION_TEETH)  # 0.322, 20 teeth, 20 deg full depth
ALLOWABLE_BENDING_STRESS = 200e6  # Pa
RATIO_RANGE = (2, 8)
TARGET_THICKNESS_PER_DIAMETER = 0.1
# The defaults of `design` (and of `inerter design`): storey mass m [kg], storey damping
# ratio zeta [-], stages per chain, tau_g / T0 [-] (rule 7), design acceleration [m/s^2].
DEFAULT_MASS = 1.0e5
DEFAULT_ZETA = 0.0
DEFAULT_STAGES = 2
DEFAULT_BRAKING_RATIO = 0.05
DEFAULT_DESIGN_ACCELERATION = 0.5 * G
# Rule 6: through-hardened steel, 300 HB; AGMA grade 1 contact strength 2.22 HB + 200 MPa.
GEAR_MATERIAL = GearMaterial("through-hardened-steel", 207e9, 0.292, ALLOWABLE_BENDING_STRESS, 866e6)
ELASTIC_COEFFICIENT = elastic_coefficient(GEAR_MATERIAL.youngs_modulus, GEAR_MATERIAL.poisson_ratio)  # sqrt(Pa)
STEEL = MATERIALS["steel"]


# The thinnest flywheel disk the rules make [m]: where the other stages nearly give M_R
# alone, eq 20 asks for a disk of a few tens of nanometres (hypothesis found sigma = 1.278 at
# T0 = 1 s, two stages: 55 nm), which no workshop turns; that gear ratio is then passed over.
MIN_FLYWHEEL_THICKNESS = 1e-3
# The largest lambda / T0 taken [-]: a frame whose retardation time is a hundred storey
# periods carries no force worth a device (the paper's Fig. 8 spans 0.01 to 0.04); far
# beyond it kf = M_R / lambda^2 underflows to 0.
MAX_LAMBDA_RATIO = 100.0


def _allowable(force: float, module: float, gear_teeth: float) -> bool:
    """Whether a mesh of `module` with a 20-tooth pinion and a `gear_teeth` gear (RACK for
    the rack) carries the tangential `force` [N] within rule 2's stresses."""
    width = FACE_WIDTH_PER_MODULE * module
    bending = bending_stress(force, width, module, LEWIS_FORM_FACTOR)
    contact = contact_stress(force, width, module * PINION_TEETH / 2.0, module * gear_teeth / 2.0, 20.0,
                             ELASTIC_COEFFICIENT)
    return bending <= GEAR_MATERIAL.allowable_bending_stress and contact <= GEAR_MATERIAL.allowable_contact_stress


def _module_for(force_at, gear_teeth: float, where: str) -> float:
    """Smallest ISO module whose mesh carries `force_at(module)` [N] allowably."""
    for module in ISO_MODULES:
        if _allowable(force_at(module), module, gear_teeth):
            return module
    raise InputError(
        f"design: the {where} force {force_at(ISO_MODULES[-1]):.3g} N needs a module above the largest of "
        f"{ISO_MODULES[-1] * 1000:.0f} mm; split the storey mass over several devices (smaller `mass`) or "
        "lower `design_acceleration`"
    )


def _chain(rotational_mass: float, stages: int, gear_teeth: int, design_acceleration: float) -> Chain | float | None:
    """The chain for one whole gear ratio, or None when its flywheel cannot be made: too
    thin, or (its thickness [m] instead) thicker than MAX_LENGTH."""
    ratio = gear_teeth / PINION_TEETH
    force = rotational_mass * design_acceleration  # at the rack (rule 2)
    modules = [_module_for(lambda m: force, RACK, "rack")]
    speed = 1.0  # v_j, the pitch-line speed of the mesh after stage j per u'
    for j in range(1, stages):
        rho = modules[j - 1] * PINION_TEETH / 2.0
        modules.append(_module_for(lambda m: force / (speed * (m * gear_teeth / 2.0) / rho), gear_teeth,
                                   f"stage-{j + 1} mesh"))
        speed *= (modules[j] * gear_teeth / 2.0) / rho
    widths = [FACE_WIDTH_PER_MODULE * m for m in modules]
    pinion_radii = [m * PINION_TEETH / 2.0 for m in modules]
    gear_radii = [modules[j + 1] * gear_teeth / 2.0 for j in range(stages - 1)]
    gear_radii.append(ratio * pinion_radii[-1])
    stage_list = []
    for j in range(stages):
        pinion_mass = STEEL * math.pi * pinion_radii[j] ** 2 * widths[j]
        common = dict(
            pinion_radius=pinion_radii[j],
            gear_radius=gear_radii[j],
            module=modules[j],
            face_width=widths[j],
            pressure_angle_deg=20.0,
            pinion_mass=pinion_mass,
        )
        if j + 1 < stages:
            stage_list.append(Stage(**common, flywheel_mass=STEEL * math.pi * gear_radii[j] ** 2 * widths[j + 1]))
        else:
            stage_list.append(Stage(**common, flywheel_thickness=1.0, density=STEEL))  # resized below
    trial = Chain(tuple(stage_list))
    speeds = trial.shaft_speed_ratios
    inertias = np.array([s.shaft_total_inertia for s in stage_list])
    rest = float(np.sum(inertias[:-1] * speeds[:-1] ** 2)) + stage_list[-1].pinion_inertia * speeds[-1] ** 2
    flywheel_radius = gear_radii[-1]
    # M_R = rest + (1/2) rho pi R^4 t theta_n'^2  (eq 20) solved for the thickness t.
    thickness = (rotational_mass - rest) / (0.5 * STEEL * math.pi * flywheel_radius**4 * speeds[-1] ** 2)
    if thickness < MIN_FLYWHEEL_THICKNESS:  # the other stages alone nearly give M_R: no flywheel to make
        return None
    if thickness > MAX_LENGTH:  # gears too small for M_R (a tiny design acceleration): a flywheel no one turns
        return thickness
    last = stage_list[-1]
    stage_list[-1] = Stage(
        pinion_radius=last.pinion_radius,
        gear_radius=last.gear_radius,
        module=last.module,
        face_width=last.face_width,
        pressure_angle_deg=last.pressure_angle_deg,
        pinion_mass=last.pinion_mass,
        flywheel_thickness=thickness,
        density=STEEL,
    )
    return Chain(tuple(stage_list))


def _with_generator(chain: Chain, braking_ratio: float, period: float) -> tuple[Stage, ...]:
    """The stages with a generator on the last shaft that brakes the free chain with time
    constant tau_g = `braking_ratio` `period` [s]: c = J / tau_g, J = M_R / r_n^2 the chain's
    inertia seen at that shaft (r_n = theta_n' / u')."""
    ratio = float(chain.shaft_speed_ratios[-1])
    inertia = chain.rotational_mass / ratio**2
    damping = inertia / (braking_ratio * period)
    if damping > MAX_GENERATOR_DAMPING:
        raise InputError(f"braking_ratio = {braking_ratio:g}: gives a generator damping c = J / tau_g = "
                         f"{damping:.3g} N m s/rad, above the {MAX_GENERATOR_DAMPING:g} allowed; allowed "
                         f"`braking_ratio` >= {inertia / (MAX_GENERATOR_DAMPING * period):.3g} here",
                         option="braking_ratio")
    return chain.stages[:-1] + (dataclasses.replace(chain.stages[-1], generator_damping=damping),)


def design(
    period: float,
    sigma: float,
    *,
    mass: float = DEFAULT_MASS,
    zeta: float = DEFAULT_ZETA,
    stages: int = DEFAULT_STAGES,
    lambda_ratio: float | None = None,
    tau_ratio: float | None = None,
    pair: bool = False,
    generator: GeneratorMode = GeneratorMode.NONE,
    braking_ratio: float = DEFAULT_BRAKING_RATIO,
    design_acceleration: float = DEFAULT_DESIGN_ACCELERATION,
    name: str | None = None,
) -> Hardware:
    """Hardware realising the paper's parameters.

    Args:
        period: T0, natural period of the storey [s].
        sigma: sigma = M_R / m [-] of the chain (of each chain for a pair); 0 for no chain.
        mass: storey mass m [kg].
        zeta: storey damping ratio [-].
        stages: number of pinion/gearwheel stages per chain (1 to 4).
        lambda_ratio: lambda / T0 [-] of a flexible frame (eq 41); None for a rigid frame.
        tau_ratio: tau_f / T0 [-] of a flexible frame (eq 42); 0 when not given.
        pair: two one-way chains of opposite senses (eqs 26-27) instead of one chain.
        generator: generator mode of every chain; for `always` and `idle` a generator on
            the flywheel's shaft brakes the freely spinning chain with a time constant of
            `braking_ratio` T0 (rule 7 of the module docstring).
        braking_ratio: tau_g / T0 [-], the idle chain's braking time per storey period.
        design_acceleration: relative acceleration that sizes the meshes [m/s^2].
        name: name written in the hardware file.

    Raises:
        InputError: a parameter is out of range, or no admissible hardware exists.
    """
    period = check_positive("period", period, option="period")
    if not MIN_PERIOD <= period <= MAX_PERIOD:
        raise InputError(f"period = {period:g} s: allowed {MIN_PERIOD:g} to {MAX_PERIOD:g} s", option="period")
    sigma = check_nonnegative("sigma", sigma, option="sigma")
    mass = check_positive("mass", mass, option="mass")
    if mass > MAX_MASS:
        raise InputError(f"mass = {mass:g} kg: allowed > 0 and up to {MAX_MASS:g} kg", option="mass")
    zeta = check_nonnegative("zeta", zeta, option="zeta")
    if zeta > MAX_DAMPING_RATIO:
        raise InputError(f"zeta = {zeta:g}: allowed 0 to {MAX_DAMPING_RATIO:g}", option="zeta")
    design_acceleration = check_positive("design_acceleration", design_acceleration, option="design_acceleration")
    if isinstance(stages, bool) or not isinstance(stages, int) or not 1 <= stages <= 4:
        raise InputError(f"stages = {stages!r}: allowed 1, 2, 3 or 4", option="stages")
    if tau_ratio is not None and lambda_ratio is None:
        raise InputError(f"tau_ratio = {tau_ratio:g}: needs `lambda_ratio` (a flexible frame)", option="tau_ratio")
    if lambda_ratio is not None:
        lambda_ratio = check_positive("lambda_ratio", lambda_ratio, option="lambda_ratio")
        if lambda_ratio > MAX_LAMBDA_RATIO:
            raise InputError(f"lambda_ratio = {lambda_ratio:g}: allowed > 0 and up to {MAX_LAMBDA_RATIO:g} "
                             "(lambda / T0 of a flexible frame)", option="lambda_ratio")
        if sigma == 0.0:
            raise InputError("lambda_ratio: needs `sigma` > 0 (lambda = sqrt(M_R / kf))", option="lambda_ratio")
    tau_ratio = check_nonnegative("tau_ratio", 0.0 if tau_ratio is None else tau_ratio, option="tau_ratio")

    storey = Storey(mass, mass * (2.0 * math.pi / period) ** 2, zeta)
    if name is not None:
        try:
            check_name("name", name)
        except InputError as error:
            raise InputError(str(error), option="name") from None
    else:
        name = f"T{period:g}-sigma{sigma:g}" + ("-pair" if pair else "")
        if lambda_ratio is not None:
            name += f"-lambda{lambda_ratio:g}"
        name = name.replace(".", "p")

    chains: tuple[Chain, ...] = ()
    if sigma > 0.0:
        rotational_mass = sigma * mass
        best = None
        thickest = None
        for gear_teeth in range(RATIO_RANGE[0] * PINION_TEETH, RATIO_RANGE[1] * PINION_TEETH + 1):
            chain = _chain(rotational_mass, stages, gear_teeth, design_acceleration)
            if isinstance(chain, float):
                thickest = chain if thickest is None else min(thickest, chain)
                continue
            if chain is None:
                continue
            flywheel = chain.stages[-1]
            misfit = abs(math.log(flywheel.flywheel_thickness / (2.0 * flywheel.gear_radius) / TARGET_THICKNESS_PER_DIAMETER))
            if best is None or misfit < best[0]:
                best = (misfit, chain)
        if best is None and thickest is not None:
            raise InputError(
                f"design_acceleration = {design_acceleration:g} m/s^2: the smallest gears that carry it need a "
                f"flywheel {thickest:.3g} m thick for sigma = {sigma:g}, above the {MAX_LENGTH:g} m allowed; give a "
                "larger `design_acceleration` (default 0.5 g) or more `stages`", option="design_acceleration"
            )
        if best is None:
            raise InputError(
                f"stages = {stages}: the gearwheels alone exceed sigma = {sigma:g}; use fewer stages", option="stages"
            )
        stages = best[1].stages
        generator = GeneratorMode(generator)
        if generator is not GeneratorMode.NONE:
            braking_ratio = check_positive("braking_ratio", braking_ratio, option="braking_ratio")
            stages = _with_generator(Chain(stages), braking_ratio, period)
        if pair:
            chains = (
                Chain(stages, "front", ClutchKind.ONE_WAY, Sense.POSITIVE, generator),
                Chain(stages, "back", ClutchKind.ONE_WAY, Sense.NEGATIVE, generator),
            )
        else:
            if generator is GeneratorMode.IDLE:
                raise InputError("generator = 'idle': needs a one-way clutch, i.e. `pair=True`", option="generator")
            chains = (Chain(stages, "chain", generator=generator),)
    elif pair:
        raise InputError("pair: needs `sigma` > 0", option="pair")

    frame = Frame()
    hardware = Hardware(storey, frame, chains, name, GEAR_MATERIAL)
    if lambda_ratio is not None:
        root = math.sqrt(hardware.rotational_mass) / (lambda_ratio * period)
        kf = root * root  # eq 39, kf = M_R / lambda^2 (inf, not an OverflowError, for a tiny lambda)
        if kf > MAX_FRAME_STIFFNESS or tau_ratio * period * kf > MAX_FRAME_DAMPING:
            smallest = math.sqrt(hardware.rotational_mass / MAX_FRAME_STIFFNESS) / period
            if tau_ratio * period * kf > MAX_FRAME_DAMPING and kf <= MAX_FRAME_STIFFNESS:
                raise InputError(f"tau_ratio = {tau_ratio:g}: gives a frame damping cf = {tau_ratio * period * kf:.3g} "
                                 f"N s/m, above the {MAX_FRAME_DAMPING:g} a frame can have; give a smaller `tau_ratio`",
                                 option="tau_ratio")
            raise InputError(f"lambda_ratio = {lambda_ratio:g}: gives a frame stiffness kf = M_R / lambda^2 = {kf:.3g} "
                             f"N/m (eq 39), above the {MAX_FRAME_STIFFNESS:g} N/m a frame can have; allowed "
                             f"`lambda_ratio` >= {smallest:.3g} here (or a rigid frame: no `lambda_ratio`)",
                             option="lambda_ratio")
        frame = Frame(FrameKind.FLEXIBLE, kf, tau_ratio * period * kf)
        hardware = Hardware(storey, frame, chains, name, GEAR_MATERIAL)
    return hardware


def at_period(hardware: Hardware, period: float, *, keep_ratios: bool = True) -> Hardware:
    """The same hardware with the storey stiffness retuned to natural period `period` [s].

    With `keep_ratios` (a design family, as the paper's spectra hold it), the frame follows
    so that lambda/T0 and tau_f/T0 stay (kf ~ 1/T0^2, cf ~ 1/T0, rule 5) and so does every
    generator's damping (~ 1/T0, rule 7): the result is `design` at that period, without
    sizing the gears again (they do not depend on T0). Without it, only the storey changes
    (a real device on storeys of other periods): sigma, lambda and tau_f stay.
    """
    period = check_positive("period", period)
    storey = hardware.storey
    scale = hardware.T0 / period
    new_storey = dataclasses.replace(storey, stiffness=storey.mass * (2.0 * math.pi / period) ** 2)
    if not keep_ratios:
        return dataclasses.replace(hardware, storey=new_storey)
    frame = hardware.frame
    if frame.kind is FrameKind.FLEXIBLE:
        frame = dataclasses.replace(frame, stiffness=frame.stiffness * scale**2, damping=frame.damping * scale)
    chains = tuple(
        dataclasses.replace(chain, stages=tuple(dataclasses.replace(s, generator_damping=s.generator_damping * scale)
                                                for s in chain.stages))
        if any(s.generator_damping for s in chain.stages) else chain
        for chain in hardware.chains)
    return dataclasses.replace(hardware, storey=new_storey, frame=frame, chains=chains)


# Tooth friction of lubricated, case-hardened steel spur gears [-]: 0.03 to 0.1, 0.05 a
# usual mean (Niemann & Winter, Maschinenelemente II, 1989, ch. 21; the range ISO/TR
# 14179-2 spans for mixed to full-film lubrication).
LUBRICATED_STEEL_MU = (0.03, 0.05, 0.1)


def minimum_backlash(module: float, centre_distance: float) -> float:
    """ISO/TR 10064-2:1996's recommended minimum normal backlash of industrial drives,
    j_bn,min = (2/3)(0.06 + 0.0005 a + 0.03 m_n) [mm], for the module m_n [m] and centre
    distance a [m]; returned in m, at the pitch circle (divided by cos 20 deg)."""
    mm = (2.0 / 3.0) * (0.06 + 0.0005 * abs(centre_distance) * 1e3 + 0.03 * module * 1e3)
    return mm * 1e-3 / math.cos(math.radians(20.0))


def typical_imperfections(hardware: Hardware) -> list[str]:
    """Lines that offer typical values of the real gear train's fields for `hardware`'s
    meshes, with their sources (`inerter design` writes them as comments): the minimum
    backlash of ISO/TR 10064-2 for each mesh (a rack has no centre distance: its pinion's
    pitch radius stands for it), and mu for lubricated steel teeth."""
    lines = ["Typical imperfections, not applied (copy into a [[chain.stage]] to model a real device):",
             f"  mesh_friction = {LUBRICATED_STEEL_MU[1]:g} (lubricated steel teeth: {LUBRICATED_STEEL_MU[0]:g} to "
             f"{LUBRICATED_STEEL_MU[2]:g}; Niemann & Winter 1989)"]
    chain = hardware.chains[0] if hardware.chains else None
    if chain is not None:
        for j, stage in enumerate(chain.stages):
            a = stage.pinion_radius + (chain.stages[j - 1].gear_radius if j > 0 else 0.0)
            b = minimum_backlash(stage.module, a)
            lines.append(f"  stage[{j}] backlash >= {b:.3g} m (ISO/TR 10064-2 minimum for module "
                         f"{stage.module * 1e3:g} mm, centre distance {a * 1e3:.4g} mm)")
    return lines

"""The hardware description: storey, support frame, flywheel chains (read from TOML by `inerter.hardware.files`).

Everything here is in SI units (m, kg, s, N, rad) except the pressure angle, which the
file and the objects give in degrees as gear designers do (`pressure_angle_deg`).

The derived quantities of the paper (Makris & Kampas 2016) are properties computed from
the hardware, never typed in: the rotational mass M_R (eq 20, generalised to include the
pinion and shaft inertias), sigma = M_R / m, lambda = sqrt(M_R / kf) (eq 39),
tau_f = cf / kf, N = kf / k and T0.

A hardware file looks like this (the `[[chain]]` table repeats for a ratcheted pair)::

    name = "sdof-inerter"
    [storey]
    mass = 1.0e5             # kg
    period = 1.0             # s   (or stiffness = ... N/m, not both)
    damping_ratio = 0.02     # -
    [frame]
    kind = "flexible"        # or "rigid" (then no other keys but mass)
    stiffness = 1.0e9        # N/m
    damping = 1.0e6          # N s/m
    mass = 0.0               # kg
    [[chain]]
    name = "front"
    clutch = "none"          # or "one-way", then sense = "positive" | "negative"
                             # (and ratchet_teeth = 24 for a ratchet; else a sprag)
    generator = "none"       # or "always" | "idle"
    [[chain.stage]]
    pinion_radius = 0.32     # m, pitch radius
    gear_radius = 0.8        # m, pitch radius of the gearwheel (last stage: flywheel radius)
    flywheel_mass = 2525.0   # kg (or flywheel_thickness [m] with material or density)
    pinion_mass = 0.0        # kg, optional
    shaft_inertia = 0.0      # kg m^2, optional
    module = 0.032           # m, of the mesh that drives this stage's pinion
    face_width = 0.32        # m, of that mesh
    pressure_angle_deg = 20.0
    generator_damping = 0.0  # N m s/rad on this shaft, optional
    mesh_stiffness = 2.0e10  # N/m per m of face width, of this pinion's mesh, optional
    mesh_damping_ratio = 0.05  # -, of that mesh, optional
    backlash = 0.0           # m, play of that mesh at the pitch circle, optional
    mesh_friction = 0.0      # -, Coulomb coefficient of its tooth sliding, optional
    bearing_drag = 0.0       # N m, constant drag torque of this shaft's bearings, optional
    bearing_damping = 0.0    # N m s/rad, viscous torque of those bearings, optional
    [gear_material]          # optional: what the teeth are made of (loads, stresses)
    name = "steel"
    youngs_modulus = 207e9   # Pa
    poisson_ratio = 0.292    # -
    allowable_bending_stress = 200e6   # Pa, optional (safety factors need it)
    allowable_contact_stress = 866e6   # Pa, optional

A one-way chain may also give its clutch's imperfections (all optional; left out, the
clutch is rigid, engages with no lost motion and overruns without drag)::

    clutch_stiffness = 2.0e5      # N m/rad, torsional stiffness of the engaged clutch
    clutch_damping_ratio = 0.05   # -, of the engaged clutch's own vibration
    clutch_free_angle = 0.0       # rad, lost motion before a sprag or pawl takes load
    clutch_drag = 0.0             # N m, drag torque while it overruns

The imperfections of a real gear train (`backlash`, `mesh_friction`, `bearing_drag`,
`bearing_damping`, and the clutch's) are all zero by default: the ideal device of the paper.
How each one enters the models, and what it amounts to at the rack (`Chain.reflected_drag`,
`Chain.reflected_backlash`, `Chain.mesh_efficiencies`), is in docs/real-gear-train.md.

The mesh stiffness is used only when a model is built with compliant meshes
(`inerter.multibody.mjcf.GearMesh.COMPLIANT`); its default, 20 N/(mm um), is the mesh stiffness
c_gamma of steel spur gears of ISO 6336-1 (method C). The default gear material is
carbon steel (E = 207 GPa, nu = 0.292) without allowables.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from inerter.errors import InputError, check_bounded, check_finite, check_nonnegative, check_positive

__all__ = [
    "MATERIALS",
    "Chain",
    "ClutchKind",
    "Configuration",
    "Frame",
    "FrameKind",
    "GearMaterial",
    "GeneratorMode",
    "Hardware",
    "Sense",
    "Stage",
    "Storey",
]

# Densities [kg/m^3] of the flywheel materials a hardware file may name.
MATERIALS: dict[str, float] = {
    "steel": 7850.0,
    "cast-iron": 7200.0,
    "aluminium": 2700.0,
}

# Fewest teeth accepted on a pinion or gear. Below ~12 teeth an involute pinion is badly
# undercut at any standard pressure angle; `inerter design` keeps to 20 or more.
MIN_TEETH = 12

# ISO 6336-1 (method C) mesh stiffness of steel spur gears, c_gamma = 20 N/(mm um), in N/m
# per m of face width; and a mesh damping ratio of a few percent, the order lumped
# gear-dynamics models assume (an assumption, not a measured value: set it from tests).
DEFAULT_MESH_STIFFNESS = 2.0e10
DEFAULT_MESH_DAMPING_RATIO = 0.05

# A pitch radius r and module mn give z = 2 r / mn teeth; z must be whole to this tolerance.
_TEETH_TOLERANCE = 1e-6

# Physical bounds on what a hardware file may give. They are far outside any storey and
# device that could be built, so that they refuse only typing errors and absurd values
# (1e300, a period of a millennium), which would otherwise overflow or stall the engines.
#
# Lengths [m]: radii, modules, face widths, flywheel thicknesses. No part of a device in a
# storey is larger than the storey (a few m), so 100 m refuses only mistakes; below a
# micron no tooth can be cut (the finest micro-gears have modules of about 1e-5 m).
MIN_LENGTH = 1e-6
MAX_LENGTH = 100.0
# Masses [kg] of the storey, frame, flywheels and pinions: the heaviest whole buildings
# weigh under 1e9 kg (a storey far less).
MAX_MASS = 1e9
# Density [kg/m^3] of a flywheel: the densest element, osmium, has 2.26e4.
MAX_DENSITY = 1e5
# Polar inertia of a shaft [kg m^2]: that of a disk of MAX_MASS and radius MAX_LENGTH.
MAX_INERTIA = 0.5 * MAX_MASS * MAX_LENGTH**2
# Braking of a generator [N m s/rad]: a 10 MW wind-turbine generator at its ~1 rad/s rated
# speed brakes with c = P / w^2 = 1e7 N m s/rad; this is a hundred of those.
MAX_GENERATOR_DAMPING = 1e9
# Natural period T0 of the storey [s]: buildings have 0.05 to 10 s, isolated ones a few s,
# shaking-table models 0.01 s and up. Beyond these bounds the engines' default steps
# (MuJoCo's T0/2000) fall below the 1e-7 s the command allows, or their default durations
# (several T0) run to hours of simulated time.
MIN_PERIOD = 1e-3
MAX_PERIOD = 1e3
# Frame stiffness [N/m] and damping [N s/m]: braced steel frames have 1e8 to 1e10 N/m; a
# stiffer support is a rigid frame (kind = "rigid").
MAX_FRAME_STIFFNESS = 1e16
MAX_FRAME_DAMPING = 1e16
# Mesh stiffness per face width [N/m per m]: 500 times ISO 6336's steel c_gamma (diamond
# teeth would be about 6 times steel's).
MAX_MESH_STIFFNESS = 1e13
# Damping ratios [-] of the storey and of a mesh: critical is 1. Above 100 the fast decay
# time of the overdamped mode, T0 / (4 pi zeta), is shorter than a few of MuJoCo's default
# T0/2000 steps (RK4 loses stability near zeta = 440) and the reduced equations turn stiff.
MAX_DAMPING_RATIO = 100.0
# Gear material [Pa]: diamond's Young's modulus is 1.2e12 Pa; no allowable stress exceeds
# a tenth of the modulus of steel (2e10 Pa).
MAX_YOUNGS_MODULUS = 1e13
MAX_STRESS = 1e11
# Teeth of a ratchet: a finer ratchet is a sprag (leave ratchet_teeth out).
MAX_RATCHET_TEETH = 100_000
# Tooth friction [-]: dry steel on steel has about 0.6; lubricated teeth 0.03 to 0.1. At 1, a
# 12-tooth pinion on a 12-tooth wheel (MIN_TEETH) loses (pi / 2)(2 / 12) = 26 % of the power
# (`Chain.mesh_efficiencies`), so every accepted mesh passes at least 74 %.
MAX_MESH_FRICTION = 1.0
# Bearing and clutch drag torques [N m]: the largest slewing bearings of cranes and wind
# turbines drag with 1e5 N m; this is ten thousand of those.
MAX_DRAG_TORQUE = 1e9
# Torsional stiffness of an engaged one-way clutch [N m/rad]: large sprag clutches have 1e5
# to 1e7; a stiffer clutch is a rigid one (leave clutch_stiffness out).
MAX_CLUTCH_STIFFNESS = 1e12
# Lost motion of a one-way clutch [rad]: sprags take up well under a degree, a coarse ratchet
# a tooth pitch; more than half a turn is no clutch.
MAX_FREE_ANGLE = math.pi


def _length(field: str, value: object) -> float:
    return check_bounded(field, value, MAX_LENGTH, "m", low=MIN_LENGTH)


def _check_period(mass: float, stiffness: float) -> None:
    period = 2.0 * math.pi * math.sqrt(mass / stiffness)
    if not MIN_PERIOD * (1.0 - 1e-9) <= period <= MAX_PERIOD * (1.0 + 1e-9):  # a period at a bound passes
        raise InputError(
            f"storey.stiffness = {stiffness:g} N/m: with mass = {mass:g} kg gives T0 = {period:g} s; "
            f"allowed T0 {MIN_PERIOD:g} to {MAX_PERIOD:g} s"
        )


class FrameKind(enum.Enum):
    """How the flywheel chains are supported."""

    RIGID = "rigid"
    FLEXIBLE = "flexible"


class ClutchKind(enum.Enum):
    """The coupling between the rack-driven pinion and the first gearwheel of a chain."""

    NONE = "none"
    ONE_WAY = "one-way"


class Sense(enum.Enum):
    """The sense of the storey's relative velocity u' in which a one-way chain resists."""

    POSITIVE = "positive"
    NEGATIVE = "negative"

    @property
    def sign(self) -> float:
        """+1 for POSITIVE, -1 for NEGATIVE: the sign of u' while the chain is driven."""
        return 1.0 if self is Sense.POSITIVE else -1.0


class GeneratorMode(enum.Enum):
    """When the generators on a chain's shafts brake it.

    IDLE: only while the chain's clutch is free and the storey moves against the chain's
    sense (see `inerter.multibody.engine.IdleRule` for why the direction matters).
    """

    NONE = "none"
    ALWAYS = "always"
    IDLE = "idle"


class Configuration(enum.Enum):
    """What the paper's reduced models see in a set of chains."""

    BARE = "bare"  # no chain: the plain oscillator
    SINGLE = "single"  # chains without clutches: one inerter, eq 15 / eqs 38-43
    PAIR = "pair"  # two one-way chains of opposite senses: eqs 26-27 / eqs 52-53
    OTHER = "other"  # anything else (e.g. a lone one-way chain): no reduced model


@dataclasses.dataclass(frozen=True)
class Storey:
    """The single-degree-of-freedom structure.

    Attributes:
        mass: m [kg].
        stiffness: k [N/m].
        damping_ratio: zeta [-], so that c = 2 zeta w0 m.
    """

    mass: float
    stiffness: float
    damping_ratio: float = 0.0

    def __post_init__(self) -> None:
        check_bounded("storey.mass", self.mass, MAX_MASS, "kg")
        check_positive("storey.stiffness", self.stiffness)
        _check_period(self.mass, self.stiffness)
        check_bounded("storey.damping_ratio", self.damping_ratio, MAX_DAMPING_RATIO, "", zero=True)

    @property
    def omega0(self) -> float:
        """w0 = sqrt(k/m) [rad/s]."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def period(self) -> float:
        """T0 = 2 pi / w0 [s]."""
        return 2.0 * math.pi / self.omega0

    @property
    def damping(self) -> float:
        """c = 2 zeta w0 m [N s/m]."""
        return 2.0 * self.damping_ratio * self.omega0 * self.mass


@dataclasses.dataclass(frozen=True)
class Frame:
    """The support of the flywheel axles (chevron frame or abutment).

    Attributes:
        kind: rigid or flexible.
        stiffness: kf [N/m]; `math.inf` for a rigid frame.
        damping: cf [N s/m]; 0 for a rigid frame.
        mass: translational mass of the frame itself [kg] (the reduced models neglect it).
    """

    kind: FrameKind = FrameKind.RIGID
    stiffness: float = math.inf
    damping: float = 0.0
    mass: float = 0.0

    def __post_init__(self) -> None:
        check_bounded("frame.mass", self.mass, MAX_MASS, "kg", zero=True)
        if self.kind is FrameKind.RIGID:
            if self.stiffness != math.inf or self.damping != 0.0:
                raise InputError(
                    f"frame.kind = 'rigid' with stiffness = {self.stiffness:g}, "
                    f"damping = {self.damping:g}: a rigid frame takes no stiffness or damping; "
                    "use kind = 'flexible'"
                )
        else:
            check_bounded("frame.stiffness", self.stiffness, MAX_FRAME_STIFFNESS, "N/m")
            check_bounded("frame.damping", self.damping, MAX_FRAME_DAMPING, "N s/m", zero=True)


@dataclasses.dataclass(frozen=True)
class Stage:
    """One stage of a chain: a pinion and the gearwheel (or flywheel) on the same shaft.

    The pinion of stage 1 meshes with the rack; the pinion of stage j+1 meshes with the
    gearwheel of stage j. The gearwheel of the last stage meshes with nothing: it is the
    flywheel. `module`, `face_width` and `pressure_angle_deg` belong to the mesh that drives
    this stage's pinion.

    Attributes:
        pinion_radius: rho_j, pitch radius of the pinion [m].
        gear_radius: R_j, pitch radius of the gearwheel, or the flywheel's radius [m].
        module: module of the pinion's mesh [m] (pitch radius = module * teeth / 2).
        face_width: face width of the pinion's mesh [m].
        pressure_angle_deg: pressure angle of the pinion's mesh [deg].
        flywheel_mass: mass of the gearwheel/flywheel disk [kg], or None when it is given
            by `flywheel_thickness` and `density`.
        flywheel_thickness: thickness of a uniform flywheel disk [m], or None.
        density: density of that disk [kg/m^3], or None.
        pinion_mass: mass of the pinion as a uniform disk [kg] (0: neglected, as the paper).
        shaft_inertia: polar moment of inertia of the shaft itself [kg m^2].
        generator_damping: braking torque per shaft speed of the generator on this shaft
            [N m s/rad] (0: no generator).
        mesh_stiffness: stiffness of the pinion's mesh along its line of action per unit
            face width [N/m per m] (used by compliant-mesh models only).
        mesh_damping_ratio: damping ratio of that mesh's own vibration [-].
        backlash: circumferential play of the pinion's mesh at the pitch circle [m]
            (0: none; at rest the mesh sits centred in its play).
        mesh_friction: Coulomb coefficient mu of that mesh's tooth sliding [-] (0: none); it
            sets the mesh's efficiency (`Chain.mesh_efficiencies`).
        bearing_drag: constant drag torque of this shaft's bearings [N m] (0: none).
        bearing_damping: viscous torque per speed of those bearings [N m s/rad] (0: none).
    """

    pinion_radius: float
    gear_radius: float
    module: float
    face_width: float
    pressure_angle_deg: float = 20.0
    flywheel_mass: float | None = None
    flywheel_thickness: float | None = None
    density: float | None = None
    pinion_mass: float = 0.0
    shaft_inertia: float = 0.0
    generator_damping: float = 0.0
    mesh_stiffness: float = DEFAULT_MESH_STIFFNESS
    mesh_damping_ratio: float = DEFAULT_MESH_DAMPING_RATIO
    backlash: float = 0.0
    mesh_friction: float = 0.0
    bearing_drag: float = 0.0
    bearing_damping: float = 0.0

    def __post_init__(self) -> None:
        self._validate("stage")

    def _validate(self, where: str) -> None:
        _length(f"{where}.pinion_radius", self.pinion_radius)
        _length(f"{where}.gear_radius", self.gear_radius)
        if self.gear_radius <= self.pinion_radius:
            raise InputError(
                f"{where}.gear_radius = {self.gear_radius:g} m: must be larger than "
                f"its pinion_radius = {self.pinion_radius:g} m"
            )
        _length(f"{where}.module", self.module)
        _length(f"{where}.face_width", self.face_width)
        angle = check_finite(f"{where}.pressure_angle_deg", self.pressure_angle_deg)
        if not 10.0 <= angle <= 35.0:
            raise InputError(f"{where}.pressure_angle_deg = {angle:g}: allowed 10 to 35 degrees")
        by_mass = self.flywheel_mass is not None
        by_geometry = self.flywheel_thickness is not None or self.density is not None
        if by_mass == by_geometry:
            raise InputError(
                f"{where}: give either flywheel_mass, or flywheel_thickness with material "
                "or density (not both, not neither)"
            )
        if by_mass:
            check_bounded(f"{where}.flywheel_mass", self.flywheel_mass, MAX_MASS, "kg")
        else:
            if self.flywheel_thickness is None or self.density is None:
                raise InputError(
                    f"{where}: flywheel_thickness needs material or density, and the reverse"
                )
            _length(f"{where}.flywheel_thickness", self.flywheel_thickness)
            check_bounded(f"{where}.density", self.density, MAX_DENSITY, "kg/m^3")
        check_bounded(f"{where}.pinion_mass", self.pinion_mass, MAX_MASS, "kg", zero=True)
        check_bounded(f"{where}.shaft_inertia", self.shaft_inertia, MAX_INERTIA, "kg m^2", zero=True)
        check_bounded(f"{where}.generator_damping", self.generator_damping, MAX_GENERATOR_DAMPING, "N m s/rad", zero=True)
        check_bounded(f"{where}.mesh_stiffness", self.mesh_stiffness, MAX_MESH_STIFFNESS, "N/m per m")
        check_bounded(f"{where}.mesh_damping_ratio", self.mesh_damping_ratio, MAX_DAMPING_RATIO, "", zero=True)
        pitch = math.pi * self.module
        backlash = check_nonnegative(f"{where}.backlash", self.backlash)
        if backlash >= pitch:
            raise InputError(f"{where}.backlash = {backlash:g} m: allowed 0 up to the circular pitch pi * module = "
                             f"{pitch:g} m (at that the teeth have no thickness left)")
        check_bounded(f"{where}.mesh_friction", self.mesh_friction, MAX_MESH_FRICTION, "", zero=True)
        check_bounded(f"{where}.bearing_drag", self.bearing_drag, MAX_DRAG_TORQUE, "N m", zero=True)
        check_bounded(f"{where}.bearing_damping", self.bearing_damping, MAX_GENERATOR_DAMPING, "N m s/rad", zero=True)

    @property
    def is_ideal(self) -> bool:
        """True when the stage has no play, no tooth or bearing friction: the paper's stage."""
        return self.backlash == 0.0 and self.mesh_friction == 0.0 and self.bearing_drag == 0.0 \
            and self.bearing_damping == 0.0

    @property
    def wheel_thickness(self) -> float:
        """Thickness of the gearwheel/flywheel disk as modelled [m]: flywheel_thickness,
        else (a wheel given by its mass) the stage's face width."""
        return self.flywheel_thickness if self.flywheel_thickness is not None else self.face_width

    @property
    def wheel_mass(self) -> float:
        """Mass of the gearwheel/flywheel disk [kg]."""
        if self.flywheel_mass is not None:
            return float(self.flywheel_mass)
        return float(self.density * math.pi * self.gear_radius**2 * self.flywheel_thickness)

    @property
    def wheel_inertia(self) -> float:
        """I_j = mW_j R_j^2 / 2 [kg m^2], a uniform disk (eq 20)."""
        return 0.5 * self.wheel_mass * self.gear_radius**2

    @property
    def pinion_inertia(self) -> float:
        """Pinion as a uniform disk of its pitch radius [kg m^2]."""
        return 0.5 * self.pinion_mass * self.pinion_radius**2

    @property
    def shaft_mass(self) -> float:
        """What shaft j carries on its bearings: pinion + gearwheel/flywheel [kg]."""
        return self.pinion_mass + self.wheel_mass

    @property
    def shaft_total_inertia(self) -> float:
        """Everything turning with shaft j: wheel + pinion + shaft [kg m^2]."""
        return self.wheel_inertia + self.pinion_inertia + self.shaft_inertia

    @property
    def pinion_teeth(self) -> float:
        """z = 2 rho / module (whole for valid hardware)."""
        return 2.0 * self.pinion_radius / self.module

    @property
    def mesh_stiffness_total(self) -> float:
        """Stiffness of the pinion's mesh along its line of action, c_gamma b [N/m]."""
        return self.mesh_stiffness * self.face_width


@dataclasses.dataclass(frozen=True)
class Chain:
    """A rack-driven chain of stages, with its clutch and generator mode.

    Attributes:
        stages: the stages from the rack on.
        name: a label.
        clutch, sense: the one-way clutch between pinion 1 and gearwheel 1 (or none), and
            the sense of u' in which it drives.
        generator: when the generators on the shafts brake.
        ratchet_teeth: a ratchet of that many teeth; None: a sprag (continuous).
        clutch_stiffness: torsional stiffness of the engaged clutch [N m/rad]; None: rigid.
        clutch_damping_ratio: damping ratio of the engaged clutch's own vibration [-]
            (needs clutch_stiffness).
        clutch_free_angle: lost motion of the clutch before it takes load [rad] (0: none).
        clutch_drag: drag torque of the clutch while it overruns [N m] (0: none).
    """

    stages: tuple[Stage, ...]
    name: str = "chain"
    clutch: ClutchKind = ClutchKind.NONE
    sense: Sense | None = None
    generator: GeneratorMode = GeneratorMode.NONE
    ratchet_teeth: int | None = None
    clutch_stiffness: float | None = None
    clutch_damping_ratio: float = 0.0
    clutch_free_angle: float = 0.0
    clutch_drag: float = 0.0

    def __post_init__(self) -> None:
        self._validate(f"chain '{self.name}'")

    def _validate(self, where: str) -> None:
        if not self.stages:
            raise InputError(f"{where}.stage: a chain needs at least one stage")
        if self.clutch is ClutchKind.ONE_WAY and self.sense is None:
            raise InputError(f"{where}.sense: a one-way clutch needs sense = 'positive' or 'negative'")
        if self.clutch is ClutchKind.NONE and self.sense is not None:
            raise InputError(f"{where}.sense = '{self.sense.value}': only a one-way clutch has a sense")
        if self.ratchet_teeth is not None:
            if self.clutch is not ClutchKind.ONE_WAY:
                raise InputError(f"{where}.ratchet_teeth = {self.ratchet_teeth!r}: only a one-way clutch has teeth")
            if isinstance(self.ratchet_teeth, bool) or not isinstance(self.ratchet_teeth, int) or self.ratchet_teeth < 2:
                raise InputError(f"{where}.ratchet_teeth = {self.ratchet_teeth!r}: allowed a whole number >= 2")
            if self.ratchet_teeth > MAX_RATCHET_TEETH:
                raise InputError(f"{where}.ratchet_teeth = {self.ratchet_teeth:.3g}: allowed up to {MAX_RATCHET_TEETH} "
                                 "(a finer ratchet is a sprag: leave ratchet_teeth out)")
        self._validate_clutch(where)
        for j, stage in enumerate(self.stages):
            stage._validate(f"{where}.stage[{j}]")
            _check_teeth(f"{where}.stage[{j}].pinion_radius", stage.pinion_radius, stage.module)
            if j + 1 < len(self.stages):
                _check_teeth(
                    f"{where}.stage[{j}].gear_radius",
                    stage.gear_radius,
                    self.stages[j + 1].module,
                    note=f" (it meshes with stage[{j + 1}]'s pinion)",
                )
        if not math.isfinite(self.rotational_mass):
            raise InputError(f"{where}.stage: {len(self.stages)} stages give a rotational mass M_R that overflows; "
                             "use fewer stages or smaller gear ratios")

    @property
    def clutch_imperfections(self) -> tuple[str, ...]:
        """The clutch fields given other than the ideal (a rigid clutch, engaging at once,
        overrunning without drag), in their order."""
        return tuple(f.name for f in dataclasses.fields(self)
                     if f.name.startswith("clutch_") and getattr(self, f.name) != f.default)

    def _validate_clutch(self, where: str) -> None:
        given = self.clutch_imperfections
        if given and self.clutch is not ClutchKind.ONE_WAY:
            raise InputError(f"{where}.{given[0]} = {getattr(self, given[0])!r}: only a one-way clutch has it "
                             "(clutch = 'one-way')")
        if self.clutch_stiffness is not None:
            check_bounded(f"{where}.clutch_stiffness", self.clutch_stiffness, MAX_CLUTCH_STIFFNESS, "N m/rad")
        check_bounded(f"{where}.clutch_damping_ratio", self.clutch_damping_ratio, MAX_DAMPING_RATIO, "", zero=True)
        if self.clutch_damping_ratio > 0.0 and self.clutch_stiffness is None:
            raise InputError(f"{where}.clutch_damping_ratio = {self.clutch_damping_ratio:g}: a rigid clutch has no "
                             "damping ratio; give clutch_stiffness [N m/rad] too")
        check_bounded(f"{where}.clutch_free_angle", self.clutch_free_angle, MAX_FREE_ANGLE, "rad", zero=True)
        check_bounded(f"{where}.clutch_drag", self.clutch_drag, MAX_DRAG_TORQUE, "N m", zero=True)

    @property
    def is_ideal(self) -> bool:
        """True when no stage and not the clutch has play, friction, drag or compliance: the
        paper's chain."""
        return all(s.is_ideal for s in self.stages) and not self.clutch_imperfections

    @property
    def mesh_efficiencies(self) -> np.ndarray:
        """eta_j, the efficiency of the mesh that drives stage j's pinion, (n_stages,) [-].

        The sliding of involute teeth grows with the distance s of the contact from the
        pitch point, v_s = s (w1 + w2); a friction mu on the normal force wastes
        mu |s| (1/r1 + 1/r2) / cos(phi) of the power. Averaged over a path of contact of one
        base pitch, equally split between approach and recess (contact ratio 1), that is
        1 - eta = (pi mu / 2) (1/z1 + 1/z2), Buckingham's classic result (Analytical
        Mechanics of Gears, 1949, ch. 17); a rack has 1/z = 0. The efficiency is the
        ratio of the power out to the power in, in either direction of flow.
        """
        wheels = (None,) + self.wheel_teeth[:-1]  # the driver of each stage's pinion: the rack, then gearwheel j-1
        out = np.empty(len(self.stages))
        for j, (stage, driver) in enumerate(zip(self.stages, wheels)):
            inverse = 1.0 / stage.pinion_teeth + (0.0 if driver is None else 1.0 / driver)
            out[j] = 1.0 - 0.5 * math.pi * stage.mesh_friction * inverse
        return out

    @property
    def reflected_drag(self) -> float:
        """F_c = sum_j tau_j |d theta_j / du| [N]: the bearings' drag torques seen at the rack
        as one Coulomb force."""
        drags = np.array([s.bearing_drag for s in self.stages])
        return float(np.sum(drags * self.shaft_speed_ratios))

    @property
    def reflected_bearing_damping(self) -> float:
        """sum_j c_j (d theta_j / du)^2 [N s/m]: the bearings' viscous torques seen at the rack."""
        damping = np.array([s.bearing_damping for s in self.stages])
        return float(np.sum(damping * self.shaft_speed_ratios**2))

    @property
    def reflected_backlash(self) -> float:
        """The play of every mesh reflected to the rack [m]: mesh j's backlash b_j turns
        shaft j freely by b_j / rho_j, which the rack takes up over b_j / (rho_j |d theta_j / du|)."""
        return float(sum(s.backlash / (s.pinion_radius * r) for s, r in zip(self.stages, self.shaft_speed_ratios)))

    @property
    def shaft_speed_ratios(self) -> np.ndarray:
        """theta_j' / u' for each shaft, (n_stages,) [rad/m]: eqs 1, 10, 17."""
        ratios = np.empty(len(self.stages))
        ratio = 1.0 / self.stages[0].pinion_radius  # eq 1
        for j, stage in enumerate(self.stages):
            ratios[j] = ratio
            if j + 1 < len(self.stages):
                ratio *= stage.gear_radius / self.stages[j + 1].pinion_radius  # eq 10
        return ratios

    @property
    def wheel_teeth(self) -> tuple[int | None, ...]:
        """Teeth of each stage's gearwheel, (n_stages,): 2 R_j / m_{j+1}, as it meshes with
        the next stage's pinion (whole for valid hardware); None for the last stage's
        wheel, a plain flywheel that meshes with nothing."""
        return tuple(round(2.0 * stage.gear_radius / nxt.module) for stage, nxt in zip(self.stages, self.stages[1:])
                     ) + (None,)

    @property
    def shaft_senses(self) -> np.ndarray:
        """s_j, the sense in which shaft j turns for u' > 0, (n_stages,) [-]: +1, -1, +1, ...
        (every external mesh reverses it; the speeds are s_j times `shaft_speed_ratios`)."""
        return np.array([1.0 if j % 2 == 0 else -1.0 for j in range(len(self.stages))])

    @property
    def rotational_mass(self) -> float:
        """M_R [kg]: kinetic energy of the chain = M_R u'^2 / 2 (eq 20, with pinions)."""
        inertias = np.array([s.shaft_total_inertia for s in self.stages])
        return float(np.sum(inertias * self.shaft_speed_ratios**2))

    @property
    def generator_damping_equivalent(self) -> float:
        """Translational damping of the chain's generators seen at the rack [N s/m]."""
        damping = np.array([s.generator_damping for s in self.stages])
        return float(np.sum(damping * self.shaft_speed_ratios**2))


def _check_teeth(field: str, radius: float, module: float, note: str = "") -> None:
    teeth = 2.0 * radius / module
    if abs(teeth - round(teeth)) > _TEETH_TOLERANCE * max(1.0, teeth):
        raise InputError(
            f"{field} = {radius:g} m: gives {teeth:.4g} teeth at module {module:g} m{note}; "
            "allowed: a pitch radius of module * z / 2 for whole z"
        )
    if round(teeth) < MIN_TEETH:
        raise InputError(
            f"{field} = {radius:g} m: gives {round(teeth)} teeth at module {module:g} m{note}; "
            f"allowed: at least {MIN_TEETH} teeth"
        )


@dataclasses.dataclass(frozen=True)
class GearMaterial:
    """What the teeth are made of: elastic constants for contact stresses, allowables for
    safety factors.

    Attributes:
        name: a label.
        youngs_modulus: E [Pa].
        poisson_ratio: nu [-].
        allowable_bending_stress: allowable tooth-root bending stress [Pa], or None.
        allowable_contact_stress: allowable surface contact stress [Pa], or None.
    """

    name: str = "steel"
    youngs_modulus: float = 207e9
    poisson_ratio: float = 0.292
    allowable_bending_stress: float | None = None
    allowable_contact_stress: float | None = None

    def __post_init__(self) -> None:
        self._validate("gear_material")

    def _validate(self, where: str) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or '"' in self.name:
            raise InputError(f"{where}.name = {self.name!r}: expected a label (text without quotes)")
        check_bounded(f"{where}.youngs_modulus", self.youngs_modulus, MAX_YOUNGS_MODULUS, "Pa")
        nu = check_finite(f"{where}.poisson_ratio", self.poisson_ratio)
        if not 0.0 <= nu < 0.5:
            raise InputError(f"{where}.poisson_ratio = {nu:g}: allowed 0 <= nu < 0.5")
        for key in ("allowable_bending_stress", "allowable_contact_stress"):
            if getattr(self, key) is not None:
                check_bounded(f"{where}.{key}", getattr(self, key), MAX_STRESS, "Pa")


@dataclasses.dataclass(frozen=True)
class Hardware:
    """A storey protected by flywheel chains on a support frame.

    Derived quantities (sigma, M_R, lambda_, tau_f, N, T0) are properties: there is one
    source of truth, this description.
    """

    storey: Storey
    frame: Frame = Frame()
    chains: tuple[Chain, ...] = ()
    name: str = "hardware"
    gear_material: GearMaterial = GearMaterial()

    @property
    def configuration(self) -> Configuration:
        """Which of the paper's reduced models describe these chains."""
        if not self.chains:
            return Configuration.BARE
        if all(c.clutch is ClutchKind.NONE for c in self.chains):
            return Configuration.SINGLE
        if (
            len(self.chains) == 2
            and all(c.clutch is ClutchKind.ONE_WAY for c in self.chains)
            and self.chains[0].sense is not self.chains[1].sense
        ):
            return Configuration.PAIR
        return Configuration.OTHER

    @property
    def is_ideal(self) -> bool:
        """True when no chain has play, friction, drag or a compliant clutch: the paper's device."""
        return all(c.is_ideal for c in self.chains)

    @property
    def mass_on_frame(self) -> float:
        """The frame and what rides on it, every shaft with its pinion and wheel [kg]."""
        return self.frame.mass + sum(s.shaft_mass for c in self.chains for s in c.stages)

    @property
    def rotational_mass(self) -> float:
        """M_R [kg] of what resists the motion at a time (eq 20).

        Chains without clutches act together (their M_R add up); in a ratcheted pair one
        chain is engaged at a time, and both must have the same M_R for eqs 26-27 to apply.
        """
        configuration = self.configuration
        if configuration is Configuration.BARE:
            return 0.0
        if configuration is Configuration.SINGLE:
            return sum(c.rotational_mass for c in self.chains)
        if configuration is Configuration.PAIR:
            front, back = (c.rotational_mass for c in self.chains)
            if abs(front - back) > 1e-9 * max(front, back):
                raise InputError(
                    f"chains '{self.chains[0].name}' and '{self.chains[1].name}': rotational "
                    f"masses {front:.6g} kg and {back:.6g} kg differ; the paper's pair "
                    "(eqs 26-27) needs equal chains"
                )
            return front
        raise InputError(
            "chains: " + ", ".join(f"'{c.name}' ({c.clutch.value})" for c in self.chains)
            + ": no reduced model of the paper fits; allowed: chains without clutch, or two "
            "one-way chains of opposite senses"
        )

    @property
    def sigma(self) -> float:
        """sigma = M_R / m [-] (eq 20)."""
        return self.rotational_mass / self.storey.mass

    @property
    def T0(self) -> float:  # noqa: N802 (the paper's name)
        """Natural period of the storey without the inerter [s]."""
        return self.storey.period

    @property
    def lambda_(self) -> float:
        """lambda = sqrt(M_R / kf) [s], the retardation time (eq 39); 0 on a rigid frame."""
        if self.frame.kind is FrameKind.RIGID:
            return 0.0
        return math.sqrt(self.rotational_mass / self.frame.stiffness)

    @property
    def tau_f(self) -> float:
        """tau_f = cf / kf [s], the relaxation time; 0 on a rigid frame."""
        if self.frame.kind is FrameKind.RIGID:
            return 0.0
        return self.frame.damping / self.frame.stiffness

    @property
    def N(self) -> float:  # noqa: N802 (the paper's name)
        """N = kf / k [-] (eq 41); inf on a rigid frame."""
        return self.frame.stiffness / self.storey.stiffness

    def with_mesh_stiffness_scaled(self, factor: float) -> "Hardware":
        """The same hardware with every mesh's stiffness c_gamma times `factor` [-] (a
        stiffer or softer tooth contact; the rigid-mesh limit is factor -> inf)."""
        if not (math.isfinite(factor) and factor > 0.0):
            raise InputError(f"factor = {factor!r}: the mesh stiffness scale must be a finite number > 0")
        return dataclasses.replace(self, chains=tuple(
            dataclasses.replace(chain, stages=tuple(dataclasses.replace(stage, mesh_stiffness=stage.mesh_stiffness
                                                                        * factor) for stage in chain.stages))
            for chain in self.chains))

    def summary(self) -> dict[str, float | str]:
        """The derived quantities, by name, in SI units."""
        out: dict[str, float | str] = {
            "name": self.name,
            "configuration": self.configuration.value,
            "m [kg]": self.storey.mass,
            "k [N/m]": self.storey.stiffness,
            "T0 [s]": self.T0,
            "zeta [-]": self.storey.damping_ratio,
            "frame": self.frame.kind.value,
        }
        if self.configuration is not Configuration.OTHER:
            out["M_R [kg]"] = self.rotational_mass
            out["sigma [-]"] = self.sigma
            if self.frame.kind is FrameKind.FLEXIBLE:
                out["kf [N/m]"] = self.frame.stiffness
                out["cf [N s/m]"] = self.frame.damping
                out["N = kf/k [-]"] = self.N
                out["lambda [s]"] = self.lambda_
                out["lambda/T0 [-]"] = self.lambda_ / self.T0
                out["tau_f [s]"] = self.tau_f
                out["tau_f/T0 [-]"] = self.tau_f / self.T0
        for chain in self.chains:
            ratios = chain.shaft_speed_ratios
            out[f"chain '{chain.name}' M_R [kg]"] = chain.rotational_mass
            out[f"chain '{chain.name}' last shaft speed / u' [rad/m]"] = float(ratios[-1])
        return out

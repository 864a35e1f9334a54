"""The hardware as a MuJoCo multibody model, built with `mujoco.MjSpec`.

The model, body by body (x is the direction of shaking, y the axis of every shaft):

- `base`: the shaker, on slide joint `base` with a motor whose force is its total mass
  times the control; the control is the ground acceleration ag [m/s^2]. The base is
  `SolverSettings.base_mass_ratio` times heavier than everything it carries, so its
  acceleration follows ag to about the inverse of that ratio.
- `storey`: mass m on slide joint `u` (relative to the base) with stiffness k and damping
  c; the rack is a geom of the storey.
- `frame`: the support of the shafts; on slide joint `uf` with stiffness kf, damping cf
  for a flexible frame, welded to the base for a rigid one.
- `<chain>_shaft<j>`: pinion j with gearwheel/flywheel j, on hinge `<chain>_theta<j>`
  carried by the frame; mass and inertia from the disks of the hardware (pinion of its
  pitch radius and face width, wheel of its radius and thickness), shaft inertia as
  joint armature.
- a one-way chain: pinion 1 on its own hinge `<chain>_pinion`, coupled to gearwheel 1 by
  the clutch `<chain>_clutch` (see `_add_clutch`): by default (`ClutchModel.LOCK`) a joint
  equality theta_pinion = theta_1 + offset that the engine switches on and off and
  re-seats at each engagement; or (`ClutchModel.VISCOUS`, and always for ratchets) a
  one-sided viscous actuator;
- generators as damping of the shaft hinges: always on (`always`), or switched by the
  engine while the chain's clutch is free (`idle`: the hinges are built undamped);
- meshes as equality constraints `<chain>_mesh<j>` (`GearMesh.RIGID`): rack-pinion 1 is
  u - uf - rho_1 theta_1 = 0 (a fixed tendon `<chain>_rack` held at length 0; on a rigid
  frame a joint equality theta_1 = u / rho_1), gear j - pinion j+1 is
  theta_{j+1} = -(R_j / rho_{j+1}) theta_j (a joint equality; an external mesh reverses
  the sense);
- or as springs along the line of action (`GearMesh.COMPLIANT`): a fixed tendon
  `<chain>_mesh<j>` whose length is the driver's pitch-circle travel less the driven's,
  delta = (u - uf) - rho_1 theta_1 and delta = s_j (R_j theta_j + rho_{j+1} theta_{j+1})
  (s_j = +-1 the sense in which shaft j turns for u' > 0), with the mesh stiffness
  k = c_gamma b of the hardware and a damping c = 2 zeta_mesh sqrt(k m_e), m_e the
  reduced mass of the two meshing bodies at the line of action (`mesh_modes`).

`Idealisation.PAPER` keeps every rotational inertia but gives the frame and the shafts a
negligible translational mass (`PAPER_MASS_RATIO` of the storey): the physics of the
paper's reduced models. `Idealisation.HARDWARE` gives them their real masses.
"""

from __future__ import annotations

import dataclasses
import enum
import math

import mujoco
import numpy as np

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import ClutchKind, Frame, FrameKind, GeneratorMode, Hardware, Sense
from inerter.hardware.layout import ChainPlaces, Layout, layout
from inerter.hardware.meshes import MeshMode, mesh_modes

__all__ = ["DEFAULT_INTEGRATOR", "ClutchModel", "GearMesh", "Idealisation", "Integrator", "MeshMode", "SolverSettings", "build_spec", "choose_settings",
           "compile_model", "mesh_modes", "timestep_rules", "to_xml"]

# Translational mass of frame and shafts in the paper's idealisation, per storey mass.
PAPER_MASS_RATIO = 1e-6
# The test rig's rack carriage, per the rotational and translational mass it drives: its
# actuator's force is this mass times x'', so the device's reaction F moves it off the
# stroke by F / mass, 1e-6 of the chain's own acceleration.
RIG_MASS_RATIO = 1e6
# Largest frame mass, per M_R, that a timestep may force onto a flexible frame (see build_spec).
FRAME_FLOOR_LIMIT = 0.01
# One-way clutch: relaxation rate of its relative motion per step, and an unreachable torque cap.
CLUTCH_RATE = 1.0
CLUTCH_FORCE_MAX = 1e30


class Idealisation(enum.Enum):
    """Which masses the multibody model carries."""

    PAPER = "paper"  # massless frame and flywheel translation (the reduced models' physics)
    HARDWARE = "hardware"  # the real masses of frame, shafts, pinions and flywheels


class GearMesh(enum.Enum):
    """How meshing teeth are modelled."""

    RIGID = "rigid"  # equality constraints: the gear ratio holds exactly
    COMPLIANT = "compliant"  # springs of the hardware's mesh stiffness along the line of action


class ClutchModel(enum.Enum):
    """How a one-way (sprag) clutch is modelled (`_add_clutch`).

    LOCK: a joint equality `<chain>_clutch`, theta_pinion = theta_1 + offset, with the
        meshes' softness; the engine (`inerter.multibody.engine.Multibody`) switches it on when the
        free pinion catches up with gearwheel 1 (rewriting the offset to the shafts'
        relative angle and projecting the velocities onto the locked motion, a plastic
        impact) and off when the torque it transmits in the chain's sense would turn
        negative. Locked, it slips only by the constraint's softness, so the loads converge
        at the default step.
    VISCOUS: a bias-only actuator pulling with -b c' (b = CLUTCH_RATE I / h) one-sided by
        its force range: a continuous sprag that slips by torque / b = O(h) while it drives,
        so the first meshes' loads converge only to first order in the step.

    Ratchets (`ratchet_teeth` set) are always viscous: the engine sets their rate to 0
    while the pawl is lifted (`Multibody.ratchets`).
    """

    LOCK = "lock"
    VISCOUS = "viscous"


# Steps per period of the fastest mesh vibration under RK4 (compliant meshes): chosen, and
# the fewest accepted; output samples per period (peaks of the ringing are sampled).
STEPS_PER_MESH_PERIOD = 40
# Steps per period of a mesh with backlash: each closing gap is an impact, whose peak the
# dead band's kink and the switched damper resolve to second order in the step (measured on
# the Fig. 4 single chain with 1 mm of rack backlash: the tooth force's pointwise error
# against the event-exact reduced model falls 3.5e-2, 7.8e-3, 1.3e-3 at 40, 80, 160 steps).
STEPS_PER_CONTACT_PERIOD = 160
# Steps per storey period T0, per frame retardation time lambda (and under viscous one-way
# clutches), and per step of the ground motion (`timestep_rules`).
STEPS_PER_T0 = 2000
STEPS_PER_LAMBDA = 20
STEPS_PER_LAMBDA_VISCOUS = 80
STEPS_PER_MOTION_STEP = 5
MIN_STEPS_PER_MESH_PERIOD = 20
SAMPLES_PER_MESH_PERIOD = 10


class Integrator(enum.Enum):
    """MuJoCo's integrator for the run (DEFAULT_INTEGRATOR, RK4, by default)."""

    EULER = "Euler"
    IMPLICITFAST = "implicitfast"
    RK4 = "RK4"

    @property
    def mjt(self) -> int:
        return {
            Integrator.EULER: mujoco.mjtIntegrator.mjINT_EULER,
            Integrator.IMPLICITFAST: mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
            Integrator.RK4: mujoco.mjtIntegrator.mjINT_RK4,
        }[self]


# The integrator of every run that does not name one (`SolverSettings`, `choose_settings`):
# RK4, which on this model is accurate to ~1e-5 of the peak where the first-order
# `implicitfast` gives ~1e-3 at the same cost (measured: `tests/test_crosscheck.py`).
DEFAULT_INTEGRATOR = Integrator.RK4


@dataclasses.dataclass(frozen=True)
class SolverSettings:
    """How MuJoCo integrates the model.

    Attributes:
        timestep: integration step [s].
        integrator: MuJoCo's integrator (default DEFAULT_INTEGRATOR).
        solref: (timeconst [s], dampratio [-]) of the mesh constraints.
        solimp: (dmin, dmax, width [m], midpoint, power) of the mesh constraints.
        base_mass_ratio: shaker base mass per mass it carries [-].
        clutch: how one-way sprag clutches are modelled (`ClutchModel`; the locks take
            solref and solimp too).
    """

    timestep: float
    integrator: Integrator = DEFAULT_INTEGRATOR
    solref: tuple[float, float] = (0.0, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9999, 0.9999, 0.001, 0.5, 2.0)
    base_mass_ratio: float = 1e6
    clutch: ClutchModel = ClutchModel.LOCK

    def __post_init__(self) -> None:
        if not (math.isfinite(self.timestep) and self.timestep > 0.0):
            raise InputError(f"timestep = {self.timestep!r}: must be a finite number > 0 s", option="timestep")
        timeconst = self.solref[0] if self.solref[0] > 0.0 else 2.0 * self.timestep
        object.__setattr__(self, "solref", (timeconst, float(self.solref[1])))
        if not isinstance(self.clutch, ClutchModel):
            try:
                object.__setattr__(self, "clutch", ClutchModel(self.clutch))
            except ValueError:
                raise InputError(f"clutch = {self.clutch!r}: allowed "
                                 f"{', '.join(repr(c.value) for c in ClutchModel)}", option="clutch") from None
        if self.solref[0] < 2.0 * self.timestep * (1.0 - 1e-12):
            raise InputError(
                f"solref timeconst = {self.solref[0]:g} s: MuJoCo needs at least 2 timesteps "
                f"({2.0 * self.timestep:g} s)"
            )

    def halved(self) -> "SolverSettings":
        """The same settings at half the timestep (constraint time constant halved too)."""
        return dataclasses.replace(self, timestep=self.timestep / 2.0, solref=(self.solref[0] / 2.0, self.solref[1]))


def viscous_clutches(hardware: Hardware, clutch: ClutchModel) -> list:
    """The chains whose one-way clutch is a viscous actuator under `clutch`: every one-way
    chain under VISCOUS, the ratchets (`ratchet_teeth` set) under LOCK."""
    return [c for c in hardware.chains if c.clutch is ClutchKind.ONE_WAY
            and (clutch is ClutchModel.VISCOUS or c.ratchet_teeth is not None)]


def locked_clutches(hardware: Hardware, clutch: ClutchModel) -> list:
    """The chains whose one-way clutch is a switched joint equality under `clutch`: the
    sprags (no `ratchet_teeth`) under LOCK, none under VISCOUS."""
    return [c for c in hardware.chains if c.clutch is ClutchKind.ONE_WAY
            and clutch is ClutchModel.LOCK and c.ratchet_teeth is None]


@dataclasses.dataclass(frozen=True)
class TimestepRule:
    """One time scale the MuJoCo step must resolve: `scale` [s] with `steps` steps.

    Attributes:
        scale: the time scale [s].
        steps: how many steps resolve it [-].
        what: the time scale in words.
        longer: what would lengthen it, in words (advice).
    """

    scale: float
    steps: int
    what: str
    longer: str

    @property
    def timestep(self) -> float:
        """The step this rule asks for, scale / steps [s]."""
        return self.scale / self.steps


def timestep_rules(hardware: Hardware, *, max_step: float | None = None, gear_mesh: GearMesh = GearMesh.RIGID,
                   clutch: ClutchModel = ClutchModel.LOCK) -> tuple[TimestepRule, ...]:
    """The time scales `choose_settings` resolves, each with its steps; the step is the
    smallest of theirs.

    - the storey period T0 with STEPS_PER_T0;
    - the frame's retardation time lambda (the frame mode has a period of about 2 pi lambda)
      with STEPS_PER_LAMBDA, or STEPS_PER_LAMBDA_VISCOUS under viscous one-way clutches
      (`clutch` VISCOUS, or ratchets), whose slip falls with the step;
    - `max_step` [s] (the ground motion's own step: a pulse's Tp/200, a record's sampling
      step) with STEPS_PER_MOTION_STEP;
    - compliant meshes: the period of their fastest own vibration (`mesh_modes`) with
      STEPS_PER_MESH_PERIOD;
    - meshes with backlash (springs whatever `gear_mesh`): their fastest period with
      STEPS_PER_CONTACT_PERIOD.
    """
    rules = [TimestepRule(hardware.T0, STEPS_PER_T0, f"the storey's period T0 = {hardware.T0:g} s",
                          "a longer period")]
    if max_step is not None:
        rules.append(TimestepRule(max_step, STEPS_PER_MOTION_STEP,
                                  f"the motion's step {max_step:.3g} s (a pulse's Tp/200, a record's sampling step)",
                                  "a longer pulse period Tp or a record sampled less finely"))
    if hardware.frame.kind is FrameKind.FLEXIBLE and hardware.chains:
        # the viscous clutch's slip falls with h; on a frame it needs the finer step (tested)
        steps = STEPS_PER_LAMBDA_VISCOUS if viscous_clutches(hardware, clutch) else STEPS_PER_LAMBDA
        rules.append(TimestepRule(hardware.lambda_, steps,
                                  f"the frame's retardation time lambda = {hardware.lambda_:.3g} s",
                                  "a softer frame (lower frame.stiffness)"))
    if gear_mesh is GearMesh.COMPLIANT and hardware.chains:
        period = min(mode.period for mode in mesh_modes(hardware))
        rules.append(TimestepRule(period, STEPS_PER_MESH_PERIOD,
                                  f"the fastest mesh vibration (period {period:.3g} s)", "rigid meshes (`gear_mesh='rigid'`)"))
    gaps = mesh_modes(hardware, only_backlash=True) if hardware.chains else []
    if gaps:
        period = min(mode.period for mode in gaps)
        rules.append(TimestepRule(period, STEPS_PER_CONTACT_PERIOD,
                                  f"the fastest vibration of a mesh with backlash (period {period:.3g} s)",
                                  "a softer mesh with backlash (its mesh_stiffness)"))
    return tuple(rules)


def choose_settings(hardware: Hardware, *, max_step: float | None = None,
                    gear_mesh: GearMesh = GearMesh.RIGID, clutch: ClutchModel = ClutchModel.LOCK) -> SolverSettings:
    """Solver settings from the hardware's fastest dynamics.

    MuJoCo's DEFAULT_INTEGRATOR (RK4), which on this model is accurate to ~1e-5 of the peak
    where the first-order `implicitfast` gives ~1e-3 at the same cost (measured:
    `tests/analysis/test_crosscheck.py`), at the smallest step of `timestep_rules`
    (`max_step` [s], the motion's own step). The mesh constraints get the stiffest softness
    MuJoCo allows, a time constant of two steps, critically damped.
    """
    rules = timestep_rules(hardware, max_step=max_step, gear_mesh=gear_mesh, clutch=clutch)
    return SolverSettings(timestep=min(rule.timestep for rule in rules), clutch=clutch)


def _disk_inertia(mass: float, radius: float, thickness: float, offset: float) -> np.ndarray:
    """Diagonal inertia (x, y, z) of a disk on the y axis at `offset` along y [kg m^2]."""
    axial = 0.5 * mass * radius**2
    transverse = 0.25 * mass * radius**2 + mass * thickness**2 / 12.0 + mass * offset**2
    return np.array([transverse, axial, transverse])


def _set_inertial(body, mass: float, inertia) -> None:
    """Mass and diagonal inertia about the body's own origin and axes."""
    body.explicitinertial = True
    body.mass = mass
    body.ipos = [0.0, 0.0, 0.0]  # MjSpec leaves it unset (NaN) otherwise
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = list(inertia)


def clutch_damping(hardware: Hardware, chain, timestep: float, *, frame_mass: float = math.inf,
                   compliant: bool = False) -> float:
    """Rate constant b [N m s/rad] of the one-way clutch of `chain` (see `_add_clutch`).

    b = CLUTCH_RATE * I / h with I the reduced inertia of the clutch's relative motion:
    the pinion side (pinion 1, and through the rack the storey, or on a flexible frame the
    lighter of storey and frame, `frame_mass` [kg]) against the chain side (the chain's
    M_R rho_1^2 less pinion 1). Its relative mode then takes 1/CLUTCH_RATE steps to relax,
    which RK4 resolves; as h shrinks, b grows and the slip vanishes. With `compliant`
    meshes the mesh springs stand between the clutch and the rest, so its two sides are
    pinion 1 alone and gearwheel 1 with its shaft.
    """
    first = chain.stages[0]
    rho2 = first.pinion_radius**2
    if compliant:
        pinion_side = first.pinion_inertia
        chain_side = first.shaft_total_inertia - first.pinion_inertia
    else:
        pinion_side = first.pinion_inertia + min(hardware.storey.mass, frame_mass) * rho2
        chain_side = max(chain.rotational_mass * rho2 - first.pinion_inertia, 1e-300)
    reduced = 1.0 / (1.0 / pinion_side + 1.0 / chain_side)
    return CLUTCH_RATE * reduced / timestep


def _add_clutch_tendon(spec: mujoco.MjSpec, chain) -> None:
    """The tendon c = theta_pinion - theta_1 [rad] of a one-way clutch: what a viscous
    clutch acts on, and where a locked one's slip is read."""
    tendon = spec.add_tendon(name=f"{chain.name}_clutch")
    tendon.info = f"chain '{chain.name}'.clutch: c = theta_pinion - theta_1"
    tendon.wrap_joint(f"{chain.name}_pinion", 1.0)
    tendon.wrap_joint(f"{chain.name}_theta1", -1.0)


def _add_clutch(spec: mujoco.MjSpec, hardware: Hardware, chain, timestep: float, frame_mass: float,
                compliant: bool) -> None:
    """A viscous one-way clutch between pinion 1 and gearwheel 1 (`ClutchModel.VISCOUS`,
    and every ratchet): a one-sided viscous coupling.

    On the tendon c = theta_pinion - theta_1, a bias-only actuator pulls with -b c'
    (a stiff rotational damper), and its force range lets it act only in the sense in
    which the pinion drives the gearwheel: the chain can overrun the pinion freely, and
    the pinion locks onto it (to a slip of torque / b) when it catches up. A sprag
    clutch, continuous engagement; b scales with 1/h, so the slip goes to zero with h.
    """
    _add_clutch_tendon(spec, chain)
    actuator = spec.add_actuator(name=f"{chain.name}_clutch", target=f"{chain.name}_clutch",
                                 trntype=mujoco.mjtTrn.mjTRN_TENDON)
    actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    actuator.gainprm[0] = 0.0
    actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    actuator.biasprm[:3] = [0.0, 0.0, -clutch_damping(hardware, chain, timestep, frame_mass=frame_mass,
                                                          compliant=compliant)]
    actuator.ctrllimited = False
    kind = "ratchet (ratchet_teeth)" if chain.ratchet_teeth is not None else "viscous sprag"
    actuator.info = (f"chain '{chain.name}'.clutch = 'one-way', sense = '{chain.sense.value}', {kind}: rate b from "
                     "the timestep (clutch_damping); the engine switches it off while a ratchet's pawl is lifted")
    actuator.forcelimited = True
    # The pinion drives the gear in the chain's sense: c' > 0 for POSITIVE, force -b c' < 0.
    actuator.forcerange = [-CLUTCH_FORCE_MAX, 0.0] if chain.sense is Sense.POSITIVE else [0.0, CLUTCH_FORCE_MAX]


def _add_clutch_lock(spec: mujoco.MjSpec, chain, settings: SolverSettings) -> None:
    """A locking one-way clutch between pinion 1 and gearwheel 1 (`ClutchModel.LOCK`): the
    joint equality `<chain>_clutch`, theta_pinion = theta_1 + offset (offset
    `eq_data[0]` = 0 at build), with the meshes' solref and solimp, on at build (at rest
    the pinion drives). The engine switches it off when the torque it transmits in the
    chain's sense, -sense f (f its constraint force), turns negative (the chain overruns),
    and on again, re-seated at the shafts' relative angle, when the free pinion catches
    up (`inerter.multibody.engine.Multibody.locks`); the XML alone holds it always on."""
    _add_clutch_tendon(spec, chain)
    data = np.zeros(12)
    data[1] = 1.0
    lock = spec.add_equality(name=f"{chain.name}_clutch", type=mujoco.mjtEq.mjEQ_JOINT, name1=f"{chain.name}_pinion",
                             name2=f"{chain.name}_theta1", data=data, solref=list(settings.solref),
                             solimp=list(settings.solimp))
    lock.info = (f"chain '{chain.name}'.clutch = 'one-way', sense = '{chain.sense.value}', a switched lock: "
                 "theta_pinion = theta_1 + offset, switched and re-seated by the engine (inerter.multibody.engine)")


def _check_buildable(hardware: Hardware, settings: SolverSettings, idealisation: Idealisation,
                     gear_mesh: GearMesh) -> dict[str, MeshMode]:
    """Refuses what the multibody model cannot represent; the mesh modes of compliant meshes."""
    modes = {mode.name: mode for mode in mesh_modes(hardware, only_backlash=gear_mesh is not GearMesh.COMPLIANT)}
    if modes:
        fastest = min(mode.period for mode in modes.values())
        if settings.timestep > fastest / MIN_STEPS_PER_MESH_PERIOD:
            raise NumericalError(
                f"timestep = {settings.timestep:g} s: resolves the fastest mesh vibration (period {fastest:.3g} s) "
                f"with {fastest / settings.timestep:.1f} steps; compliant meshes need {MIN_STEPS_PER_MESH_PERIOD} "
                f"or more: lower the timestep to {fastest / STEPS_PER_MESH_PERIOD:.3g} s (the default)"
            )
    for chain in hardware.chains:
        for j, stage in enumerate(chain.stages):
            if stage.mesh_friction > 0.0:
                raise InputError(f"chain '{chain.name}'.stage[{j}].mesh_friction = {stage.mesh_friction:g}: the "
                                 "multibody model does not take tooth friction yet; the reduced engine does "
                                 "(inerter.reduced.imperfect, inerter.rig)")
        imperfect = chain.clutch_imperfections
        if imperfect:
            raise InputError(f"chain '{chain.name}'.{imperfect[0]} = {getattr(chain, imperfect[0])!r}: no engine "
                             "models the clutch's imperfections yet (the fields are read and checked)")
        if chain.clutch is ClutchKind.ONE_WAY and any(s.backlash > 0.0 for s in chain.stages):
            raise InputError(f"chain '{chain.name}'.stage.backlash: the multibody model takes backlash on chains "
                             "without one-way clutches only, so far (a clutch lock's decisions assume a linear "
                             "mechanism between them)")
        if (chain.clutch is ClutchKind.ONE_WAY and hardware.frame.kind is FrameKind.FLEXIBLE
                and idealisation is Idealisation.PAPER):
            raise InputError(
                f"chain '{chain.name}': a one-way clutch on a massless flexible frame (idealisation "
                "'paper') has nothing to lock against: its pinion side weighs only the frame's floor "
                "mass, so the clutch's slip grows as the step shrinks; use idealisation 'hardware'"
            )
        if modes and hardware.frame.kind is FrameKind.FLEXIBLE and idealisation is Idealisation.PAPER:
            raise InputError(
                "gear mesh 'compliant' on a flexible frame with idealisation 'paper': the rack mesh's spring "
                "would shake a massless frame, a mode no timestep resolves; use idealisation 'hardware' "
                "(or rigid meshes)"
            )
        if chain.generator is GeneratorMode.IDLE and chain.clutch is not ClutchKind.ONE_WAY:
            raise InputError(
                f"chain '{chain.name}': generator = 'idle' needs a one-way clutch (it brakes the chain "
                "while the clutch is free); allowed: 'always' or 'none'"
            )
    return modes


def _new_spec(hardware: Hardware, settings: SolverSettings) -> mujoco.MjSpec:
    """An empty spec with the solver options: no gravity (horizontal shaking does no work
    against it), a tight Newton solve of the mesh constraints."""
    spec = mujoco.MjSpec()
    spec.modelname = hardware.name
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.autolimits = True
    spec.option.timestep = settings.timestep
    spec.option.integrator = settings.integrator.mjt
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.tolerance = 1e-12
    spec.option.iterations = 200
    spec.option.ls_iterations = 100
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    return spec


def _box(body, name: str, half_size, pos, rgba, info: str) -> None:
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half_size), pos=list(pos), rgba=rgba,
                         contype=0, conaffinity=0)
    geom.info = info


def _add_base(spec: mujoco.MjSpec, places: Layout, rig: bool = False):
    """The shaker's table: a slider on the world, carrying storey and frame (on a test rig,
    `rig`, the ground itself: no joint, no shaker)."""
    base = spec.worldbody.add_body(name="base", pos=[0, 0, 0])
    _box(base, "ground", places.ground_half_size, places.ground_centre, [0.5, 0.5, 0.5, 1], "picture only")
    if rig:
        base.info = "the test rig's bed, fixed to the ground"
        return base, None
    base.info = "the shaking table (settings.base_mass_ratio)"
    base.add_joint(name="base", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0]).info = "ground motion ag"
    shaker = spec.add_actuator(name="shaker", target="base", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    shaker.set_to_motor()
    shaker.ctrllimited = False
    shaker.info = "ctrl = ag [m/s^2]: gear = the base mass and all it carries"
    return base, shaker


def _add_storey(spec: mujoco.MjSpec, base, hardware: Hardware, places: Layout, rig_mass: float = 0.0):
    """The storey: mass m on the spring k and dashpot c of its columns (eq 15's m, k, c).
    On a test rig (`rig_mass` > 0 [kg]) the rack's carriage instead: that mass, free of
    springs, driven through the stroke by the actuator `stroke`."""
    m = rig_mass if rig_mass > 0.0 else hardware.storey.mass
    storey = base.add_body(name="storey", pos=list(places.storey_pos))
    storey.info = "the test rig's rack carriage (RIG_MASS_RATIO)" if rig_mass > 0.0 else "storey.mass"
    _set_inertial(storey, m, [m, m, m])
    if rig_mass > 0.0:
        u = storey.add_joint(name="u", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
        u.info = "the rack's stroke x on the test rig"
        stroke = spec.add_actuator(name="stroke", target="u", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        stroke.set_to_motor()
        stroke.ctrllimited = False
        stroke.gear = [m, 0, 0, 0, 0, 0]
        stroke.info = "ctrl = x'' [m/s^2] of the prescribed stroke: gear = the carriage's mass"
    else:
        u = storey.add_joint(name="u", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0],
                             stiffness=hardware.storey.stiffness, damping=hardware.storey.damping)
        u.info = "storey.stiffness, storey.damping_ratio"
    _box(storey, "storey", places.storey_half_size, [0, 0, 0], [0.7, 0.7, 0.8, 1], "picture only")
    for chain, place in zip(hardware.chains, places.chains):  # the racks, their pitch lines on the storey's underside
        _box(storey, f"{chain.name}_rack", place.rack_half_size, place.rack_centre, [0.6, 0.5, 0.3, 1],
             f"chain '{chain.name}'.stage[0].face_width, module")
    return storey


def _add_frame(base, hardware: Hardware, settings: SolverSettings, places: Layout, paper: bool, tiny: float):
    """The support frame: a slider of stiffness kf and damping cf on the base (eqs 31-33),
    rigid (no joint) otherwise. Returns the body and the mass it is given [kg]."""
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    # A massless frame is a stiff spring on nothing: its mass must keep kf / mass within
    # what the step resolves. kf h^2 puts that mode at one radian per step and weighs
    # (h / lambda)^2 of M_R, 2.5e-3 at h = lambda / 20. (kf h^2 / 4, two radians per step,
    # is still stable under RK4 but resolves the mode so poorly that u converges worse.)
    stiff_floor = hardware.frame.stiffness * settings.timestep**2 if flexible else 0.0
    if flexible and hardware.chains and stiff_floor > FRAME_FLOOR_LIMIT * hardware.rotational_mass:
        raise NumericalError(
            f"timestep = {settings.timestep:g} s: resolves the frame's lambda = {hardware.lambda_:g} s with "
            f"{hardware.lambda_ / settings.timestep:.1f} steps, so the frame needs a mass of "
            f"{stiff_floor / hardware.rotational_mass:.1%} of M_R to stay stable; lower the timestep to "
            f"{hardware.lambda_ / STEPS_PER_LAMBDA:g} s or less"
        )
    frame_mass = max(tiny, stiff_floor) if paper else max(hardware.frame.mass, tiny, stiff_floor)
    frame = base.add_body(name="frame", pos=list(places.frame_pos))
    frame.info = "frame.mass" + (" (idealisation 'paper': a floor mass)" if paper else "")
    _set_inertial(frame, frame_mass, [frame_mass] * 3)
    if flexible:
        uf = frame.add_joint(name="uf", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0],
                             stiffness=hardware.frame.stiffness, damping=hardware.frame.damping)
        uf.info = "frame.stiffness, frame.damping"
    _box(frame, "frame", places.frame_half_size, [0, 0, 0], [0.3, 0.3, 0.3, 1], "picture only")
    return frame, frame_mass


def _cylinder(body, name: str, radius: float, half_length: float, offset: float, rgba, info: str) -> None:
    geom = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[radius, half_length, 0],
                         pos=[0, offset, 0], quat=[math.sqrt(0.5), math.sqrt(0.5), 0, 0], rgba=rgba,
                         contype=0, conaffinity=0)
    geom.info = info


def _add_shafts(frame, chain, place: ChainPlaces, paper: bool, tiny: float, settings: SolverSettings) -> float:
    """The chain's shafts on hinges in the frame, each with its pinion and gearwheel or
    flywheel (eq 20's inertias); a one-way clutch's pinion 1 on a hinge of its own.
    A shaft's bearings are its hinge's `frictionloss` (bearing_drag, a Coulomb torque, with
    the meshes' solref and solimp as its softness) and `damping` (bearing_damping, plus an
    `always` generator's). Returns the mass they add [kg]."""
    one_way = chain.clutch is ClutchKind.ONE_WAY
    generator = chain.generator is GeneratorMode.ALWAYS
    added = 0.0
    for j, (stage, shaft) in enumerate(zip(chain.stages, place.shafts)):
        where = f"chain '{chain.name}'.stage[{j}]"
        wheel_t = stage.wheel_thickness
        pinion_inertia = _disk_inertia(stage.pinion_mass, stage.pinion_radius, stage.face_width, shaft.pinion_offset)
        wheel_inertia = _disk_inertia(stage.wheel_mass, stage.gear_radius, wheel_t, shaft.wheel_offset)
        body = frame.add_body(name=shaft.name, pos=list(shaft.pos))
        if j == 0 and one_way:
            # The clutch sits between pinion 1 and gearwheel 1: the pinion turns on its
            # own hinge, concentric with the shaft.
            pinion = frame.add_body(name=f"{chain.name}_input", pos=list(shaft.pos))
            pinion.info = f"{where}.pinion_radius, module, face_width (the clutch's pinion side)"
            _set_inertial(pinion, tiny if paper else max(stage.pinion_mass, tiny), pinion_inertia)
            added += pinion.mass
            pinion.add_joint(name=f"{chain.name}_pinion", type=mujoco.mjtJoint.mjJNT_HINGE,
                             axis=[0, 1, 0]).info = f"chain '{chain.name}'.clutch: the pinion side's hinge"
            inertia, mass = wheel_inertia, stage.wheel_mass
        else:
            inertia = pinion_inertia + wheel_inertia
            mass = stage.shaft_mass
        body.info = f"{where}: pinion and gearwheel (radii, face width, flywheel mass or thickness, density)"
        _set_inertial(body, tiny if paper else mass, inertia)
        added += body.mass
        hinge = body.add_joint(name=f"{chain.name}_theta{j + 1}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0],
                               armature=stage.shaft_inertia,
                               damping=stage.bearing_damping + (stage.generator_damping if generator else 0.0))
        hinge.info = f"{where}.shaft_inertia, generator_damping (chain generator '{chain.generator.value}')"
        if stage.bearing_damping > 0.0:
            hinge.info += ", bearing_damping"
        if stage.bearing_drag > 0.0:
            hinge.frictionloss = stage.bearing_drag
            hinge.solref_friction = list(settings.solref)
            hinge.solimp_friction = list(settings.solimp)
            hinge.info += ", bearing_drag (frictionloss)"
        _cylinder(pinion if j == 0 and one_way else body, f"{chain.name}_pinion{j + 1}", stage.pinion_radius,
                  0.5 * stage.face_width, shaft.pinion_offset, [0.8, 0.6, 0.2, 1], f"{where}.pinion_radius")
        _cylinder(body, f"{chain.name}_wheel{j + 1}", stage.gear_radius, 0.5 * wheel_t, shaft.wheel_offset,
                  [0.2, 0.4, 0.8, 0.8], f"{where}.gear_radius")
    return added


def _add_meshes(spec: mujoco.MjSpec, chain, settings: SolverSettings, flexible: bool, modes: dict) -> None:
    """The chain's gear meshes: rigid ones as equality constraints (eqs 1, 10); compliant
    ones, and every mesh with backlash, as springs (`_add_mesh_spring`)."""
    one_way = chain.clutch is ClutchKind.ONE_WAY
    first = chain.stages[0]
    input_joint = f"{chain.name}_pinion" if one_way else f"{chain.name}_theta1"
    solref, solimp = list(settings.solref), list(settings.solimp)
    if f"{chain.name}_mesh1" in modes:
        _add_mesh_spring(spec, chain, 0, input_joint, flexible, modes[f"{chain.name}_mesh1"])
    elif flexible:  # the rack travels with u - uf on the frame
        tendon = spec.add_tendon(name=f"{chain.name}_rack")
        tendon.info = f"chain '{chain.name}'.stage[0].pinion_radius: u - uf - rho_1 theta_1"
        tendon.wrap_joint("u", 1.0)
        tendon.wrap_joint("uf", -1.0)
        tendon.wrap_joint(input_joint, -first.pinion_radius)
        mesh = spec.add_equality(name=f"{chain.name}_mesh1", type=mujoco.mjtEq.mjEQ_TENDON,
                                 name1=f"{chain.name}_rack", data=np.zeros(12), solref=solref, solimp=solimp)
        mesh.info = f"chain '{chain.name}'.stage[0].pinion_radius (eq 1: theta_1 = u / rho_1)"
    else:
        data = np.zeros(12)
        data[1] = 1.0 / first.pinion_radius
        mesh = spec.add_equality(name=f"{chain.name}_mesh1", type=mujoco.mjtEq.mjEQ_JOINT,
                                 name1=input_joint, name2="u", data=data, solref=solref, solimp=solimp)
        mesh.info = f"chain '{chain.name}'.stage[0].pinion_radius (eq 1: theta_1 = u / rho_1)"
    for j in range(1, len(chain.stages)):
        name = f"{chain.name}_mesh{j + 1}"
        if name in modes:
            _add_mesh_spring(spec, chain, j, input_joint, flexible, modes[name])
            continue
        data = np.zeros(12)
        data[1] = -chain.stages[j - 1].gear_radius / chain.stages[j].pinion_radius
        mesh = spec.add_equality(name=name, type=mujoco.mjtEq.mjEQ_JOINT,
                                 name1=f"{chain.name}_theta{j + 1}", name2=f"{chain.name}_theta{j}", data=data,
                                 solref=solref, solimp=solimp)
        mesh.info = (f"chain '{chain.name}'.stage[{j - 1}].gear_radius, stage[{j}].pinion_radius "
                     "(eq 10: theta_{j+1} = -(R_j / rho_{j+1}) theta_j)")


def build_spec(hardware: Hardware, settings: SolverSettings, *, idealisation: Idealisation = Idealisation.HARDWARE,
               gear_mesh: GearMesh = GearMesh.RIGID, rig: bool = False) -> mujoco.MjSpec:
    """The MjSpec of `hardware` (see the module docstring for its bodies and joints), from
    the named builders: the table (`_add_base`), the storey, the frame, each chain's
    shafts, meshes and clutch (`settings.clutch`; the clutch locks are the last
    equalities). Every element's `info` names the hardware field it came from.

    With `rig`, the test rig of `inerter.rig`: the frame is rigid and stands still on the
    ground (the table's control stays 0), and instead of the storey a carriage of
    RIG_MASS_RATIO times what it drives carries the rack through the stroke x(t), its
    actuator `stroke` taking x'' [m/s^2] as control."""
    if rig:
        if any(c.clutch is ClutchKind.ONE_WAY for c in hardware.chains) or not hardware.chains:
            raise InputError("chains: the test rig takes chains without one-way clutches (clutch = 'none'), "
                             "and at least one")
        hardware = dataclasses.replace(hardware, frame=Frame(FrameKind.RIGID, mass=hardware.frame.mass))
    modes = _check_buildable(hardware, settings, idealisation, gear_mesh)
    places = layout(hardware)
    spec = _new_spec(hardware, settings)
    m = hardware.storey.mass
    tiny = PAPER_MASS_RATIO * m
    paper = idealisation is Idealisation.PAPER
    flexible = hardware.frame.kind is FrameKind.FLEXIBLE
    base, shaker = _add_base(spec, places, rig)
    rig_mass = RIG_MASS_RATIO * (hardware.rotational_mass + hardware.mass_on_frame) if rig else 0.0
    _add_storey(spec, base, hardware, places, rig_mass)
    if rig:
        m = 0.0  # the carriage is not carried by the table: the rig's frame never moves
    frame, frame_mass = _add_frame(base, hardware, settings, places, paper, tiny)
    carried = m + frame_mass
    # What rides on the frame as modelled (`Hardware.mass_on_frame`, with the frame's mass
    # floored and, under PAPER, floor masses for the shafts): the pinion side of a clutch
    # is only as heavy as that.
    shafts = tiny * sum(len(c.stages) for c in hardware.chains) if paper else hardware.mass_on_frame - hardware.frame.mass
    riding = frame_mass + shafts
    viscous = viscous_clutches(hardware, settings.clutch)
    for chain, place in zip(hardware.chains, places.chains):
        carried += _add_shafts(frame, chain, place, paper, tiny, settings)
        _add_meshes(spec, chain, settings, flexible, modes)
        if any(chain is c for c in viscous):
            _add_clutch(spec, hardware, chain, settings.timestep, riding if flexible else math.inf, bool(modes))
    for chain in locked_clutches(hardware, settings.clutch):  # after every mesh: the meshes' rows keep their ids
        _add_clutch_lock(spec, chain, settings)
    base_mass = settings.base_mass_ratio * carried
    _set_inertial(base, base_mass, [base_mass] * 3)
    if shaker is not None:
        shaker.gear = [base_mass + carried, 0, 0, 0, 0, 0]
    return spec


def _add_mesh_spring(spec: mujoco.MjSpec, chain, j: int, input_joint: str, flexible: bool, mode: MeshMode) -> None:
    """Mesh j of the chain as a spring-damper along its line of action: the fixed tendon
    `<chain>_mesh<j+1>` of the driver's pitch travel less the driven's. Its rest length is 0;
    with backlash b its spring has the dead band [-b/2, b/2] (MuJoCo's two-value
    `springlength`), centred at rest, and its damper is switched by the engine to act only
    while the teeth touch (`inerter.multibody.switching.Contact`)."""
    stage = chain.stages[j]
    half = 0.5 * stage.backlash
    tendon = spec.add_tendon(name=mode.name, springlength=[-half, half] if half > 0.0 else [0.0, 0.0])
    tendon.stiffness[0] = mode.stiffness
    tendon.damping[0] = mode.damping
    tendon.info = (f"chain '{chain.name}'.stage[{j}].mesh_stiffness_total, mesh_damping_ratio "
                   "(a compliant mesh along its line of action)")
    if half > 0.0:
        tendon.info += (f"; stage[{j}].backlash: the spring's dead band, and its damper switched on by the engine "
                        "only while the teeth touch")
    if j == 0:
        tendon.wrap_joint("u", 1.0)
        if flexible:
            tendon.wrap_joint("uf", -1.0)
        tendon.wrap_joint(input_joint, -stage.pinion_radius)
    else:
        sense = chain.shaft_senses[j - 1]  # of the driving shaft j
        tendon.wrap_joint(f"{chain.name}_theta{j}", sense * chain.stages[j - 1].gear_radius)
        tendon.wrap_joint(f"{chain.name}_theta{j + 1}", sense * stage.pinion_radius)


def compile_model(hardware: Hardware, settings: SolverSettings, *, idealisation: Idealisation = Idealisation.HARDWARE,
                  gear_mesh: GearMesh = GearMesh.RIGID, rig: bool = False):
    """The compiled MjModel of `hardware` (`build_spec`)."""
    return build_spec(hardware, settings, idealisation=idealisation, gear_mesh=gear_mesh, rig=rig).compile()


# Which MjSpec list holds the elements of each MJCF tag, by the section they sit in.
_SPEC_LISTS = {"worldbody": {"body": "bodies", "joint": "joints", "geom": "geoms", "site": "sites"},
               "tendon": "tendons", "actuator": "actuators", "equality": "equalities", "sensor": "sensors"}


def to_xml(spec: mujoco.MjSpec) -> str:
    """The MJCF of `spec`, with each element's `info` (the hardware field it comes from) as a
    comment on the line before it: MuJoCo's XML writer drops `info`, and a reader of the
    file should see where every number came from."""
    import xml.etree.ElementTree as ET

    infos = {}
    for section, lists in _SPEC_LISTS.items():
        for tag, attribute in (lists.items() if isinstance(lists, dict) else [(None, lists)]):
            for element in getattr(spec, attribute):
                if element.info and element.name:
                    infos[section, tag, element.name] = element.info
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring(spec.to_xml(), parser=parser)

    def annotate(parent, section: str) -> None:
        children = list(parent)
        for i, child in enumerate(children):
            inner = child.tag if parent is root else section
            tag = child.tag if inner == "worldbody" else None
            info = infos.get((inner, tag, child.get("name")))
            if info is not None:
                comment = ET.Comment(" " + info.replace("--", "- -") + " ")
                gap = (parent.text if i == 0 else children[i - 1].tail) or ""
                comment.tail = "\n" + gap.rsplit("\n", 1)[-1]  # the element's own indentation
                parent.insert(list(parent).index(child), comment)
            annotate(child, inner)

    annotate(root, "")
    return ET.tostring(root, encoding="unicode").replace(" />", "/>") + "\n"  # MuJoCo's "<tag/>"

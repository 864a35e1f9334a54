"""What each tooth, shaft, clutch and the frame must carry: loads from the multibody run.

The paper's variational formulation never computes the forces between the stages of a
chain; the multibody model does. From a `Response` of `inerter.multibody.engine`:

- per mesh `<chain>_mesh<j>` (rack - pinion 1, gearwheel j-1 - pinion j): the tangential
  tooth force W_t at the pitch point (from the mesh's constraint or spring, see
  `inerter.multibody.engine._tooth_forces`), positive when the driver pushes the driven pinion
  the way it turns for u' > 0; the radial force W_r = |W_t| tan(phi), which always
  pushes the two apart; the normal force along the line of action W_n = |W_t| / cos(phi);
- per shaft `<chain>_shaft<j>`: the torque in the shaft between pinion j and gearwheel j
  (positive in the shaft's forward sense), and the bearing reaction, the force the
  bearings put on everything turning with the shaft, in the frame's (x, z) plane;
- per one-way clutch: the torque it transmits;
- the frame: the force the chains put on it along x, the support force.

Signs and axes: x is the direction of shaking, z is up, every shaft turns about y. The
bearing reactions are dynamic (the model has no gravity: the shaking is horizontal); the
peak table adds the parts' weight (the hardware's real masses) to the vertical one.

Stresses (`inerter.hardware.gearing`): Lewis root bending on the driver's and the driven's teeth
and Hertz contact at the pitch point, from |W_t|; safety factors are the allowables of the
hardware's `[gear_material]` over the peak stresses. A chain without clutch loads both
flanks of every tooth in turn (`reversing`): AGMA practice lowers the bending allowable
for such fully reversed bending (to 70 % for idler gears); the factors here do not.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from inerter.errors import InputError, NumericalError
from inerter.hardware.gearing import RACK, bending_stress, contact_stress, elastic_coefficient, lewis_form_factor
from inerter.hardware.description import ClutchKind, FrameKind, Hardware
from inerter.multibody.mjcf import GearMesh, Idealisation, SolverSettings, choose_settings
from inerter.constants import G
from inerter.motions.base import GroundMotion
from inerter.multibody.engine import IdleRule, Multibody
from inerter.io.tables import read_table, write_table
from inerter.response import Channel, Response

__all__ = ["ClutchLoad", "Loads", "MeshLoad", "ShaftLoad", "compare_meshes", "compute_loads", "impact_force", "peak_changes",
           "read_load_channels", "simulate_loads"]

_META = "load channels: "


def read_load_channels(path) -> tuple[Channel, ...]:
    """The load histories that `Loads.to_csv` wrote to `path`, as channels (name, SI unit,
    description, values (n,)), equal to them to the bit; the first is t [s]."""
    table = read_table(path)
    meta = next((c[len(_META):] for c in table.comments if c.startswith(_META)), None)
    if meta is None:
        raise InputError(f"{path}: not loads written by inerter (no '# {_META.strip()}' line)")
    descriptions = json.loads(meta)
    return tuple(Channel(name, table.units[name], descriptions.get(name, ""), np.asarray(values))
                 for name, values in table.columns.items())

# A mesh "reverses" when its tooth force reaches this fraction of its peak in both senses.
REVERSING_FRACTION = 0.05
# simulate_loads halves the step until every peak changes by less than this fraction of
# itself (the error of a first-order result, which the clutch's O(h) slip makes these),
# at most MAX_HALVINGS times (each halving doubles the cost of the last run).
LOADS_TOLERANCE = 0.01
MAX_HALVINGS = 5


@dataclasses.dataclass(frozen=True, eq=False)
class MeshLoad:
    """The loads of one mesh, arrays (n,) at the response's times.

    Attributes:
        name: `<chain>_mesh<j>`.
        driver: `<chain>_rack` or `<chain>_wheel<j-1>`; driven: `<chain>_pinion<j>`.
        tangential: W_t [N], signed (see the module docstring).
        radial: W_r = |W_t| tan(phi) [N], separating.
        normal: W_n = |W_t| / cos(phi) [N], along the line of action.
        pressure_angle_deg, module [m], face_width [m]: of the mesh.
        driver_teeth, driven_teeth: tooth counts (`math.inf` for the rack).
        driver_bending, driven_bending: Lewis root stresses [Pa], or None (no Lewis table
            for this pressure angle).
        contact: Hertz contact stress [Pa].
    """

    name: str
    driver: str
    driven: str
    tangential: np.ndarray
    radial: np.ndarray
    normal: np.ndarray
    pressure_angle_deg: float
    module: float
    face_width: float
    driver_teeth: float
    driven_teeth: float
    driver_bending: np.ndarray | None
    driven_bending: np.ndarray | None
    contact: np.ndarray

    @property
    def reversing(self) -> bool:
        """Whether both flanks carry load (W_t reaches REVERSING_FRACTION of its peak in
        both senses)."""
        peak = float(np.max(np.abs(self.tangential)))
        return bool(peak > 0.0 and min(np.max(self.tangential), -np.min(self.tangential)) > REVERSING_FRACTION * peak)


@dataclasses.dataclass(frozen=True, eq=False)
class ShaftLoad:
    """The loads of one shaft, arrays (n,).

    Attributes:
        name: `<chain>_shaft<j>`.
        torque: torque between pinion j and gearwheel j [N m], in the shaft's forward
            sense (the clutch's, for a one-way chain's first shaft).
        reaction_x, reaction_z: the bearings' force on the turning parts [N] (dynamic).
        weight: weight of the turning parts (the hardware's masses) [N].
    """

    name: str
    torque: np.ndarray
    reaction_x: np.ndarray
    reaction_z: np.ndarray
    weight: float

    @property
    def reaction_with_weight(self) -> np.ndarray:
        """|(R_x, R_z + weight)| [N], (n,): what the bearings carry in all."""
        return np.hypot(self.reaction_x, self.reaction_z + self.weight)


@dataclasses.dataclass(frozen=True, eq=False)
class ClutchLoad:
    """A one-way clutch: the torque it transmits [N m], (n,), >= 0 in its chain's sense."""

    name: str
    torque: np.ndarray


@dataclasses.dataclass(frozen=True, eq=False)
class Loads:
    """Every load of one multibody run.

    Attributes:
        response: the run.
        hardware: its hardware.
        gear_mesh: rigid or compliant meshes.
        meshes, shafts, clutches: per part.
        frame_load: force the chains put on the frame along x [N], (n,): the sum of the
            bearing reactions, reversed.
        support_force: what the frame's support carries along x [N], (n,): kf uf + cf uf'
            on a flexible frame (eq 33), frame_load less the frame's own inertia force on
            a rigid one.
        errors: the discretisation error of each peak (`peak_changes` keys), as a
            fraction of the peak: its change from a run at twice this run's step; None
            for a run that was not refined.
        timesteps: the steps of the runs of the refinement, coarsest first [s] (this
            run's is the last, the only one of a single run).
    """

    response: Response
    hardware: Hardware
    gear_mesh: GearMesh
    meshes: tuple[MeshLoad, ...]
    shafts: tuple[ShaftLoad, ...]
    clutches: tuple[ClutchLoad, ...]
    frame_load: np.ndarray
    support_force: np.ndarray
    errors: dict[str, float] | None = None
    timesteps: tuple[float, ...] = ()

    def peak_values(self) -> dict[str, float]:
        """The peak (largest magnitude) of every load whose size the hardware is designed
        for, by `<part> <load>` [N or N m]: each mesh's tangential force, each shaft's
        torque and dynamic bearing load, each clutch's torque, the frame load and the
        support force."""
        out = {}
        for mesh in self.meshes:
            out[f"{mesh.name} tangential"] = float(np.max(np.abs(mesh.tangential)))
        for shaft in self.shafts:
            out[f"{shaft.name} torque"] = float(np.max(np.abs(shaft.torque)))
            out[f"{shaft.name} bearing"] = float(np.max(np.hypot(shaft.reaction_x, shaft.reaction_z)))
        for clutch in self.clutches:
            out[f"{clutch.name} torque"] = float(np.max(np.abs(clutch.torque)))
        out["frame_load"] = float(np.max(np.abs(self.frame_load)))
        out["support_force"] = float(np.max(np.abs(self.support_force)))
        return out

    @property
    def worst_error(self) -> tuple[str, float] | None:
        """(name, error) of the peak with the largest discretisation error, or None for a
        run that was not refined."""
        if not self.errors:
            return None
        name = max(self.errors, key=self.errors.get)
        return name, self.errors[name]

    def peaks(self) -> dict:
        """Peak loads, stresses and safety factors by part (JSON-ready, SI units)."""
        material = self.hardware.gear_material

        def factor(allowable, stress):
            return None if allowable is None or stress is None or stress == 0.0 else allowable / stress

        def peak(x):
            return None if x is None else float(np.max(np.abs(x)))

        meshes = {}
        for mesh in self.meshes:
            bending = [peak(mesh.driver_bending), peak(mesh.driven_bending)]
            worst = None if bending[0] is None else max(bending)
            meshes[mesh.name] = {
                "driver": mesh.driver, "driven": mesh.driven,
                "tangential [N]": peak(mesh.tangential), "radial [N]": peak(mesh.radial),
                "normal [N]": peak(mesh.normal), "reversing": mesh.reversing,
                "driver_bending [Pa]": bending[0], "driven_bending [Pa]": bending[1],
                "contact [Pa]": peak(mesh.contact),
                "bending_safety [-]": factor(material.allowable_bending_stress, worst),
                "contact_safety [-]": factor(material.allowable_contact_stress, peak(mesh.contact)),
            }
        shafts = {
            s.name: {"torque [N m]": peak(s.torque), "bearing_dynamic [N]": peak(np.hypot(s.reaction_x, s.reaction_z)),
                     "bearing_with_weight [N]": peak(s.reaction_with_weight), "weight [N]": s.weight}
            for s in self.shafts
        }
        out = {
            "hardware": self.hardware.name, "motion": self.response.motion, "model": self.response.model,
            "gear_material": dataclasses.asdict(material),
            "meshes": meshes, "shafts": shafts,
            "clutches": {c.name: {"torque [N m]": peak(c.torque)} for c in self.clutches},
            "frame": {"frame_load [N]": peak(self.frame_load), "support_force [N]": peak(self.support_force)},
        }
        if self.errors is not None:
            out["discretisation"] = {
                "timesteps [s]": list(self.timesteps),
                "errors [-]": dict(self.errors),
                "note": "each peak's change from the run at twice the last step, as a fraction of the peak",
            }
        return out

    def to_json(self) -> str:
        return json.dumps(self.peaks(), indent=2)

    @property
    def channels(self) -> tuple[Channel, ...]:
        """Every load history as a named channel with its SI unit and description, each
        (n,), on the run's output times (the first channel, t [s])."""
        out = [Channel("t", "s", "time", self.response.t)]

        def add(name: str, unit: str, description: str, values) -> None:
            out.append(Channel(name, unit, description, values))

        for mesh in self.meshes:
            add(f"{mesh.name}_tangential", "N", f"tangential tooth force W_t of mesh {mesh.name}", mesh.tangential)
            add(f"{mesh.name}_radial", "N", f"radial tooth force W_r = W_t tan(phi) of mesh {mesh.name}", mesh.radial)
            add(f"{mesh.name}_normal", "N", f"normal tooth force W_t / cos(phi) of mesh {mesh.name}", mesh.normal)
            if mesh.driven_bending is not None:
                add(f"{mesh.name}_driver_bending", "Pa", f"Lewis bending stress of the driver's teeth, {mesh.name}",
                    mesh.driver_bending)
                add(f"{mesh.name}_driven_bending", "Pa", f"Lewis bending stress of the driven pinion, {mesh.name}",
                    mesh.driven_bending)
            add(f"{mesh.name}_contact", "Pa", f"Hertz contact stress of mesh {mesh.name}", mesh.contact)
        for shaft in self.shafts:
            add(f"{shaft.name}_torque", "N m", f"torque carried by shaft {shaft.name}", shaft.torque)
            add(f"{shaft.name}_bearing_x", "N", f"bearing reaction of shaft {shaft.name} along x", shaft.reaction_x)
            add(f"{shaft.name}_bearing_z", "N", f"bearing reaction of shaft {shaft.name} along z", shaft.reaction_z)
        for clutch in self.clutches:
            add(f"{clutch.name}_torque", "N m", f"torque the one-way clutch {clutch.name} passes on", clutch.torque)
        add("frame_load", "N", "force the chains put on the frame along x (the bearing reactions, reversed)",
            self.frame_load)
        add("support_force", "N", "what the frame's support carries along x", self.support_force)
        return tuple(out)

    def to_csv(self, path) -> None:
        """Writes the load histories as a CSV table (`inerter.io.tables`: units in the line above
        the column names, descriptions on a comment line): `read_load_channels` reads them
        back to the bit."""
        channels = self.channels
        r = self.response
        write_table(path, {c.name: c.values for c in channels}, {c.name: c.unit for c in channels},
                    comments=[f"inerter loads: {r.model}; hardware {self.hardware.name}; motion {r.motion}",
                              _META + json.dumps({c.name: c.description for c in channels})])

    def table(self) -> str:
        """The peaks as a readable table (kN, kN m, MPa)."""
        p = self.peaks()
        material = self.hardware.gear_material
        lines = [f"{p['model']}, {p['hardware']}, {p['motion']}",
                 f"gear material: {material.name} (E = {material.youngs_modulus / 1e9:g} GPa, nu = {material.poisson_ratio:g})"]

        def mpa(x):
            return "   -   " if x is None else f"{x / 1e6:7.1f}"

        def sf(x):
            return "   -  " if x is None else f"{x:6.2f}"

        lines.append("")
        errors = self.errors

        def err(key):  # the discretisation error of a peak, in per cent
            return "" if errors is None else f"{100.0 * errors[key]:7.2f}"

        lines.append(f"{'mesh':<20}{'Wt kN':>9}{'Wr kN':>9}{'Wn kN':>9}  {'rev':>3}{'sb drv':>9}{'sb pin':>9}"
                     f"{'sc MPa':>9}{'SF b':>7}{'SF c':>7}" + ("" if errors is None else f"{'err %':>7}"))
        for name, m in p["meshes"].items():
            lines.append(f"{name:<20}{m['tangential [N]'] / 1e3:9.2f}{m['radial [N]'] / 1e3:9.2f}{m['normal [N]'] / 1e3:9.2f}"
                         f"  {'yes' if m['reversing'] else 'no':>3}  {mpa(m['driver_bending [Pa]'])}  {mpa(m['driven_bending [Pa]'])}"
                         f"  {mpa(m['contact [Pa]'])}{sf(m['bending_safety [-]'])} {sf(m['contact_safety [-]'])}"
                         + err(f"{name} tangential"))
        lines.append("")
        lines.append(f"{'shaft':<16}{'torque kN m':>12}{'bearing kN':>12}{'+ weight kN':>12}"
                     + ("" if errors is None else f"{'err % T':>9}{'err % B':>9}"))
        for name, s in p["shafts"].items():
            lines.append(f"{name:<16}{s['torque [N m]'] / 1e3:12.3f}{s['bearing_dynamic [N]'] / 1e3:12.2f}"
                         f"{s['bearing_with_weight [N]'] / 1e3:12.2f}"
                         + ("" if errors is None else f"  {err(name + ' torque')}  {err(name + ' bearing')}"))
        for name, c in p["clutches"].items():
            lines.append(f"{name:<16}{c['torque [N m]'] / 1e3:12.3f}" + ("" if errors is None else
                                                                          f"{'':24}  {err(name + ' torque')}"))
        lines.append("")
        lines.append(f"frame load {p['frame']['frame_load [N]'] / 1e3:.2f} kN, support force "
                     f"{p['frame']['support_force [N]'] / 1e3:.2f} kN (peaks)"
                     + ("" if errors is None else
                        f", errors {100.0 * errors['frame_load']:.2f} % and {100.0 * errors['support_force']:.2f} %"))
        if errors is not None:
            worst, error = self.worst_error
            steps = ", ".join(f"{h:.3g}" for h in self.timesteps)
            lines.append(f"discretisation: runs at h = {steps} s; err % is each peak's change from the run at twice "
                         f"the last step (largest {100.0 * error:.2f} %, {worst})")
        if material.allowable_bending_stress is None or material.allowable_contact_stress is None:
            lines.append("safety factors need allowable_bending_stress and allowable_contact_stress in [gear_material]")
        return "\n".join(lines)


def impact_force(tangential: np.ndarray, contact: np.ndarray) -> np.ndarray:
    """The tooth force of a mesh with backlash during its impacts, (n,) [N], 0 elsewhere:
    from each sample where its gap closes (`contact`, (n,), turns from 0 to +-1) to the
    first crest of |W_t| after it (the impact's peak), or to where the teeth part."""
    out = np.zeros_like(tangential)
    n = len(tangential)
    closing = np.flatnonzero((contact[1:] != 0) & (contact[:-1] == 0)) + 1
    for k in closing:
        end = k
        while end + 1 < n and contact[end + 1] == contact[k] and abs(tangential[end + 1]) >= abs(tangential[end]):
            end += 1
        out[k:end + 1] = tangential[k:end + 1]
    return out


def compute_loads(body: Multibody, response: Response, *, stresses: bool = True) -> Loads:
    """The loads of `response`, a run of `body` (see the module docstring).

    Args:
        body: the compiled model that produced `response` (its geometry and masses).
        response: the run.
        stresses: also the Lewis and Hertz stresses (needs 20 deg pressure angles for the
            Lewis table); False gives the forces only.
    """
    hardware = body.hardware
    model = body.model
    n = len(response.t)
    frame_acc = response.ag + (response["uf_acc"] if body.flexible else 0.0)
    material = hardware.gear_material
    coefficient = elastic_coefficient(material.youngs_modulus, material.poisson_ratio)
    meshes, shafts, clutches = [], [], []
    total_x = np.zeros(n)
    for chain in hardware.chains:
        one_way = chain.clutch is ClutchKind.ONE_WAY
        centres = [model.body(f"{chain.name}_shaft{j + 1}").pos[[0, 2]].copy() for j in range(len(chain.stages))]
        on_shaft = []  # the mesh force on each driven pinion, (n, 2) in (x, z)
        chain_meshes, impacts = [], []
        for j, (stage, sense) in enumerate(zip(chain.stages, chain.shaft_senses)):
            w = np.asarray(response[f"{chain.name}_mesh{j + 1}_force"], dtype=float)
            phi = math.radians(stage.pressure_angle_deg)
            if j == 0:
                towards = np.array([0.0, 1.0])  # pinion 1 to the rack's pitch line, above it
                driver_radius, driver_teeth, driver = RACK, RACK, f"{chain.name}_rack"
            else:
                line = centres[j - 1] - centres[j]
                distance = float(np.linalg.norm(line))
                towards = line / distance
                expected = chain.stages[j - 1].gear_radius + stage.pinion_radius
                if abs(distance - expected) > 1e-9 * expected:
                    raise NumericalError(
                        f"{chain.name}_mesh{j + 1}: centre distance {distance:g} m in the model, "
                        f"expected R + rho = {expected:g} m; report this as a bug")
                driver_radius = chain.stages[j - 1].gear_radius
                driver_teeth = chain.wheel_teeth[j - 1]
                driver = f"{chain.name}_wheel{j}"
            # forward tangent at the contact, s_j (y x e) in (x, z): y x (ex, ez) = (ez, -ex)
            tangent = sense * np.array([towards[1], -towards[0]])
            radial = np.abs(w) * math.tan(phi)
            on_shaft.append(np.outer(w, tangent) - np.outer(radial, towards))
            driven_teeth = round(stage.pinion_teeth)
            if stresses:
                y_driver = lewis_form_factor(driver_teeth, pressure_angle_deg=stage.pressure_angle_deg)
                y_driven = lewis_form_factor(driven_teeth, pressure_angle_deg=stage.pressure_angle_deg)

            def row(name: str, force: np.ndarray, stage=stage, phi=phi, driver=driver, driver_teeth=driver_teeth,
                    driver_radius=driver_radius, driven=f"{chain.name}_pinion{j + 1}", driven_teeth=driven_teeth):
                """The MeshLoad of this mesh carrying the tangential tooth force `force` (n,) [N]."""
                bending = [bending_stress(force, stage.face_width, stage.module, y) for y in (y_driver, y_driven)] \
                    if stresses else [None, None]
                return MeshLoad(
                    name=name, driver=driver, driven=driven, tangential=force,
                    radial=np.abs(force) * math.tan(phi), normal=np.abs(force) / math.cos(phi),
                    pressure_angle_deg=stage.pressure_angle_deg, module=stage.module, face_width=stage.face_width,
                    driver_teeth=driver_teeth, driven_teeth=driven_teeth,
                    driver_bending=bending[0], driven_bending=bending[1],
                    contact=contact_stress(force, stage.face_width, stage.pinion_radius, driver_radius,
                                           stage.pressure_angle_deg, coefficient),
                )

            name = f"{chain.name}_mesh{j + 1}"
            chain_meshes.append(row(name, w))
            if f"{name}_contact" in response:  # a mesh with backlash: its impacts as a row of their own
                impacts.append(row(f"{name}_impact", impact_force(w, np.asarray(response[f"{name}_contact"]))))
        meshes += chain_meshes + impacts
        for j, (stage, sense) in enumerate(zip(chain.stages, chain.shaft_senses)):
            parts = [f"{chain.name}_shaft{j + 1}"] + ([f"{chain.name}_input"] if j == 0 and one_way else [])
            mass = sum(float(model.body(p).mass[0]) for p in parts)
            applied = on_shaft[j] - (on_shaft[j + 1] if j + 1 < len(chain.stages) else 0.0)
            reaction = np.outer(mass * frame_acc, [1.0, 0.0]) - applied  # Newton: m a = applied + reaction
            total_x -= reaction[:, 0]
            if j == 0 and one_way:
                chain_sense = chain.sense.sign
                torque = chain_sense * response[f"{chain.name}_clutch_torque"]
            else:
                alpha = sense * response[f"{chain.name}_alpha{j + 1}"]
                torque = chain_meshes[j].tangential * stage.pinion_radius - stage.pinion_inertia * alpha
            shafts.append(ShaftLoad(f"{chain.name}_shaft{j + 1}", torque, reaction[:, 0], reaction[:, 1],
                                    stage.shaft_mass * G))
        if one_way:
            clutches.append(ClutchLoad(f"{chain.name}_clutch", response[f"{chain.name}_clutch_torque"]))
    if hardware.frame.kind is FrameKind.FLEXIBLE:
        support = response["support_force"]
    else:
        support = total_x - float(model.body("frame").mass[0]) * frame_acc
    return Loads(response, hardware, body.gear_mesh, tuple(meshes), tuple(shafts), tuple(clutches), total_x, support)


def peak_changes(fine: Loads, coarse: Loads) -> dict[str, float]:
    """How much each peak of `fine` (`Loads.peak_values`) differs from that of `coarse`, a
    run of the same hardware and motion at twice the step, as a fraction of the peak [-].

    For a first-order result (the one-way clutch's slip is O(h)) this is the error of
    `fine` itself: p(h) = p + c h gives p(h) - p(2h) = -c h. A peak below 1e-6 of the
    largest of its kind (forces, torques) is measured against that instead.
    """
    a, b = fine.peak_values(), coarse.peak_values()
    if a.keys() != b.keys():
        raise NumericalError("the two runs of the step refinement have different parts; report this as a bug")
    kind = {key: key.rsplit(" ", 1)[-1] for key in a}
    largest = {k: max(abs(a[key]) for key in a if kind[key] == k) for k in set(kind.values())}
    out = {}
    for key in a:
        scale = max(abs(a[key]), 1e-6 * largest[kind[key]])
        out[key] = 0.0 if scale == 0.0 else abs(a[key] - b[key]) / scale
    return out


def simulate_loads(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    gear_mesh: GearMesh = GearMesh.RIGID,
    idealisation: Idealisation = Idealisation.HARDWARE,
    settings: SolverSettings | None = None,
    duration: float | None = None,
    dt: float | None = None,
    idle_rule: IdleRule = IdleRule.DIRECTION,
    stresses: bool = True,
    tolerance: float | None = LOADS_TOLERANCE,
    max_halvings: int = MAX_HALVINGS,
    progress: bool = False,
    on_refine=None,
) -> Loads:
    """Runs the multibody model of `hardware` under `motion` and returns its loads
    (arguments as `inerter.multibody.engine.simulate_mujoco`).

    The step refines itself: runs at `settings.timestep` (default: `choose_settings`) and
    at half of it, halving again until every peak (`Loads.peak_values`) changes by less
    than `tolerance` of itself [-] from the run before. The loads of the last run are
    returned with each peak's change as its `errors`. More than `max_halvings` halvings
    raise NumericalError naming the peak that has not settled. `tolerance=None`: one run
    at the step, no error estimate. `on_refine(loads)` is called after each run (for a
    progress line); `progress`: a bar on stderr for each run longer than 2 s.
    """
    if not hardware.chains:
        raise InputError(f"hardware '{hardware.name}': has no chain, so no gear loads; add a [[chain]]")
    if tolerance is not None and not (math.isfinite(tolerance) and 0.0 < tolerance < 1.0):
        raise InputError(f"tolerance = {tolerance!r}: must be a fraction of the peak between 0 and 1 (e.g. 0.01)",
                         option="tolerance")
    if isinstance(max_halvings, bool) or not isinstance(max_halvings, int) or not 1 <= max_halvings <= 12:
        raise InputError(f"max_halvings = {max_halvings!r}: must be an integer from 1 to 12 (each halving doubles "
                         "the cost of the run before)", option="max_halvings")
    if stresses:
        for chain in hardware.chains:
            for j, stage in enumerate(chain.stages):
                lewis_form_factor(round(stage.pinion_teeth), pressure_angle_deg=stage.pressure_angle_deg)
    if settings is None:
        settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh)

    def run(at: SolverSettings, output_step: float | None) -> Loads:
        body = Multibody.build(hardware, at, idealisation, idle_rule, gear_mesh)
        response = body.simulate(motion, duration=duration, dt=output_step, progress=progress)
        return dataclasses.replace(compute_loads(body, response, stresses=stresses), timesteps=(at.timestep,))

    loads = run(settings, dt)
    if on_refine is not None:
        on_refine(loads)
    if tolerance is None:
        return loads
    # the output samples stay where the first run put them, so that only the step changes
    output_step = float(loads.response.t[1] - loads.response.t[0]) if dt is None else dt
    steps = [settings.timestep]
    for _ in range(max_halvings):
        settings = settings.halved()
        steps.append(settings.timestep)
        finer = run(settings, output_step)
        errors = peak_changes(finer, loads)
        loads = dataclasses.replace(finer, errors=errors, timesteps=tuple(steps))
        if on_refine is not None:
            on_refine(loads)
        if max(errors.values()) < tolerance:
            return loads
    worst, error = loads.worst_error
    raise NumericalError(
        f"the peak {worst} still changes by {100.0 * error:.2g} % when the step halves to {steps[-1]:.3g} s "
        f"(after {max_halvings} halvings from {steps[0]:.3g} s; {100.0 * tolerance:g} % wanted): allow more "
        f"halvings (`max_halvings={max_halvings + 2}`, each doubling the cost), or a larger `tolerance`")


def compare_meshes(rigid: Loads, compliant: Loads) -> str:
    """A Markdown table of the peak tooth loads along each chain, rigid beside compliant
    meshes: the mesh's pitch-line speed per u' (v_j), the peak tangential force of both,
    their ratio (the dynamic factor of mesh vibration), and the compliant run's stresses
    and safety factors."""
    hardware = rigid.hardware
    speeds = {}
    for chain in hardware.chains:
        for j, (stage, ratio) in enumerate(zip(chain.stages, chain.shaft_speed_ratios)):
            speeds[f"{chain.name}_mesh{j + 1}"] = stage.pinion_radius * ratio
    p_rigid, p_compliant = rigid.peaks()["meshes"], compliant.peaks()["meshes"]

    def mpa(x):
        return "-" if x is None else f"{x / 1e6:.0f}"

    def sf(x):
        return "-" if x is None else f"{x:.2f}"

    lines = [f"{hardware.name} under {rigid.response.motion}",
             "",
             "| mesh | v_j | module [mm] | W_t rigid [kN] | W_t compliant [kN] | compliant / rigid | "
             "sigma_b pinion [MPa] | SF bending | sigma_c [MPa] | SF contact |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for mesh in compliant.meshes:
        r, c = p_rigid[mesh.name], p_compliant[mesh.name]
        lines.append(
            f"| {mesh.name} | {speeds[mesh.name]:.3g} | {mesh.module * 1e3:g} | {r['tangential [N]'] / 1e3:.1f} | "
            f"{c['tangential [N]'] / 1e3:.1f} | {c['tangential [N]'] / r['tangential [N]']:.3f} | "
            f"{mpa(c['driven_bending [Pa]'])} | {sf(c['bending_safety [-]'])} | {mpa(c['contact [Pa]'])} | "
            f"{sf(c['contact_safety [-]'])} |")
    return "\n".join(lines)

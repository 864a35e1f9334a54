"""Meshes of the hardware with trimesh: involute spur gears and pinions, the rack, flywheels.

Every gear is an extruded involute outline of its tooth count, module and pressure angle
(addendum m, dedendum 1.25 m); the outline is star-shaped about the axis, so it is
triangulated as a fan. All meshes are in the part's own frame, the shaft along +y, in metres.

Besides the meshes: `attach_meshes` puts them into a model's `MjSpec` as visual geoms (the
dynamics keep the model's explicit inertias) and `mass_properties` weighs the parts the
hardware gives by geometry. `inerter.analysis.tooth_contact` checks, on a simulated response, that the
tooth outlines of every mesh stay in contact without overlapping.
"""

from __future__ import annotations

import math
import os
import pathlib
import tempfile

import mujoco
import numpy as np
import trimesh

from inerter.constants import MESH_FILE_TYPES
from inerter.errors import InputError
from inerter.hardware.description import Hardware
from inerter.hardware.layout import RACK_HALF_LENGTH, Layout, layout

__all__ = [
    "attach_meshes",
    "export_meshes",
    "flank_chord_error",
    "gear_mesh",
    "gear_outline",
    "hardware_meshes",
    "mass_properties",
    "pinion_phase",
    "rack_mesh",
    "rack_outline",
]

# Length of every rack [m]: longer than any storey drift the models see (`inerter.hardware.layout`).
RACK_LENGTH = 2.0 * RACK_HALF_LENGTH
# Sides of the polygon of a plain flywheel disk. An inscribed n-gon has the disk's polar
# moment times n sin(2 pi/n) (2 + cos(2 pi/n)) / (6 pi), about 1 - (2 pi/n)^2 / 3: -1.4e-3 here.
FLYWHEEL_SECTIONS = 96


def _involute(angle: np.ndarray) -> np.ndarray:
    return np.tan(angle) - angle


def gear_outline(teeth: int, module: float, pressure_angle_deg: float, *, phase: float = 0.0,
                 points_per_flank: int = 8) -> np.ndarray:
    """The outline of an involute spur gear in its plane, (n, 2) [m], counter-clockwise,
    tooth 0 centred at angle `phase` [rad] from the first axis.

    Each flank has `points_per_flank` points at equal steps dt of the involute's roll angle t
    (r = r_base sqrt(1 + t^2)), where its radius of curvature is r_base t: a chord then
    falls inside the true flank by about r_base t dt^2 / 8 (`flank_chord_error`). Below the
    base circle the flank runs radially down to the root circle."""
    if teeth < 3:
        raise InputError(f"teeth = {teeth}: a gear needs at least 3 teeth")
    if points_per_flank < 2:
        raise InputError(f"points_per_flank = {points_per_flank}: allowed 2 or more")
    alpha = math.radians(pressure_angle_deg)
    pitch = module * teeth / 2.0
    base = pitch * math.cos(alpha)
    tip = pitch + module
    root = max(pitch - 1.25 * module, 0.2 * pitch)
    start = max(base, root)
    roll = np.linspace(math.sqrt((start / base) ** 2 - 1.0), math.sqrt((tip / base) ** 2 - 1.0), points_per_flank)
    radii = base * np.sqrt(1.0 + roll**2)
    radii[0], radii[-1] = start, tip  # exactly, whatever the rounding
    # Half the tooth's angular thickness at radius r: pi/(2z) + inv(alpha) - inv(alpha_r).
    alpha_r = np.arccos(np.clip(base / radii, -1.0, 1.0))
    half = math.pi / (2 * teeth) + _involute(alpha) - _involute(alpha_r)
    points = []
    for k in range(teeth):
        centre = phase + 2.0 * math.pi * k / teeth
        gap_end = centre - half[0]
        previous = centre - 2.0 * math.pi / teeth + half[0]
        for phi in np.linspace(previous, gap_end, 3)[1:]:
            points.append((root * math.cos(phi), root * math.sin(phi)))
        for r, h in zip(radii, half):  # rising flank
            points.append((r * math.cos(centre - h), r * math.sin(centre - h)))
        for r, h in zip(radii[::-1], half[::-1]):  # falling flank
            points.append((r * math.cos(centre + h), r * math.sin(centre + h)))
        points.append((root * math.cos(centre + half[0]), root * math.sin(centre + half[0])))
    points = np.array(points)
    # Where the root circle lies outside the base circle, the flanks start on it: drop the
    # repeated points, which would make edges of no length (and faces of no area).
    return points[np.any(points != np.roll(points, 1, axis=0), axis=1)]


def flank_chord_error(teeth: int, module: float, pressure_angle_deg: float, *, points_per_flank: int = 8) -> float:
    """The largest distance by which the true involute flank lies outside the chords of
    `gear_outline`'s flank [m], measured on 256 points of the involute per chord (about
    r_base t dt^2 / 8, the sagitta at the radius of curvature r_base t)."""
    alpha = math.radians(pressure_angle_deg)
    pitch = module * teeth / 2.0
    base = pitch * math.cos(alpha)
    start = max(base, max(pitch - 1.25 * module, 0.2 * pitch))
    roll = np.linspace(math.sqrt((start / base) ** 2 - 1.0), math.sqrt(((pitch + module) / base) ** 2 - 1.0),
                       points_per_flank)

    def involute(t: np.ndarray) -> np.ndarray:  # the unrolled string's end, from angle 0
        return base * np.stack([np.cos(t) + t * np.sin(t), np.sin(t) - t * np.cos(t)], axis=-1)

    ends = involute(roll)
    inner = involute(roll[:-1, None] + np.linspace(0.0, 1.0, 256) * np.diff(roll)[:, None])  # (chords, 256, 2)
    chord = np.diff(ends, axis=0)
    normal = np.stack([-chord[:, 1], chord[:, 0]], axis=-1) / np.hypot(chord[:, 0], chord[:, 1])[:, None]
    return float(np.max(np.abs(np.einsum("ckj,cj->ck", inner - ends[:-1, None], normal))))


def _extrude_star(outline: np.ndarray, thickness: float) -> trimesh.Trimesh:
    """Extrudes a star-shaped outline (n, 2) along y, centred on y = 0."""
    n = len(outline)
    half = 0.5 * thickness
    ring_front = np.c_[outline[:, 0], np.full(n, -half), outline[:, 1]]
    ring_back = np.c_[outline[:, 0], np.full(n, half), outline[:, 1]]
    vertices = np.vstack([ring_front, ring_back, [[0.0, -half, 0.0], [0.0, half, 0.0]]])
    c_front, c_back = 2 * n, 2 * n + 1
    i = np.arange(n)
    j = (i + 1) % n
    faces = np.vstack([
        np.c_[np.full(n, c_front), j, i],
        np.c_[np.full(n, c_back), n + i, n + j],
        np.c_[i, j, n + j],
        np.c_[i, n + j, n + i],
    ])
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    if mesh.volume < 0.0:  # orient outwards (the outline's sense decides)
        mesh.invert()
    return mesh


def gear_mesh(teeth: int, module: float, pressure_angle_deg: float, thickness: float, *,
              phase: float = 0.0) -> trimesh.Trimesh:
    """An involute spur gear, axis along y, in its own frame [m]; the outline's plane is
    (x, z), tooth 0 at angle `phase` from +x towards +z."""
    return _extrude_star(gear_outline(teeth, module, pressure_angle_deg, phase=phase), thickness)


def _rack_sections(module: float, pressure_angle_deg: float, length: float) -> np.ndarray:
    """The rack's teeth as trapezoids (teeth, 4, 2) in (x, z) [m]: root left, root right, tip
    right, tip left; a tooth centred on x = 0, pitch line z = 0, teeth pointing down."""
    pitch = math.pi * module
    alpha = math.radians(pressure_angle_deg)
    addendum, dedendum = module, 1.25 * module
    top = pitch / 4.0 + dedendum * math.tan(alpha)  # half widths of a tooth at root and tip
    bottom = pitch / 4.0 - addendum * math.tan(alpha)
    n = int(length / pitch) // 2
    x = np.arange(-n, n + 1)[:, None] * pitch
    return np.stack([np.c_[x - top, np.full_like(x, dedendum)], np.c_[x + top, np.full_like(x, dedendum)],
                     np.c_[x + bottom, np.full_like(x, -addendum)], np.c_[x - bottom, np.full_like(x, -addendum)]],
                    axis=1)


def rack_outline(module: float, pressure_angle_deg: float, length: float) -> np.ndarray:
    """The section of `rack_mesh` in its (x, z) plane, (n, 2) [m], counter-clockwise: the
    teeth from -x to +x, then back along the plate's top (2 modules above the root line)."""
    section = _rack_sections(module, pressure_angle_deg, length)
    profile = section[:, [0, 3, 2, 1]].reshape(-1, 2)  # root, tip, tip, root of each tooth
    dedendum, back = 1.25 * module, 2.0 * module
    half = 0.5 * length
    ends = np.array([[half, dedendum], [half, dedendum + back], [-half, dedendum + back], [-half, dedendum]])
    return np.vstack([profile, ends])


def rack_mesh(module: float, pressure_angle_deg: float, face_width: float, length: float) -> trimesh.Trimesh:
    """A straight rack along x, teeth pointing down (-z), pitch line at z = 0 [m]."""
    dedendum, back = 1.25 * module, 2.0 * module
    # One closed prism per tooth (trapezoid section), and the back plate as a box.
    section = _rack_sections(module, pressure_angle_deg, length)  # (teeth, 4, 2)
    teeth = len(section)
    front = np.concatenate([section[..., :1], np.full((teeth, 4, 1), -face_width / 2), section[..., 1:]], axis=2)
    rear = front.copy()
    rear[..., 1] = face_width / 2
    vertices = np.concatenate([front, rear], axis=1).reshape(-1, 3)
    prism = np.array([[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6], [0, 4, 5], [0, 5, 1],
                      [1, 5, 6], [1, 6, 2], [2, 6, 7], [2, 7, 3], [3, 7, 4], [3, 4, 0]])
    faces = (prism[None] + 8 * np.arange(teeth)[:, None, None]).reshape(-1, 3)
    plate = trimesh.creation.box(extents=[length, face_width, back],
                                 transform=trimesh.transformations.translation_matrix([0, 0, dedendum + back / 2]))
    teeth_mesh = trimesh.Trimesh(vertices, faces, process=False)
    if teeth_mesh.volume < 0.0:
        teeth_mesh.invert()
    return trimesh.util.concatenate([plate, teeth_mesh])


def pinion_phase(j: int, teeth: int) -> float:
    """Angle of tooth 0 of pinion j+1 at rest [rad]: a gap facing what drives it (the rack
    above pinion 1, gear j on the -x side of pinion j+1), so the teeth are in phase."""
    gap_at = math.pi / 2 if j == 0 else math.pi
    return gap_at - math.pi / teeth


def hardware_meshes(hardware: Hardware) -> dict[str, trimesh.Trimesh]:
    """One mesh per part, named as the MJCF geoms: `<chain>_pinion<j>`, `<chain>_wheel<j>`,
    `<chain>_rack`, each in its own frame (gears: axis along y), each wheel as thick as the
    model's disk of it (flywheel_thickness, else the stage's face width)."""
    meshes: dict[str, trimesh.Trimesh] = {}
    for chain in hardware.chains:
        first = chain.stages[0]
        meshes[f"{chain.name}_rack"] = rack_mesh(first.module, first.pressure_angle_deg, first.face_width,
                                                 RACK_LENGTH)
        for j, stage in enumerate(chain.stages):
            # In mesh at rest: pinion 1 has a gap at the top, under the rack tooth at x = 0;
            # gear j has a tooth at +x, pinion j+1 (on the +x side) a gap facing it.
            z = round(stage.pinion_teeth)
            meshes[f"{chain.name}_pinion{j + 1}"] = gear_mesh(
                z, stage.module, stage.pressure_angle_deg, stage.face_width, phase=pinion_phase(j, z))
            thickness = stage.wheel_thickness
            if j + 1 < len(chain.stages):
                nxt = chain.stages[j + 1]
                teeth = chain.wheel_teeth[j]
                meshes[f"{chain.name}_wheel{j + 1}"] = gear_mesh(teeth, nxt.module, nxt.pressure_angle_deg, thickness)
            else:
                disk = trimesh.creation.cylinder(radius=stage.gear_radius, height=thickness,
                                                 sections=FLYWHEEL_SECTIONS)
                disk.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
                meshes[f"{chain.name}_wheel{j + 1}"] = disk
    return meshes


def export_meshes(hardware: Hardware, folder: pathlib.Path, *, file_type: str = MESH_FILE_TYPES[0]) -> list[pathlib.Path]:
    """Writes every part's mesh to `folder` as STL or GLB; returns the paths."""
    if file_type not in MESH_FILE_TYPES:
        raise InputError(f"file_type = {file_type!r}: allowed " + ", ".join(repr(t) for t in MESH_FILE_TYPES),
                         option="file_type")
    # every mesh first, in memory, then each to a temporary file, renamed into place only once
    # all are written: a failure before the end leaves the folder as it was
    data = {f"{name}.{file_type}": mesh.export(file_type=file_type) for name, mesh in hardware_meshes(hardware).items()}
    folder = pathlib.Path(folder)
    made = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    temporary: dict[pathlib.Path, str] = {}
    try:
        for name, content in data.items():
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
            temporary[folder / name] = tmp
            with os.fdopen(fd, "wb") as handle:
                handle.write(content if isinstance(content, bytes) else content.encode())
        for path, tmp in temporary.items():
            os.chmod(tmp, 0o644)
            os.replace(tmp, path)
    except BaseException:
        for tmp in temporary.values():
            if os.path.exists(tmp):
                os.unlink(tmp)
        if made and not any(folder.iterdir()):
            folder.rmdir()
        raise
    return list(temporary)


# ----------------------------------------------------------------------------- MuJoCo


def _rack_placement(places: Layout, chain_places, chain) -> tuple[np.ndarray, np.ndarray]:
    """(position, quaternion) of `<chain>_rack`'s mesh in the storey body (`inerter.hardware.layout`):
    its pitch line on top of pinion 1's pitch circle, along the world's x, a tooth over
    pinion 1's axis at rest, centred on pinion 1's face."""
    first = chain_places.shafts[0]
    pinion = places.frame_pos + first.pos + np.array([0.0, first.pinion_offset, 0.0])
    pitch_point = pinion + np.array([0.0, 0.0, chain.stages[0].pinion_radius])
    return pitch_point - places.storey_pos, np.array([1.0, 0.0, 0.0, 0.0])  # the storey body is not turned


def attach_meshes(spec: mujoco.MjSpec, hardware: Hardware) -> None:
    """Turns the primitive visual geoms of `spec` into the meshes of `hardware_meshes`, in place.

    `spec` is what `inerter.multibody.mjcf.build_spec(hardware, ...)` built. Each geom keeps its name,
    body, position and colour and becomes a mesh geom of the same name's mesh: the gears'
    axes are along y already, so their orientation is the identity and their teeth are in
    phase at rest; each rack is placed with its pitch line tangent to the top of pinion 1's
    pitch circle, a tooth over pinion 1's axis and its face across pinion 1's (the box it
    replaces sits half a face width beside it). The geoms stay visual (no contacts), and
    the dynamics do not change: the bodies carry explicit inertias, which the compiler does
    not infer from geoms.

    Raises:
        InputError: the spec infers inertias from geoms, or lacks a part's geom, or has
            meshes attached already.
    """
    if spec.compiler.inertiafromgeom != mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE:
        raise InputError("spec.compiler.inertiafromgeom: must be FALSE (explicit inertias), or the meshes "
                         "would change the bodies' masses")
    meshes = hardware_meshes(hardware)
    geoms = {}
    for name in meshes:
        geom = spec.geom(name)
        if geom is None:
            raise InputError(f"geom '{name}': not in the spec; build it with inerter.multibody.mjcf.build_spec for "
                             f"hardware '{hardware.name}'")
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            raise InputError(f"geom '{name}': is a mesh already (attach_meshes was called on this spec)")
        geoms[name] = geom
    places = layout(hardware)
    placements = {f"{c.name}_rack": _rack_placement(places, p, c) for c, p in zip(hardware.chains, places.chains)}
    for name, mesh in meshes.items():
        asset = spec.add_mesh(name=name)
        asset.uservert = np.asarray(mesh.vertices, dtype=float).ravel().tolist()
        asset.userface = np.asarray(mesh.faces, dtype=int).ravel().tolist()
        geom = geoms[name]
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = name
        geom.contype = 0
        geom.conaffinity = 0
        if name in placements:
            geom.pos, geom.quat = (list(v) for v in placements[name])
        else:
            geom.quat = [1.0, 0.0, 0.0, 0.0]


# ----------------------------------------------------------------------------- mass


def mass_properties(hardware: Hardware) -> dict[str, tuple[float, float]]:
    """(mass [kg], inertia about the shaft [kg m^2]) of the meshes of the parts that the
    hardware gives by geometry (a stage's wheel with flywheel_thickness and density), at the
    stage's density, by part name (`<chain>_wheel<j>`).

    A toothed wheel is weighed with its teeth, where `Stage.wheel_inertia` takes the disk of
    its pitch radius; a plain flywheel is the inscribed polygon of FLYWHEEL_SECTIONS sides.
    """
    meshes = hardware_meshes(hardware)
    out: dict[str, tuple[float, float]] = {}
    for chain in hardware.chains:
        for j, stage in enumerate(chain.stages):
            if stage.density is None:
                continue
            name = f"{chain.name}_wheel{j + 1}"
            mesh = meshes[name].copy()
            mesh.density = stage.density
            out[name] = (float(mesh.mass), float(mesh.moment_inertia_frame(np.eye(4))[1, 1]))
    return out

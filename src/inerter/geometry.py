"""Meshes of the hardware with trimesh: involute spur gears and pinions, the rack, flywheels.

Every gear is an extruded involute outline of its tooth count, module and pressure angle
(addendum m, dedendum 1.25 m); the outline is star-shaped about the axis, so it is
triangulated as a fan. All meshes are in the part's own frame, the shaft along +y, in metres.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import trimesh

from inerter.errors import InputError
from inerter.hardware import Hardware

__all__ = ["gear_mesh", "hardware_meshes", "rack_mesh", "export_meshes"]


def _involute(angle: np.ndarray) -> np.ndarray:
    return np.tan(angle) - angle


def gear_outline(teeth: int, module: float, pressure_angle_deg: float, *, phase: float = 0.0,
                 points_per_flank: int = 8) -> np.ndarray:
    """The outline of an involute spur gear in its plane, (n, 2) [m], counter-clockwise,
    tooth 0 centred at angle `phase` [rad] from the first axis."""
    if teeth < 3:
        raise InputError(f"teeth = {teeth}: a gear needs at least 3 teeth")
    alpha = math.radians(pressure_angle_deg)
    pitch = module * teeth / 2.0
    base = pitch * math.cos(alpha)
    tip = pitch + module
    root = max(pitch - 1.25 * module, 0.2 * pitch)
    start = max(base, root)
    radii = np.linspace(start, tip, points_per_flank)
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
    return np.array(points)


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


def rack_mesh(module: float, pressure_angle_deg: float, face_width: float, length: float) -> trimesh.Trimesh:
    """A straight rack along x, teeth pointing down (-z), pitch line at z = 0 [m]."""
    pitch = math.pi * module
    alpha = math.radians(pressure_angle_deg)
    addendum, dedendum, back = module, 1.25 * module, 2.0 * module
    top = pitch / 4.0 + dedendum * math.tan(alpha)  # half widths of a tooth at root and tip
    bottom = pitch / 4.0 - addendum * math.tan(alpha)
    n = int(length / pitch) // 2
    x = np.arange(-n, n + 1)[:, None] * pitch
    # One closed prism per tooth (trapezoid section), and the back plate as a box.
    section = np.stack([np.c_[x - top, np.full_like(x, dedendum)], np.c_[x + top, np.full_like(x, dedendum)],
                        np.c_[x + bottom, np.full_like(x, -addendum)], np.c_[x - bottom, np.full_like(x, -addendum)]],
                       axis=1)  # (teeth, 4, 2)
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


def hardware_meshes(hardware: Hardware) -> dict[str, trimesh.Trimesh]:
    """One mesh per part, named as the MJCF geoms: `<chain>_pinion<j>`, `<chain>_wheel<j>`,
    `<chain>_rack`, each in its own frame (gears: axis along y)."""
    meshes: dict[str, trimesh.Trimesh] = {}
    for chain in hardware.chains:
        first = chain.stages[0]
        meshes[f"{chain.name}_rack"] = rack_mesh(first.module, first.pressure_angle_deg, first.face_width, 2.4)
        for j, stage in enumerate(chain.stages):
            # In mesh at rest: pinion 1 has a gap at the top, under the rack tooth at x = 0;
            # gear j has a tooth at +x, pinion j+1 (on the +x side) a gap facing it.
            z = round(stage.pinion_teeth)
            gap_at = math.pi / 2 if j == 0 else math.pi
            meshes[f"{chain.name}_pinion{j + 1}"] = gear_mesh(
                z, stage.module, stage.pressure_angle_deg, stage.face_width, phase=gap_at - math.pi / z)
            if j + 1 < len(chain.stages):
                nxt = chain.stages[j + 1]
                teeth = round(2.0 * stage.gear_radius / nxt.module)
                meshes[f"{chain.name}_wheel{j + 1}"] = gear_mesh(teeth, nxt.module, nxt.pressure_angle_deg, nxt.face_width)
            else:
                thickness = stage.flywheel_thickness if stage.flywheel_thickness is not None else stage.face_width
                disk = trimesh.creation.cylinder(radius=stage.gear_radius, height=thickness, sections=96)
                disk.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
                meshes[f"{chain.name}_wheel{j + 1}"] = disk
    return meshes


def export_meshes(hardware: Hardware, folder: pathlib.Path, *, file_type: str = "stl") -> list[pathlib.Path]:
    """Writes every part's mesh to `folder` as STL or GLB; returns the paths."""
    if file_type not in ("stl", "glb"):
        raise InputError(f"file_type = {file_type!r}: allowed 'stl', 'glb'")
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, mesh in hardware_meshes(hardware).items():
        path = folder / f"{name}.{file_type}"
        mesh.export(path)
        paths.append(path)
    return paths

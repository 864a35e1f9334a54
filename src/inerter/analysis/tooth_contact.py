"""The meshing check: on a simulated response, do the tooth outlines of every gear mesh stay
in contact without overlapping?

Each mesh's two parts (rack or gearwheel, and pinion) are the involute outlines of
`inerter.multibody.part_meshes`, placed where the multibody model puts them at every sample and turned
by the response's shaft angles; `mesh_penetration` gives the deepest overlap of each mesh.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from inerter.errors import InputError
from inerter.multibody.part_meshes import RACK_LENGTH, gear_outline, pinion_phase, rack_outline
from inerter.hardware.description import ClutchKind, Hardware
from inerter.multibody.mjcf import build_spec, choose_settings
from inerter.response import Response

__all__ = ["CHECK_POINTS_PER_FLANK", "SAMPLES_PER_MODULE", "mesh_penetration", "outline_overlap"]

# Outlines sampled this many times per module, and gear flanks of this many points, whose
# chords lie within 1.7e-5 modules of the true involute (20 teeth, 20 deg;
# `inerter.multibody.part_meshes.flank_chord_error`): an overlap deeper than twice that cannot hide
# between the chords.
SAMPLES_PER_MODULE = 20
CHECK_POINTS_PER_FLANK = 128



class _Part:
    """A rigid outline in its own plane (x, z), counter-clockwise: its edges, its boundary
    sampled every `spacing`, and for a gear (star-shaped about its origin) its tip radius and
    the number of outline points per tooth."""

    def __init__(self, outline: np.ndarray, spacing: float, *, tip: float | None = None,
                 per_tooth: int | None = None) -> None:
        self.start = np.asarray(outline, dtype=float)
        self.end = np.roll(self.start, -1, axis=0)
        self.lo, self.hi = self.start.min(axis=0), self.start.max(axis=0)
        self.tip, self.per_tooth = tip, per_tooth
        if tip is not None:
            angles = np.unwrap(np.arctan2(self.start[:, 1], self.start[:, 0]))
            self.angles = np.r_[angles, angles[0] + 2.0 * math.pi]  # non-decreasing: star-shaped
        edge = self.end - self.start
        pieces = np.maximum(1, np.ceil(np.hypot(edge[:, 0], edge[:, 1]) / spacing).astype(int))
        index = np.repeat(np.arange(len(edge)), pieces)
        fraction = (np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)) / pieces[index]
        self.samples = self.start[index] + fraction[:, None] * edge[index]

    def depth_of(self, points: np.ndarray) -> float:
        """The largest distance of `points` (n, 2), in this part's frame, inside its outline [m]."""
        near = np.all((points >= self.lo) & (points <= self.hi), axis=1)
        if self.tip is not None:
            near &= np.einsum("ij,ij->i", points, points) < self.tip**2
        points = points[near]
        if not len(points):
            return 0.0
        if self.tip is None:
            inside = self._crossings(points) % 2 == 1
            if not inside.any():
                return 0.0
            return float(np.max(_distance_to_edges(points[inside], self.start[None], self.end[None])))
        # A star-shaped outline: the point is inside where it lies left of the edge its ray
        # from the origin crosses; its nearest boundary is within a tooth either side.
        a0 = self.angles[0]
        phi = a0 + np.mod(np.arctan2(points[:, 1], points[:, 0]) - a0, 2.0 * math.pi)
        edge = np.clip(np.searchsorted(self.angles, phi, side="right") - 1, 0, len(self.start) - 1)
        s, e = self.start[edge], self.end[edge]
        inside = (e[:, 0] - s[:, 0]) * (points[:, 1] - s[:, 1]) - (e[:, 1] - s[:, 1]) * (points[:, 0] - s[:, 0]) > 0.0
        if not inside.any():
            return 0.0
        window = (edge[inside, None] + np.arange(-self.per_tooth, self.per_tooth + 1)) % len(self.start)
        return float(np.max(_distance_to_edges(points[inside], self.start[window], self.end[window])))

    def _crossings(self, points: np.ndarray) -> np.ndarray:
        """How many edges a ray from each point towards +x crosses, (n,)."""
        px, pz = points[:, :1], points[:, 1:]
        s, e = self.start, self.end
        can = ((np.maximum(s[:, 1], e[:, 1]) >= pz.min()) & (np.minimum(s[:, 1], e[:, 1]) <= pz.max())
               & (np.maximum(s[:, 0], e[:, 0]) >= px.min()))
        s, e = s[can], e[can]
        straddle = (s[:, 1] > pz) != (e[:, 1] > pz)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross = s[:, 0] + (pz - s[:, 1]) * (e[:, 0] - s[:, 0]) / (e[:, 1] - s[:, 1])
        return np.count_nonzero(straddle & (px < cross), axis=1)


def _distance_to_edges(points: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Distance of each point (n, 2) to the nearest of its segments start-end (n or 1, m, 2) [m]."""
    offset = points[:, None, :] - start
    edge = np.broadcast_to(end - start, offset.shape)
    t = np.clip(np.einsum("nmk,nmk->nm", offset, edge) / np.maximum(np.einsum("nmk,nmk->nm", edge, edge), 1e-300),
                0.0, 1.0)
    gap = offset - t[..., None] * edge
    return np.sqrt(np.min(np.einsum("nmk,nmk->nm", gap, gap), axis=1))


def _gear_part(teeth: int, module: float, pressure_angle_deg: float, phase: float, points_per_flank: int) -> _Part:
    outline = gear_outline(teeth, module, pressure_angle_deg, phase=phase, points_per_flank=points_per_flank)
    return _Part(outline, module / SAMPLES_PER_MODULE, tip=module * (teeth / 2 + 1), per_tooth=len(outline) // teeth)


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def _overlap(first: _Part, first_pose, second: _Part, second_pose) -> float:
    """The deeper of the two overlaps of `first` and `second`, each placed at (centre (2,),
    angle [rad]) in a common plane: world = centre + R(angle) own."""
    (c1, a1), (c2, a2) = first_pose, second_pose
    # a point of the first in the second's frame: R(-a2) (c1 + R(a1) p - c2)
    into_second = first.samples @ _rotation(a1 - a2).T + _rotation(-a2) @ (c1 - c2)
    into_first = second.samples @ _rotation(a2 - a1).T + _rotation(-a1) @ (c2 - c1)
    return max(second.depth_of(into_second), first.depth_of(into_first))


def outline_overlap(first: np.ndarray, second: np.ndarray, *, spacing: float) -> float:
    """How deep two closed outlines (n, 2) in one plane overlap [m]: the largest distance by
    which a point of either boundary (sampled every `spacing` [m] and at its vertices) lies
    inside the other; 0 where they only touch or are apart."""
    if not (math.isfinite(spacing) and spacing > 0.0):
        raise InputError(f"spacing = {spacing!r}: must be a finite number > 0 m")
    pose = (np.zeros(2), 0.0)
    return _overlap(_Part(first, spacing), pose, _Part(second, spacing), pose)


def _angle(response: Response, key: str) -> np.ndarray:
    if key not in response:
        raise InputError(f"response of '{response.hardware.name}': has no '{key}'; mesh_penetration needs a "
                         "multibody response (engine mujoco) of the hardware")
    return np.asarray(response[key], dtype=float)


def _mesh_poses(hardware: Hardware, response: Response, points_per_flank: int):
    """Per mesh: (name, first part, second part, and each part's centres (n, 2) and angles
    (n,) [rad] in the support frame's (x, z) plane at the response's samples)."""
    model = build_spec(hardware, choose_settings(hardware)).compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)  # the reference configuration: every joint at 0
    frame = data.xpos[model.body("frame").id]
    n = len(response.t)

    def centre(geom: str) -> np.ndarray:
        return np.tile((data.geom_xpos[model.geom(geom).id] - frame)[[0, 2]], (n, 1))

    # A hinge turning theta about +y turns the (x, z) plane by -theta (+z goes towards +x).
    def turned(key: str) -> np.ndarray:
        return -_angle(response, key)

    uf = np.asarray(response["uf"] if "uf" in response else np.zeros(n), dtype=float)
    rack_travel = np.c_[np.asarray(response.u, dtype=float) - uf, np.zeros(n)]
    out = []
    for chain in hardware.chains:
        first, name = chain.stages[0], chain.name
        rack = _Part(rack_outline(first.module, first.pressure_angle_deg, RACK_LENGTH),
                     first.module / SAMPLES_PER_MODULE)
        teeth = round(first.pinion_teeth)
        pinion = _gear_part(teeth, first.module, first.pressure_angle_deg, pinion_phase(0, teeth), points_per_flank)
        pinion_angle = turned(f"{name}_pinion" if chain.clutch is ClutchKind.ONE_WAY else f"{name}_theta1")
        # the rack's origin: a tooth over pinion 1's axis at rest, on its pitch circle's top
        rack_origin = centre(f"{name}_pinion1") + [0.0, first.pinion_radius] + rack_travel
        out.append((f"{name}_mesh1", rack, pinion, (rack_origin, np.zeros(n)),
                    (centre(f"{name}_pinion1"), pinion_angle)))
        for j in range(1, len(chain.stages)):
            stage = chain.stages[j]
            wheel_teeth, teeth = chain.wheel_teeth[j - 1], round(stage.pinion_teeth)
            wheel = _gear_part(wheel_teeth, stage.module, stage.pressure_angle_deg, 0.0, points_per_flank)
            pinion = _gear_part(teeth, stage.module, stage.pressure_angle_deg, pinion_phase(j, teeth),
                                points_per_flank)
            out.append((f"{name}_mesh{j + 1}", wheel, pinion,
                        (centre(f"{name}_wheel{j}"), turned(f"{name}_theta{j}")),
                        (centre(f"{name}_pinion{j + 1}"), turned(f"{name}_theta{j + 1}"))))
    return out


def mesh_penetration(hardware: Hardware, response: Response, *,
                     points_per_flank: int = CHECK_POINTS_PER_FLANK) -> dict[str, np.ndarray]:
    """How deep the two tooth outlines of every mesh overlap at each sample of `response`,
    (n,) [m] by mesh: `<chain>_mesh1` (rack and pinion 1), `<chain>_mesh<j+1>` (gear j and
    pinion j+1), the names of the model's mesh constraints.

    The outlines are those of `hardware_meshes` (flanks of `points_per_flank` points), in
    the (x, z) plane of the support frame at the shafts' centres of the MuJoCo model: each
    gear turned by its simulated angle, the rack moved by u - uf. The depth is
    `outline_overlap`'s, with samples every module / 20. Standard involute teeth at the
    standard centre distance have no backlash: in mesh they touch on the line of action, and
    the outlines' chords fall inside the true flanks by `flank_chord_error`, so an overlap
    shallower than that may go unseen, and one deeper shows the mesh out of step.

    Raises:
        InputError: the response lacks a shaft angle (it is not a multibody response).
    """
    out: dict[str, np.ndarray] = {}
    for name, first, second, (c1, a1), (c2, a2) in _mesh_poses(hardware, response, points_per_flank):
        out[name] = np.array([_overlap(first, (c1[k], a1[k]), second, (c2[k], a2[k])) for k in range(len(response.t))])
    return out

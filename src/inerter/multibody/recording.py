"""Rerun recordings of a multibody response: the mechanism in 3D and its time series.

Entities (one timeline, `sim_time`):
- `world/storey` (box, slides by u) with `world/storey/<chain>_rack`;
- `world/frame` (slides by uf) with `world/frame/<chain>_shaft<j>` turning by theta_j,
  carrying the meshes `.../pinion` and `.../wheel` (and `<chain>_input` for a clutch's pinion);
- `plots/...`: u, total acceleration, F1, shaft speeds, tangential tooth forces of every
  mesh, clutch torques and states, harvested energy.
Meshes are logged once (static), transforms and scalars by columns.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from inerter.constants import DEFAULT_FPS
from inerter.errors import InputError
from inerter.multibody.part_meshes import hardware_meshes
from inerter.hardware.description import ClutchKind, Hardware
from inerter.hardware.layout import layout
from inerter.response import Engine, Response

__all__ = ["DEFAULT_FPS", "record"]

TIMELINE = "sim_time"


def _frames(response: Response, fps: float) -> np.ndarray:
    """Indices of the samples to show, about `fps` per simulated second."""
    n = len(response.t)
    dt = float(response.t[1] - response.t[0]) if n > 1 else 1.0
    samples_per_frame = 1.0 / (fps * dt)  # inf for an fps below the reach of floats: one frame
    stride = n if not samples_per_frame < n else max(1, int(round(samples_per_frame)))
    return np.arange(0, n, stride)


def _mesh(mesh, rgb) -> rr.Mesh3D:
    return rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.faces, vertex_normals=mesh.vertex_normals,
                     albedo_factor=rgb)


def _quaternions(angles: np.ndarray) -> np.ndarray:
    """Rotations about +y by `angles` (n,) [rad], as (n, 4) xyzw."""
    return np.c_[np.zeros_like(angles), np.sin(angles / 2), np.zeros_like(angles), np.cos(angles / 2)]


def blueprint(hardware: Hardware) -> rrb.Blueprint:
    """The 3D view beside the plots."""
    plots = [rrb.TimeSeriesView(origin="plots/u", name="u [m]"),
             rrb.TimeSeriesView(origin="plots/total_acc", name="total acceleration [m/s^2]"),
             rrb.TimeSeriesView(origin="plots/frame_force", name="F1 [N]"),
             rrb.TimeSeriesView(origin="plots/shaft_speed", name="shaft speeds [rad/s]"),
             rrb.TimeSeriesView(origin="plots/tooth_force", name="tangential tooth forces [N]")]
    if any(c.clutch is ClutchKind.ONE_WAY for c in hardware.chains):
        plots += [rrb.TimeSeriesView(origin="plots/clutch_torque", name="clutch torque [N m]"),
                  rrb.TimeSeriesView(origin="plots/harvested_energy", name="harvested energy [J]")]
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial3DView(origin="world", name="mechanism"), rrb.Vertical(*plots),
                                        column_shares=[3, 2]), collapse_panels=True)


def record(response: Response, path: str | pathlib.Path, *, fps: float = DEFAULT_FPS) -> None:
    """Writes `response` (of the mujoco engine) as a Rerun recording at `path` [.rrd]: the
    mechanism of its hardware in 3D, turning as it turned, and its channels as plots;
    `fps` frames per simulated second."""
    hardware = response.hardware
    if response.engine is not Engine.MUJOCO:
        raise InputError(f"response: of the {response.engine.value} engine; a recording shows the multibody "
                         "model: simulate with `engine='mujoco'`", option="response")
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"fps = {fps!r}: must be a number > 0", option="fps")
    places = layout(hardware)  # the rest poses the MJCF is built from
    frames = _frames(response, fps)
    times = rr.TimeColumn(TIMELINE, duration=response.t[frames])
    meshes = hardware_meshes(hardware)
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    rec = rr.RecordingStream(f"inerter_{hardware.name}")
    rec.save(path, default_blueprint=blueprint(hardware))

    # Static geometry.
    rec.log("world/ground", rr.Boxes3D(half_sizes=places.ground_half_size, centers=places.ground_centre,
                                       colors=[120, 120, 120]), static=True)
    rec.log("world/storey/block", rr.Boxes3D(half_sizes=places.storey_half_size, colors=[180, 180, 205]), static=True)
    frame_z = places.frame_pos[2]
    rec.log("world/frame/post", rr.Boxes3D(half_sizes=places.frame_half_size, colors=[70, 70, 70]), static=True)
    for chain, place in zip(hardware.chains, places.chains):
        rack = meshes[f"{chain.name}_rack"]
        # the rack across pinion 1's face (as the MJCF's rack geom), its pitch line on the storey's underside
        rec.log(f"world/storey/{chain.name}_rack", rr.Transform3D(translation=place.rack_pitch_line), static=True)
        rec.log(f"world/storey/{chain.name}_rack/mesh", _mesh(rack, [0.6, 0.5, 0.3]), static=True)
        for j, (stage, seat) in enumerate(zip(chain.stages, place.shafts)):
            shaft = f"world/frame/{seat.name}"
            pos = seat.pos
            rec.log(f"{shaft}/wheel", rr.Transform3D(translation=[0, seat.wheel_offset, 0]), static=True)
            rec.log(f"{shaft}/wheel/mesh", _mesh(meshes[f"{chain.name}_wheel{j + 1}"], [0.25, 0.45, 0.8]), static=True)
            pinion_parent = f"world/frame/{chain.name}_input" if (j == 0 and chain.clutch is ClutchKind.ONE_WAY) else shaft
            rec.log(f"{pinion_parent}/pinion", rr.Transform3D(translation=[0, seat.pinion_offset, 0]), static=True)
            rec.log(f"{pinion_parent}/pinion/mesh", _mesh(meshes[f"{chain.name}_pinion{j + 1}"], [0.85, 0.65, 0.25]),
                    static=True)
            angle = response[f"{chain.name}_theta{j + 1}"][frames]
            rec.send_columns(shaft, indexes=[times], columns=rr.Transform3D.columns(
                translation=np.tile(pos, (len(frames), 1)), quaternion=_quaternions(angle)))
            if j == 0 and chain.clutch is ClutchKind.ONE_WAY:
                angle = response[f"{chain.name}_pinion"][frames]
                rec.send_columns(f"world/frame/{chain.name}_input", indexes=[times], columns=rr.Transform3D.columns(
                    translation=np.tile(pos, (len(frames), 1)), quaternion=_quaternions(angle)))

    # Motion of the storey and the frame.
    storey_z = places.storey_pos[2]
    rec.send_columns("world/storey", indexes=[times], columns=rr.Transform3D.columns(
        translation=np.c_[response.u[frames], np.zeros(len(frames)), np.full(len(frames), storey_z)]))
    uf = (response["uf"] if "uf" in response else np.zeros(len(response.t)))[frames]
    rec.send_columns("world/frame", indexes=[times], columns=rr.Transform3D.columns(
        translation=np.c_[uf, np.zeros(len(frames)), np.full(len(frames), frame_z)]))

    # Time series.
    series = {"plots/u": response.u, "plots/total_acc": response.total_acc, "plots/frame_force": response.frame_force}
    for channel in response.extra:
        key, values = channel.name, channel.values
        if "_omega" in key:
            series[f"plots/shaft_speed/{key}"] = values
        elif key.endswith("_clutch_torque"):
            series[f"plots/clutch_torque/{key}"] = values
        elif key.endswith("_engaged"):
            series[f"plots/clutch_state/{key}"] = values
        elif key.endswith("_harvested_energy"):
            series[f"plots/harvested_energy/{key}"] = values
        elif "_mesh" in key and key.endswith("_force"):
            series[f"plots/tooth_force/{key}"] = values
        elif "_mesh" in key and key.endswith("_gap"):
            series[f"plots/mesh_gap/{key}"] = values
        elif "_mesh" in key and key.endswith("_contact"):
            series[f"plots/mesh_contact/{key}"] = values
        elif key.endswith("_damping_power") or "_drag_power" in key:
            series[f"plots/friction_power/{key}"] = values
    for entity, values in series.items():
        rec.send_columns(entity, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values)[frames]))
    rec.flush()
    rec.disconnect()

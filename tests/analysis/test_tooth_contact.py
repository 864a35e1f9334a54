"""Tests of inerter.analysis.tooth_contact: the tooth outlines of every mesh in contact, never overlapping."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from conftest import FLOAT32_M, MESHED_MODELS, MODELS, meshed_models, world_vertices
from inerter.constants import G
from inerter.errors import InputError
from inerter.hardware.description import ClutchKind
from inerter.hardware.files import load_hardware
from inerter.multibody.part_meshes import flank_chord_error
from inerter.analysis.tooth_contact import CHECK_POINTS_PER_FLANK, mesh_penetration, outline_overlap
from inerter.motions.pulses import RickerPulse
from inerter.multibody.engine import simulate_mujoco
from inerter.response import Channel, Engine, Response

NAMES = MESHED_MODELS
PULSE = RickerPulse(0.5 * G, 0.5, 1.0)


@pytest.fixture(scope="module", params=NAMES)
def case(request):
    hardware = load_hardware(MODELS / request.param / f"{request.param}.toml")
    return hardware, simulate_mujoco(hardware, PULSE, duration=2.0)


@pytest.fixture(scope="module")
def single():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    return hardware, simulate_mujoco(hardware, PULSE, duration=2.0)




def _shifted(response, key, angle):
    assert key in response, key
    extra = tuple(dataclasses.replace(c, values=c.values + angle) if c.name == key else c for c in response.extra)
    return dataclasses.replace(response, extra=extra)


def _at(response, index):
    """The response at the samples `index` only."""
    pick = {f: getattr(response, f)[index] for f in ("t", "u", "v", "a", "ag", "frame_force")}
    return dataclasses.replace(response, extra=tuple(dataclasses.replace(c, values=c.values[index])
                                                     for c in response.extra), **pick)


def _kinematic(hardware, u):
    """A response that follows the meshes exactly: theta_1 = u / rho_1, theta_{j+1} = -(R_j / rho_{j+1}) theta_j."""
    zero = np.zeros_like(u)
    extra = []
    for chain in hardware.chains:
        theta = u / chain.stages[0].pinion_radius
        if chain.clutch is ClutchKind.ONE_WAY:
            extra.append(Channel(f"{chain.name}_pinion", "rad", "clutch pinion angle", theta))
        for j, stage in enumerate(chain.stages):
            if j:
                theta = -chain.stages[j - 1].gear_radius / stage.pinion_radius * theta
            extra.append(Channel(f"{chain.name}_theta{j + 1}", "rad", "shaft angle", theta))
    return Response(t=np.arange(len(u), dtype=float), u=u, v=zero, a=zero, ag=zero, frame_force=zero,
                    model="kinematic", engine=Engine.MUJOCO, hardware=hardware, motion="sweep", extra=tuple(extra))


def _modules(hardware):
    return {f"{c.name}_mesh{j + 1}": s.module for c in hardware.chains for j, s in enumerate(c.stages)}


def test_the_checks_flanks_lie_within_1_7e_5_modules_of_the_involute():
    # inerter.analysis.tooth_contact's premise: chords within 1.7e-5 modules (20 teeth, 20 deg), so an
    # overlap deeper than twice that cannot hide between them
    assert flank_chord_error(20, 1.0, 20.0, points_per_flank=CHECK_POINTS_PER_FLANK) < 1.7e-5


@pytest.mark.parametrize("points_per_flank", [8, 128])
def test_teeth_of_every_mesh_touch_at_rest_without_overlap(points_per_flank):
    hardware = load_hardware(MODELS / "fig4-pair" / "fig4-pair.toml")
    depth = mesh_penetration(hardware, _kinematic(hardware, np.zeros(1)), points_per_flank=points_per_flank)
    assert set(depth) == set(_modules(hardware))
    # the chords of every flank lie inside its involute: the outlines only touch
    assert all(d[0] == 0.0 for d in depth.values()), depth


def test_kinematic_sweep_through_several_tooth_pitches_never_overlaps():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    sweep = _kinematic(hardware, np.linspace(-0.16, 0.16, 321))  # the rack's pitch is 0.1 m
    for name, depth in mesh_penetration(hardware, sweep).items():
        assert depth.max() <= 1e-12, name  # coordinates of ~1 m round off at 2e-16 m


def test_simulated_ricker_run_keeps_every_mesh_within_1e_3_module(case):
    hardware, response = case
    chain = hardware.chains[0]
    # the run turns pinion 2 through more than one tooth pitch
    turn = np.ptp(response[f"{chain.name}_theta2"]) * chain.stages[1].pinion_teeth / (2 * math.pi)
    assert turn > 1.0
    depth = mesh_penetration(hardware, response)
    for name, module in _modules(hardware).items():
        assert depth[name][0] == 0.0
        assert depth[name].max() < 1e-3 * module, (name, depth[name].max())


@pytest.mark.parametrize("shaft", [1, 2])
def test_quarter_pitch_turn_of_a_shaft_overlaps_its_teeth_by_base_radius_times_the_turn(single, shaft):
    hardware, response = single
    first, second = hardware.chains[0].stages
    alpha = math.radians(first.pressure_angle_deg)
    stage = (first, second)[shaft - 1]
    delta = math.pi / (2 * round(stage.pinion_teeth))  # a quarter of the pinion's tooth pitch
    every = slice(None, None, 8)  # 51 samples through the pulse: overlapping teeth cost more
    depth = mesh_penetration(hardware, _at(_shifted(response, f"chain_theta{shaft}", delta), every))
    # turning an involute flank by delta moves it along its normal by r_base delta, at every
    # point; the depth found falls short by at most the samples' spacing (m / 20) in the
    # flanks' curvature, (m / 40)^2 / (2 * 0.5 m) = 6e-4 m at the least active radius of curvature
    pinion_base = stage.pinion_radius * math.cos(alpha)
    assert depth[f"chain_mesh{shaft}"].min() == pytest.approx(pinion_base * delta, rel=1e-3)
    assert depth[f"chain_mesh{shaft}"].max() == pytest.approx(pinion_base * delta, rel=1e-3)
    assert pinion_base * delta > 0.7 * stage.module  # of the order of the module: the check can fail
    if shaft == 2:
        assert depth["chain_mesh1"].max() < 1e-3 * first.module
    else:  # gearwheel 1 turns with pinion 1: off by delta less whole pitches of its own
        teeth = round(2 * first.gear_radius / second.module)
        off = math.remainder(delta, 2 * math.pi / teeth)
        wheel_base = first.gear_radius * math.cos(alpha)
        assert depth["chain_mesh2"].max() == pytest.approx(wheel_base * abs(off), rel=1e-3)


def _mujoco_sections(model, data, hardware):
    """Per mesh, the two outlines MuJoCo places: the front rings of the gear meshes, the rack
    mesh's teeth and plate, in the world's (x, z)."""
    out = {}
    for chain in hardware.chains:
        def ring(part, teeth, c=chain):
            world = world_vertices(model, data, f"{c.name}_{part}")
            n = (len(world) - 2) // 2  # front ring, back ring, two centres
            assert n % teeth == 0
            return world[:n][:, [0, 2]]
        rack = world_vertices(model, data, f"{chain.name}_rack")[:, [0, 2]]
        plate, teeth = rack[:8], rack[8:].reshape(-1, 8, 2)[:, [0, 3, 2, 1]].reshape(-1, 2)
        (x0, x1), (z0, z1) = (plate[:, 0].min(), plate[:, 0].max()), (plate[:, 1].min(), plate[:, 1].max())
        rack = np.vstack([teeth, [[x1, z0], [x1, z1], [x0, z1], [x0, z0]]])
        stages = chain.stages
        out[f"{chain.name}_mesh1"] = (rack, ring("pinion1", round(stages[0].pinion_teeth)))
        for j in range(1, len(stages)):
            wheel_teeth = round(2 * stages[j - 1].gear_radius / stages[j].module)
            out[f"{chain.name}_mesh{j + 1}"] = (ring(f"wheel{j}", wheel_teeth),
                                                ring(f"pinion{j + 1}", round(stages[j].pinion_teeth)))
    return out


def test_mesh_penetration_equals_the_overlap_of_the_mesh_sections_mujoco_places(case):
    hardware, response = case
    _, meshed = meshed_models(hardware)
    chain = hardware.chains[0]
    delta = math.pi / (2 * round(chain.stages[1].pinion_teeth))
    peak = int(np.argmax(np.abs(response.u)))
    states = [_at(response, [0, peak]), _at(_shifted(response, f"{chain.name}_theta2", delta), [peak])]
    modules = _modules(hardware)
    found = 0
    for state in states:
        depth = mesh_penetration(hardware, state, points_per_flank=8)  # the meshes' own flanks
        for k in range(len(state.t)):
            data = mujoco.MjData(meshed)
            data.qpos[meshed.joint("u").qposadr[0]] = state.u[k]
            for channel in state.extra:
                if channel.unit == "rad" or channel.name == "uf":
                    data.qpos[meshed.joint(channel.name).qposadr[0]] = channel.values[k]
            mujoco.mj_kinematics(meshed, data)
            for name, (first, second) in _mujoco_sections(meshed, data, hardware).items():
                overlap = outline_overlap(first, second, spacing=modules[name] / 20)
                assert overlap == pytest.approx(depth[name][k], abs=FLOAT32_M), (name, k)
                found += overlap > 0.5 * modules[name]
    assert found >= 1  # the shifted state does overlap, seen through MuJoCo's own placement


def test_mesh_penetration_needs_the_shaft_angles_of_a_multibody_response(single):
    hardware, response = single
    with pytest.raises(InputError, match="chain_theta1"):
        mesh_penetration(hardware, dataclasses.replace(response, extra=()))

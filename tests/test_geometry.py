"""The gear meshes in the MuJoCo model, their mass properties, and the meshing check."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import mujoco
import numpy as np
import pytest
import scipy.linalg

from inerter.constants import G
from inerter.errors import InputError
from inerter.geometry import (
    FLYWHEEL_SECTIONS,
    attach_meshes,
    flank_chord_error,
    gear_outline,
    hardware_meshes,
    mass_properties,
    mesh_penetration,
    outline_overlap,
    rack_mesh,
    rack_outline,
)
from inerter.hardware import ClutchKind, load_hardware
from inerter.mjcf import build_spec, choose_settings
from inerter.motions import RickerPulse
from inerter.multibody import simulate_mujoco
from inerter.response import Channel, Engine, Response

MODELS = pathlib.Path(__file__).parent.parent / "models"
# rigid frame; one-way clutches (pinion 1 on its own hinge); flexible frame (the rack moves by u - uf)
NAMES = ["fig4-single", "fig4-pair", "fig8-single-lambda0p02"]
# MuJoCo stores mesh vertices as float32: 2^-24 of coordinates below 1 m, with room for the
# transforms composed in double.
FLOAT32_M = 1e-7
PULSE = RickerPulse(0.5 * G, 0.5, 1.0)


@pytest.fixture(scope="module", params=NAMES)
def case(request):
    hardware = load_hardware(MODELS / request.param / f"{request.param}.toml")
    return hardware, simulate_mujoco(hardware, PULSE, duration=2.0)


@pytest.fixture(scope="module")
def single():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    return hardware, simulate_mujoco(hardware, PULSE, duration=2.0)


def _models(hardware):
    settings = choose_settings(hardware)
    spec = build_spec(hardware, settings)
    attach_meshes(spec, hardware)
    return build_spec(hardware, settings).compile(), spec.compile()


def _rest(model):
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data


def _world_vertices(model, data, name):
    geom = model.geom(name)
    mesh = int(geom.dataid[0])
    vert = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
    return data.geom_xpos[geom.id] + vert @ data.geom_xmat[geom.id].reshape(3, 3).T


def _gear_parts(hardware):
    """(geom name, tip radius [m]) of every toothed or plain wheel and pinion."""
    out = []
    for chain in hardware.chains:
        for j, stage in enumerate(chain.stages):
            out.append((f"{chain.name}_pinion{j + 1}", stage.module * (round(stage.pinion_teeth) / 2 + 1)))
            if j + 1 < len(chain.stages):
                nxt = chain.stages[j + 1]
                teeth = round(2 * stage.gear_radius / nxt.module)
                out.append((f"{chain.name}_wheel{j + 1}", nxt.module * (teeth / 2 + 1)))
            else:
                out.append((f"{chain.name}_wheel{j + 1}", stage.gear_radius))
    return out


def _reduced_mass(model, hardware):
    """The mass matrix on the null space of the mesh constraints, as `measured_sigma` takes it."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)
    joints = ["u"] + [f"{c.name}_theta{j + 1}" for c in hardware.chains for j in range(len(c.stages))]
    cols = [int(model.joint(name).dofadr[0]) for name in joints]
    rows = data.efc_type[: data.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    basis = scipy.linalg.null_space(data.efc_J.reshape(data.nefc, model.nv)[rows][:, cols])
    return mass, basis.T @ mass[np.ix_(cols, cols)] @ basis


# ----------------------------------------------------------------------------- attach_meshes


@pytest.mark.parametrize("name", NAMES)
def test_attached_meshes_leave_masses_mass_matrix_and_trajectory_bit_for_bit_unchanged(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    plain, meshed = _models(hardware)
    assert meshed.nmesh == len(hardware_meshes(hardware)) and plain.nmesh == 0
    for field in ("body_mass", "body_inertia", "body_ipos", "body_iquat", "dof_armature"):
        np.testing.assert_array_equal(getattr(meshed, field), getattr(plain, field), err_msg=field)
    mass_plain, reduced_plain = _reduced_mass(plain, hardware)
    mass_meshed, reduced_meshed = _reduced_mass(meshed, hardware)
    np.testing.assert_array_equal(mass_meshed, mass_plain)
    np.testing.assert_array_equal(reduced_meshed, reduced_plain)
    runs = []
    for model in (plain, meshed):
        data = mujoco.MjData(model)
        data.qpos[:] = np.linspace(0.01, 0.1, model.nq)
        data.ctrl[0] = 3.0
        for _ in range(300):
            mujoco.mj_step(model, data)
        runs.append(np.r_[data.qpos, data.qvel])
    np.testing.assert_array_equal(runs[1], runs[0])


@pytest.mark.parametrize("name", NAMES[:2])
def test_mesh_geoms_are_visual_and_sit_where_the_primitives_were(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    plain, meshed = _models(hardware)
    rest_plain, rest_meshed = _rest(plain), _rest(meshed)
    meshes = hardware_meshes(hardware)
    for part, _ in _gear_parts(hardware):
        geom = meshed.geom(part)
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_MESH
        assert geom.contype[0] == 0 and geom.conaffinity[0] == 0
        assert geom.bodyid[0] == plain.geom(part).bodyid[0]
        world = _world_vertices(meshed, rest_meshed, part)
        # MuJoCo recentres the mesh (mesh_pos) but the geom ends where the primitive was
        intended = rest_plain.geom_xpos[plain.geom(part).id] + np.asarray(meshes[part].vertices)
        np.testing.assert_allclose(world, intended, rtol=0, atol=FLOAT32_M)
        # as wide along the shaft as the primitive disk (the same mass's thickness)
        assert np.ptp(world[:, 1]) == pytest.approx(2 * plain.geom(part).size[1], abs=FLOAT32_M)


@pytest.mark.parametrize("name", NAMES[:2])
def test_each_gear_mesh_reaches_module_times_half_the_teeth_plus_one_from_its_hinge(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    _, meshed = _models(hardware)
    data = _rest(meshed)
    for part, tip in _gear_parts(hardware):
        joint = int(meshed.body_jntadr[meshed.geom(part).bodyid[0]])
        axis = data.xaxis[joint]
        assert np.allclose(axis, [0, 1, 0])
        offset = _world_vertices(meshed, data, part) - data.xanchor[joint]
        radial = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
        assert radial.max() == pytest.approx(tip, rel=0, abs=FLOAT32_M), part


@pytest.mark.parametrize("name", NAMES[:2])
def test_rack_mesh_pitch_line_lies_on_pinion1_pitch_circle_and_the_rack_box_top(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    plain, meshed = _models(hardware)
    rest_plain, rest_meshed = _rest(plain), _rest(meshed)
    for chain in hardware.chains:
        first = chain.stages[0]
        world = _world_vertices(meshed, rest_meshed, f"{chain.name}_rack")
        pinion = rest_plain.geom_xpos[plain.geom(f"{chain.name}_pinion1").id]
        box = plain.geom(f"{chain.name}_rack")
        box_top = rest_plain.geom_xpos[box.id][2] + box.size[2]
        tips = world[np.abs(world[:, 2] - world[:, 2].min()) < FLOAT32_M]
        pitch_line = tips[0, 2] + first.module  # tips are one addendum below it
        assert pitch_line == pytest.approx(pinion[2] + first.pinion_radius, abs=FLOAT32_M)
        assert pitch_line == pytest.approx(box_top, abs=FLOAT32_M)
        # a tooth (its two tip corners about its centre) over pinion 1's axis, across its face
        x = np.sort(np.unique(np.round(tips[:, 0], 9)))
        centres = 0.5 * (x[0::2] + x[1::2])
        assert np.min(np.abs(centres - pinion[0])) < FLOAT32_M
        assert 0.5 * (world[:, 1].min() + world[:, 1].max()) == pytest.approx(pinion[1], abs=FLOAT32_M)


def test_attach_meshes_refuses_a_spec_meshed_already_or_inferring_inertia_from_geoms():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    spec = build_spec(hardware, choose_settings(hardware))
    attach_meshes(spec, hardware)
    with pytest.raises(InputError, match="is a mesh already"):
        attach_meshes(spec, hardware)
    spec = build_spec(hardware, choose_settings(hardware))
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE
    with pytest.raises(InputError, match="inertiafromgeom"):
        attach_meshes(spec, hardware)


# ----------------------------------------------------------------------------- mass


def _polygon_area_and_polar_moment(outline):
    x, z = outline[:, 0], outline[:, 1]
    x2, z2 = np.roll(x, -1), np.roll(z, -1)
    cross = x * z2 - x2 * z
    return cross.sum() / 2, ((x * x + x * x2 + x2 * x2 + z * z + z * z2 + z2 * z2) * cross).sum() / 12


def _toothed_by_geometry(hardware):
    """The hardware with gearwheel 1 (90 teeth) given as a steel disk as thick as its face."""
    chain = hardware.chains[0]
    first = chain.stages[0]
    geometric = dataclasses.replace(first, flywheel_mass=None, flywheel_thickness=first.face_width, density=7850.0)
    return dataclasses.replace(hardware, chains=(dataclasses.replace(chain, stages=(geometric, *chain.stages[1:])),))


def test_mass_properties_weighs_only_the_wheels_the_hardware_gives_by_geometry():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    assert list(mass_properties(hardware)) == ["chain_wheel2"]  # wheel 1 is given by its mass
    assert list(mass_properties(_toothed_by_geometry(hardware))) == ["chain_wheel1", "chain_wheel2"]


def test_flywheel_mesh_inertia_is_the_uniform_disk_less_the_inscribed_polygon_deficit():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    stage = hardware.chains[0].stages[1]
    mass, inertia = mass_properties(hardware)["chain_wheel2"]
    n = FLYWHEEL_SECTIONS
    step = 2 * math.pi / n
    # an inscribed n-gon: area n sin(step) / (2 pi) of the disk's, polar moment n sin(step) (2 + cos(step)) / (6 pi)
    assert mass / stage.wheel_mass == pytest.approx(n * math.sin(step) / (2 * math.pi), rel=1e-12)
    assert inertia / stage.wheel_inertia == pytest.approx(n * math.sin(step) * (2 + math.cos(step)) / (6 * math.pi),
                                                          rel=1e-12)
    # which is the tessellation error, bounded by (2 pi / n)^2 / 3 = 1.43e-3 for 96 sections
    assert 0 < 1 - inertia / stage.wheel_inertia <= step**2 / 3


def test_toothed_wheel_inertia_is_its_outline_polar_moment_and_within_half_the_root_and_tip_annuli():
    hardware = _toothed_by_geometry(load_hardware(MODELS / "fig4-single" / "fig4-single.toml"))
    first, second = hardware.chains[0].stages
    mass, inertia = mass_properties(hardware)["chain_wheel1"]
    teeth = round(2 * first.gear_radius / second.module)
    area, polar = _polygon_area_and_polar_moment(gear_outline(teeth, second.module, second.pressure_angle_deg))
    # an independent weighing of the extruded outline
    assert mass == pytest.approx(first.density * first.flywheel_thickness * area, rel=1e-12)
    assert inertia == pytest.approx(first.density * first.flywheel_thickness * polar, rel=1e-12)
    # The teeth fill more than half of each pitch inside the pitch circle and less outside,
    # so the wheel lies within half the root-to-pitch and pitch-to-tip annuli of the pitch
    # disk `Stage.wheel_inertia` takes (measured: 0.47 % below it at 90 teeth, 0.55 % at 76).
    pitch = first.wheel_inertia
    root = pitch * ((first.gear_radius - 1.25 * second.module) / first.gear_radius) ** 4
    tip = pitch * ((first.gear_radius + second.module) / first.gear_radius) ** 4
    assert pitch - 0.5 * (pitch - root) < inertia < pitch + 0.5 * (tip - pitch)
    assert inertia < pitch  # the gaps outweigh the tips here


# ----------------------------------------------------------------------------- outlines


def test_rack_outline_holds_the_front_section_of_the_rack_mesh():
    module, face = 0.032, 0.32
    mesh = rack_mesh(module, 20.0, face, 2.4)
    front = np.asarray(mesh.vertices)[np.isclose(mesh.vertices[:, 1], -face / 2)][:, [0, 2]]
    outline = rack_outline(module, 20.0, 2.4)
    def key(points):
        return sorted(map(tuple, np.round(points, 12)))

    assert key(front) == key(outline)
    assert _polygon_area_and_polar_moment(outline)[0] > 0  # counter-clockwise


def test_flank_chord_error_falls_as_the_square_of_the_roll_step():
    coarse, fine = flank_chord_error(20, 1.0, 20.0, points_per_flank=64), flank_chord_error(20, 1.0, 20.0, points_per_flank=128)
    assert coarse / fine == pytest.approx((127 / 63) ** 2, rel=0.01)
    assert fine < 1.7e-5  # the check's flanks (CHECK_POINTS_PER_FLANK), in modules


# ----------------------------------------------------------------------------- meshing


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
            world = _world_vertices(model, data, f"{c.name}_{part}")
            n = (len(world) - 2) // 2  # front ring, back ring, two centres
            assert n % teeth == 0
            return world[:n][:, [0, 2]]
        rack = _world_vertices(model, data, f"{chain.name}_rack")[:, [0, 2]]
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
    _, meshed = _models(hardware)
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

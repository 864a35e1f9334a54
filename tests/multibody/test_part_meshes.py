"""The gear meshes in the MuJoCo model, their mass properties, and the meshing check."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest
import scipy.linalg

from conftest import FLOAT32_M, MESHED_MODELS, MODELS, meshed_models, rest, world_vertices
from inerter.hardware.design import design
from inerter.errors import InputError
from inerter.multibody.part_meshes import (
    FLYWHEEL_SECTIONS,
    attach_meshes,
    flank_chord_error,
    gear_outline,
    hardware_meshes,
    mass_properties,
    rack_mesh,
    rack_outline,
)
from inerter.hardware.files import load_hardware
from inerter.multibody.mjcf import build_spec, choose_settings

NAMES = MESHED_MODELS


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
    plain, meshed = meshed_models(hardware)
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
    plain, meshed = meshed_models(hardware)
    rest_plain, rest_meshed = rest(plain), rest(meshed)
    meshes = hardware_meshes(hardware)
    for part, _ in _gear_parts(hardware):
        geom = meshed.geom(part)
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_MESH
        assert geom.contype[0] == 0 and geom.conaffinity[0] == 0
        assert geom.bodyid[0] == plain.geom(part).bodyid[0]
        world = world_vertices(meshed, rest_meshed, part)
        # MuJoCo recentres the mesh (mesh_pos) but the geom ends where the primitive was
        intended = rest_plain.geom_xpos[plain.geom(part).id] + np.asarray(meshes[part].vertices)
        np.testing.assert_allclose(world, intended, rtol=0, atol=FLOAT32_M)
        # as wide along the shaft as the primitive disk (the same mass's thickness)
        assert np.ptp(world[:, 1]) == pytest.approx(2 * plain.geom(part).size[1], abs=FLOAT32_M)


@pytest.mark.parametrize("name", NAMES[:2])
def test_each_gear_mesh_reaches_module_times_half_the_teeth_plus_one_from_its_hinge(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    _, meshed = meshed_models(hardware)
    data = rest(meshed)
    for part, tip in _gear_parts(hardware):
        joint = int(meshed.body_jntadr[meshed.geom(part).bodyid[0]])
        axis = data.xaxis[joint]
        assert np.allclose(axis, [0, 1, 0])
        offset = world_vertices(meshed, data, part) - data.xanchor[joint]
        radial = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)
        assert radial.max() == pytest.approx(tip, rel=0, abs=FLOAT32_M), part


@pytest.mark.parametrize("name", NAMES[:2])
def test_rack_mesh_pitch_line_lies_on_pinion1_pitch_circle_and_the_rack_box_top(name):
    hardware = load_hardware(MODELS / name / f"{name}.toml")
    plain, meshed = meshed_models(hardware)
    rest_plain, rest_meshed = rest(plain), rest(meshed)
    for chain in hardware.chains:
        first = chain.stages[0]
        world = world_vertices(meshed, rest_meshed, f"{chain.name}_rack")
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


def test_gear_outline_has_its_teeth_tip_and_root_circles():
    teeth, module = 20, 0.01
    outline = gear_outline(teeth, module, 20.0)
    radius = np.hypot(outline[:, 0], outline[:, 1])
    pitch = module * teeth / 2
    assert radius.max() == pytest.approx(pitch + module, rel=1e-9)
    assert radius.min() == pytest.approx(pitch - 1.25 * module, rel=1e-9)
    tips = np.sum((radius[1:] > pitch + 0.999 * module) & (radius[:-1] <= pitch + 0.999 * module))
    assert tips == teeth


def test_gear_meshes_have_the_volume_of_their_pitch_disk_to_a_few_percent():
    hardware = design(1.0, 1.0)
    meshes = hardware_meshes(hardware)
    stage = hardware.chains[0].stages[0]
    pinion = meshes["chain_pinion1"]
    disk = math.pi * stage.pinion_radius**2 * stage.face_width
    assert pinion.volume == pytest.approx(disk, rel=0.05)

"""Tests of inerter.hardware.layout: the rest poses that the MJCF and the Rerun recording share."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from inerter.hardware.design import design
from inerter.hardware.layout import layout
from inerter.multibody.mjcf import GearMesh, build_spec, choose_settings

HARDWARE = {
    "single": design(1.0, 1.0, stages=3),
    "pair": design(1.0, 1.0, pair=True, generator="idle"),
    "flexible": design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.01),
}


def _rest(hardware, gear_mesh=GearMesh.RIGID):
    model = build_spec(hardware, choose_settings(hardware, gear_mesh=gear_mesh), gear_mesh=gear_mesh).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.parametrize("name", list(HARDWARE))
def test_rest_poses_of_the_layout_are_mujocos_kinematics(name):
    hardware = HARDWARE[name]
    places = layout(hardware)
    model, data = _rest(hardware)
    body = lambda n: data.xpos[model.body(n).id]  # noqa: E731
    geom = lambda n: data.geom_xpos[model.geom(n).id]  # noqa: E731
    np.testing.assert_array_equal(body("storey"), places.storey_pos)
    np.testing.assert_array_equal(body("frame"), places.frame_pos)
    np.testing.assert_allclose(geom("ground"), places.ground_centre, atol=1e-15)
    for chain, place in zip(hardware.chains, places.chains):
        np.testing.assert_allclose(geom(f"{chain.name}_rack"), places.storey_pos + place.rack_centre, atol=1e-15)
        for j, seat in enumerate(place.shafts):
            centre = places.frame_pos + seat.pos
            np.testing.assert_allclose(body(seat.name), centre, atol=1e-15)
            np.testing.assert_allclose(geom(f"{chain.name}_pinion{j + 1}"), centre + [0, seat.pinion_offset, 0],
                                       atol=1e-15)
            np.testing.assert_allclose(geom(f"{chain.name}_wheel{j + 1}"), centre + [0, seat.wheel_offset, 0],
                                       atol=1e-15)


@pytest.mark.parametrize("name", list(HARDWARE))
def test_each_pinion_meshes_at_its_pitch_circles(name):
    hardware = HARDWARE[name]
    places = layout(hardware)
    for chain, place in zip(hardware.chains, places.chains):
        first = place.shafts[0].pos + places.frame_pos
        # pinion 1's pitch circle touches the rack's pitch line
        rack_line = places.storey_pos[2] + place.rack_pitch_line[2]
        assert first[2] + chain.stages[0].pinion_radius == pytest.approx(rack_line, abs=1e-15)
        for j in range(1, len(chain.stages)):
            distance = np.linalg.norm((place.shafts[j].pos - place.shafts[j - 1].pos)[[0, 2]])
            assert distance == pytest.approx(chain.stages[j - 1].gear_radius + chain.stages[j].pinion_radius,
                                             rel=1e-15)


def test_the_chains_of_a_pair_sit_apart_along_the_shafts():
    places = layout(HARDWARE["pair"])
    front, back = (p.shafts[0].pos for p in places.chains)
    assert back[1] - front[1] > 0.5 and front[0] == back[0] and front[2] == back[2]

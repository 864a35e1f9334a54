"""Rerun recordings, read back with Rerun's own Python API (`rerun.chunk.RrdReader`)."""

from __future__ import annotations

import math

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from inerter.constants import G
from inerter.hardware.design import design
from inerter.multibody.mjcf import Idealisation
from inerter.motions.pulses import SinePulse
from inerter.multibody.engine import simulate_mujoco
from inerter.multibody.recording import record


def _read(path) -> dict[str, dict[str, list]]:
    """entity -> column -> values, in time order; `sim_time` in seconds."""
    out: dict[str, dict[str, list]] = {}
    for chunk in RrdReader(str(path)).stream():
        batch = chunk.to_record_batch()
        entity = out.setdefault(str(chunk.entity_path), {})
        for name in batch.schema.names:
            column = batch.column(name)
            if name == "sim_time":
                values = (column.cast(pa.int64()).to_numpy() * 1e-9).tolist()
            elif ":" in name:
                values = column.to_pylist()
            else:
                continue
            entity.setdefault(name, []).extend(values)
    return out


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    response = simulate_mujoco(hardware, SinePulse(0.5 * G, 0.5), duration=2.0, idealisation=Idealisation.PAPER)
    path = tmp_path_factory.mktemp("rec") / "pair.rrd"
    record(response, path, fps=60.0)
    return hardware, response, path, _read(path)


def test_recording_holds_the_mechanism_and_the_plots(recorded):
    hardware, _, _, data = recorded
    for name in ("/world/storey", "/world/frame", "/world/storey/front_rack/mesh", "/plots/u",
                 "/plots/total_acc", "/plots/frame_force", "/plots/clutch_torque/front_clutch_torque",
                 "/plots/harvested_energy/back_harvested_energy", "/world/frame/front_input"):
        assert name in data, name
    for chain in hardware.chains:
        for j in range(len(chain.stages)):
            assert f"/world/frame/{chain.name}_shaft{j + 1}" in data
            assert f"/world/frame/{chain.name}_shaft{j + 1}/wheel/mesh" in data


@pytest.mark.parametrize("when", [0.25, 0.6, 1.5])
def test_logged_u_and_shaft_angle_equal_the_simulation_at_given_times(recorded, when):
    _, response, _, data = recorded
    u = data["/plots/u"]
    i = int(np.argmin(np.abs(np.array(u["sim_time"]) - when)))
    t = u["sim_time"][i]
    k = int(np.argmin(np.abs(response.t - t)))
    assert abs(response.t[k] - t) < 1e-9
    assert u["Scalars:scalars"][i][0] == pytest.approx(response.u[k], rel=1e-12, abs=1e-15)
    shaft = data["/world/frame/front_shaft2"]
    j = shaft["sim_time"].index(t)
    x, y, z, w = shaft["Transform3D:quaternion"][j][0]
    angle = 2 * math.atan2(y, w)  # a rotation about +y
    expected = response["front_theta2"][k]
    assert math.remainder(angle - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
    assert x == 0 and z == 0


def test_recording_samples_about_the_requested_frame_rate(recorded):
    _, response, _, data = recorded
    t = np.array(data["/plots/u"]["sim_time"])
    dt = response.t[1] - response.t[0]
    # the frame interval is the multiple of the output step closest to 1/60 s
    assert abs(np.mean(np.diff(t)) - 1 / 60.0) <= dt / 2 + 1e-12
    assert len(t) < len(response.t) / 2


@pytest.mark.parametrize("fps, frames", [(1e-300, 1), (1e300, None)])
def test_a_frame_rate_beyond_the_samples_gives_one_frame_or_every_sample(recorded, fps, frames):
    from inerter.multibody.recording import _frames

    response = recorded[1]
    shown = _frames(response, fps)
    assert len(shown) == (len(response.t) if frames is None else frames) and shown[0] == 0


def test_the_recordings_rest_poses_are_mujocos_kinematics(recorded):
    """Every logged body and its pinion and wheel, at t = 0 (at rest), where MuJoCo puts
    them (to Rerun's float32): the scene and the simulation share `inerter.hardware.layout`."""
    import mujoco

    from inerter.multibody.mjcf import build_spec, choose_settings

    hardware, _, _, data = recorded
    model = build_spec(hardware, choose_settings(hardware), idealisation=Idealisation.PAPER).compile()
    rest = mujoco.MjData(model)
    mujoco.mj_forward(model, rest)

    def logged(*entities) -> np.ndarray:  # world position: the entity's and its parents' translations at t = 0
        return sum(np.array(data[e]["Transform3D:translation"][0][0], dtype=float) for e in entities)

    def near(a, b):
        np.testing.assert_allclose(a, b, atol=1e-6)

    near(logged("/world/storey"), rest.xpos[model.body("storey").id])
    near(logged("/world/frame"), rest.xpos[model.body("frame").id])
    checked = 0
    for chain in hardware.chains:
        for j in range(1, len(chain.stages) + 1):
            shaft = f"/world/frame/{chain.name}_shaft{j}"
            near(logged("/world/frame", shaft), rest.xpos[model.body(f"{chain.name}_shaft{j}").id])
            near(logged("/world/frame", shaft, shaft + "/wheel"), rest.geom_xpos[model.geom(f"{chain.name}_wheel{j}").id])
            pinion = f"/world/frame/{chain.name}_input" if j == 1 else shaft
            near(logged("/world/frame", pinion, pinion + "/pinion"),
                 rest.geom_xpos[model.geom(f"{chain.name}_pinion{j}").id])
            checked += 3
    assert checked == 3 * sum(len(c.stages) for c in hardware.chains) > 0


def test_a_real_gear_trains_recording_plots_each_meshs_gap_contact_and_friction_power(tmp_path):
    from conftest import with_stages
    from inerter.hardware.files import load_hardware

    hardware = with_stages(load_hardware("models/fig4-single/fig4-single.toml"),
                           dict(backlash=1e-3, bearing_drag=600.0), dict(bearing_drag=100.0))
    response = simulate_mujoco(hardware, SinePulse(0.5 * G, 0.5), duration=1.0)
    path = tmp_path / "real.rrd"
    record(response, path, fps=30.0)
    data = _read(path)
    for name in ("/plots/mesh_gap/chain_mesh1_gap", "/plots/mesh_contact/chain_mesh1_contact",
                 "/plots/friction_power/chain_mesh1_damping_power", "/plots/friction_power/chain_drag_power1",
                 "/plots/friction_power/chain_drag_power2"):
        assert name in data, name

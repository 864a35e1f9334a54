"""The real gear train's fields (issue 19): backlash, tooth friction, bearings, clutch."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import with_stages

from inerter.errors import InputError
from inerter.hardware.description import ClutchKind, Sense
from inerter.hardware.files import load_hardware, parse_hardware, to_toml

SINGLE = "models/fig4-single/fig4-single.toml"
PAIR = "models/fig4-pair/fig4-pair.toml"


_with_stages = with_stages


def test_every_model_in_the_repository_is_the_ideal_device_and_writes_no_imperfection_keys():
    for path in (SINGLE, PAIR):
        hardware = load_hardware(path)
        assert hardware.is_ideal
        text = to_toml(hardware)
        for key in ("backlash", "mesh_friction", "bearing_drag", "bearing_damping", "clutch_stiffness",
                    "clutch_free_angle", "clutch_drag", "clutch_damping_ratio"):
            assert key not in text


def test_imperfections_read_back_equal_from_the_toml_they_write():
    pair = load_hardware(PAIR)
    chain = dataclasses.replace(pair.chains[0], clutch_stiffness=2e5, clutch_damping_ratio=0.05,
                                clutch_free_angle=0.01, clutch_drag=3.0)
    hardware = _with_stages(dataclasses.replace(pair, chains=(chain, pair.chains[1])),
                            dict(backlash=2e-4, mesh_friction=0.05, bearing_drag=12.0, bearing_damping=0.5))
    assert not hardware.is_ideal
    assert parse_hardware(to_toml(hardware)) == hardware


@pytest.mark.parametrize("key, value, words", [
    ("backlash", -1e-4, "stage[0].backlash = -0.0001: must be >= 0"),
    ("backlash", 0.2, "stage[0].backlash = 0.2 m: allowed 0 up to the circular pitch"),
    ("mesh_friction", 1.5, "stage[0].mesh_friction = 1.5: allowed 0 to 1"),
    ("bearing_drag", "'a'", "stage[0].bearing_drag"),
    ("bearing_damping", -2.0, "stage[0].bearing_damping = -2"),
])
def test_a_bad_stage_imperfection_is_refused_in_one_line_naming_the_field(key, value, words):
    text = open(SINGLE).read().replace("\n[[chain.stage]]", f"\n[[chain.stage]]\n{key} = {value}", 1)
    with pytest.raises(InputError) as error:
        parse_hardware(text)
    assert words in str(error.value) and "\n" not in str(error.value)


@pytest.mark.parametrize("line, words", [
    ("clutch_stiffness = 0.0", "chain[0].clutch_stiffness = 0: must be > 0"),
    ("clutch_damping_ratio = 0.1", "a rigid clutch has no damping ratio"),
    ("clutch_free_angle = 4.0", "chain[0].clutch_free_angle = 4 rad: allowed 0 to 3.14159 rad"),
    ("clutch_drag = -1.0", "chain[0].clutch_drag = -1"),
])
def test_a_bad_clutch_imperfection_is_refused_in_one_line_naming_the_field(line, words):
    text = open(PAIR).read().replace('generator = "none"', f'generator = "none"\n{line}', 1)
    with pytest.raises(InputError) as error:
        parse_hardware(text)
    assert words in str(error.value) and "\n" not in str(error.value)


def test_a_chain_without_a_one_way_clutch_takes_no_clutch_imperfection():
    text = open(SINGLE).read().replace('generator = "none"', 'generator = "none"\nclutch_drag = 1.0', 1)
    with pytest.raises(InputError, match=r"chain\[0\].clutch_drag = 1.0: only a one-way clutch has it"):
        parse_hardware(text)


def test_mesh_efficiency_is_buckinghams_one_minus_pi_mu_half_the_sum_of_inverse_teeth():
    hardware = _with_stages(load_hardware(SINGLE), dict(mesh_friction=0.06), dict(mesh_friction=0.04))
    chain = hardware.chains[0]
    z1 = 2 * chain.stages[0].pinion_radius / chain.stages[0].module  # the rack's pinion
    z2, zw = 2 * chain.stages[1].pinion_radius / chain.stages[1].module, chain.wheel_teeth[0]
    expected = [1 - math.pi * 0.06 / 2 * (1 / z1), 1 - math.pi * 0.04 / 2 * (1 / z2 + 1 / zw)]
    assert chain.mesh_efficiencies == pytest.approx(expected, rel=1e-15)




def test_drags_and_play_reflect_to_the_rack_through_each_shafts_speed_ratio():
    hardware = _with_stages(load_hardware(SINGLE), dict(bearing_drag=10.0, backlash=1e-4, bearing_damping=2.0),
                            dict(bearing_drag=5.0, backlash=2e-4, bearing_damping=1.0))
    chain = hardware.chains[0]
    n = chain.shaft_speed_ratios
    assert chain.reflected_drag == pytest.approx(10.0 * n[0] + 5.0 * n[1], rel=1e-15)
    assert chain.reflected_bearing_damping == pytest.approx(2.0 * n[0] ** 2 + 1.0 * n[1] ** 2, rel=1e-15)
    # mesh 2's play turns pinion 2 by b2 / rho_2, which the rack takes up over b2 / (rho_2 n_2)
    rho2 = chain.stages[1].pinion_radius
    assert chain.reflected_backlash == pytest.approx(1e-4 + 2e-4 / (rho2 * n[1]), rel=1e-15)
    assert np.all(chain.mesh_efficiencies == 1.0)


def test_the_worst_accepted_mesh_still_passes_three_quarters_of_its_power():
    # mu at its bound 1 on MIN_TEETH = 12 teeth both sides: 1 - (pi / 2)(2 / 12) = 0.738
    hardware = _with_stages(load_hardware(SINGLE), dict(mesh_friction=1.0), dict(mesh_friction=1.0))
    assert np.min(hardware.chains[0].mesh_efficiencies) > 1 - math.pi / 12

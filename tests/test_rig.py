"""The test rig in both engines, against the closed forms of a stroke X sin(w t)."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import with_stages

from inerter.errors import InputError
from inerter.hardware.files import load_hardware
from inerter.motions.strokes import parse_stroke
from inerter.rig import rig_test, rigid_chain_force

SINGLE = "models/fig4-single/fig4-single.toml"
X, F = 0.02, 1.0  # the stroke: 20 mm at 1 Hz
STROKE = f"sine:X={X},f={F},cycles=3"


def _with_stages(*changes):
    return with_stages(load_hardware(SINGLE), *changes)


@pytest.mark.parametrize("engine", ["reduced", "mujoco"])
def test_the_ideal_chain_on_the_rig_is_its_rotational_mass_times_the_strokes_acceleration(engine):
    hardware = load_hardware(SINGLE)
    test = rig_test(hardware, parse_stroke(STROKE), engine=engine)
    expected = hardware.rotational_mass * parse_stroke(STROKE).motion(test.t)[2]
    assert np.max(np.abs(test.force - expected)) < 1e-5 * np.max(np.abs(expected))
    assert np.max(np.abs(test.work_per_cycle())) < 1e-5 * hardware.rotational_mass * (2 * math.pi * F * X) ** 2


@pytest.mark.parametrize("engine", ["reduced", "mujoco"])
def test_bearing_drag_takes_four_reflected_drags_times_the_amplitude_per_cycle(engine):
    hardware = _with_stages(dict(bearing_drag=300.0), dict(bearing_drag=120.0))
    fc = hardware.chains[0].reflected_drag
    work = rig_test(hardware, parse_stroke(STROKE), engine=engine, dt=1 / 2000).work_per_cycle()
    assert work == pytest.approx(4 * fc * X, rel=1e-4)


@pytest.mark.parametrize("engine", ["reduced", "mujoco"])
def test_bearing_damping_takes_pi_c_w_x_squared_per_cycle(engine):
    hardware = _with_stages(dict(bearing_damping=50.0), dict(bearing_damping=8.0))
    c = hardware.chains[0].reflected_bearing_damping
    work = rig_test(hardware, parse_stroke(STROKE), engine=engine, dt=1 / 2000).work_per_cycle()
    assert work == pytest.approx(math.pi * c * 2 * math.pi * F * X**2, rel=1e-4)


def test_tooth_friction_takes_w2_x2_sum_b_over_eta_less_b_eta_per_cycle_converging_with_the_samples():
    # Each inertia j (inertance b_j at the rack, efficiency eta_j = the product of the meshes'
    # from the rack to it) takes b_j w^2 X^2 / 2 in each quarter cycle it speeds up, for which
    # the rack pays 1 / eta_j times that, and gives it back at eta_j times: per cycle exactly
    # w^2 X^2 sum_j b_j (1 / eta_j - eta_j), i.e. 2 w^2 X^2 sum_j b_j (1 - eta_j) to first order.
    hardware = _with_stages(dict(mesh_friction=0.05), dict(mesh_friction=0.08))
    chain = hardware.chains[0]
    eta = np.cumprod(chain.mesh_efficiencies)
    b = np.array([s.shaft_total_inertia for s in chain.stages]) * chain.shaft_speed_ratios**2
    w = 2 * math.pi * F
    exact = w**2 * X**2 * np.sum(b * (1 / eta - eta))
    errors = [abs(rig_test(hardware, parse_stroke(STROKE), dt=dt).work_per_cycle()[-1] / exact - 1)
              for dt in (1 / 400, 1 / 1600)]
    assert errors[1] < 1e-5 and errors[1] < errors[0] / 10  # the trapezoid's kinks: second order
    assert exact == pytest.approx(2 * w**2 * X**2 * np.sum(b * (1 - eta)), rel=0.05)


def test_the_closed_form_rig_force_refuses_backlash_and_names_the_engine_that_takes_it():
    hardware = _with_stages(dict(backlash=1e-4), dict())
    with pytest.raises(InputError, match="use engine 'mujoco' for backlash"):
        rigid_chain_force(hardware, np.zeros(3), np.zeros(3))


def test_the_rig_refuses_a_one_way_chain_in_one_line():
    with pytest.raises(InputError, match="clutch = 'one-way': the test rig takes chains without one-way clutches"):
        rig_test(load_hardware("models/fig4-pair/fig4-pair.toml"), parse_stroke(STROKE))


def _backlash(gap, zeta):
    return _with_stages(dict(backlash=gap, mesh_damping_ratio=zeta), dict())


def test_with_rack_backlash_the_multibody_rig_force_is_the_independent_piecewise_solution():
    from inerter.multibody.mjcf import choose_settings
    from inerter.rig import piecewise_rig_force

    hardware = _backlash(1e-3, 0.5)  # well-damped impacts: one per reversal, a periodic force
    stroke = parse_stroke("sine:X=10mm,f=1,cycles=1")
    h = choose_settings(hardware).timestep
    test = rig_test(hardware, stroke, engine="mujoco", timestep=h, dt=2 * h)
    reference = piecewise_rig_force(hardware, stroke, test.t)
    assert np.max(np.abs(test.force - reference)) < 1e-3 * np.max(np.abs(reference))
    assert np.any(reference == 0.0) and np.any(reference != 0.0)  # free flight across the gap, and contact


def test_the_describing_functions_inertance_tends_to_the_ideal_as_the_gap_closes_in_both_engines():
    from inerter.multibody.mjcf import choose_settings
    from inerter.rig import describing_function

    stroke = parse_stroke("sine:X=10mm,f=1,cycles=1")
    excess = []
    for gap in (2e-3, 2e-4):  # X / gap = 5 and 50
        hardware = _backlash(gap, 0.5)
        h = choose_settings(hardware).timestep
        b_reduced, _ = describing_function(rig_test(hardware, stroke, dt=2 * h))
        b_mujoco, _ = describing_function(rig_test(hardware, stroke, engine="mujoco", timestep=h, dt=2 * h))
        assert b_mujoco == pytest.approx(b_reduced, rel=2e-3)
        excess.append(b_reduced / hardware.rotational_mass - 1.0)
    assert 0.0 < excess[1] < excess[0] / 3  # the play's effective inertance falls towards M_R

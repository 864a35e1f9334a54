"""The imperfect reduced inerter (issue 19) against closed forms and the paper's eq 15."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import with_stages

import inerter
from inerter.errors import InputError
from inerter.hardware.description import Storey
from inerter.hardware.files import load_hardware
from inerter.motions.records import Record
from inerter.motions.specs import parse_motion
from inerter.reduced.imperfect import ImperfectInerter, simulate_imperfect

SINGLE = "models/fig4-single/fig4-single.toml"
PULSE = "ricker:ap=0.3g,Tp=0.5,t0=1.0"


def _with_stages(*changes, storey=None):
    return with_stages(load_hardware(SINGLE), *changes, storey=storey)


def _maxima(t, u, after):
    """The maxima of u after `after` [s], each refined by the parabola through its samples."""
    i = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:]) & (t[1:-1] > after)) + 1
    y0, y1, y2 = u[i - 1], u[i], u[i + 1]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return t[i] + shift * (t[1] - t[0]), y1 - 0.25 * (y0 - y2) * shift


def test_with_every_imperfection_zero_the_imperfect_model_is_the_papers_eq_15():
    hardware = load_hardware(SINGLE)
    paper = inerter.simulate(hardware, PULSE, duration=6.0)
    lumped = simulate_imperfect(hardware, parse_motion(PULSE), duration=6.0)
    for channel in ("u", "a", "frame_force"):
        assert np.max(np.abs(lumped[channel] - paper[channel])) < 1e-7 * np.max(np.abs(paper[channel]))


def test_bearing_drag_takes_four_reflected_drags_over_k_of_amplitude_per_cycle_at_the_inerters_period():
    hardware = _with_stages(dict(bearing_drag=600.0), dict(bearing_drag=100.0))
    fc, k = hardware.chains[0].reflected_drag, hardware.storey.stiffness
    response = simulate_imperfect(hardware, parse_motion(PULSE), duration=8.0, dt=1e-3)
    times, peaks = _maxima(response.t, response.u, after=2.5)
    assert np.diff(peaks) == pytest.approx(-4 * fc / k, rel=1e-4)
    period = 2 * math.pi * math.sqrt((hardware.storey.mass + hardware.rotational_mass) / k)
    assert np.diff(times) == pytest.approx(period, rel=1e-4)  # a parabola over the kink at each stop


def test_a_play_wider_than_twice_the_bare_drift_leaves_the_bare_storey_to_round_off():
    # a record (linear between samples, ending at rest) that both engines follow exactly
    t = np.arange(0, 2.0, 0.01)
    record = Record("burst", 0.01, np.where(t < 1.0, 0.5 * np.sin(2 * np.pi * 3 * t), 0.0))
    hardware = _with_stages(dict(backlash=0.08), dict())
    bare = dataclasses.replace(hardware, chains=())
    expected = inerter.simulate(bare, record, duration=4.0, dt=0.01)
    assert 2 * np.max(np.abs(expected.u)) < hardware.chains[0].reflected_backlash
    lumped = simulate_imperfect(hardware, record, duration=4.0, dt=0.01)
    assert np.all(lumped["contact"] == 0)
    assert np.max(np.abs(lumped.u - expected.u)) < 1e-12 * np.max(np.abs(expected.u))
    assert np.max(np.abs(lumped.frame_force)) == 0.0


def test_a_gap_closing_at_dv_peaks_at_dv_sqrt_of_the_contact_stiffness_times_the_two_bodies_reduced_mass():
    # no storey spring to speak of (T0 = 1000 s): a burst of ground acceleration sends the
    # storey across the gap at dv = -integral of ag, into the chain at rest; undamped contact
    storey = Storey(1e5, 1e5 * (2 * math.pi / 1000.0) ** 2)
    hardware = _with_stages(dict(backlash=4e-3, mesh_damping_ratio=0.0), dict(), storey=storey)
    model = ImperfectInerter.from_hardware(hardware)
    step = 1e-3
    samples = np.zeros(400)
    samples[1:21] = 2.0  # 0.02 s at 2 m/s^2 (linear ramps either end): dv = 0.04 m/s
    record = Record("push", step, samples)
    dv = step * samples.sum()
    response = simulate_imperfect(hardware, record, duration=0.3, dt=2e-5)
    first = response["contact"] != 0
    assert first.any()
    touch = np.flatnonzero(first)[0]
    impact = slice(touch, touch + np.flatnonzero(~first[touch:])[0])  # the first contact
    m_eq = model.m * model.M / (model.m + model.M)
    assert np.max(np.abs(response.frame_force[impact])) == pytest.approx(dv * math.sqrt(model.k_c * m_eq), rel=1e-3)


def test_the_contact_law_is_the_rack_meshes_stiffness_and_damping_from_the_hardware():
    hardware = _with_stages(dict(backlash=1e-3), dict())
    model = ImperfectInerter.from_hardware(hardware)
    stage = hardware.chains[0].stages[0]
    assert model.k_c == stage.mesh_stiffness * stage.face_width
    m_e = 1 / (1 / hardware.storey.mass + stage.pinion_radius**2 / stage.shaft_total_inertia)
    assert model.c_c == pytest.approx(2 * stage.mesh_damping_ratio * math.sqrt(model.k_c * m_e), rel=1e-14)
    assert model.gap == 1e-3 and model.M == hardware.rotational_mass


def test_the_rattle_in_the_gap_amplifies_a_change_of_a_part_in_a_billion_to_a_percent_within_seconds():
    # Why two engines that agree to 1e-5 through a pulse part after it: the impacts in the
    # gap make the motion sensitive; the model alone shows it, with the motion scaled by 1 + 1e-9.
    hardware = _with_stages(dict(backlash=1e-3, mesh_damping_ratio=0.0), dict())
    base = simulate_imperfect(hardware, parse_motion(PULSE), duration=4.0)
    nudged = simulate_imperfect(hardware, parse_motion("ricker:ap=0.3000000003g,Tp=0.5,t0=1.0"), duration=4.0)
    change = np.abs(nudged.u - base.u) / np.max(np.abs(base.u))
    assert np.max(change[base.t < 1.0]) < 1e-7
    assert np.max(change[base.t > 3.0]) > 1e-4


def test_the_paper_models_refuse_an_imperfect_device_and_name_the_model_that_takes_it():
    hardware = _with_stages(dict(bearing_drag=5.0), dict())
    with pytest.raises(InputError, match="which the paper's eq 15 leave out .* the imperfect reduced model"):
        inerter.simulate(hardware, PULSE, model="single")
    assert inerter.simulate(hardware, PULSE, duration=1.0).model == "imperfect inerter (lumped)"


def test_the_imperfect_model_refuses_a_pair_and_a_flexible_frame():
    with pytest.raises(InputError, match="takes one chain without a clutch"):
        ImperfectInerter.from_hardware(load_hardware("models/fig4-pair/fig4-pair.toml"))
    with pytest.raises(InputError, match="takes a rigid frame"):
        ImperfectInerter.from_hardware(load_hardware("models/fig8-single-lambda0p02/fig8-single-lambda0p02.toml"))


def test_tooth_friction_makes_the_storey_swing_on_the_inertance_in_while_it_speeds_the_chain_and_out_while_it_slows():
    # Free vibration: from rest at an extreme the spring speeds storey and chain up (the rack
    # drives the meshes: inertance B_in = sum b_j / eta_1..j) to u = 0, then the chain gives
    # power back (B_out = sum b_j eta_1..j) to the next extreme. Each half cycle the amplitude
    # falls by sqrt((m + B_out) / (m + B_in)), and the period is pi / w_in + pi / w_out.
    hardware = _with_stages(dict(mesh_friction=0.08), dict(mesh_friction=0.05))
    model = ImperfectInerter.from_hardware(hardware)
    chain = hardware.chains[0]
    eta = np.cumprod(chain.mesh_efficiencies)
    m, k = model.m, model.k
    b = np.array(model.b)
    b_in, b_out = float(np.sum(b / eta)), float(np.sum(b * eta))
    response = simulate_imperfect(hardware, parse_motion(PULSE), duration=8.0, dt=1e-3)
    times, peaks = _maxima(response.t, response.u, after=2.5)
    assert peaks[1:] / peaks[:-1] == pytest.approx((m + b_out) / (m + b_in), rel=1e-5)
    assert np.diff(times) == pytest.approx(math.pi * (math.sqrt((m + b_in) / k) + math.sqrt((m + b_out) / k)), rel=1e-4)


def test_the_time_histories_chain_force_is_the_rigs_closed_form_at_its_own_speed_and_acceleration():
    from inerter.rig import rigid_chain_force

    hardware = _with_stages(dict(mesh_friction=0.06, bearing_drag=300.0, bearing_damping=20.0),
                            dict(mesh_friction=0.04, bearing_drag=50.0))
    response = simulate_imperfect(hardware, parse_motion(PULSE), duration=5.0)
    moving = response["stuck"] == 0
    expected = rigid_chain_force(hardware, response.v, response.a)
    scale = np.max(np.abs(response.frame_force))
    assert np.max(np.abs(response.frame_force - expected)[moving]) < 1e-9 * scale


@pytest.mark.parametrize("changes", [
    (dict(bearing_drag=600.0), dict(bearing_drag=100.0)),
    (dict(backlash=1e-3), dict()),
    (dict(mesh_friction=0.06, bearing_drag=300.0, bearing_damping=20.0), dict(mesh_friction=0.04)),
])
def test_the_compiled_kernel_takes_the_reference_loops_events_and_states(changes):
    hardware = _with_stages(*changes)
    compiled = simulate_imperfect(hardware, parse_motion(PULSE), duration=1.2)
    reference = simulate_imperfect(hardware, parse_motion(PULSE), duration=1.2, compiled=False)
    # the same modes at every sample (the event counts may differ by a root on a boundary that
    # changes nothing, counted once in one loop and twice in the other)
    assert np.array_equal(compiled["contact"], reference["contact"])
    assert np.array_equal(compiled["stuck"], reference["stuck"])
    for channel in ("u", "frame_force"):
        scale = np.max(np.abs(reference[channel]))
        assert np.max(np.abs(compiled[channel] - reference[channel])) < 1e-8 * scale

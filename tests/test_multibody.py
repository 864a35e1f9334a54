"""The MuJoCo engine against the reduced models, in the limit where both describe the same
physics (massless frame and shaft translation), and what the real masses change."""

from __future__ import annotations

import dataclasses
import pathlib

import mujoco
import numpy as np
import pytest

from inerter.crosscheck import compare, convergence, departure, fig8_pulse
from inerter.design import STANDARD_GRAVITY as G
from inerter.design import design
from inerter.errors import InputError, NumericalError
from inerter.mjcf import Idealisation, Integrator, SolverSettings, build_spec, choose_settings
from inerter.motions import AntisymmetricRickerPulse, RickerPulse, SinePulse, load_at2
from inerter.multibody import Multibody, measured_sigma, simulate_mujoco

DATA = pathlib.Path(__file__).parent / "data"
MODELS = pathlib.Path(__file__).parent.parent / "models"

# (hardware, motion) of the paper's set-ups and beyond: Fig. 4 (one-sine), Fig. 6 (rigid,
# Ricker), Fig. 8 (flexible, Ricker), antisymmetric Rickers and a record.
CASES = {
    "fig4-sine-T1-sigma1": (design(1.0, 1.0), SinePulse(0.5 * G, 0.5)),
    "fig6-ricker-T1-sigma0.5": (design(1.0, 0.5), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig6-ricker-T2-sigma1": (design(2.0, 1.0), RickerPulse(0.5 * G, 1.0, 2.0)),
    "fig6-anti-T0.5-sigma1": (design(0.5, 1.0, zeta=0.02), AntisymmetricRickerPulse(0.3 * G, 0.25, 0.75)),
    "fig8-ricker-lambda0.01": (design(1.0, 1.0, zeta=0.02, lambda_ratio=0.01, tau_ratio=0.01), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig8-ricker-lambda0.02-sigma0.5": (design(1.0, 0.5, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig8-anti-lambda0.04-T2": (design(2.0, 1.0, zeta=0.02, lambda_ratio=0.04, tau_ratio=0.01), AntisymmetricRickerPulse(0.4 * G, 1.0, 3.0)),
    "record-pacoima-T1-sigma1": (design(1.0, 1.0, zeta=0.02), load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2")),
    "record-pacoima-lambda0.02": (design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01),
                                  load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2")),
}


@pytest.mark.parametrize("name", CASES)
def test_multibody_matches_reduced_model_with_paper_masses(name):
    hardware, motion = CASES[name]
    result = compare(hardware, motion, idealisation=Idealisation.PAPER, duration=6.0)
    assert result.difference["u"] < 1e-3, result
    assert result.difference["total_acc"] < 5e-3, result
    assert result.difference["frame_force"] < 5e-3, result


def test_multibody_difference_shrinks_when_the_timestep_halves():
    hardware, motion = CASES["fig8-ricker-lambda0.01"]
    coarse, fine = convergence(hardware, motion, duration=4.0)
    assert fine.timestep == coarse.timestep / 2
    for channel in ("u", "total_acc", "frame_force"):
        assert fine.difference[channel] < 0.6 * coarse.difference[channel], channel


def test_rk4_is_more_accurate_than_implicitfast_at_the_same_timestep():
    # Why choose_settings picks RK4: first-order implicitfast is ~100x further off.
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    settings = choose_settings(hardware, max_step=motion.max_step)
    rk4 = compare(hardware, motion, settings=settings, duration=4.0)
    implicit = compare(hardware, motion, settings=dataclasses.replace(settings, integrator=Integrator.IMPLICITFAST),
                       duration=4.0)
    assert implicit.difference["u"] > 30 * rk4.difference["u"]


@pytest.mark.parametrize("kwargs", [dict(), dict(stages=3), dict(lambda_ratio=0.02, tau_ratio=0.01), dict(sigma=0.3, stages=1)])
def test_sigma_measured_from_mass_matrix_equals_eq20(kwargs):
    sigma = kwargs.pop("sigma", 1.0)
    hardware = design(1.0, sigma, **kwargs)
    assert measured_sigma(hardware) == pytest.approx(hardware.sigma, rel=1e-12)


def test_frame_force_is_measured_from_the_mesh_not_copied():
    # On a rigid frame F1 is the rack-pinion constraint force; it must equal sigma m u''
    # of the multibody's own acceleration (eq 24), and differ from a copy of the reduced F1.
    hardware, motion = CASES["fig4-sine-T1-sigma1"]
    r = simulate_mujoco(hardware, motion, duration=3.0, idealisation=Idealisation.PAPER)
    np.testing.assert_allclose(r.frame_force, hardware.sigma * hardware.storey.mass * r.a,
                               atol=1e-4 * np.max(np.abs(r.frame_force)))


@pytest.mark.parametrize("idealisation", list(Idealisation))
def test_flexible_frame_support_force_is_rack_force_less_frame_inertia(idealisation):
    hardware, motion = CASES["fig8-ricker-lambda0.01"]
    r = simulate_mujoco(hardware, motion, duration=4.0, idealisation=idealisation)
    support = hardware.frame.stiffness * r.extra["uf [m]"] + hardware.frame.damping * r.extra["uf_rate [m/s]"]
    np.testing.assert_array_equal(r.extra["support_force [N]"], support)
    # Newton on the frame and what rides on it: F1 - (kf uf + cf uf') = m_ride * (uf'' + ag).
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step), idealisation)
    riding = body.model.body_subtreemass[body.model.body("frame").id]
    inertia = riding * (r.extra["uf_acc [m/s^2]"] + r.ag)
    np.testing.assert_allclose(r.frame_force - support, inertia, atol=1e-6 * np.max(np.abs(r.frame_force)))
    if idealisation is Idealisation.PAPER:
        # what rides is only the floor mass that keeps the frame mode resolvable
        assert np.max(np.abs(inertia)) < 5e-3 * np.max(np.abs(r.frame_force))


def test_shaft_speeds_follow_the_gear_ratios():
    hardware, motion = CASES["fig6-ricker-T2-sigma1"]
    r = simulate_mujoco(hardware, motion, duration=3.0)
    ratios = hardware.chains[0].shaft_speed_ratios
    for j, ratio in enumerate(ratios, start=1):
        omega = r.extra[f"chain_omega{j} [rad/s]"]
        sign = (-1) ** (j - 1)  # each external mesh reverses the sense
        np.testing.assert_allclose(omega, sign * ratio * r.v, atol=1e-6 * ratio * np.max(np.abs(r.v)))


def test_shaker_base_tracks_the_ground_acceleration():
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    r = simulate_mujoco(hardware, motion, duration=3.0)
    assert np.max(np.abs(r.ag - motion.acceleration(r.t))) < 1e-5 * motion.peak


def test_real_masses_on_a_flexible_frame_move_the_peaks():
    # The finding the README table reports: with the shafts' real masses riding on the
    # frame, the response departs from the paper's massless-frame model.
    hardware = design(1.0, 1.0, zeta=0.02, lambda_ratio=0.04, tau_ratio=0.01)
    change = departure(hardware, fig8_pulse(1.0, 2.0))
    assert max(abs(v) for v in change.values()) > 0.01
    rigid = departure(design(1.0, 1.0, zeta=0.02), fig8_pulse(1.0, 2.0))
    # On a rigid frame the shafts ride on the ground: their mass changes nothing.
    assert max(abs(v) for v in rigid.values()) < 1e-6


def test_too_large_timestep_is_an_error_with_advice():
    hardware, motion = CASES["fig8-ricker-lambda0.01"]
    settings = SolverSettings(timestep=5e-3, integrator=Integrator.RK4)  # lambda / 2
    with pytest.raises(NumericalError, match="lower the timestep"):
        simulate_mujoco(hardware, motion, duration=3.0, settings=settings, idealisation=Idealisation.PAPER)


def test_mesh_violation_beyond_tolerance_is_an_error_with_advice():
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    settings = SolverSettings(timestep=2e-2, integrator=Integrator.EULER)
    with pytest.raises(NumericalError, match="mesh constraint was violated.*lower the timestep"):
        simulate_mujoco(hardware, motion, duration=3.0, dt=2e-2, settings=settings)


def test_solref_below_two_timesteps_is_refused():
    with pytest.raises(InputError, match="2 timesteps"):
        SolverSettings(timestep=1e-3, solref=(1e-3, 1.0))


def test_output_step_must_be_a_multiple_of_the_timestep():
    hardware, motion = CASES["fig4-sine-T1-sigma1"]
    with pytest.raises(InputError, match="whole multiple"):
        simulate_mujoco(hardware, motion, duration=1.0, dt=7.3e-4)


# ---------------------------------------------------------------- generated models

@pytest.mark.parametrize("name", ["fig4-single", "fig8-single-lambda0p02"])
def test_committed_mjcf_equals_regenerated(name, tmp_path, capsys):
    from inerter.cli import main

    committed = (MODELS / f"{name}.xml").read_text().splitlines()
    assert committed[0].startswith("<!-- Generated by: inerter build ")
    out = tmp_path / f"{name}.xml"
    assert main(["build", str(MODELS / f"{name}.toml"), "-o", str(out)]) == 0
    assert out.read_text().splitlines()[1:] == committed[1:], f"models/{name}.xml drifted: regenerate it"


@pytest.mark.parametrize("name", ["fig4-single", "fig8-single-lambda0p02"])
def test_committed_mjcf_loads_and_steps_without_warnings(name):
    from inerter.hardware import load_hardware

    model = mujoco.MjModel.from_xml_path(str(MODELS / f"{name}.xml"))
    data = mujoco.MjData(model)
    data.ctrl[0] = 0.3 * G
    for _ in range(2000):
        mujoco.mj_step(model, data)
    assert all(w.number == 0 for w in data.warning)
    # The XML stores 6 significant digits; its sigma is eq 20's to that precision.
    hardware = load_hardware(MODELS / f"{name}.toml")
    body = Multibody(hardware, choose_settings(hardware), Idealisation.HARDWARE, model)
    mujoco.mj_forward(model, data)
    assert body.dof("u") == 1 and len(body.shaft_joints) == len(hardware.chains[0].stages)


def test_mujoco_warning_during_a_run_is_an_error_with_advice(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step), Idealisation.PAPER)
    body.model.jnt_stiffness[body.model.joint("u").id] = 1e18  # a spring no step can follow
    with pytest.raises(NumericalError, match="MuJoCo warned.*lower the timestep"):
        body.step(motion, 5000)

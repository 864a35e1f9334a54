"""The MuJoCo engine against the reduced models, in the limit where both describe the same
physics (massless frame and shaft translation), and what the real masses change."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from conftest import CASES, MODELS, with_stages
from inerter.constants import G
from inerter.hardware.design import design
from inerter.errors import InputError, NumericalError
from inerter.hardware.files import load_hardware
from inerter.multibody.mjcf import ClutchModel, GearMesh, Idealisation, Integrator, SolverSettings, build_spec, choose_settings
from inerter.motions.pulses import RickerPulse, SinePulse
from inerter.multibody.engine import Multibody, measured_sigma, simulate_mujoco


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
    support = hardware.frame.stiffness * r["uf"] + hardware.frame.damping * r["uf_rate"]
    np.testing.assert_array_equal(r["support_force"], support)
    # Newton on the frame and what rides on it: F1 - (kf uf + cf uf') = m_ride * (uf'' + ag).
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step), idealisation)
    riding = body.model.body_subtreemass[body.model.body("frame").id]
    inertia = riding * (r["uf_acc"] + r.ag)
    np.testing.assert_allclose(r.frame_force - support, inertia, atol=1e-6 * np.max(np.abs(r.frame_force)))
    if idealisation is Idealisation.PAPER:
        # what rides is only the floor mass that keeps the frame mode resolvable
        assert np.max(np.abs(inertia)) < 5e-3 * np.max(np.abs(r.frame_force))


def test_shaft_speeds_follow_the_gear_ratios():
    hardware, motion = CASES["fig6-ricker-T2-sigma1"]
    r = simulate_mujoco(hardware, motion, duration=3.0)
    ratios = hardware.chains[0].shaft_speed_ratios
    for j, ratio in enumerate(ratios, start=1):
        omega = r[f"chain_omega{j}"]
        sign = (-1) ** (j - 1)  # each external mesh reverses the sense
        np.testing.assert_allclose(omega, sign * ratio * r.v, atol=1e-6 * ratio * np.max(np.abs(r.v)))


def test_shaker_base_tracks_the_ground_acceleration():
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    r = simulate_mujoco(hardware, motion, duration=3.0)
    assert np.max(np.abs(r.ag - motion.acceleration(r.t))) < 1e-5 * motion.peak


def test_too_large_timestep_is_an_error_with_advice():
    hardware, motion = CASES["fig8-ricker-lambda0.01"]
    settings = SolverSettings(timestep=5e-3, integrator=Integrator.RK4)  # lambda / 2
    with pytest.raises(NumericalError, match="lower the timestep"):
        simulate_mujoco(hardware, motion, duration=3.0, settings=settings, idealisation=Idealisation.PAPER)


def test_mesh_violation_beyond_tolerance_is_an_error_with_advice():
    # A soft mesh constraint (time constant 10 steps): the gears slip against each other.
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    settings = SolverSettings(timestep=2e-2, integrator=Integrator.EULER, solref=(0.2, 1.0))
    with pytest.raises(NumericalError, match="mesh constraint was violated.*lower the timestep"):
        simulate_mujoco(hardware, motion, duration=3.0, dt=2e-2, settings=settings)


def test_solref_below_two_timesteps_is_refused():
    with pytest.raises(InputError, match="2 timesteps"):
        SolverSettings(timestep=1e-3, solref=(1e-3, 1.0))


def test_output_step_must_be_a_multiple_of_the_timestep():
    hardware, motion = CASES["fig4-sine-T1-sigma1"]
    with pytest.raises(InputError, match="whole multiple"):
        simulate_mujoco(hardware, motion, duration=1.0, dt=7.3e-4)


def test_mujoco_warning_during_a_run_is_an_error_with_advice(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT into the working folder
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step), Idealisation.PAPER)
    body.model.jnt_stiffness[body.model.joint("u").id] = 1e18  # a spring no step can follow
    with pytest.raises(NumericalError, match="MuJoCo warned.*lower the timestep"):
        body.step(motion, 5000)


# ----------------------------------------------------------- the ratcheted pair (clutches)

from inerter.hardware.description import Sense  # noqa: E402
from inerter.multibody.engine import IdleRule  # noqa: E402
from inerter.reduced.simulate import simulate_reduced  # noqa: E402

FIG4 = SinePulse(0.5 * G, 0.5)


def _pair_run(generator="idle", braking_ratio=0.05, motion=FIG4, rule=IdleRule.DIRECTION, duration=4.0,
              clutch=ClutchModel.LOCK, **kwargs):
    hardware = design(1.0, 1.0, pair=True, generator=generator, braking_ratio=braking_ratio, **kwargs)
    settings = choose_settings(hardware, max_step=motion.max_step, clutch=clutch)
    dt = settings.timestep * 4
    return hardware, simulate_mujoco(hardware, motion, duration=duration, dt=dt, idealisation=Idealisation.PAPER,
                                     idle_rule=rule, settings=settings)


def _slip(hardware, r, chain):
    """s (omega_pinion - omega_gear1): > 0 when the pinion drives, < 0 when the chain overruns."""
    sense = 1.0 if chain.sense is Sense.POSITIVE else -1.0
    return sense * (r[f"{chain.name}_pinion_omega"] - r[f"{chain.name}_omega1"])


def test_clutch_never_transmits_torque_in_its_free_sense():
    hardware, r = _pair_run(generator="none", clutch=ClutchModel.VISCOUS)
    for chain in hardware.chains:
        torque = r[f"{chain.name}_clutch_torque"]
        slip = _slip(hardware, r, chain)
        assert np.min(torque) >= 0.0
        assert np.all(torque[slip < 0.0] == 0.0)  # overrunning: no torque at all
        assert np.max(torque) > 1e4  # and it does drive the chain when locked


def test_the_clutch_lock_transmits_no_negative_torque_and_none_while_free():
    hardware, r = _pair_run()  # the braked pair, locks (the default)
    for chain in hardware.chains:
        torque = r[f"{chain.name}_clutch_torque"]
        locked = r[f"{chain.name}_engaged"] > 0.5
        assert np.min(torque) >= 0.0  # at the samples: released where it would turn negative
        assert np.all(torque[~locked] == 0.0)
        assert np.max(torque) > 1e4 and 0.05 < locked.mean() < 0.95  # it drives the chain, part of the time


def test_a_locked_clutch_slips_only_by_the_constraints_softness():
    # While locked the pinion and gearwheel 1 turn together to 1e-4 of the pinion's peak
    # speed (5e-6 measured; the viscous sprag slips 1.3e-2 at the same step), and the
    # relative angle holds where the lock was seated to 1e-6 rad.
    hardware, r = _pair_run()
    scale = np.max(np.abs(r["front_pinion_omega"]))
    for chain in hardware.chains:
        locked = r[f"{chain.name}_engaged"] > 0.5
        assert np.max(np.abs(_slip(hardware, r, chain)[locked])) < 1e-4 * scale
    viscous = _pair_run(clutch=ClutchModel.VISCOUS)[1]
    locked = viscous["front_clutch_torque"] > 0.0
    assert np.max(np.abs(_slip(hardware, viscous, hardware.chains[0])[locked])) > 1e-3 * scale


def _stretches(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(int), 0]))
    return list(zip(edges[::2], edges[1::2]))


def test_each_engagement_seats_the_lock_where_the_shafts_are():
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    body = Multibody.build(hardware, choose_settings(hardware, max_step=FIG4.max_step), Idealisation.HARDWARE)
    states, switching = body.step_with_harvest(FIG4, int(round(2.5 / body.model.opt.timestep)))
    full = np.vstack([body.initial_state()[None], states])
    stretches = 0
    for i, lock in enumerate(body.locks):
        c = full[:, 1 + lock.pinion_qpos] - full[:, 1 + lock.gear_qpos]
        on = switching.locks_on[:, i]
        seats = []
        for start, stop in _stretches(on):
            offset = switching.lock_offsets[start:stop, i]
            assert np.ptp(offset) == 0.0  # one seat per engagement
            assert abs(offset[0] - c[start]) < 1e-12  # where the shafts were when it locked
            assert np.max(np.abs(c[start:stop] - offset[0])) < 1e-6  # and the relative angle holds there
            seats.append(float(offset[0]))
        # the chain overran between engagements (by 0.4 rad and more here), so each lock was
        # seated at a new angle: a lock that kept its first offset would pull the shafts back
        assert np.all(np.abs(np.diff(seats[1:])) > 1e-2)
        stretches += len(seats)
        assert np.all(switching.impact_losses[~on, i] == 0.0)  # losses only where a lock engaged
    assert stretches >= 4
    assert np.all(switching.impact_losses >= 0.0) and np.sum(switching.impact_losses) > 0.0


def test_the_braked_three_stage_pairs_first_mesh_load_is_converged_at_the_default_step_with_locks():
    # The braked three-stage pair on its flexible frame (the loads' example): the peak
    # tooth force of each first mesh changes by less than 1e-3 from h0 to h0 / 2 with the
    # clutch locks (1e-4 measured), where the viscous sprag's changes by 1 % (first order).
    hardware = design(1.0, 1.0, stages=3, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, pair=True, generator="idle")
    motion = RickerPulse(0.5 * G, 1.0, 2.0)
    changes = {}
    for clutch in ClutchModel:
        settings = choose_settings(hardware, max_step=motion.max_step, clutch=clutch)
        peaks = []
        for s in (settings, settings.halved()):
            r = simulate_mujoco(hardware, motion, duration=3.0, dt=20 * settings.timestep, settings=s)
            peaks.append(np.array([np.max(np.abs(r[f"{c.name}_mesh1_force"])) for c in hardware.chains]))
        changes[clutch] = np.max(np.abs(peaks[1] / peaks[0] - 1.0))
    assert changes[ClutchModel.LOCK] < 1e-3
    assert changes[ClutchModel.VISCOUS] > 5e-3


def test_clutch_slip_while_driving_vanishes_as_the_timestep_shrinks():
    slips = []
    for halvings in (0, 1):
        hardware = design(1.0, 1.0, pair=True)
        settings = choose_settings(hardware, max_step=FIG4.max_step, clutch=ClutchModel.VISCOUS)
        for _ in range(halvings):
            settings = settings.halved()
        r = simulate_mujoco(hardware, FIG4, duration=0.5, dt=2e-3, settings=settings, idealisation=Idealisation.PAPER)
        chain = hardware.chains[0]
        locked = r[f"{chain.name}_clutch_torque"] > 0.0
        slips.append(np.max(np.abs(_slip(hardware, r, chain)[locked])) / np.max(np.abs(r["front_pinion_omega"])))
    assert slips[0] < 2e-2
    assert slips[1] < 0.6 * slips[0]


def test_idle_flywheel_speed_decays_at_the_rate_its_braking_predicts():
    hardware, r = _pair_run(generator="always", braking_ratio=0.2, duration=3.0)
    chain = hardware.chains[0]
    n = len(chain.stages)
    omega = r[f"{chain.name}_omega{n}"]
    free = (r[f"{chain.name}_clutch_torque"] == 0.0) & (r.t > 0.6) & (np.abs(omega) > 1e-3 * np.max(np.abs(omega)))
    # the longest free stretch
    edges = np.flatnonzero(np.diff(np.r_[0, free.astype(int), 0]))
    start, stop = max(zip(edges[::2], edges[1::2]), key=lambda p: p[1] - p[0])
    t, w = r.t[start + 2:stop - 2], omega[start + 2:stop - 2]
    measured = -np.polyfit(t, np.log(np.abs(w)), 1)[0]
    # The free chain is everything downstream of the clutch; J and c seen at shaft n.
    ratios = chain.shaft_speed_ratios
    inertia = sum(s.shaft_total_inertia * (ratios[j] / ratios[-1]) ** 2 for j, s in enumerate(chain.stages))
    inertia -= chain.stages[0].pinion_inertia * (ratios[0] / ratios[-1]) ** 2
    damping = sum(s.generator_damping * (ratios[j] / ratios[-1]) ** 2 for j, s in enumerate(chain.stages))
    assert measured == pytest.approx(damping / inertia, rel=1e-3)


def test_clutch_engages_only_when_the_pinion_catches_up_with_the_chain():
    hardware, r = _pair_run(generator="none", motion=RickerPulse(0.5 * G, 0.5, 1.5))
    scale = np.max(np.abs(r["front_pinion_omega"]))
    onsets = 0
    for chain in hardware.chains:
        engaged = r[f"{chain.name}_clutch_torque"] > 0.0
        slip = _slip(hardware, r, chain)
        for k in np.flatnonzero(~engaged[:-1] & engaged[1:]):
            onsets += 1
            assert slip[k] <= 1e-2 * scale  # just before: the pinion had not overtaken the chain
            assert abs(slip[k + 1]) < 2e-2 * scale  # at engagement the two turn together
    assert onsets >= 2


def _u_difference(hardware, r, motion) -> float:
    reduced = simulate_reduced(hardware, motion, duration=float(r.t[-1]), dt=float(r.t[1] - r.t[0]))
    n = min(len(r.t), len(reduced.t))
    return float(np.max(np.abs(r.u[:n] - reduced.u[:n])) / np.max(np.abs(reduced.u)))


@pytest.mark.parametrize("motion", [FIG4, RickerPulse(0.5 * G, 1.0, 2.0), RickerPulse(0.5 * G, 0.5, 1.5),
                                    RickerPulse(0.5 * G, 1 / 3, 1.0)],
                         ids=["fig4-right", "fig6-right-T0/Tp=1", "fig6-right-T0/Tp=2", "fig6-right-T0/Tp=3"])
def test_pair_with_idle_braking_converges_to_eqs_26_27(motion):
    hardware, r = _pair_run(motion=motion)
    assert _u_difference(hardware, r, motion) < 2e-2


def test_pair_with_idle_braking_converges_to_eqs_26_27_for_sigma_half():
    motion = RickerPulse(0.5 * G, 0.5, 1.0)
    hardware = design(1.0, 0.5, pair=True, generator="idle")
    r = simulate_mujoco(hardware, motion, duration=4.0, idealisation=Idealisation.PAPER)
    assert _u_difference(hardware, r, motion) < 2e-2


def test_pair_departs_from_eq27_when_a_short_pulse_reaccelerates_the_storey():
    # A finding: at T0/Tp = 6 the storey is pushed again in the direction it already moves.
    # Eq 27 re-engages the released chain at once (turning with the rack, by fiat); a real
    # chain coasts at its release speed and the pinion must catch up with it first.
    motion = RickerPulse(0.5 * G, 1 / 6, 0.5)
    hardware, r = _pair_run(motion=motion)
    assert _u_difference(hardware, r, motion) > 0.1


def test_idle_braking_switched_by_direction_approaches_eqs_26_27_as_braking_grows():
    errors = {ratio: _u_difference(*_pair_run(braking_ratio=ratio), FIG4) for ratio in (0.5, 0.2, 0.05)}
    assert errors[0.5] > errors[0.2] > errors[0.05]
    assert errors[0.05] < 2e-2


@pytest.mark.slow
def test_idle_braking_switched_by_clutch_state_departs_more_as_braking_grows_with_the_viscous_sprag():
    # A finding of the viscous sprag: braking whenever the clutch is free catches the chain
    # released at u'' = 0 at once, and the sprag, chattering about release, passes the
    # brake's torque to the storey through its slip: chain and brake ride it as a damper.
    errors = {ratio: _u_difference(*_pair_run(braking_ratio=ratio, rule=IdleRule.CLUTCH_FREE,
                                              clutch=ClutchModel.VISCOUS), FIG4)
              for ratio in (0.05, 0.01)}
    assert errors[0.01] > errors[0.05] > 0.02


def test_idle_braking_switched_by_clutch_state_slides_at_zero_clutch_torque_with_locks():
    # With locks the chain braked below the pinion's speed slides on the edge of release:
    # its brake takes the share of its damping that leaves the lock no torque, so the
    # storey moves as if the chain were free and the pair approaches eqs 26-27 as braking
    # grows (1.4e-2 at tau_g = 0.01 T0 measured, where the viscous sprag is off by 0.6).
    hardware, r = _pair_run(braking_ratio=0.01, rule=IdleRule.CLUTCH_FREE)
    assert _u_difference(hardware, r, FIG4) < 2e-2
    on = r["front_generator_on"] > 0.5
    power = r["front_generator_power"]
    locked = r["front_engaged"] > 0.5
    assert np.any(locked & on & (power > 0.0))  # the brake holds a locked chain: the sliding
    assert np.max(r["front_clutch_torque"][locked & on]) < 1e-6 * np.max(r["front_clutch_torque"])


def test_unbraked_pair_locks_once_and_then_rings():
    # Without braking both chains overrun for good after the pulse: the storey keeps
    # ringing, where eqs 26-27 decay.
    hardware, r = _pair_run(generator="none", duration=6.0)
    reduced = simulate_reduced(hardware, FIG4, duration=float(r.t[-1]), dt=float(r.t[1] - r.t[0]))
    late = r.t > 4.0
    assert np.max(np.abs(r.u[late])) > 3 * np.max(np.abs(reduced.u[: len(r.u)][late]))


def test_energy_balance_of_the_braked_pair_closes():
    # Relative frame: input -ag sum m_i v_i = kinetic + strain + dissipated (storey damper,
    # clutch slip, generators); rigid frame, paper masses.
    hardware, r = _pair_run(generator="idle", duration=3.0, zeta=0.02)
    m, k, c = hardware.storey.mass, hardware.storey.stiffness, hardware.storey.damping
    p_in = -r.ag * m * r.v
    kinetic = 0.5 * m * r.v**2
    slip_power = np.zeros_like(r.t)
    harvested = np.zeros_like(r.t)
    for chain in hardware.chains:
        first = chain.stages[0]
        kinetic += 0.5 * first.pinion_inertia * r[f"{chain.name}_pinion_omega"] ** 2
        for j, s in enumerate(chain.stages):
            wheel = s.shaft_total_inertia - (first.pinion_inertia if j == 0 else 0.0)
            kinetic += 0.5 * wheel * r[f"{chain.name}_omega{j + 1}"] ** 2
        slip_power += r[f"{chain.name}_clutch_torque"] * _slip(hardware, r, chain)
        harvested += r[f"{chain.name}_harvested_energy"]
    strain = 0.5 * k * r.u**2
    integral = lambda p: np.r_[0.0, np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(r.t))]  # noqa: E731
    w_in = integral(p_in)
    dissipated = integral(c * r.v**2) + integral(slip_power)
    balance = kinetic + strain + dissipated + harvested - w_in
    assert np.max(np.abs(balance)) < 1e-3 * np.max(np.abs(w_in))
    assert harvested[-1] > 0.1 * w_in[-1]


@pytest.mark.parametrize("gear_mesh", list(GearMesh), ids=lambda g: g.value)
@pytest.mark.parametrize("model", ["fig4-pair-idle", "fig8-pair-lambda0p02", "fig8-single-lambda0p02"])
def test_the_engines_energy_balance_closes_at_the_default_step_while_the_dampers_take_a_large_part(model, gear_mesh):
    # Every run checks E - E0 + D - W (from the model's inertia matrix, springs, dampers,
    # switched generators and clutches, a step at a time): measured at most 3.1e-5 of the
    # energy held and taken; leaving out what the dampers took would be 1000 times that.
    hardware = load_hardware(MODELS / model / f"{model}.toml")
    motion = RickerPulse(0.5 * G, hardware.T0, 2.0 * hardware.T0)
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh),
                           Idealisation.HARDWARE, gear_mesh=gear_mesh)
    n_steps = int(round(3.0 * hardware.T0 / body.model.opt.timestep))
    states, switching = body.step_with_harvest(motion, n_steps)
    balance = body.energy_balance(motion, states, switching)
    assert balance.relative < 1e-4
    assert np.max(np.abs(balance.residual)) < 1e-3 * balance.dissipated[-1]


def test_energy_balance_flags_a_run_whose_integration_is_too_coarse():
    # A bare storey (no mesh to violate) with the first-order implicitfast at 40 steps a
    # period, which the period check (20) lets through: 8 % of the energy unaccounted for.
    hardware = design(1.0, 0.0, zeta=0.05)
    motion = RickerPulse(0.5 * G, 1.0, 2.0)
    coarse = SolverSettings(timestep=hardware.T0 / 40, integrator=Integrator.IMPLICITFAST)
    with pytest.raises(NumericalError, match="energy balance is off by .* lower the timestep"):
        Multibody.build(hardware, coarse, Idealisation.HARDWARE).simulate(motion, duration=5.0)
    # the braked pair at 10 and 5 times its default step: the residual is the step's error
    hardware = load_hardware(MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml")
    settings = choose_settings(hardware, max_step=motion.max_step)
    residuals = []
    for factor in (10, 5):
        body = Multibody.build(hardware, dataclasses.replace(settings, timestep=factor * settings.timestep,
                                                             solref=(0.0, 1.0)), Idealisation.HARDWARE)
        states, switching = body.step_with_harvest(motion, int(round(5.0 / body.model.opt.timestep)))
        residuals.append(body.energy_balance(motion, states, switching).relative)
    assert residuals[1] < residuals[0] / 3


def test_the_engines_energy_residual_agrees_with_a_balance_from_the_outputs():
    # A second formulation: the balance of test_energy_balance_of_the_braked_pair_closes,
    # from the hardware's masses and the sampled outputs, against the engine's channel.
    hardware, r = _pair_run(generator="idle", duration=3.0, zeta=0.02)
    residual = r["energy_residual"]
    assert residual.shape == r.t.shape and residual[0] == 0.0
    w_in = np.r_[0.0, np.cumsum(0.5 * (r.ag[1:] * r.v[1:] + r.ag[:-1] * r.v[:-1]) * np.diff(r.t))]
    assert np.max(np.abs(residual)) < 1e-4 * np.max(np.abs(hardware.storey.mass * w_in))


def test_one_way_clutch_on_a_massless_flexible_frame_is_refused():
    hardware = design(1.0, 1.0, pair=True, lambda_ratio=0.02, tau_ratio=0.01)
    with pytest.raises(InputError, match="massless flexible frame"):
        build_spec(hardware, choose_settings(hardware), idealisation=Idealisation.PAPER)


@pytest.mark.parametrize("clutch", list(ClutchModel), ids=lambda c: c.value)
def test_flexible_pair_with_real_masses_follows_eqs_52_53_as_the_step_shrinks(clutch):
    # The hardware (shafts' real masses on the frame, idle generators) approaches the literal
    # reading of eqs 52-53 (restart from a relaxed frame), not eqs 26-27. The viscous sprag
    # approaches it as its slip falls with the step; the locks are there at the default
    # step, off by the real masses' 8.1e-3 (measured; the sprag's limit too).
    motion = RickerPulse(0.5 * G, 0.5, 1.0)
    hardware = design(1.0, 1.0, zeta=0.02, pair=True, generator="idle", lambda_ratio=0.02, tau_ratio=0.01)
    flexible = simulate_reduced(hardware, motion, duration=3.0, dt=5e-3)
    rigid = simulate_reduced(design(1.0, 1.0, zeta=0.02, pair=True), motion, duration=3.0, dt=5e-3)
    settings = choose_settings(hardware, max_step=motion.max_step, clutch=clutch)
    errors = []
    for s in (settings, settings.halved()):
        r = simulate_mujoco(hardware, motion, duration=3.0, dt=5e-3, settings=s)
        n = min(len(r.t), len(flexible.t))
        errors.append(np.max(np.abs(r.u[:n] - flexible.u[:n])) / np.max(np.abs(flexible.u)))
    if clutch is ClutchModel.VISCOUS:
        assert errors[1] < 0.8 * errors[0]
    else:
        assert abs(errors[1] - errors[0]) < 1e-2 * errors[0]  # converged in the step
    assert errors[0] < 2e-2
    to_rigid = np.max(np.abs(r.u[:n] - rigid.u[:n])) / np.max(np.abs(rigid.u))
    assert to_rigid > 2 * errors[1]


# ------------------------------------------------------------------------- ratchets

def _with_teeth(hardware, teeth):
    return dataclasses.replace(hardware, chains=tuple(dataclasses.replace(c, ratchet_teeth=teeth)
                                                      for c in hardware.chains))


def test_ratchet_with_fine_teeth_converges_to_the_sprag():
    # a ratchet is a viscous clutch with a pawl: against the viscous sprag at the same step
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    viscous = choose_settings(hardware, max_step=FIG4.max_step, clutch=ClutchModel.VISCOUS)
    sprag = simulate_mujoco(hardware, FIG4, duration=3.0, idealisation=Idealisation.PAPER, settings=viscous)
    differences = []
    for teeth in (1000, 100_000):
        r = simulate_mujoco(_with_teeth(hardware, teeth), FIG4, duration=3.0, idealisation=Idealisation.PAPER)
        differences.append(np.max(np.abs(r.u - sprag.u)) / np.max(np.abs(sprag.u)))
    assert differences[1] < 1e-3
    assert differences[1] < 0.1 * differences[0]


def test_ratchet_engages_up_to_one_tooth_after_the_pinion_turns_back():
    teeth = 48
    pitch = 2 * math.pi / teeth
    hardware = _with_teeth(design(1.0, 1.0, pair=True, generator="idle"), teeth)
    settings = choose_settings(hardware, max_step=FIG4.max_step)
    r = simulate_mujoco(hardware, FIG4, duration=3.0, dt=settings.timestep, settings=settings,
                        idealisation=Idealisation.PAPER)
    lags = []
    for chain in hardware.chains:
        c = chain.sense.sign * (r[f"{chain.name}_pinion"] - r[f"{chain.name}_theta1"])
        torque = r[f"{chain.name}_clutch_torque"]
        engaged = torque > 0.0
        releases = np.flatnonzero(engaged[:-1] & ~engaged[1:])
        onsets = np.flatnonzero(~engaged[:-1] & engaged[1:])
        for onset in onsets:
            before = releases[releases < onset]
            if not before.size:
                continue
            lowest = np.min(c[before[-1]:onset + 1])
            lags.append(c[onset + 1] - lowest)
    assert lags
    assert all(-1e-6 <= lag <= pitch * 1.02 for lag in lags)  # never more than one tooth
    assert max(lags) > 0.2 * pitch  # and not at once, as a sprag would


# ------------------------------------------------------------------ re-entrant engine


def _switched_pair():
    """A pair whose runs switch both idle generators and ratchet pawls."""
    return _with_teeth(design(1.0, 1.0, pair=True, generator="idle"), 24)


def _run(hardware, motion):
    return simulate_mujoco(hardware, motion, duration=2.0)


def _same_bytes(a, b):
    return len(a.channels) == len(b.channels) and all(
        x.name == y.name and x.values.tobytes() == y.values.tobytes() for x, y in zip(a.channels, b.channels))


@pytest.mark.parametrize("switched", ["ratchets", "locks"])
def test_two_runs_of_one_model_in_threads_give_the_bytes_of_the_runs_one_after_the_other(switched):
    import concurrent.futures

    hardware = _switched_pair() if switched == "ratchets" else design(1.0, 1.0, pair=True, generator="idle")
    body = Multibody.build(hardware, choose_settings(hardware), Idealisation.HARDWARE)
    assert body.idle_generators and (body.ratchets if switched == "ratchets" else body.locks)
    motions = (RickerPulse(0.5 * G, 0.5, 0.8), SinePulse(0.3 * G, 0.4))
    pristine = (body.model.dof_damping.copy(), body.model.actuator_biasprm.copy(), body.model.eq_data.copy())
    serial = [body.simulate(m, duration=2.0) for m in motions]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(lambda m: body.simulate(m, duration=2.0), motions))
    assert all(_same_bytes(a, b) for a, b in zip(serial, threaded))
    # the compiled model is never switched: every run switched a copy of its own
    assert np.array_equal(body.model.dof_damping, pristine[0])
    assert np.array_equal(body.model.actuator_biasprm, pristine[1])
    assert np.array_equal(body.model.eq_data, pristine[2])  # the locks' offsets, rewritten in a copy


def test_two_runs_in_processes_give_the_bytes_of_the_runs_one_after_the_other():
    import concurrent.futures
    import multiprocessing

    hardware = _switched_pair()
    motions = (RickerPulse(0.5 * G, 0.5, 0.8), SinePulse(0.3 * G, 0.4))
    serial = [_run(hardware, m) for m in motions]
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        parallel = list(pool.map(_run, [hardware] * 2, motions))
    assert all(_same_bytes(a, b) for a, b in zip(serial, parallel))


def test_chunked_stepping_gives_the_bytes_of_one_rollout_call():
    from mujoco import rollout

    import inerter.multibody.switching

    hardware = design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.01)
    body = Multibody.build(hardware, choose_settings(hardware), Idealisation.HARDWARE)
    motion = RickerPulse(0.5 * G, 0.5, 1.0)
    n = 3 * inerter.multibody.switching.CHUNK_STEPS + 123
    chunked = body.step(motion, n)
    data = mujoco.MjData(body.model)
    whole, _ = rollout.rollout(body.model, data, body.initial_state(), body.controls(motion, n)[None])
    assert chunked.tobytes() == whole[0].tobytes()


def test_ctrl_c_stops_a_long_multibody_run_within_a_second():
    import signal
    import subprocess
    import sys
    import time

    # Python's Ctrl-C handler, as a terminal gives it (a background job, such as CI's, starts
    # with SIGINT ignored, and the child would inherit that)
    code = ("import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "from inerter.hardware.design import design; from inerter.multibody.mjcf import Idealisation, choose_settings; "
            "from inerter.motions.pulses import SinePulse; from inerter.multibody.engine import Multibody; "
            "hw = design(1.0, 1.0); body = Multibody.build(hw, choose_settings(hw), Idealisation.HARDWARE); "
            "print('stepping', flush=True); body.simulate(SinePulse(3.0, 0.5), duration=3000.0, dt=0.1)")
    process = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert process.stdout.readline() == b"stepping\n", process.stderr.read().decode()
    time.sleep(1.0)  # into the 6e6 steps of mujoco.rollout
    assert process.poll() is None, process.stderr.read().decode()
    start = time.perf_counter()
    process.send_signal(signal.SIGINT)
    process.wait(timeout=60)
    assert time.perf_counter() - start < 1.0
    assert b"KeyboardInterrupt" in process.stderr.read()


def test_sigma_measured_on_a_model_with_a_sparse_constraint_jacobian_equals_eq20():
    # 30 two-stage chains: 62 dofs, past the 60 at which MuJoCo keeps efc_J sparse.
    hardware = design(1.0, 1.0)
    chains = tuple(dataclasses.replace(hardware.chains[0], name=f"c{i}") for i in range(30))
    many = dataclasses.replace(hardware, chains=chains)
    model = Multibody.build(many, choose_settings(many), Idealisation.HARDWARE).model
    assert model.nv >= 60 and mujoco.mj_isSparse(model)
    assert measured_sigma(many) == pytest.approx(many.sigma, rel=1e-9)


# --- the real gear train (issue 19): bearings and backlash -------------------------------

SINGLE = "models/fig4-single/fig4-single.toml"
PULSE = RickerPulse(0.3 * G, 0.5, 1.0)


def _real(*changes, storey=None):
    return with_stages(load_hardware(SINGLE), *changes, storey=storey)


def test_bearing_drag_as_hinge_frictionloss_takes_four_reflected_drags_over_k_per_cycle_converging_with_the_step():
    hardware = _real(dict(bearing_drag=600.0), dict(bearing_drag=100.0))
    fc, k = hardware.chains[0].reflected_drag, hardware.storey.stiffness
    period = 2 * math.pi * math.sqrt((hardware.storey.mass + hardware.rotational_mass) / k)
    errors = []
    settings = choose_settings(hardware, max_step=PULSE.max_step)
    for s in (settings, settings.halved()):
        r = simulate_mujoco(hardware, PULSE, duration=8.0, settings=s)
        t, u = r.t, r.u
        i = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:]) & (t[1:-1] > 2.5)) + 1
        shift = 0.5 * (u[i - 1] - u[i + 1]) / (u[i - 1] - 2 * u[i] + u[i + 1])
        peaks, times = u[i] - 0.25 * (u[i - 1] - u[i + 1]) * shift, t[i] + shift * (t[1] - t[0])
        assert np.diff(peaks) == pytest.approx(-4 * fc / k, rel=1e-3)
        errors.append(abs(np.mean(np.diff(times)) / period - 1))
    assert errors[0] < 1e-3 and errors[1] < errors[0] / 1.5  # the friction rows' softness, O(h)


def test_the_multibody_model_with_rack_backlash_converges_with_the_step_to_the_event_exact_lumped_model():
    from inerter.reduced.imperfect import simulate_imperfect

    hardware = _real(dict(backlash=1e-3), dict())
    settings = choose_settings(hardware, max_step=PULSE.max_step)
    runs = [simulate_mujoco(hardware, PULSE, duration=1.5, settings=s, dt=4 * settings.timestep)
            for s in (settings, settings.halved())]
    lumped = simulate_imperfect(hardware, PULSE, duration=float(runs[0].t[-1]), dt=4 * settings.timestep)
    assert np.any(lumped["contact"] != 0) and np.any(lumped["contact"] == 0)  # the gap opens and closes
    n = min(len(lumped.t), len(runs[0].t))
    peak = np.max(np.abs(lumped.u))
    differences = [np.max(np.abs(r.u[:n] - lumped.u[:n])) / peak for r in runs]
    assert differences[0] < 2e-5 and differences[1] < differences[0]
    force = np.max(np.abs(lumped.frame_force))
    assert np.max(np.abs(runs[1].frame_force)) == pytest.approx(force, rel=1e-4)
    # the mesh's gap and contact state are channels (Rerun plots them), and say what the lumped model says
    contact = runs[1]["chain_mesh1_contact"][:n]
    assert set(np.unique(contact)) == {-1.0, 0.0, 1.0}
    assert np.mean(contact == lumped["contact"][:n]) > 0.99
    assert np.max(np.abs(runs[1]["chain_mesh1_gap"][:n] - lumped["gap"][:n])) < 1e-3 * np.max(np.abs(lumped.u))


def test_a_closing_gap_in_the_multibody_model_peaks_at_dv_sqrt_of_the_mesh_stiffness_times_the_reduced_mass():
    from inerter.motions.records import Record

    storey_hw = load_hardware(SINGLE).storey
    storey = dataclasses.replace(storey_hw, stiffness=storey_hw.mass * (2 * math.pi / 1000.0) ** 2)
    hardware = _real(dict(backlash=4e-3, mesh_damping_ratio=0.0), dict(), storey=storey)
    samples = np.zeros(400)
    samples[1:21] = 2.0
    record = Record("push", 1e-3, samples)
    dv = 1e-3 * samples.sum()
    settings = choose_settings(hardware, max_step=record.time_step)
    r = simulate_mujoco(hardware, record, duration=0.3, settings=settings, dt=settings.timestep)
    chain = hardware.chains[0]
    k = chain.stages[0].mesh_stiffness_total
    m, M = hardware.storey.mass, hardware.rotational_mass
    assert np.max(np.abs(r["chain_mesh1_force"])) == pytest.approx(dv * math.sqrt(k * m * M / (m + M)), rel=1e-3)


def test_the_bearings_drag_power_channels_sum_to_the_reflected_drag_times_the_storeys_speed():
    hardware = _real(dict(bearing_drag=600.0), dict(bearing_drag=100.0))
    r = simulate_mujoco(hardware, PULSE, duration=3.0)
    powers = [c for c in r.extra if c.name.endswith(("drag_power1", "drag_power2"))]
    assert len(powers) == 2 and all(c.unit == "W" for c in powers)
    total = sum(c.values for c in powers)
    # each shaft turns at n_j u' (the meshes' soft equalities hold it to ~1e-6), so the sum is F_c |u'|
    expected = hardware.chains[0].reflected_drag * np.abs(r.v)
    assert np.max(np.abs(total - expected)) < 1e-4 * np.max(expected)


def test_a_backlash_meshs_damping_power_is_zero_in_the_gap_and_c_delta_rate_squared_in_contact():
    hardware = _real(dict(backlash=1e-3), dict())
    r = simulate_mujoco(hardware, PULSE, duration=1.5)
    power, contact = r["chain_mesh1_damping_power"], r["chain_mesh1_contact"]
    assert np.all(power[contact == 0] == 0.0) and np.all(power >= 0.0) and np.max(power[contact != 0]) > 0.0


def test_bearings_and_backlash_keep_the_multibody_energy_balance_to_a_part_in_ten_thousand():
    for hardware in (_real(dict(bearing_drag=600.0, bearing_damping=40.0), dict(bearing_drag=100.0)),
                     _real(dict(backlash=1e-3), dict())):
        body = Multibody.build(hardware, choose_settings(hardware, max_step=PULSE.max_step), Idealisation.HARDWARE)
        states, switching = body.step_with_harvest(PULSE, int(3.0 / body.model.opt.timestep))
        balance = body.energy_balance(PULSE, states, switching)
        assert balance.dissipated[-1] > 10.0  # J: the imperfections take their share
        assert balance.relative < 1e-4


def test_a_one_way_chain_with_backlash_is_refused_by_the_multibody_model_so_far():
    hardware = load_hardware("models/fig4-pair/fig4-pair.toml")
    chain = hardware.chains[0]
    stages = (dataclasses.replace(chain.stages[0], backlash=1e-4),) + chain.stages[1:]
    hardware = dataclasses.replace(hardware, chains=(dataclasses.replace(chain, stages=stages), hardware.chains[1]))
    with pytest.raises(InputError, match="takes backlash on chains without one-way clutches only, so far"):
        simulate_mujoco(hardware, PULSE, duration=1.0)


def test_tooth_friction_and_the_clutchs_imperfections_are_refused_by_the_multibody_model_not_ignored():
    hardware = _real(dict(mesh_friction=0.05), dict())
    with pytest.raises(InputError, match=r"stage\[0\].mesh_friction = 0.05: the multibody model does not take tooth"):
        simulate_mujoco(hardware, PULSE, duration=0.5)
    pair = load_hardware("models/fig4-pair/fig4-pair.toml")
    chains = (dataclasses.replace(pair.chains[0], clutch_drag=2.0), pair.chains[1])
    with pytest.raises(InputError, match="clutch_drag = 2.0: no engine models the clutch's imperfections yet"):
        simulate_mujoco(dataclasses.replace(pair, chains=chains), PULSE, duration=0.5)

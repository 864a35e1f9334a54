"""Tests of inerter.engines: one `simulate` for both engines, its options checked in one place."""

from __future__ import annotations

import numpy as np
import pytest

from inerter.hardware.design import design
from inerter.engines import ENGINE_OPTIONS, simulate
from inerter.errors import InputError
from inerter.hardware.files import to_toml
from inerter.motions.specs import parse_motion
from inerter.multibody.engine import simulate_mujoco
from inerter.reduced.simulate import Method, simulate_reduced
from inerter.reduced.frequency import simulate_frequency_domain
from inerter.reduced.equations import ReducedModel
from inerter.response import Engine

RICKER = "ricker:ap=0.5g,Tp=0.5,t0=1.5"


@pytest.fixture(scope="module")
def hardware():
    return design(1.0, 1.0)


def test_reduced_simulate_is_simulate_reduced_to_the_bit(hardware):
    motion = parse_motion(RICKER)
    a = simulate(hardware, motion, model="damper", zeta_d=0.2, method="dop853")
    b = simulate_reduced(hardware, motion, model=ReducedModel.DAMPER, zeta_d=0.2, method=Method.DOP853)
    assert a.u.tobytes() == b.u.tobytes() and a.frame_force.tobytes() == b.frame_force.tobytes()


def test_frequency_domain_is_simulate_frequency_domain():
    hardware = design(1.0, 1.0, zeta=0.1)  # damped, so that the response dies out in the FFT's window
    motion = parse_motion(RICKER)
    a = simulate(hardware, motion, domain="frequency")
    assert a.u.tobytes() == simulate_frequency_domain(hardware, motion).u.tobytes()


def test_mujoco_simulate_is_simulate_mujoco_to_the_bit(hardware):
    motion = parse_motion(RICKER)
    a = simulate(hardware, motion, engine=Engine.MUJOCO, duration=1.0)
    b = simulate_mujoco(hardware, motion, duration=1.0)
    assert a.u.tobytes() == b.u.tobytes() and a["chain_theta1"].tobytes() == b["chain_theta1"].tobytes()


def test_hardware_path_and_motion_text_are_read(hardware, tmp_path):
    path = tmp_path / "hw.toml"
    path.write_text(to_toml(hardware))
    a = simulate(path, RICKER)
    b = simulate(hardware, parse_motion(RICKER))
    assert np.array_equal(a.u, b.u)


@pytest.mark.parametrize("engine, option, value", [
    ("mujoco", "model", "single"), ("mujoco", "zeta_d", 0.1), ("mujoco", "method", "exact"),
    ("mujoco", "domain", "time"), ("reduced", "timestep", 1e-4), ("reduced", "integrator", "RK4"),
    ("reduced", "idealisation", "paper"), ("reduced", "gear_mesh", "compliant"),
])
def test_an_option_of_the_other_engine_is_refused_naming_it(hardware, engine, option, value):
    with pytest.raises(InputError, match=f"^{option}: only the") as error:
        simulate(hardware, RICKER, engine=engine, **{option: value})
    assert error.value.option == option


def test_every_engine_specific_option_is_listed_once():
    reduced, mujoco = ENGINE_OPTIONS[Engine.REDUCED], ENGINE_OPTIONS[Engine.MUJOCO]
    assert not reduced & mujoco
    import inspect
    keywords = {p.name for p in inspect.signature(simulate).parameters.values() if p.kind is p.KEYWORD_ONLY}
    assert reduced | mujoco | {"engine", "duration", "dt", "progress"} == keywords


@pytest.mark.parametrize("option, value, allowed", [
    ("engine", "opensees", "'reduced', 'mujoco'"), ("model", "kelvin", "'single'"),
    ("method", "rk45", "'exact', 'dop853'"), ("domain", "laplace", "'time', 'frequency'"),
])
def test_a_value_outside_the_choices_names_the_option_and_the_allowed(hardware, option, value, allowed):
    with pytest.raises(InputError, match=f"{option} = '{value}': allowed .*{allowed}"):
        simulate(hardware, RICKER, **{option: value})


def test_method_in_the_frequency_domain_is_refused(hardware):
    with pytest.raises(InputError, match="method = 'exact': only the time domain"):
        simulate(hardware, RICKER, domain="frequency", method="exact")


def test_options_are_keyword_only(hardware):
    with pytest.raises(TypeError):
        simulate(hardware, RICKER, "mujoco")  # noqa: the engine must be named


# ------------------------------------------------ solver settings and run size, one rule each

def test_resolve_settings_is_choose_settings_with_the_given_timestep_and_integrator(hardware):
    from inerter.engines import resolve_settings
    from inerter.multibody.mjcf import DEFAULT_INTEGRATOR, ClutchModel, GearMesh, Integrator, SolverSettings, choose_settings

    motion = parse_motion(RICKER)
    chosen = choose_settings(hardware, max_step=motion.max_step)
    assert resolve_settings(hardware, motion) == chosen and chosen.integrator is DEFAULT_INTEGRATOR
    assert resolve_settings(hardware, None) == choose_settings(hardware)  # a model built without a motion
    assert resolve_settings(hardware, motion, gear_mesh="compliant", clutch="viscous") == choose_settings(
        hardware, max_step=motion.max_step, gear_mesh=GearMesh.COMPLIANT, clutch=ClutchModel.VISCOUS)
    assert resolve_settings(hardware, motion, timestep=1e-4) == SolverSettings(timestep=1e-4)
    assert resolve_settings(hardware, motion, integrator="Euler") == SolverSettings(
        timestep=chosen.timestep, integrator=Integrator.EULER)
    # simulate takes its settings from the one rule: the same run to the bit
    a = simulate(hardware, motion, engine="mujoco", duration=2.0, timestep=4e-4, integrator="implicitfast")
    b = simulate_mujoco(hardware, motion, duration=2.0,
                        settings=resolve_settings(hardware, motion, timestep=4e-4, integrator="implicitfast"))
    assert a.u.tobytes() == b.u.tobytes()


@pytest.mark.parametrize("options, message, option", [
    (dict(integrator="rk45"), "integrator = 'rk45': allowed 'Euler', 'implicitfast', 'RK4'", "integrator"),
    (dict(gear_mesh="soft"), "gear_mesh = 'soft': allowed 'rigid', 'compliant'", "gear_mesh"),
    (dict(clutch="sprag"), "clutch = 'sprag': allowed 'lock', 'viscous'", "clutch"),
    (dict(timestep=-1.0), "timestep = -1.0: must be a finite number > 0 s", "timestep"),
])
def test_resolve_settings_refuses_a_bad_value_naming_the_keyword(hardware, options, message, option):
    from inerter.engines import resolve_settings

    with pytest.raises(InputError) as error:
        resolve_settings(hardware, parse_motion(RICKER), **options)
    assert (str(error.value), error.value.option) == (message, option)


def test_estimate_work_counts_the_steps_and_the_states_mujoco_returns():
    import glob

    from inerter.engines import estimate_work, resolve_settings
    from inerter.hardware.files import load_hardware
    from inerter.multibody.mjcf import build_spec

    motion = parse_motion(RICKER)
    for path in sorted(glob.glob("models/*/*.toml")):
        hardware = load_hardware(path)
        settings = resolve_settings(hardware, motion, clutch="viscous")  # the clutch model with the most controls
        work = estimate_work(hardware, motion, engine="mujoco", settings=settings, duration=2.0, runs=(1.0, 0.5))
        model = build_spec(hardware, settings).compile()
        assert work.steps == pytest.approx(3.0 * 2.0 / settings.timestep, rel=1e-12)
        # time, positions, velocities and controls, 8 bytes each per step
        assert work.state_bytes == pytest.approx(8.0 * work.steps * (1 + model.nq + model.nv + model.nu), rel=1e-12)
        locked = build_spec(hardware, resolve_settings(hardware, motion)).compile()
        assert work.state_bytes >= 8.0 * work.steps * (1 + locked.nq + locked.nv + locked.nu)
        assert work.timestep == settings.timestep and work.rule.timestep == pytest.approx(settings.timestep)


def test_estimate_work_gives_each_engines_output_step_and_samples(hardware):
    from inerter.engines import estimate_work, resolve_settings
    from inerter.sampling import default_duration, default_step, multibody_output_step

    motion = parse_motion(RICKER)
    reduced = estimate_work(hardware, motion)
    assert reduced.duration == default_duration(hardware, motion) and reduced.output_step == default_step(hardware, motion)
    assert reduced.samples == reduced.duration / reduced.output_step and reduced.steps == 0 and reduced.timestep is None
    settings = resolve_settings(hardware, motion)
    mujoco = estimate_work(hardware, motion, engine="mujoco", duration=3.0)
    assert mujoco.output_step == multibody_output_step(hardware, settings.timestep) and mujoco.duration == 3.0
    assert mujoco.rule.what.startswith("the storey's period T0")  # 2000 steps of T0 = 1 s: 5e-4 s
    assert estimate_work(hardware, motion, engine="mujoco", gear_mesh="compliant").output_step is None
    assert estimate_work(hardware, motion, dt=0.01, duration=2.0).samples == pytest.approx(200.0)


@pytest.mark.parametrize("options, message, option", [
    (dict(duration=-1.0), "duration = -1: must be > 0", "duration"),
    (dict(dt=float("nan")), "dt = nan: expected a finite number", "dt"),
    (dict(engine="opensees"), "engine = 'opensees': allowed 'reduced', 'mujoco'", "engine"),
])
def test_estimate_work_refuses_a_bad_value_naming_the_keyword(hardware, options, message, option):
    from inerter.engines import estimate_work

    with pytest.raises(InputError) as error:
        estimate_work(hardware, parse_motion(RICKER), **options)
    assert (str(error.value), error.value.option) == (message, option)


def test_hardware_info_is_the_summary_with_what_the_engines_make_of_the_hardware():
    from inerter.engines import hardware_info
    from inerter.hardware.files import load_hardware
    from inerter.multibody.engine import measured_sigma
    from inerter.multibody.mjcf import mesh_modes

    single = load_hardware("models/fig4-single/fig4-single.toml")
    info = hardware_info(single)
    summary = single.summary()
    assert list(info)[:len(summary)] == list(summary) and all(info[k] == v for k, v in summary.items())
    assert info["sigma measured in MuJoCo [-]"] == measured_sigma(single)
    assert info["gear material"] == single.gear_material.name
    assert info["allowable_bending_stress [Pa]"] == single.gear_material.allowable_bending_stress
    for mode in mesh_modes(single):
        assert info[f"{mode.name} stiffness [N/m], compliant"] == mode.stiffness
        assert info[f"{mode.name} period [s], compliant"] == mode.period
    pair = hardware_info(load_hardware("models/fig4-pair/fig4-pair.toml"))  # one-way clutches: sigma not measured
    assert "sigma measured in MuJoCo [-]" not in pair and "front_mesh1 period [s], compliant" in pair
    bare = hardware_info(design(1.0, 0.0))
    assert "compliant meshes" not in bare and not any("compliant" in k for k in bare)

"""Tests of inerter.engines: one `simulate` for both engines, its options checked in one place."""

from __future__ import annotations

import numpy as np
import pytest

from inerter.hardware.design import design
from inerter.engines import ENGINE_OPTIONS, simulate
from inerter.errors import InputError
from inerter.hardware.files import to_toml
from inerter.motions.records import parse_motion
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

"""Tests of inerter.mjcf: the MjSpec built from the hardware, every element traced to its
field, and the solver settings chosen from the hardware's fastest dynamics."""

from __future__ import annotations

import mujoco
import pytest

from inerter.design import design
from inerter.errors import InputError
from inerter.hardware import FrameKind
from inerter.mjcf import GearMesh, Idealisation, Integrator, SolverSettings, build_spec, choose_settings

HARDWARE = {
    "single": design(1.0, 1.0, stages=3),
    "pair-idle": design(1.0, 1.0, pair=True, generator="idle"),
    "flexible": design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.01),
    "flexible-pair": design(1.0, 1.0, pair=True, lambda_ratio=0.02, tau_ratio=0.01),
}
KINDS = ("bodies", "joints", "geoms", "equalities", "actuators", "tendons")


@pytest.mark.parametrize("gear_mesh", list(GearMesh))
@pytest.mark.parametrize("name", list(HARDWARE))
def test_every_element_names_the_hardware_field_it_came_from(name, gear_mesh):
    hardware = HARDWARE[name]
    spec = build_spec(hardware, choose_settings(hardware, gear_mesh=gear_mesh), gear_mesh=gear_mesh)
    untraced = [f"{kind}: {element.name}" for kind in KINDS for element in getattr(spec, kind)
                if element.name != "world" and not element.info]
    assert untraced == []
    spec.compile()


def test_chain_elements_cite_their_chain_and_stage():
    hardware = HARDWARE["single"]
    spec = build_spec(hardware, choose_settings(hardware))
    assert "stage[2]" in spec.body("chain_shaft3").info
    assert "stage[1].gear_radius" in spec.equality("chain_mesh3").info
    assert spec.joint("u").info == "storey.stiffness, storey.damping_ratio"


def test_step_resolves_the_storey_period_with_2000_steps_and_the_frame_with_20():
    rigid, flexible = HARDWARE["single"], HARDWARE["flexible"]
    assert choose_settings(rigid).timestep == pytest.approx(rigid.T0 / 2000)
    assert flexible.frame.kind is FrameKind.FLEXIBLE
    assert choose_settings(flexible).timestep == pytest.approx(min(flexible.T0 / 2000, flexible.lambda_ / 20))
    assert choose_settings(HARDWARE["flexible-pair"]).timestep == pytest.approx(HARDWARE["flexible-pair"].lambda_ / 80)
    assert choose_settings(rigid, max_step=1e-3).timestep == pytest.approx(2e-4)  # a record's step / 5
    assert choose_settings(rigid).integrator is Integrator.RK4


def test_the_compiled_model_carries_the_step_and_integrator_chosen():
    hardware = HARDWARE["single"]
    model = build_spec(hardware, SolverSettings(timestep=1e-4, integrator=Integrator.EULER)).compile()
    assert model.opt.timestep == 1e-4 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER


def test_a_one_way_clutch_on_a_massless_flexible_frame_is_refused():
    hardware = HARDWARE["flexible-pair"]
    with pytest.raises(InputError, match="one-way clutch on a massless flexible frame"):
        build_spec(hardware, choose_settings(hardware), idealisation=Idealisation.PAPER)

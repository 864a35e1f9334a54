"""Tests of inerter.multibody.mjcf: the MjSpec built from the hardware, every element traced to its
field, and the solver settings chosen from the hardware's fastest dynamics."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from inerter.hardware.design import design
from inerter.errors import InputError
from inerter.hardware.description import FrameKind
from inerter.multibody.mjcf import ClutchModel, GearMesh, Idealisation, Integrator, SolverSettings, build_spec, choose_settings, timestep_rules, to_xml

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


def test_the_written_mjcf_carries_every_elements_hardware_field_as_a_comment_and_loads_unchanged():
    hardware = HARDWARE["flexible-pair"]
    spec = build_spec(hardware, choose_settings(hardware))
    text = to_xml(spec)
    lines = text.splitlines()
    annotated = 0
    for attribute in ("bodies", "joints", "geoms", "tendons", "actuators", "equalities"):
        for element in getattr(spec, attribute):
            if element.info:
                line = next(i for i, line in enumerate(lines) if f'name="{element.name}"' in line
                            and f"<!-- {element.info} -->" in lines[i - 1])
                annotated += line > 0
    assert annotated >= 30
    with_comments = mujoco.MjModel.from_xml_string(text)
    plain = mujoco.MjModel.from_xml_string(spec.to_xml())
    for field in ("body_mass", "body_inertia", "jnt_stiffness", "dof_damping", "eq_data", "tendon_stiffness"):
        np.testing.assert_array_equal(getattr(with_comments, field), getattr(plain, field))
    assert spec.to_xml().replace("\n", "").replace(" ", "") == "".join(
        line for line in text.replace(" ", "").splitlines() if not line.startswith("<!--"))


def test_step_resolves_the_storey_period_with_2000_steps_and_the_frame_with_20():
    rigid, flexible = HARDWARE["single"], HARDWARE["flexible"]
    assert choose_settings(rigid).timestep == pytest.approx(rigid.T0 / 2000)
    assert flexible.frame.kind is FrameKind.FLEXIBLE
    assert choose_settings(flexible).timestep == pytest.approx(min(flexible.T0 / 2000, flexible.lambda_ / 20))
    pair = HARDWARE["flexible-pair"]
    assert choose_settings(pair).timestep == pytest.approx(min(pair.T0 / 2000, pair.lambda_ / 20))  # clutch locks
    assert choose_settings(pair, clutch=ClutchModel.VISCOUS).timestep == pytest.approx(pair.lambda_ / 80)
    assert choose_settings(rigid, max_step=1e-3).timestep == pytest.approx(2e-4)  # a record's step / 5
    assert choose_settings(rigid).integrator is Integrator.RK4


def test_the_chosen_step_is_the_finest_of_the_timestep_rules_each_naming_its_time_scale():
    pair = HARDWARE["flexible-pair"]
    for clutch, frame_steps in ((ClutchModel.LOCK, 20), (ClutchModel.VISCOUS, 80)):
        rules = timestep_rules(pair, max_step=1e-3, gear_mesh=GearMesh.COMPLIANT, clutch=clutch)
        assert [rule.scale for rule in rules[:3]] == [pair.T0, 1e-3, pair.lambda_]
        assert [rule.steps for rule in rules[:3]] == [2000, 5, frame_steps]
        assert "lambda" in rules[2].what and "mesh" in rules[3].what
        chosen = choose_settings(pair, max_step=1e-3, gear_mesh=GearMesh.COMPLIANT, clutch=clutch).timestep
        assert chosen == min(rule.scale / rule.steps for rule in rules)


def test_the_compiled_model_carries_the_step_and_integrator_chosen():
    hardware = HARDWARE["single"]
    model = build_spec(hardware, SolverSettings(timestep=1e-4, integrator=Integrator.EULER)).compile()
    assert model.opt.timestep == 1e-4 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER


def test_a_one_way_clutch_on_a_massless_flexible_frame_is_refused():
    hardware = HARDWARE["flexible-pair"]
    with pytest.raises(InputError, match="one-way clutch on a massless flexible frame"):
        build_spec(hardware, choose_settings(hardware), idealisation=Idealisation.PAPER)


@pytest.mark.parametrize("clutch", list(ClutchModel), ids=lambda c: c.value)
def test_one_way_clutches_on_a_flexible_frame_need_lambda_over_80_only_when_viscous(clutch):
    # choose_settings' rule "80 under viscous one-way clutches": the viscous sprag slips
    # while it drives by an amount that falls with the step, and at the frame's own
    # lambda / 20 the braked pair on the flexible frame is off eqs 52-53 by 3.4e-2 of the
    # peak (measured; 1.1e-2 at lambda / 80, where the slip is 2.4e-2 of the pinion's speed
    # against 8.9e-2). The locks slip only by their softness (3e-5 at lambda / 20): 8.1e-3
    # off at both steps, the real masses' departure.
    from inerter.constants import G
    from inerter.motions.pulses import RickerPulse
    from inerter.multibody.engine import simulate_mujoco
    from inerter.reduced.simulate import simulate_reduced

    motion = RickerPulse(0.5 * G, 0.5, 1.0)
    hardware = design(1.0, 1.0, zeta=0.02, pair=True, generator="idle", lambda_ratio=0.02, tau_ratio=0.01)
    eqs_52_53 = simulate_reduced(hardware, motion, duration=3.0, dt=5e-3)
    error, slip = {}, {}
    for steps in (20, 80):
        settings = SolverSettings(timestep=hardware.lambda_ / steps, integrator=Integrator.RK4, clutch=clutch)
        r = simulate_mujoco(hardware, motion, duration=3.0, dt=5e-3, settings=settings)
        error[steps] = float(np.max(np.abs(r.u - eqs_52_53.u)) / np.max(np.abs(eqs_52_53.u)))
        slip[steps] = max(float(np.max(np.abs(r[f"{c.name}_pinion_omega"] - r[f"{c.name}_omega1"])[
            r[f"{c.name}_engaged"] > 0.5])) for c in hardware.chains) / float(np.max(np.abs(r["front_pinion_omega"])))
    if clutch is ClutchModel.VISCOUS:
        assert error[20] > 2e-2 > error[80]  # 2e-2: what tests/multibody/test_engine.py allows at the chosen step
        assert slip[80] < 0.35 * slip[20]  # about proportional to the step
    else:
        assert error[20] < 2e-2 and abs(error[20] - error[80]) < 1e-3 * error[80]
        assert slip[20] < 1e-4


def test_a_clutch_lock_is_the_last_equality_and_names_its_field():
    hardware = HARDWARE["pair-idle"]
    model = build_spec(hardware, choose_settings(hardware)).compile()
    names = [model.equality(i).name for i in range(model.neq)]
    assert names[-2:] == ["front_clutch", "back_clutch"] and model.nu == 1  # no clutch actuators
    assert all(model.eq_active0) and model.eq_type[-1] == mujoco.mjtEq.mjEQ_JOINT
    spec = build_spec(hardware, choose_settings(hardware))
    assert "front" in spec.equality("front_clutch").info and "clutch" in spec.equality("front_clutch").info
    viscous = build_spec(hardware, choose_settings(hardware, clutch=ClutchModel.VISCOUS)).compile()
    assert viscous.neq == model.neq - 2 and viscous.nu == 3
    ratchets = dataclasses.replace(hardware, chains=tuple(dataclasses.replace(c, ratchet_teeth=24)
                                                          for c in hardware.chains))
    assert build_spec(ratchets, choose_settings(ratchets)).compile().nu == 3  # ratchets stay viscous


def test_solver_settings_default_to_the_integrator_choose_settings_picks():
    from inerter.multibody.mjcf import DEFAULT_INTEGRATOR

    chosen = choose_settings(design(1.0, 1.0))
    assert chosen.integrator is DEFAULT_INTEGRATOR is Integrator.RK4
    assert SolverSettings(timestep=chosen.timestep, clutch=chosen.clutch) == chosen


def test_a_mesh_with_backlash_is_a_dead_band_spring_and_a_bearing_a_hinge_frictionloss_each_named_in_its_comment():
    import dataclasses as _dc

    from inerter.hardware.files import load_hardware as _load
    from inerter.multibody.mjcf import build_spec as _build, choose_settings as _choose, to_xml as _to_xml

    hardware = _load("models/fig4-single/fig4-single.toml")
    chain = hardware.chains[0]
    stages = (_dc.replace(chain.stages[0], backlash=2e-4, bearing_drag=7.0, bearing_damping=3.0),) + chain.stages[1:]
    hardware = _dc.replace(hardware, chains=(_dc.replace(chain, stages=stages),))
    spec = _build(hardware, _choose(hardware))
    model = spec.compile()
    mesh = model.tendon("chain_mesh1").id
    assert list(model.tendon_lengthspring[mesh]) == pytest.approx([-1e-4, 1e-4])
    assert model.tendon_stiffness[mesh] == chain.stages[0].mesh_stiffness_total
    hinge = model.joint("chain_theta1")
    assert hinge.frictionloss[0] == 7.0 and hinge.damping[0] == 3.0
    xml = _to_xml(spec)
    assert "stage[0].backlash: the spring's dead band" in xml and "bearing_drag (frictionloss)" in xml
    assert "chain_mesh2" in [model.equality(i).name for i in range(model.neq)]  # the mesh without play stays rigid

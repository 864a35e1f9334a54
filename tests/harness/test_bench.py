"""Tests of tools.bench: what each benchmark times is what its label says, and its
alternative kernels compute the engine's numbers, so that a speed ratio compares like with like."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from tools import bench
from inerter.constants import G
from inerter.hardware.description import GeneratorMode
from inerter.multibody.mjcf import Idealisation, choose_settings
from inerter.motions.records import Record
from inerter.motions.pulses import RickerPulse
from inerter.multibody.engine import Multibody
from inerter.analysis.spectra import parse_design, response_spectrum


def test_lfilter_with_the_same_exact_maps_gives_the_engines_bare_spectrum(elcentro):
    # The benchmark's alternative kernel computes the same numbers (so its timing compares
    # like with like).
    T = np.geomspace(0.05, 10.0, 7)
    # lfilter starts from rest before its first sample: give both a record starting at zero
    record = Record("ELC180-from-rest", elcentro.time_step, np.concatenate([[0.0], elcentro.samples]))
    ours = response_spectrum(record, T, designs=[parse_design("bare", zeta=0.05)]).psa[0, 0]
    np.testing.assert_allclose(bench._lfilter_psa(record, T, 0.05), ours, rtol=1e-8)


@pytest.mark.parametrize("label", list(bench.CASES))
def test_each_multibody_case_is_the_hardware_its_label_names(label):
    hardware = bench._hardware(bench.CASES[label])
    assert hardware.sigma == pytest.approx(1.0, rel=1e-9) and hardware.T0 == pytest.approx(1.0)
    assert ("lambda/T0 = 0.02" in label) == (hardware.lambda_ > 0)
    if hardware.lambda_ > 0:
        assert hardware.lambda_ / hardware.T0 == pytest.approx(0.02, rel=1e-9)
    assert ("pair" in label) == (len(hardware.chains) == 2)
    idle = all(c.generator is GeneratorMode.IDLE for c in hardware.chains)
    assert ("idle generators" in label) == idle
    teeth = {c.ratchet_teeth for c in hardware.chains}
    assert teeth == ({1000} if "1000-tooth" in label else {None})


@pytest.mark.parametrize("label", list(bench.CASES))
def test_the_raw_rollout_steps_the_engines_states_unless_the_engine_switches(label):
    # engine_overhead times the engine against mujoco.rollout of the same model and controls:
    # the same trajectory where nothing is switched, so the ratio is the engine's own cost.
    hardware = bench._hardware(bench.CASES[label])
    motion = RickerPulse(0.5 * G, 0.5, 1.5)
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step), Idealisation.HARDWARE)
    n = 2000
    engine = body.step(motion, n)
    raw, _ = rollout.rollout(body.model, mujoco.MjData(body.model), body.initial_state(), body.controls(motion, n)[None])
    switched = bool(body.idle_generators or body.ratchets or body.locks)
    assert switched == ("switched" in label)
    assert (engine.tobytes() == raw[0].tobytes()) is not switched


@pytest.mark.parametrize("label, spec", list(bench.SPECTRUM_DESIGNS.items()))
def test_each_spectrum_design_is_the_design_its_label_names(label, spec):
    family = parse_design(spec, zeta=0.05)
    sigma = 0.0 if label.startswith("bare") else 1.0
    assert family.sigma == sigma and family.pair == ("pair" in label)
    assert family.lambda_ratio == (0.02 if "lambda/T0 = 0.02" in label else None)
    assert family.tau_ratio == (0.01 if "tau_f/T0 = 0.01" in label else None)

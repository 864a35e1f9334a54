"""The run set-up both engines share: default duration and output steps (`inerter.sampling`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inerter.constants import G
from inerter.hardware.design import design
from inerter.motions.records import Record
from inerter.motions.pulses import RickerPulse
from inerter.sampling import SAMPLES_PER_PERIOD, default_duration, default_step, multibody_output_step


def test_the_default_duration_is_the_motion_and_three_periods_of_the_slowest_mode():
    hardware = design(0.8, 1.0)  # sigma = 1: the slowest mode has period T0 sqrt(2)
    motion = RickerPulse(0.3 * G, 0.5, 1.0)
    assert default_duration(hardware, motion) == pytest.approx(motion.end_time + 3.0 * 0.8 * math.sqrt(2.0), rel=1e-12)
    bare = design(0.8, 0.0)
    assert default_duration(bare, motion) == pytest.approx(motion.end_time + 3.0 * 0.8, rel=1e-12)


def test_the_default_step_resolves_T0_with_200_samples_unless_the_motion_needs_finer():
    hardware = design(1.0, 1.0)
    assert SAMPLES_PER_PERIOD == 200
    assert default_step(hardware, RickerPulse(0.3 * G, 2.0, 4.0)) == pytest.approx(1.0 / 200)
    short = RickerPulse(0.3 * G, 0.2, 0.4)
    assert default_step(hardware, short) == short.max_step < 1.0 / 200


def test_a_records_default_step_divides_its_own_step_by_a_whole_number():
    hardware = design(1.0, 1.0)
    record = Record("coarse", 0.02, np.zeros(100))  # 0.02 s: 4 output steps of 0.005 s
    assert default_step(hardware, record) == pytest.approx(0.005)
    fine = Record("fine", 0.001, np.zeros(100))
    assert default_step(hardware, fine) == 0.001


def test_the_multibody_output_step_is_whole_timesteps_near_T0_over_200_or_a_shorter_period():
    hardware = design(1.0, 1.0)
    h = 3e-4
    assert multibody_output_step(hardware, h) == pytest.approx(17 * h)  # 0.005 / 3e-4 = 16.7
    assert multibody_output_step(hardware, h, shortest=1e-3) == pytest.approx(3 * h)
    assert multibody_output_step(hardware, 0.01) == 0.01  # at least one timestep


def test_max_samples_is_the_reduced_engines_bound():
    from inerter.errors import InputError
    from inerter.reduced.simulate import simulate_reduced
    from inerter.sampling import MAX_SAMPLES

    hardware = design(1.0, 1.0)
    with pytest.raises(InputError, match=r"samples over .*allowed up to 2e7"):  # refused before any work
        simulate_reduced(hardware, RickerPulse(0.3 * G, 0.5, 1.0), dt=1e-3, duration=(MAX_SAMPLES + 1) * 1e-3)

"""Tests of inerter.analysis.crosscheck: the multibody model against the paper's equations, where
both describe the same physics (the paper's masses), and its convergence in the step."""

from __future__ import annotations

import dataclasses

import pytest

from conftest import CASES
from inerter.analysis.crosscheck import compare, convergence
from inerter.multibody.mjcf import Idealisation, Integrator, choose_settings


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


def test_rk4_is_accurate_to_1e5_of_the_peak_where_implicitfast_is_off_by_1e3_at_the_same_timestep():
    # Why choose_settings picks RK4 (its docstring's numbers): first-order implicitfast is
    # two orders of magnitude further off (measured 4.2e-6 against 1.95e-3 in u).
    hardware, motion = CASES["fig6-ricker-T1-sigma0.5"]
    settings = choose_settings(hardware, max_step=motion.max_step)
    rk4 = compare(hardware, motion, settings=settings, duration=4.0)
    implicit = compare(hardware, motion, settings=dataclasses.replace(settings, integrator=Integrator.IMPLICITFAST),
                       duration=4.0)
    assert max(rk4.difference.values()) < 1e-5
    assert 3e-4 < implicit.difference["u"] < 3e-3
    assert implicit.difference["u"] > 30 * rk4.difference["u"]

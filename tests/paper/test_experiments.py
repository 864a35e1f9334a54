"""Tests of inerter.paper.experiments: the paper's set-ups on the full mechanics."""

import pytest

from inerter.constants import G
from inerter.hardware.design import design
from inerter.motions.pulses import RickerPulse, SinePulse
from inerter.multibody.engine import IdleRule
from inerter.paper.experiments import braking_approach, departure, fig8_pulse
from inerter.analysis.spectra import _pulse


def test_real_masses_on_a_flexible_frame_move_the_peaks():
    # The finding the README table reports: with the shafts' real masses riding on the
    # frame, the response departs from the paper's massless-frame model.
    hardware = design(1.0, 1.0, zeta=0.02, lambda_ratio=0.04, tau_ratio=0.01)
    change = departure(hardware, fig8_pulse(1.0, 2.0))
    assert set(change) == {"u", "total_acc", "frame_force"}
    assert max(abs(v) for v in change.values()) > 0.01
    rigid = departure(design(1.0, 1.0, zeta=0.02), fig8_pulse(1.0, 2.0))
    # On a rigid frame the shafts ride on the ground: their mass changes nothing.
    assert max(abs(v) for v in rigid.values()) < 1e-6


@pytest.mark.parametrize("period, ratio", [(1.0, 2.0), (2.5, 0.5)])
def test_fig8_pulse_is_the_ricker_of_the_fig8_spectra_at_that_period_ratio(period, ratio):
    # eq 29, ap = 0.5 g, Tp = T0 / (T0/Tp), centred at 2 Tp: the pulse `pulse_spectra` runs
    Tp = period / ratio
    assert fig8_pulse(period, ratio) == RickerPulse(0.5 * G, Tp, 2.0 * Tp) == _pulse("ricker", 0.5 * G, Tp)
    assert fig8_pulse(period, ratio, ap=0.2 * G) == RickerPulse(0.2 * G, Tp, 2.0 * Tp)


@pytest.mark.slow
def test_braking_approach_shrinks_as_the_idle_generators_brake_faster():
    rows = braking_approach([0.2, 0.02], {"sine": SinePulse(0.5 * G, 0.5)})
    assert [row["braking_ratio"] for row in rows] == [0.2, 0.02]
    assert set(rows[0]) == {"braking_ratio"} | {f"sine, {rule.value}" for rule in IdleRule}
    key = "sine, direction"
    assert rows[1][key] < rows[0][key]


def test_the_departure_grows_with_the_frames_flexibility_at_every_pulse():
    # Stiffer frames carry the shafts' masses with less motion of their own: the departure
    # from the massless frame grows with lambda/T0 (the `inerter departure` table).
    from inerter.paper.experiments import departure_table

    rows = departure_table([2.0], lambda_ratios=(0.01, 0.04))
    assert [r["lambda_ratio"] for r in rows] == [0.01, 0.04]
    assert abs(rows[1]["total_acc"]) > 3 * abs(rows[0]["total_acc"]) > 0.0


def test_the_braking_pulses_are_the_papers_fig4_and_fig6_pulses():
    from inerter.paper.experiments import braking_motions

    motions = list(braking_motions().values())
    assert motions == [SinePulse(0.5 * G, 0.5), RickerPulse(0.5 * G, 0.5, 1.0)]

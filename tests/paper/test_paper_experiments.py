"""Tests of inerter.paper.experiments: the paper's set-ups on the full mechanics."""

import pytest

from inerter.constants import G
from inerter.design import design
from inerter.motions import SinePulse
from inerter.paper.experiments import braking_approach, departure, fig8_pulse


def test_real_masses_on_a_flexible_frame_move_the_peaks():
    # The finding the README table reports: with the shafts' real masses riding on the
    # frame, the response departs from the paper's massless-frame model.
    hardware = design(1.0, 1.0, zeta=0.02, lambda_ratio=0.04, tau_ratio=0.01)
    change = departure(hardware, fig8_pulse(1.0, 2.0))
    assert max(abs(v) for v in change.values()) > 0.01
    rigid = departure(design(1.0, 1.0, zeta=0.02), fig8_pulse(1.0, 2.0))
    # On a rigid frame the shafts ride on the ground: their mass changes nothing.
    assert max(abs(v) for v in rigid.values()) < 1e-6


@pytest.mark.slow
def test_braking_approach_shrinks_as_the_idle_generators_brake_faster():
    rows = braking_approach([0.2, 0.02], {"sine": SinePulse(0.5 * G, 0.5)})
    key = "sine, direction"
    assert rows[1][key] < rows[0][key]

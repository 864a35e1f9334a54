"""The clutch trial (issue 12, point 5): the engine's two one-way clutch formulations side
by side. The lock's own facts are tested with the engine, in tests/multibody/test_engine.py."""

from __future__ import annotations

import pytest

from tools.clutch_trial import QUIET, clutch_trial, simulate_clutch
from inerter.constants import G
from inerter.hardware.design import design
from inerter.multibody.mjcf import ClutchModel
from inerter.motions.pulses import SinePulse

FIG4 = SinePulse(0.5 * G, 0.5)


def test_the_trial_tabulates_both_engine_formulations_at_each_step():
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    table, results = clutch_trial(hardware, FIG4, halvings=1, duration=1.0)
    assert list(results) == [ClutchModel.VISCOUS, ClutchModel.LOCK]
    for clutch, rows in results.items():
        assert [h for h, _, _ in rows] == pytest.approx([rows[0][0], rows[0][0] / 2])
        assert rows[1][2].steps == 2 * rows[0][2].steps
        assert (rows[0][2].engagements > 0) is (clutch is ClutchModel.LOCK)
    lines = table.splitlines()
    assert sum(line.startswith("| lock |") for line in lines) == 2
    assert sum(line.startswith("| viscous |") for line in lines) == 2
    # the two formulations of one clutch: the same rack-mesh peak to 1e-3 (2e-4 measured)
    lock, viscous = ([p["front_mesh1"] for _, p, _ in results[c]] for c in (ClutchModel.LOCK, ClutchModel.VISCOUS))
    assert lock[1] == pytest.approx(viscous[1], rel=1e-3) and lock[1] != viscous[1]


def test_the_lock_slips_only_by_its_softness_where_the_sprag_slips_by_its_step():
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    lock = simulate_clutch(hardware, FIG4, duration=1.5).stats
    viscous = simulate_clutch(hardware, FIG4, duration=1.5, clutch=ClutchModel.VISCOUS).stats
    assert lock.locked_slip < 1e-4 < 1e-3 < viscous.locked_slip  # 5e-6 and 1.3e-2 measured
    assert lock.lock_error < 1e-6 and lock.engagements >= 2 and lock.impact_loss > 0.0


def test_no_energy_appears_at_engagement_from_a_free_start():
    # Free vibration from u' = 0.3 m/s: every engagement is a plastic impact whose loss the
    # engine's balance books; what is left is the soft constraints' part.
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    run = simulate_clutch(hardware, QUIET, duration=2.5, initial_velocity=0.3)
    assert run.stats.engagements >= 2
    assert 0.0 < run.stats.impact_loss and run.stats.energy_residual < 1e-4


def test_the_pair_releases_at_once_from_a_free_start_as_the_viscous_one_does():
    # From u' = v0 with the driven chain locked the storey decelerates: the flywheels
    # overrun, both clutches let them go, and the storey swings out as if bare (first peak).
    hardware = design(1.0, 1.0, pair=True)
    peaks = [simulate_clutch(hardware, QUIET, duration=0.4, initial_velocity=0.3, clutch=clutch).peaks()["u"]
             for clutch in ClutchModel]
    assert peaks[0] == pytest.approx(peaks[1], rel=1e-4)

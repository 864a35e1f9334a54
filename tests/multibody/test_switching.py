"""What a run switches and the runs without clutch locks (`inerter.multibody.switching`):
the generators' gating, the ratchet pawls' track and the chunk rules, on numbers alone."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inerter.errors import InputError
from inerter.multibody.switching import (IdleGenerator, IdleRule, Pawl, Ratchet, SwitchedParts, next_reversal_chunk,
                                         pawl_track)

# chain 0 drives in +x on pinion dof 0 / gearwheel dof 1, chain 1 in -x on dofs 2 / 3 (a lock each)
GENERATORS = (IdleGenerator(0, 1, 1.0, np.array([1]), np.array([5.0]), 0),
              IdleGenerator(2, 3, -1.0, np.array([3]), np.array([5.0]), 1))


def test_a_direction_generator_is_on_while_its_pinion_turns_backwards():
    parts = SwitchedParts(GENERATORS, (), (), IdleRule.DIRECTION)
    qvel = np.array([[1.0, 1.0, 1.0, 1.0], [-1.0, 0.0, -1.0, 0.0]])
    np.testing.assert_array_equal(parts.gating(qvel), [[False, True], [True, False]])
    assert SwitchedParts((), (), ()).gating(qvel).shape == (2, 0) and not SwitchedParts((), (), ()).any


def test_a_clutch_free_generator_on_a_lock_is_on_exactly_while_its_lock_is_off():
    parts = SwitchedParts(GENERATORS, (), (), IdleRule.CLUTCH_FREE)
    qvel = np.zeros((2, 4))
    np.testing.assert_array_equal(parts.gating(qvel, np.array([[True, False], [False, True]])),
                                  [[False, True], [True, False]])
    with pytest.raises(InputError, match="^locked = None: "):
        parts.gating(qvel)


def test_a_seated_pawl_follows_the_tooth_and_a_lifted_one_drops_on_the_first_tooth_above_its_lowest_point():
    pitch = 2 * math.pi / 24
    ratchet = Ratchet(0, 0, 1, 1.0, pitch, 10.0, 0, 1)
    c = np.array([0.0, 0.01, 0.02, 0.015])  # theta_pinion - theta_1: forward, then back (overrun)
    seated, memory = pawl_track(np.column_stack([c, np.zeros(4)]), ratchet, Pawl(True, 0.0, 0.0))
    np.testing.assert_array_equal(seated, [True, True, True, False])  # lifts where c falls below its tooth
    assert memory(2) == (0.02, 0.02)
    c = np.array([0.01, -0.5 * pitch, 0.2 * pitch, 0.6 * pitch])  # lifted at tooth 0.02: down half a pitch, up again
    seated, memory = pawl_track(np.column_stack([c, np.zeros(4)]), ratchet, Pawl(False, 0.02, 0.02))
    # teeth at 0.02 + j pitch; the first above the lowest point reached (-0.5 pitch) is 0.02 itself
    np.testing.assert_array_equal(seated, [False, False, True, True])
    assert memory(3) == (pytest.approx(0.02), -0.5 * pitch)


def test_a_chunk_runs_to_just_past_the_next_pinion_reversal():
    assert next_reversal_chunk(np.zeros((1, 2))) == 64  # too few states to tell
    assert next_reversal_chunk(np.array([[2.0, 1.0], [3.0, 2.0]])) == 512  # no pinion slows towards zero
    assert next_reversal_chunk(np.array([[100.0, 5.0], [99.0, 5.0]])) == int(99.0 * 1.1 + 4)  # 99 steps away
    assert next_reversal_chunk(np.array([[1.0, 5.0], [0.9, 5.0]])) == 16  # 9 steps away: at least 16


def test_a_backlash_meshs_damper_takes_the_share_of_the_step_its_teeth_touch():
    from inerter.multibody.switching import Contact, contact_share

    contact = Contact(0, np.array([1.0, -1.0]), 0.5e-3, 100.0)  # delta = q0 - q1, gap 1 mm
    q = np.array([[0.0, 0.0], [0.7e-3, 0.0], [0.4e-3, 0.0], [0.0, 0.7e-3], [0.6e-3, 0.0]])
    v = np.array([[0.0, 0.0], [0.0, 0.0], [0.2, 0.0], [0.0, 0.0], [-0.2, 0.0]])
    share = contact_share(contact, q, v, 1e-3)  # the step moves delta by 0.2 mm where v = 0.2
    assert share == pytest.approx([0.0, 1.0, 0.5, 1.0, 0.5])

"""The clutch locks of a multibody run (`inerter.multibody.locks`): their decisions on numbers
alone (no MuJoCo model), and the chunked run against deciding at every step."""

from __future__ import annotations

import numpy as np
import pytest

from inerter.multibody import locks
from inerter.constants import G
from inerter.hardware.design import design
from inerter.errors import NumericalError
from inerter.multibody.mjcf import GearMesh, Idealisation, choose_settings
from inerter.motions.pulses import RickerPulse, SinePulse
from inerter.multibody.engine import Multibody
from inerter.multibody.locks import LOCK_CHUNK_STEPS, LOCK_MAP_TOLERANCE, RELEASE_FLOOR, LockRules

FIG4 = SinePulse(0.5 * G, 0.5)


@pytest.mark.parametrize("gear_mesh", [GearMesh.RIGID, GearMesh.COMPLIANT])
def test_lock_chunks_of_rollout_give_the_states_and_switches_of_deciding_every_step(monkeypatch, gear_mesh):
    """The chunks between lock decisions (`LockStepper`) against the loop that decides
    at every step (LOCK_CHUNK_STEPS = 1): the same switches at the same steps, the same
    states to round-off (the compliant pair's mesh ringing switches a generator every 20 steps)."""
    hardware = design(1.0, 1.0, stages=3, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, pair=True, generator="idle")
    motion = RickerPulse(0.5 * G, 1.0, 1.0)
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh),
                           Idealisation.HARDWARE, gear_mesh=gear_mesh)
    n = int(round(1.6 / body.model.opt.timestep))
    chunked = body.step_with_harvest(motion, n)
    monkeypatch.setattr(locks, "LOCK_CHUNK_STEPS", 1)
    stepped = body.step_with_harvest(motion, n)
    for a, b in ((chunked[1].locks_on, stepped[1].locks_on), (chunked[1].generators_on, stepped[1].generators_on)):
        np.testing.assert_array_equal(a, b)
    assert np.sum(np.diff(stepped[1].locks_on.astype(int), axis=0) != 0) >= 4  # the locks did switch
    scale = np.max(np.abs(stepped[0]), axis=0)
    assert np.max(np.abs(chunked[0] - stepped[0]) / np.where(scale > 0.0, scale, 1.0)) < 1e-9


def test_a_lock_torque_map_that_misses_the_solved_torques_is_an_error(monkeypatch):
    """The chunks' affine map of the lock torques (exact for this linear mechanism) is
    checked at every decision: one that is off by 1e-4 of the torque scale stops the run."""
    hardware = design(1.0, 1.0, pair=True, generator="idle")
    body = Multibody.build(hardware, choose_settings(hardware, max_step=FIG4.max_step), Idealisation.HARDWARE)
    exact = locks.lock_torque_map
    offset = 1e-4 * body.lock_torque_scale(FIG4)

    def biased(*args):
        f = exact(*args)
        return lambda q, v, a: f(q, v, a) + offset

    monkeypatch.setattr(locks, "lock_torque_map", biased)
    with pytest.raises(NumericalError, match=r"departed from their affine map by 1\.00e-04 of their scale"):
        body.step_with_harvest(FIG4, int(round(2.5 / body.model.opt.timestep)))


RULES = LockRules(slip_floor=1e-3, torque_scale=1e4)  # release below -0.1 N m


def test_the_lock_with_the_most_negative_torque_below_the_floor_lets_go_first_and_a_held_one_never():
    assert RULES.release_below == -RELEASE_FLOOR * 1e4
    assert RULES.release([True, True, True], [-5.0, -7.0, 3.0], [False, False, False]) == (1, -7.0)
    assert RULES.release([True, False, True], [-5.0, -7.0, 3.0], [False, False, False]) == (0, -5.0)  # 1 is off
    assert RULES.release([True, True, True], [-5.0, -7.0, 3.0], [False, True, False]) == (0, -5.0)  # 1 is braked
    assert RULES.release([True, True], [-0.05, 2.0], [False, False]) == (-1, RULES.release_below)  # above the floor
    assert RULES.release([False, False], [-9.0, -9.0], [False, False])[0] == -1


def test_a_free_lock_takes_hold_only_where_its_slip_rises_above_the_floor_and_it_was_not_just_released():
    active, released = [False, False, False, True], [False, True, False, False]
    slip, before = [2e-3, 2e-3, 2e-3, 5e-3], [1e-3, 1e-3, 3e-3, 1e-3]
    # 0: rises above the floor; 1: released at this decision; 2: falling; 3: already on
    assert RULES.engage(active, released, slip, before) == [0]
    assert RULES.engage([False], [False], [0.5e-3], [-1.0]) == []  # rising, but below the floor


def test_a_chunk_is_cut_where_a_slip_rises_above_the_floor_a_torque_nears_the_release_floor_or_a_generator_switches():
    active = [True, False]
    torque = np.array([[50.0, 0.0], [1.0, 0.0], [-0.095, 0.0], [20.0, 0.0], [20.0, 0.0]])  # lock 0 (on)
    slip = np.array([[0.0, -1e-3], [0.0, 0.5e-3], [0.0, 0.9e-3], [0.0, 2e-3], [0.0, 1e-3]])  # lock 1 (free)
    rows = RULES.decision_rows(active, slip, [0.0, -2e-3], torque)
    # row 2: within LOCK_MAP_TOLERANCE of the release floor (-0.1 + 0.01 N m); row 3: rising above it
    assert (LOCK_MAP_TOLERANCE - RELEASE_FLOOR) * 1e4 == pytest.approx(-0.09)
    np.testing.assert_array_equal(rows, [False, False, True, True, False])
    generators = np.array([True, False, False, False, False])
    np.testing.assert_array_equal(RULES.decision_rows(active, slip, [0.0, -2e-3], torque, generators),
                                  [True, False, True, True, False])
    # with every lock off, a torque (the map's zeros) never cuts
    assert not RULES.decision_rows([False, False], np.zeros((3, 2)), [0.0, 0.0], np.full((3, 2), -1.0)).any()


def test_the_next_chunk_runs_to_just_past_the_next_crossing_and_at_most_twice_the_quiet_run():
    def chunk(**kwargs):
        args = dict(switched=False, done=10, quiet=1000, active=[True, False],
                    torque=np.array([[210.0, 0.0], [200.0, 0.0]]), slip=np.array([[0.0, -1.0], [0.0, -1.0]]),
                    speeds=np.zeros((2, 0)))
        return RULES.next_chunk(**{**args, **kwargs})

    assert chunk(switched=True, done=1) == 1  # switched after one step: decide the next at once
    assert chunk() == int(20 * 1.1 + 4)  # the torque falls by 10 a step from 200: crosses in 20 steps
    assert chunk(torque=np.array([[110.0, 0.0], [100.0, 0.0]])) == 16  # 10 steps away: at least 16
    assert chunk(quiet=3) == 2 * 3 + 16  # capped at twice the quiet run
    assert chunk(torque=np.array([[100.0, 0.0], [110.0, 0.0]])) == LOCK_CHUNK_STEPS  # nothing closing
    # a free lock's slip closing on the floor from below: 1 per step, 19.001 steps away
    assert chunk(slip=np.array([[0.0, -20.0], [0.0, -19.0]]), torque=np.array([[100.0, 0.0], [110.0, 0.0]])) \
        == int(19.001 * 1.1 + 4)

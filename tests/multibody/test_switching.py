"""How a run switches the hardware's idle generators, pawls and clutch locks (`inerter.multibody.switching`)."""

from __future__ import annotations

import numpy as np
import pytest

from inerter.multibody import switching
from inerter.constants import G
from inerter.hardware.design import design
from inerter.errors import NumericalError
from inerter.multibody.mjcf import GearMesh, Idealisation, choose_settings
from inerter.motions.records import RickerPulse, SinePulse
from inerter.multibody.engine import Multibody
from inerter.multibody.switching import Run

FIG4 = SinePulse(0.5 * G, 0.5)


@pytest.mark.parametrize("gear_mesh", [GearMesh.RIGID, GearMesh.COMPLIANT])
def test_lock_chunks_of_rollout_give_the_states_and_switches_of_deciding_every_step(monkeypatch, gear_mesh):
    """The chunks between lock decisions (`Run._step_locked`) against the loop that decides
    at every step (LOCK_CHUNK_STEPS = 1): the same switches at the same steps, the same
    states to round-off (the compliant pair's mesh ringing switches a generator every 20 steps)."""
    hardware = design(1.0, 1.0, stages=3, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, pair=True, generator="idle")
    motion = RickerPulse(0.5 * G, 1.0, 1.0)
    body = Multibody.build(hardware, choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh),
                           Idealisation.HARDWARE, gear_mesh=gear_mesh)
    n = int(round(1.6 / body.model.opt.timestep))
    chunked = body.step_with_harvest(motion, n)
    monkeypatch.setattr(switching, "LOCK_CHUNK_STEPS", 1)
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
    exact = Run._lock_torques
    offset = 1e-4 * body.lock_torque_scale(FIG4)

    def biased(self, *args):
        f = exact(self, *args)
        return lambda q, v, a: f(q, v, a) + offset

    monkeypatch.setattr(Run, "_lock_torques", biased)
    with pytest.raises(NumericalError, match=r"departed from their affine map by 1\.00e-04 of their scale"):
        body.step_with_harvest(FIG4, int(round(2.5 / body.model.opt.timestep)))

"""Tests of inerter.analysis.events: jumps of sampled histories, their pairing across two
engines, and the difference that counts a jump taken at different samples as one of time."""

from __future__ import annotations

import numpy as np

from inerter.analysis.events import find_jumps, pair_events, shifted_difference, state_changes

T = np.arange(0.0, 4.0, 0.005)  # 5 ms samples, as the engines' default output at T0 = 1 s
SINE = np.sin(2.0 * np.pi * T / 1.4)  # the engaged pair's period, 280 samples a cycle


def test_a_step_on_a_sine_is_found_at_the_first_sample_past_it():
    x = SINE + 0.05 * (np.arange(len(T)) >= 692)  # 5 % of the peak, at 3.46 s
    assert find_jumps(x).tolist() == [692]


def test_a_smooth_sine_has_no_jumps_even_at_20_samples_a_cycle():
    assert find_jumps(SINE).size == 0
    assert find_jumps(np.sin(2.0 * np.pi * T / 0.1)).size == 0


def test_a_kink_is_not_a_jump():
    # u' at an engagement: the slope changes at once, the value does not
    assert find_jumps(np.abs(T - 2.0012) + 0.1 * SINE).size == 0


def test_a_jump_with_a_sample_of_settling_after_it_is_one_jump_at_its_largest_change():
    x = SINE.copy()
    x[300:] += 0.3
    x[301:] += 0.01  # the multibody lock's settling in the next sample
    assert find_jumps(x).tolist() == [300]


def test_a_jump_smaller_than_the_floor_of_the_peak_is_not_one():
    x = SINE + 5e-3 * (np.arange(len(T)) >= 400)  # 0.5 % of the peak
    assert find_jumps(x).tolist() == [400]
    assert find_jumps(x, floor=1e-2).size == 0


def test_state_changes_are_the_first_samples_of_each_new_state():
    assert state_changes(np.array([1, 1, 0, 0, 1, 1, 1, 0])).tolist() == [2, 4, 7]


def test_events_pair_nearest_first_each_once_and_not_beyond_the_window():
    # 100 pairs with 101 (not 97, which is farther); 200 has no partner within 5 samples
    assert pair_events(np.array([100, 200, 300]), np.array([97, 101, 300, 210])) == [(0, 1), (2, 2)]
    assert pair_events(np.array([100]), np.array([])) == []


def test_a_step_taken_one_sample_later_is_no_value_difference_once_shifted():
    k = np.arange(len(T))
    reduced, multibody = SINE + 0.2 * (k >= 692), SINE + 0.2 * (k >= 693)  # the jump one sample later
    pointwise = np.abs(multibody - reduced)
    shifted = shifted_difference(multibody, reduced, [(693, 692)])
    assert np.max(pointwise) > 0.2
    # what is left is the sine's change over one sample, 2 pi / 280 of its peak at most
    assert np.max(shifted) < 2.0 * np.pi / 280
    assert np.array_equal(shifted[:690], pointwise[:690]) and np.array_equal(shifted[695:], pointwise[695:])


def test_a_step_two_samples_apart_is_also_shifted_away_sample_by_sample():
    k = np.arange(len(T))
    reduced, multibody = 0.2 * (k >= 692), 0.2 * (k >= 694)
    assert np.max(shifted_difference(multibody, reduced, [(694, 692)])) == 0.0
    assert np.max(shifted_difference(multibody, reduced, [])) == 0.2

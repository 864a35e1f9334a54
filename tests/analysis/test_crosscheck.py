"""Tests of inerter.analysis.crosscheck: the multibody model against the paper's equations, where
both describe the same physics (the paper's masses), and its convergence in the step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import CASES, MODELS
from inerter.analysis.crosscheck import CHANNELS, compare, convergence, explain
from inerter.hardware.files import load_hardware
from inerter.motions.specs import parse_motion
from inerter.multibody.mjcf import Idealisation, Integrator, choose_settings

RICKER = "ricker:ap=0.5g,Tp=0.5,t0=1.5"  # the pulse of issue 19's measurement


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


@pytest.fixture(scope="module")
def braked_pair():
    """The braked Fig. 4 pair under the Ricker pulse, to 4 s: past the engagement at 3.46 s."""
    return compare(load_hardware(MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml"), parse_motion(RICKER),
                   duration=4.0)


def test_the_engagement_near_3_46_s_is_an_event_of_both_engines_within_one_sample(braked_pair):
    for name in ("engaged", "total_acc", "frame_force"):
        events = braked_pair.events[name]
        reduced, multibody = next((r, m) for r, m in events.matched if abs(r.time - 3.46) < 0.01)
        assert abs(multibody.index - reduced.index) <= 1, name
        assert abs(multibody.time - reduced.time) <= braked_pair.sample * 1.001, name
    # the reduced model's located event (3.4598 s) lies before its sample at 3.46 s
    assert next(r for r, _ in braked_pair.events["engaged"].matched if abs(r.time - 3.46) < 0.01).time == \
        pytest.approx(3.46)


def test_every_clutch_change_pairs_across_the_engines_and_every_jump_is_at_an_engagement(braked_pair):
    engaged = braked_pair.events["engaged"]
    assert len(engaged.reduced) == len(engaged.multibody) == len(engaged.pairs) > 10
    assert np.max(np.abs(engaged.offsets)) <= 1  # to 4 s (2 samples from 5.6 s on)
    for reduced, _ in braked_pair.events["total_acc"].matched:
        assert any(abs(e.index - reduced.index) <= 1 and e.size > 0 for e in engaged.reduced)


def test_a_jump_taken_at_another_sample_leaves_the_shifted_difference_well_below_the_pointwise_one(braked_pair):
    assert braked_pair.difference["total_acc"] > 0.1  # the jump at 3.46 s, one sample apart
    assert braked_pair.difference_shifted["total_acc"] < 0.25 * braked_pair.difference["total_acc"]
    assert braked_pair.difference_shifted["frame_force"] < 0.25 * braked_pair.difference["frame_force"]
    # u has no jumps: nothing is shifted
    assert braked_pair.events["u"].pairs == ()
    assert braked_pair.difference_shifted["u"] == braked_pair.difference["u"]


def test_the_peaks_agree_at_the_same_samples_where_the_pointwise_difference_does_not(braked_pair):
    for c in CHANNELS:
        assert abs(braked_pair.peak_difference[c]) < 5e-3, c
        assert braked_pair.peak_time_multibody[c] == pytest.approx(braked_pair.peak_time_reduced[c], abs=1e-9), c


def test_while_every_clutch_is_free_the_multibody_f1_carries_the_clutch_pinions(braked_pair):
    # a solid pinion of mass m and radius rho on the rack reflects J / rho^2 = m / 2; the
    # clutch sits between it and gearwheel 1, so both pinions stay with the storey
    hardware = load_hardware(MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml")
    pinions = sum(chain.stages[0].pinion_mass / 2.0 for chain in hardware.chains)
    assert braked_pair.free_mass == pytest.approx(pinions, rel=1e-4)
    assert 5e-3 < braked_pair.free_force < 2e-2


def test_explain_calls_the_jumps_an_event_time_difference_and_says_what_remains(braked_pair):
    lines = {line.split(":")[0]: line for line in explain([braked_pair])}
    assert "event-time difference" in lines["total_acc"] and "each at a clutch engagement" in lines["total_acc"]
    assert "event-time difference" not in lines["u"]  # u has no jump to shift
    assert "kg x u''" in lines["clutches"]


def test_without_clutches_there_are_no_events_and_the_shifted_difference_is_the_pointwise_one():
    result = compare(load_hardware(MODELS / "fig4-single" / "fig4-single.toml"), parse_motion(RICKER), duration=3.0)
    assert set(result.events) == set(CHANNELS)  # no "engaged"
    for c in CHANNELS:
        assert result.events[c].reduced == result.events[c].multibody == (), c
        assert result.difference_shifted[c] == result.difference[c], c
    assert result.free_mass is None
    assert explain([result]) == []  # it agrees to 1e-5: nothing to explain


def test_with_rack_backlash_verify_says_how_long_the_engines_agree_and_that_the_peaks_do():
    import dataclasses as _dc

    from inerter.analysis.crosscheck import compare as _compare, explain as _explain
    from inerter.hardware.files import load_hardware as _load
    from inerter.motions.specs import parse_motion as _parse
    from inerter.multibody.mjcf import Idealisation as _Ideal

    hardware = _load("models/fig4-single/fig4-single.toml")
    chain = hardware.chains[0]
    stages = (_dc.replace(chain.stages[0], backlash=5e-4, bearing_drag=200.0), chain.stages[1])
    hardware = _dc.replace(hardware, chains=(_dc.replace(chain, stages=stages),))
    row = _compare(hardware, _parse("ricker:ap=0.3g,Tp=0.5,t0=1.0"), idealisation=_Ideal.HARDWARE, duration=1.6)
    assert row.first_contact is not None and row.first_contact < 1.0
    assert row.agreement_time["u"] > 1.59 and row.difference["u"] < 5e-3  # u agrees throughout
    assert abs(row.peak_difference["u"]) < 1e-4 and abs(row.peak_difference["frame_force"]) < 1e-3
    sentences = _explain([row])
    assert any("past the first impact" in s and s.startswith("frame_force") for s in sentences)


@pytest.mark.slow
def test_three_set_ups_with_rack_backlash_agree_to_1e_3_of_the_peak_in_u_and_f1_while_the_motion_lasts():
    # the rows of the documentation's backlash table, which this test checks against its page
    from conftest import ROOT
    from tools import doc_tables

    rows = doc_tables.backlash_agreement()
    agreeing = [label for label, _, f in rows if f["u"] < 1e-3 and f["F1"] < 1e-3]
    assert len(agreeing) >= 3, agreeing
    assert all(abs(f["u_peak"]) < 1e-3 for _, _, f in rows)  # the peaks agree in every set-up, the record's too
    page = doc_tables.blocks((ROOT / "docs/real-gear-train.md").read_text(encoding="utf-8"))["backlash-crosscheck"]
    assert doc_tables.backlash_crosscheck_table(ROOT).rstrip("\n") + "\n" == page, "run `inerter tables backlash-crosscheck`"

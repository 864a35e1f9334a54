"""Tests of inerter.paper.findings: the paper's claims judged on the spectra of Figs. 6 and 8."""

import numpy as np

from conftest import PAPER_RATIOS
from inerter.io.tables import read_table
from inerter.paper import figures
from inerter.paper.findings import Finding, Verdict, _last_below, _share, findings, format_findings, write_findings


def test_fig6_findings_of_the_paper_hold(fig6):
    rows = findings(fig6[1])
    verdicts = {r.claim: r.verdict for r in rows}
    for claim, verdict in verdicts.items():
        if "suppresses Sa" in claim:
            # "(say 1.5 < T0/Tp < 3)": for sigma = 1 the inerter's Sa rises above the
            # dampers' before T0/Tp = 3, so the claim holds over part of that band.
            assert verdict in (Verdict.YES, Verdict.PARTLY), claim
        else:
            assert verdict is Verdict.YES, claim


def test_without_fig8_the_findings_rest_on_the_ten_claims_of_fig6(fig6):
    rows = findings(fig6[1])
    assert len(rows) == 10 and all(r.claim.startswith("Fig 6") for r in rows)
    assert [r.claim for r in rows if "sigma=0.5" in r.claim] == [
        "Fig 6: sigma=0.5 suppresses Sd for T0/Tp > 1.5", "Fig 6: sigma=0.5 suppresses Sa for 1.5 < T0/Tp < 3",
        "Fig 6 right: the pair (sigma=0.5) lowers Sd for most of the spectrum",
        "Fig 6 right: the pair (sigma=0.5) lowers F1 only up to T0/Tp = 2"]


def test_fig8_findings_judge_every_frame_and_the_softest_suppresses_least(fig6, fig8):
    rows = [r for r in findings(fig6[1], fig8_spectra=fig8[1]) if r.claim.startswith("Fig 8")]
    assert [r.claim for r in rows[:3]] == [f"Fig 8: lambda/T0 = {lam:g} suppresses Sa for 1.5 < T0/Tp < 3"
                                           for lam in (0.01, 0.02, 0.04)]
    assert all("zeta = 0.02" in r.measured and "sigma = 0.5 and 1" in r.measured for r in rows[:3])
    only_stiff = rows[3]
    assert only_stiff.claim == "Fig 8: that suppression holds only for stiff frames (lambda/T0 <= 0.02)"
    assert only_stiff.measured.startswith("share of the band suppressed at lambda/T0 = 0.01, 0.02, 0.04: ")
    assert only_stiff.verdict is Verdict.YES


def test_findings_judge_the_sigmas_the_spectra_were_computed_for(tmp_path):
    spectra = figures.fig6(tmp_path, PAPER_RATIOS, sigmas=(1.0, 2.0))
    claims = [r.claim for r in findings(spectra)]
    assert "Fig 6: sigma=2 suppresses Sd for T0/Tp > 1.5" in claims
    assert "Fig 6 right: the pair (sigma=2) lowers F1 only up to T0/Tp = 2" in claims
    assert not [c for c in claims if "sigma=0.5" in c]


def test_a_share_is_yes_on_the_whole_band_partly_on_half_and_no_below():
    assert _share(np.ones(5, bool)) is Verdict.YES
    assert _share(np.array([True, True, False, False])) is Verdict.PARTLY
    assert _share(np.array([True, False, False])) is Verdict.NO
    assert Finding("c", "m", Verdict.YES).holds and not Finding("c", "m", Verdict.PARTLY).holds


def test_last_below_is_where_an_unbroken_run_from_the_first_ratio_ends():
    ratios = np.array([1.5, 2.0, 2.5, 3.0])
    assert _last_below(ratios, np.array([True, True, False, True])) == "2.00"
    assert _last_below(ratios, np.ones(4, bool)) == "3.00"
    assert _last_below(ratios, np.array([False, True, True, True])) == "none"


def test_the_table_and_the_csv_give_every_claim_its_verdict_and_measure(fig6, tmp_path):
    rows = findings(fig6[1])
    text = format_findings(rows).splitlines()
    assert text[0].split() == ["finding", "of", "the", "paper", "holds", "measured"] and len(text) == 2 + len(rows)
    for line, row in zip(text[2:], rows):
        assert line.startswith(row.claim) and f"  {row.verdict.value}" in line and line.endswith(row.measured)
    write_findings(tmp_path / "findings.csv", rows)
    table = read_table(tmp_path / "findings.csv")
    assert table.columns["claim"] == [r.claim for r in rows]
    assert table.columns["holds"] == [r.verdict.value for r in rows]
    assert table.columns["measured"] == [r.measured for r in rows]


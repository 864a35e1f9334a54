"""Tests of inerter.paper.figures and inerter.paper.findings, on a coarse grid of T0/Tp."""

import numpy as np
import pytest

from inerter.paper import figures
from inerter.paper.findings import Verdict, findings
from inerter.io import read_table
from inerter.paper.reproduce import fig5_pacoima
from inerter.pulsefit import PulseKind


@pytest.fixture(scope="module")
def fig6(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig6")
    return out, figures.fig6(out, np.linspace(0.25, 6.0, 24), jobs=2)


@pytest.fixture(scope="module")
def fig8(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig8")
    return out, figures.fig8(out, np.linspace(0.25, 6.0, 24), jobs=2, pair=False)


def test_fig6_writes_png_and_csv_with_every_curve(fig6):
    out, spectra = fig6
    assert (out / "fig6.png").stat().st_size > 10_000
    table = read_table(out / "fig6.csv")
    assert len(table.columns) == 1 + 3 * len(spectra) and list(table.columns)[0] == "T0/Tp"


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


def test_fig8_stiff_frames_suppress_acceleration_more_than_flexible(fig8):
    spectra = fig8[1]
    bare = spectra["bare"]
    band = (bare.period_ratio > 1.5) & (bare.period_ratio < 3.0)
    share = {lam: np.mean(spectra[f"single_sigma1_lambda{lam:g}"].peak_total_acc[band] < bare.peak_total_acc[band])
             for lam in figures.LAMBDA_RATIOS}
    assert share[0.01] >= share[0.02] > share[0.04]


def test_fig4_pair_force_opposes_velocity_and_single_drives(tmp_path):
    responses = figures.fig4(tmp_path)
    single, pair = responses["single"], responses["pair"]
    assert np.max(-single.frame_force * single.v) > 0  # the single inerter drives the storey at times
    assert np.max(-pair.frame_force * pair.v) <= 1e-9 * np.max(np.abs(pair.frame_force * pair.v))
    assert (tmp_path / "fig4.png").exists() and (tmp_path / "fig4.csv").exists()
    # Fig. 4 right decays: the pair's late motion is smaller than the single inerter's.
    late = single.t > 3.0
    assert np.max(np.abs(pair.u[late])) < 0.5 * np.max(np.abs(single.u[late]))


def test_fig6_hardware_idle_generators_match_the_idealisation_and_the_others_depart(tmp_path):
    ratios = np.array([1.0, 2.0, 3.0, 5.0])
    spectra = figures.fig6_hardware(tmp_path, ratios, jobs=2)
    assert (tmp_path / "fig6_hardware.png").exists() and (tmp_path / "fig6_hardware.csv").exists()
    ideal = spectra["idealisation"]
    idle, none, always = spectra["hardware_idle"], spectra["hardware_none"], spectra["hardware_always"]
    up_to_3 = ratios <= 3.0
    np.testing.assert_allclose(idle.peak_u[up_to_3], ideal.peak_u[up_to_3], rtol=1e-2)
    # Unbraked chains never re-engage after the first lock: more displacement for long periods.
    assert np.all(none.peak_u[ratios >= 3.0] > 1.1 * ideal.peak_u[ratios >= 3.0])
    # Generators always on are a large viscous damper: less displacement, more acceleration.
    assert np.all(always.peak_u < ideal.peak_u) and np.all(always.peak_total_acc[ratios >= 2.0] > ideal.peak_total_acc[ratios >= 2.0])


def test_fig5_writes_png_and_csv_with_one_row_per_record(tmp_path):
    fits = fig5_pacoima(tmp_path)
    records = ["Pacoima Dam fault normal (antisymmetric)", "Pacoima Dam fault normal (symmetric)"]
    assert list(fits) == records
    assert fits[records[0]].kind is PulseKind.RICKER_ANTI and fits[records[1]].kind is PulseKind.RICKER
    assert (tmp_path / "fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = read_table(tmp_path / "fig5.csv")
    assert table.units["ap"] == "m/s^2" and table.units["Tp"] == "s" and table.units["t0"] == "s"
    assert table.columns["record"] == list(records)
    for k, name in enumerate(table.columns["record"]):
        fit = fits[name]
        assert table.columns["kind"][k] == fit.kind.value and table.columns["polarity"][k] == fit.polarity
        for key in ("ap", "Tp", "t0", "residual"):
            assert table.columns[key][k] == getattr(fit, key)  # to the bit
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.slow
def test_an_interrupted_paper_run_is_marked_incomplete_and_a_rerun_redoes_only_what_is_missing(tmp_path, monkeypatch):
    import json

    from inerter.paper import reproduce as paper

    calls = []
    real_fig6 = figures.fig6

    def interrupted(*args, **kwargs):
        calls.append("fig6")
        raise KeyboardInterrupt

    monkeypatch.setattr(paper.figures, "fig6", interrupted)
    with pytest.raises(KeyboardInterrupt):
        paper.reproduce(tmp_path, points=8, jobs=1, fig8=False, log=lambda line: None)
    manifest = json.loads((tmp_path / paper.MANIFEST).read_text())
    assert manifest["complete"] is False and list(manifest["steps"]) == ["fig4", "fig5"]

    def counted(name, real):
        def run(*args, **kwargs):
            calls.append(name)
            return real(*args, **kwargs)
        return run

    monkeypatch.setattr(paper.figures, "fig6", counted("fig6", real_fig6))
    monkeypatch.setattr(paper.figures, "fig4", counted("fig4", figures.fig4))
    monkeypatch.setattr(paper, "fig5_pacoima", counted("fig5", paper.fig5_pacoima))
    lines = []
    rows = paper.reproduce(tmp_path, points=8, jobs=1, fig8=False, log=lines.append)
    assert calls == ["fig6", "fig6"]  # fig4 and fig5 were not redone
    assert any("Resuming" in line for line in lines)
    assert any("rest on Fig. 6 alone" in line for line in lines)
    manifest = json.loads((tmp_path / paper.MANIFEST).read_text())
    assert manifest["complete"] is True and {"fig4", "fig5", "fig6", "fig6_hardware"} <= set(manifest["steps"])
    assert rows and (tmp_path / "findings.csv").is_file()
    calls.clear()
    paper.reproduce(tmp_path, points=8, jobs=1, fig8=False, log=lambda line: None)
    assert calls == ["fig4", "fig5", "fig6"]  # after a complete run, a rerun computes everything again

"""Tests of inerter.paper.reproduce: `inerter paper`'s steps, their set-ups, and resuming."""

import json
import types

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from conftest import DATA
from inerter.io.tables import read_table
from inerter.motions.records import load_at2
from inerter.paper import figures
from inerter.paper import reproduce as paper
from inerter.analysis.pulsefit import SAN_FERNANDO_1971_FAULT_NORMAL_DEG, PulseKind, fit_pulse


def test_fig5_fits_both_wavelets_to_pacoima_dam_rotated_to_the_fault_normal(tmp_path):
    fits = paper.fig5_pacoima(tmp_path)
    records = ["Pacoima Dam fault normal (antisymmetric)", "Pacoima Dam fault normal (symmetric)"]
    assert list(fits) == records
    assert fits[records[0]].kind is PulseKind.RICKER_ANTI and fits[records[1]].kind is PulseKind.RICKER
    both = "RSN77_SFERN_PUL164-hor1.AT2+RSN77_SFERN_PUL254-hor2.AT2"
    assert {f.record for f in fits.values()} == {f"{both}@{SAN_FERNANDO_1971_FAULT_NORMAL_DEG:g}deg"}  # 203 deg
    assert 0.8 < fits[records[0]].Tp < 2.0  # the near-fault pulse (tests/analysis/test_pulsefit.py)
    assert (tmp_path / "fig5.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert read_table(tmp_path / "fig5.csv").columns["record"] == records


def test_fig5_rotates_to_the_azimuth_it_is_given(tmp_path):
    fits = paper.fig5_pacoima(tmp_path, azimuth_deg=164.0)
    assert {f.record for f in fits.values()} == {"RSN77_SFERN_PUL164-hor1.AT2+RSN77_SFERN_PUL254-hor2.AT2@164deg"}
    # rotated to its own azimuth, the 164-deg component is itself: the same fit
    direct = fit_pulse(load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2"), PulseKind.RICKER_ANTI)
    rotated = fits["Pacoima Dam fault normal (antisymmetric)"]
    assert (rotated.ap, rotated.Tp, rotated.t0) == pytest.approx((direct.ap, direct.Tp, direct.t0), rel=1e-9)


def test_fig4_recordings_hold_the_single_chain_and_the_idle_pair_for_the_duration(tmp_path):
    paths = paper.fig4_recordings(tmp_path, duration=0.5)
    assert [p.name for p in paths] == ["fig4-single.rrd", "fig4-pair-idle.rrd"]
    for path in paths:
        assert path.read_bytes()[:4] == b"RRF2"  # a Rerun recording
        times = [chunk.to_record_batch().column("sim_time").cast(pa.int64()).to_numpy().max() * 1e-9
                 for chunk in RrdReader(str(path)).stream() if "sim_time" in chunk.to_record_batch().schema.names]
        assert 0.45 < max(times) <= 0.5


def _stubs(monkeypatch, fig6_spectra):
    """Every step of `reproduce` replaced by a stub that records its ratios [-] and returns
    data the findings can read (Fig. 6's spectra from the fixture)."""
    seen = {}

    def step(name, result):
        def run(out, ratios=None, **kwargs):
            seen[name] = None if ratios is None else np.asarray(ratios)
            out.mkdir(parents=True, exist_ok=True)
            (out / f"{name}.png").write_bytes(b"")
            (out / f"{name}.csv").write_text("")
            return result
        return run

    fit = types.SimpleNamespace(Tp=1.3, ap=5.0)
    monkeypatch.setattr(paper.figures, "fig4", step("fig4", {}))
    monkeypatch.setattr(paper, "fig5_pacoima", step("fig5", {"Pacoima Dam fault normal (antisymmetric)": fit}))
    monkeypatch.setattr(paper.figures, "fig6", step("fig6", fig6_spectra))
    monkeypatch.setattr(paper.figures, "fig8", step("fig8", None))
    monkeypatch.setattr(paper.figures, "fig6_hardware", step("fig6_hardware", {}))
    return seen


def test_reproduce_runs_each_spectrum_on_points_ratios_in_the_range_and_every_other_for_the_multibody(
        tmp_path, monkeypatch, fig6):
    seen = _stubs(monkeypatch, fig6[1])
    lines = []
    rows = paper.reproduce(tmp_path, points=7, fig8=False, log=lines.append)
    np.testing.assert_array_equal(seen["fig6"], np.linspace(0.1, 6.0, 7))  # Figs. 6 and 8 plot T0/Tp from 0.1 to 6
    np.testing.assert_array_equal(seen["fig6_hardware"], np.linspace(0.1, 6.0, 7)[::2])
    assert "fig8" not in seen and any("rest on Fig. 6 alone" in line for line in lines)
    assert [r.claim for r in rows] == read_table(tmp_path / "findings.csv").columns["claim"]
    manifest = json.loads((tmp_path / paper.MANIFEST).read_text())
    assert manifest["complete"] is True and manifest["settings"] == {"points": 7, "fig8": False, "recordings": None}

    seen.clear()
    paper.reproduce(tmp_path / "other", points=5, ratio_range=(0.5, 4.0), log=lambda line: None)
    np.testing.assert_array_equal(seen["fig6"], np.linspace(0.5, 4.0, 5))
    np.testing.assert_array_equal(seen["fig8"], np.linspace(0.5, 4.0, 5))
    settings = json.loads((tmp_path / "other" / paper.MANIFEST).read_text())["settings"]
    assert settings["ratio_range"] == [0.5, 4.0]  # a resumed run must have been started on the same ratios


@pytest.mark.slow
def test_an_interrupted_paper_run_is_marked_incomplete_and_a_rerun_redoes_only_what_is_missing(tmp_path, monkeypatch):
    # 4 points, the fewest the findings accept: what is checked is the resumption, not the spectra
    calls = []
    real_fig6 = figures.fig6

    def interrupted(*args, **kwargs):
        calls.append("fig6")
        raise KeyboardInterrupt

    monkeypatch.setattr(paper.figures, "fig6", interrupted)
    with pytest.raises(KeyboardInterrupt):
        paper.reproduce(tmp_path, points=4, jobs=1, fig8=False, log=lambda line: None)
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
    rows = paper.reproduce(tmp_path, points=4, jobs=1, fig8=False, log=lines.append)
    assert calls == ["fig6", "fig6"]  # fig4 and fig5 were not redone
    assert any("Resuming" in line for line in lines)
    assert any("rest on Fig. 6 alone" in line for line in lines)
    manifest = json.loads((tmp_path / paper.MANIFEST).read_text())
    assert manifest["complete"] is True and {"fig4", "fig5", "fig6", "fig6_hardware"} <= set(manifest["steps"])
    assert rows and (tmp_path / "findings.csv").is_file()
    calls.clear()

    def hardware_interrupted(*args, **kwargs):  # stops the rerun once it has redone the rest
        calls.append("fig6_hardware")
        raise KeyboardInterrupt

    monkeypatch.setattr(paper.figures, "fig6_hardware", hardware_interrupted)
    with pytest.raises(KeyboardInterrupt):
        paper.reproduce(tmp_path, points=4, jobs=1, fig8=False, log=lambda line: None)
    assert calls == ["fig4", "fig5", "fig6", "fig6_hardware"]  # after a complete run, a rerun computes everything again


@pytest.mark.parametrize("points", [2, 3])
def test_too_few_points_for_the_findings_band_are_refused_before_any_work(points, tmp_path):
    from inerter.errors import InputError
    from inerter.paper.reproduce import reproduce

    with pytest.raises(InputError, match=r"points = \d: no T0/Tp .* 1.5 < T0/Tp < 3.* points >= 4"):
        reproduce(tmp_path / "out", points=points, fig8=False, log=lambda line: None)
    assert not (tmp_path / "out").exists()

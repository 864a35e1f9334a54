"""Tests of inerter.paper.figures: each figure's data, PNG and CSV, and its set-up as parameters."""

import numpy as np
import pytest

from inerter.constants import G
from inerter.errors import InputError
from inerter.io.tables import read_table
from inerter.motions.records import Record
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse, SinePulse
from inerter.paper import figures
from inerter.analysis.pulsefit import PulseKind
from inerter.reduced.equations import ReducedModel

PNG = b"\x89PNG\r\n\x1a\n"


def test_fig6_writes_png_and_csv_with_every_curve(fig6):
    out, spectra = fig6
    assert (out / "fig6.png").stat().st_size > 10_000
    table = read_table(out / "fig6.csv")
    assert len(table.columns) == 1 + 3 * len(spectra) and list(table.columns)[0] == "T0/Tp"


def test_fig6_computes_the_papers_inerters_pairs_and_dampers_by_default(fig6):
    # Fig. 6: sigma = 0.5 and 1 (single chain and pair) against zeta_d = 0.1, 0.2, 0.3 (eq 28)
    spectra = fig6[1]
    assert list(spectra) == ["bare", "single_sigma0.5", "pair_sigma0.5", "single_sigma1", "pair_sigma1",
                             "damper_zeta0.1", "damper_zeta0.2", "damper_zeta0.3"]
    assert [spectra[k].family.zeta_d for k in spectra if k.startswith("damper")] == [0.1, 0.2, 0.3]
    assert all(s.family.lambda_ratio is None and s.family.zeta == 0.0 for s in spectra.values())  # rigid, undamped
    assert all(s.pulse == "ricker" and s.ap == pytest.approx(0.5 * G) for s in spectra.values())


def test_fig6_takes_other_sigmas_dampers_and_pulse(tmp_path):
    ratios = np.array([1.0, 2.0])
    spectra = figures.fig6(tmp_path, ratios, sigmas=(2.0,), damper_zetas=(0.5,), ap=0.2 * G, Tp=0.4)
    assert list(spectra) == ["bare", "single_sigma2", "pair_sigma2", "damper_zeta0.5"]
    assert spectra["single_sigma2"].family.sigma == 2.0 and spectra["damper_zeta0.5"].family.zeta_d == 0.5
    assert spectra["bare"].ap == 0.2 * G and spectra["bare"].Tp == 0.4
    # the normalised spectrum of a linear model does not depend on the pulse's scale
    again = figures.fig6(tmp_path, ratios, sigmas=(2.0,), damper_zetas=(0.5,))
    for key in spectra:
        np.testing.assert_allclose(spectra[key].normalized()["peak_u/(ap(Tp/2pi)^2)"],
                                   again[key].normalized()["peak_u/(ap(Tp/2pi)^2)"], rtol=1e-6, err_msg=key)


def test_fig8_stiff_frames_suppress_acceleration_more_than_flexible(fig8):
    spectra = fig8[1]
    bare = spectra["bare"]
    band = (bare.period_ratio > 1.5) & (bare.period_ratio < 3.0)
    share = {lam: np.mean(spectra[f"single_sigma1_lambda{lam:g}"].peak_total_acc[band] < bare.peak_total_acc[band])
             for lam in (0.01, 0.02, 0.04)}  # Fig. 8's frames
    assert share[0.01] >= share[0.02] > share[0.04]


def test_fig8_sets_up_the_papers_frames_and_maxwell_dampers_by_default(fig8):
    # Fig. 8: zeta = 0.02, tau_f/T0 = 0.01, lambda/T0 = 0.01, 0.02, 0.04; dampers zeta_d = 0.1, 0.3
    # on the frame of sigma = 1 at lambda/T0 = 0.02 (eq 46)
    spectra = fig8[1]
    singles = [s.family for k, s in spectra.items() if k.startswith("single")]
    assert sorted({(f.sigma, f.lambda_ratio) for f in singles}) == [(s, lam) for s in (0.5, 1.0)
                                                                    for lam in (0.01, 0.02, 0.04)]
    assert all(f.zeta == 0.02 and f.tau_ratio == 0.01 for f in singles)
    dampers = [s.family for k, s in spectra.items() if k.startswith("maxwell")]
    assert [(f.model, f.zeta_d, f.frame_sigma, f.lambda_ratio) for f in dampers] == [
        (ReducedModel.MAXWELL, 0.1, 1.0, 0.02), (ReducedModel.MAXWELL, 0.3, 1.0, 0.02)]
    assert not [k for k in spectra if k.startswith("pair")]  # pair=False leaves the right panel out


def test_fig8_takes_other_frames_and_damping(tmp_path):
    spectra = figures.fig8(tmp_path, np.array([2.0]), pair=True, sigmas=(1.0,), lambda_ratios=(0.03,), zeta=0.05,
                           tau_ratio=0.002, damper_zetas=(0.2,), damper_lambda_ratio=0.03, damper_frame_sigma=1.0)
    assert list(spectra) == ["bare", "single_sigma1_lambda0.03", "pair_sigma1_lambda0.03", "maxwell_zeta0.2"]
    assert all(s.family.zeta == 0.05 for s in spectra.values())
    assert spectra["pair_sigma1_lambda0.03"].family.tau_ratio == 0.002
    assert spectra["bare"].family.label == "bare storey, zeta=0.05"
    assert spectra["maxwell_zeta0.2"].family.label == "damper zeta_d=0.2 (frame of sigma=1, lambda/T0=0.03)"


@pytest.fixture(scope="module")
def fig4(tmp_path_factory):
    """(folder, responses) of `figures.fig4` with the paper's set-up."""
    out = tmp_path_factory.mktemp("fig4")
    return out, figures.fig4(out)


def test_fig4_pair_force_opposes_velocity_and_single_drives(fig4):
    out, responses = fig4
    single, pair = responses["single"], responses["pair"]
    assert np.max(-single.frame_force * single.v) > 0  # the single inerter drives the storey at times
    assert np.max(-pair.frame_force * pair.v) <= 1e-9 * np.max(np.abs(pair.frame_force * pair.v))
    assert (out / "fig4.png").read_bytes()[:8] == PNG and (out / "fig4.csv").exists()
    # Fig. 4 right decays: the pair's late motion is smaller than the single inerter's.
    late = single.t > 3.0
    assert np.max(np.abs(pair.u[late])) < 0.5 * np.max(np.abs(single.u[late]))


def test_fig4_is_the_papers_set_up_by_default_and_takes_another(fig4, tmp_path):
    # Fig. 4: T0 = 1.0 s, sigma = 1, one-sine pulse ap = 0.5 g, Tp = 0.5 s, 0-4 s
    paper = fig4[1]["pair"]
    assert paper.hardware.T0 == pytest.approx(1.0) and paper.hardware.sigma == pytest.approx(1.0)
    assert paper.t[-1] == pytest.approx(4.0) and np.max(np.abs(paper.ag)) == pytest.approx(0.5 * G, rel=1e-6)
    assert paper.motion == SinePulse(0.5 * G, 0.5).label
    other = figures.fig4(tmp_path, period=2.0, sigma=0.5, ap=0.3 * G, Tp=0.8, duration=3.0, dt=4e-3, mass=2.5e4)
    for r in other.values():
        assert r.hardware.T0 == pytest.approx(2.0) and r.hardware.sigma == pytest.approx(0.5)
        assert r.hardware.storey.mass == 2.5e4 and r.t[1] == 4e-3 and r.t[-1] == pytest.approx(3.0)
        assert r.motion == SinePulse(0.3 * G, 0.8).label
    assert read_table(tmp_path / "fig4.csv").comments[0] == "Fig. 4 time histories; storey m = 2.5e4 kg"


@pytest.mark.slow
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


# ------------------------------------------------------------------ Fig. 5

def _two_pulses() -> dict:
    """Two made-up records, each one wavelet of known ap, Tp and t0 (no noise)."""
    t = 0.01 * np.arange(1001)
    anti = Record("anti", 0.01, -AntisymmetricRickerPulse(0.4 * G, 1.2, 4.0).acceleration(t))
    sym = Record("sym", 0.01, RickerPulse(0.3 * G, 0.7, 3.0).acceleration(t))
    return {"antisymmetric": (anti, PulseKind.RICKER_ANTI), "symmetric": (sym, "ricker")}


def test_fig5_fits_each_record_and_writes_one_csv_row_per_record_to_the_bit(tmp_path):
    fits = figures.fig5(tmp_path, _two_pulses())
    assert list(fits) == ["antisymmetric", "symmetric"]
    anti, sym = fits["antisymmetric"], fits["symmetric"]
    assert (anti.kind, anti.polarity, sym.kind, sym.polarity) == (PulseKind.RICKER_ANTI, -1, PulseKind.RICKER, 1)
    assert (anti.ap, anti.Tp, anti.t0) == pytest.approx((0.4 * G, 1.2, 4.0), rel=1e-6)
    assert (sym.ap, sym.Tp, sym.t0) == pytest.approx((0.3 * G, 0.7, 3.0), rel=1e-6)
    assert (tmp_path / "fig5.png").read_bytes()[:8] == PNG
    table = read_table(tmp_path / "fig5.csv")
    assert table.units["ap"] == "m/s^2" and table.units["Tp"] == "s" and table.units["t0"] == "s"
    assert table.columns["record"] == list(fits)
    for k, fit in enumerate(fits.values()):
        assert table.columns["kind"][k] == fit.kind.value and table.columns["polarity"][k] == fit.polarity
        for key in ("ap", "Tp", "t0", "residual"):
            assert table.columns[key][k] == getattr(fit, key)  # to the bit
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.mark.parametrize("records, pattern", [({}, "non-empty dict"), ([1, 2], "non-empty dict"),
                                              ({"x": "not a pair"}, r"records\['x'\]: expected a pair")])
def test_fig5_refuses_records_that_are_not_named_pairs_of_record_and_kind(tmp_path, records, pattern):
    with pytest.raises(InputError, match=pattern):
        figures.fig5(tmp_path, records)
    assert not list(tmp_path.iterdir())

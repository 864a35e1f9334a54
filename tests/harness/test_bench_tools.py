"""The third-party response-spectrum tools of `tools.bench_tools` against PEER's spectra.

Reference: PEER NGA-West2 published spectra of RSN8883 (2008 Chino Hills, Anaheim - Lakeview &
Riverdale; h1 = the 360 file, h2 = the 90 file, 16396 samples at dt = 0.005 s), 5 %-damped
PSA per component and RotD50 at 2 % and 5 %, in g, periods 0.01-20 s. Compared for
T >= 0.05 s (10 dt); below that PEER's processing resamples the record. The tolerances are
round numbers above the errors measured with eqsig 1.2.17, pyRotd 0.6.1 and dvars 0.1.6.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from conftest import DATA
from tools import bench_tools
from inerter.constants import G
from inerter.motions.records import Record, load_at2

PUBLISHED = DATA / "peer_published_RSN8883.json"  # committed, with its source in tests/data/README.md
MIN_PERIOD = 0.05


@pytest.fixture(scope="module")
def peer() -> dict:
    """PEER's periods (>= 0.05 s), component records and spectra (converted to m/s^2)."""
    data = json.loads(PUBLISHED.read_text())
    periods = np.array(data["period_s"])
    keep = periods >= MIN_PERIOD
    records = {c: load_at2(DATA / name) for c, name in data["components"].items()}
    spectra = {
        spec["damping"]: {
            key: np.array(values)[keep] * G
            for key, values in spec.items()
            if key != "damping"
        }
        for spec in data["spectra"]
    }
    return {"periods": periods[keep], "records": records, "spectra": spectra}


def _relative_error(computed: np.ndarray, published: np.ndarray) -> np.ndarray:
    return computed / published - 1.0


@pytest.mark.parametrize("component", ["h1", "h2"])
def test_eqsig_psa_is_at_most_1_5_percent_above_peer_and_never_below(peer, component):
    """eqsig resamples the record (linearly, 2x here), so its peaks include points between
    samples: measured +0.94 % (h1, T = 0.07 s) and +1.17 % (h2, T = 0.065 s) above PEER's
    sample peaks, and never more than 1.5e-5 below."""
    err = _relative_error(
        bench_tools.eqsig_psa(peer["records"][component], peer["periods"], 0.05),
        peer["spectra"][0.05][component],
    )
    assert np.max(err) < 0.015
    assert np.min(err) > -1e-4


@pytest.mark.parametrize("component", ["h1", "h2"])
def test_pyrotd_psa_matches_peer_within_3_percent(peer, component):
    """pyrotd works in the frequency domain without zero padding (circular response): measured
    max error 1.26 % (h1, T = 9.5 s) and 2.56 % (h2, T = 20 s), at the long periods."""
    err = _relative_error(
        bench_tools.pyrotd_psa(peer["records"][component], peer["periods"], 0.05),
        peer["spectra"][0.05][component],
    )
    assert np.max(np.abs(err)) < 0.03


@pytest.mark.parametrize("component", ["h1", "h2"])
def test_zero_padding_brings_pyrotd_within_1_5_percent_of_peer(peer, component):
    """Zero padded, pyrotd's long-period wrap-around goes: measured max error 0.68 % (h1) and
    1.20 % (h2), both now at T = 0.05 s (band-limited against piecewise-linear input), and
    1.6e-4 for T >= 1 s."""
    err = _relative_error(
        bench_tools.pyrotd_psa(
            peer["records"][component], peer["periods"], 0.05, zero_pad=True
        ),
        peer["spectra"][0.05][component],
    )
    assert np.max(np.abs(err)) < 0.015
    assert np.max(np.abs(err[peer["periods"] >= 1.0])) < 5e-4


@pytest.mark.parametrize("component", ["h1", "h2"])
def test_dvars_psa_matches_peer_within_2e_4(peer, component):
    """dvars (C Nigam-Jennings, peaks at the samples) is PEER's method: measured max error
    3.6e-5 (h1) and 8.1e-5 (h2), the published digits (0.00023846 g at 20 s)."""
    err = _relative_error(
        bench_tools.dvars_psa(peer["records"][component], peer["periods"], 0.05),
        peer["spectra"][0.05][component],
    )
    assert np.max(np.abs(err)) < 2e-4


@pytest.mark.parametrize(
    ("zeta", "tolerance"),
    [(0.05, 0.02), (0.02, 0.10)],
)
def test_pyrotd_rotd50_matches_peer(peer, zeta, tolerance):
    """RotD50 from pyrotd, unpadded: measured max error 1.23 % at 5 % (T = 9 s) and 8.7 % at
    2 % (T = 6.5 s): lightly damped long-period responses wrap around the unpadded record.
    RotD100 is never below RotD50."""
    rotd = bench_tools.pyrotd_rotd(
        peer["records"]["h1"], peer["records"]["h2"], peer["periods"], zeta
    )
    err = _relative_error(rotd[50], peer["spectra"][zeta]["rotd50"])
    assert np.max(np.abs(err)) < tolerance
    assert np.all(rotd[100] >= rotd[50])


@pytest.mark.parametrize("zeta", [0.05, 0.02])
def test_zero_padded_pyrotd_rotd50_matches_peer_within_1_5_percent(peer, zeta):
    """Zero padded, pyrotd's RotD50 is within 1.5 %: measured 0.84 % at 5 % and 1.23 % at 2 %
    (both at T = 0.067 s)."""
    rotd = bench_tools.pyrotd_rotd(
        peer["records"]["h1"], peer["records"]["h2"], peer["periods"], zeta,
        percentiles=(50,), zero_pad=True,
    )
    err = _relative_error(rotd[50], peer["spectra"][zeta]["rotd50"])
    assert np.max(np.abs(err)) < 0.015


def _short_record() -> Record:
    record = bench_tools.synthetic_record(n=4000, dt=0.01, seed=3)
    return Record("short", record.time_step, record.samples)


def test_dvars_single_log_grid_call_equals_one_call_per_period():
    """Log-spaced periods take one dars call, other periods one call each: same values."""
    record = _short_record()
    log_periods = np.geomspace(0.1, 5.0, 12)
    shuffled = log_periods[[3, 0, 11, 5, 1, 2, 4, 6, 7, 8, 9, 10]]
    np.testing.assert_allclose(
        bench_tools.dvars_psa(record, log_periods, 0.05)[[3, 0, 11, 5, 1, 2, 4, 6, 7, 8, 9, 10]],
        bench_tools.dvars_psa(record, shuffled, 0.05),
        rtol=1e-12,
    )
    single = np.array([bench_tools.dvars_psa(record, [t], 0.05)[0] for t in log_periods])
    np.testing.assert_allclose(bench_tools.dvars_psa(record, log_periods, 0.05), single, rtol=1e-6)


def test_tools_agree_with_each_other_on_a_synthetic_record():
    """At 0.2-5 s (>= 20 dt, so eqsig does not resample) eqsig equals dvars to 1e-6; pyrotd
    is within 1 % once zero padded (unpadded it is 6.7 % off at 5 s on this 40 s record)."""
    record = _short_record()
    periods = np.array([0.2, 0.5, 1.0, 2.0, 5.0])
    results = {}
    for name, fn in bench_tools.TOOLS.items():
        results[name] = fn(record, periods, 0.05)
        assert results[name].shape == periods.shape
    padded = bench_tools.pyrotd_psa(record, periods, 0.05, zero_pad=True)
    np.testing.assert_allclose(results["eqsig"], results["dvars"], rtol=1e-6)
    np.testing.assert_allclose(padded, results["dvars"], rtol=1e-2)
    assert abs(results["pyrotd"][-1] / results["dvars"][-1] - 1.0) > 0.03


def test_eqsig_psa_is_returned_in_the_callers_period_order():
    record = _short_record()
    periods = np.array([2.0, 0.3, 1.0])
    forward = bench_tools.eqsig_psa(record, np.sort(periods), 0.05)
    np.testing.assert_allclose(
        bench_tools.eqsig_psa(record, periods, 0.05), forward[[2, 0, 1]], rtol=1e-12
    )


@pytest.mark.parametrize("tool", ["eqsig", "pyrotd", "dvars"])
def test_missing_tool_raises_import_error_naming_the_bench_extra(monkeypatch, tool):
    monkeypatch.setitem(sys.modules, tool, None)  # makes `import tool` fail
    with pytest.raises(ImportError, match=r"pip install -e '\.\[bench\]'"):
        bench_tools.TOOLS[tool](_short_record(), np.array([1.0]), 0.05)


def test_time_tool_returns_the_best_of_repeats_after_a_warm_up():
    import time

    calls = []
    pauses = iter([0.3, 0.15, 0.01, 0.15])  # the untimed warm-up is the slowest call [s]

    def work(x):
        calls.append(x)
        time.sleep(next(pauses))

    best = bench_tools.time_tool(work, 7, repeats=3)
    assert calls == [7, 7, 7, 7]
    assert isinstance(best, float) and 0.01 <= best < 0.15  # the fastest timed call, not the warm-up


def test_synthetic_record_is_reproducible_with_the_requested_size_and_a_0_3g_peak():
    a = bench_tools.synthetic_record(n=5000, dt=0.005, seed=1)
    b = bench_tools.synthetic_record(n=5000, dt=0.005, seed=1)
    c = bench_tools.synthetic_record(n=5000, dt=0.005, seed=2)
    assert a.samples.shape == (5000,) and a.time_step == 0.005
    np.testing.assert_array_equal(a.samples, b.samples)
    assert not np.array_equal(a.samples, c.samples)
    assert a.peak == pytest.approx(0.3 * G)

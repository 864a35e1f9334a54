"""Third-party response-spectrum tools, wrapped for a like-for-like benchmark.

Each ``<tool>_psa(record, periods, zeta)`` returns the pseudo-spectral acceleration

    PSA(T) = (2 pi / T)^2 max_t |u(t)|   [m/s^2], shape (n_periods,),

of a linear oscillator with period T and damping ratio zeta under the ground acceleration of a
`~inerter.motions.records.Record`, computed with the tool as its documentation says to use it. The
conventions that differ between the tools (units, period against frequency, PSA against total
acceleration, resampling) are handled here and stated in each docstring:

=========  ============================================  ==========================================
tool       method                                        peak taken over
=========  ============================================  ==========================================
eqsig      Nigam-Jennings (1969) exact recurrence for    the record linearly interpolated to
           acceleration linear between samples, in       ``max(T_min / 20, dt / 4)`` when that is
           numpy, all periods at once                    below dt (so partly between samples)
pyrotd     frequency domain: FFT of the record times     the samples, or a band-limited (FFT zero
           the oscillator transfer function, inverse     padded) interpolation when 5 f_osc
           FFT; no zero padding in time (circular)       exceeds the Nyquist frequency
dvars      Nigam-Jennings exact recurrence in C          the samples
           (Boore's ``rdcalcdp``), float32 input
=========  ============================================  ==========================================

The tools are optional (``pip install -e '.[bench]'``) and imported lazily. `time_tool` times
one of them, `synthetic_record` builds a long reproducible record for the timings, and
`pyrotd_rotd` gives the orientation-independent RotD50 / RotD100 of a pair of components.
"""

from __future__ import annotations

import contextlib
import io
import time
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from inerter.constants import G
from inerter.motions.records import Record

__all__ = [
    "TOOLS",
    "dvars_psa",
    "eqsig_psa",
    "pyrotd_psa",
    "pyrotd_rotd",
    "synthetic_record",
    "time_tool",
]

_INSTALL_HINT = "pip install -e '.[bench]'"


def _require(module: str, distribution: str) -> Any:
    """Imports `module` or raises ImportError pointing to the ``bench`` extra."""
    import importlib

    try:
        # dvars prints "Loading shared library from ..." on import; keep stdout clean.
        with contextlib.redirect_stdout(io.StringIO()):
            return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(
            f"{distribution} is not installed (needed for the response-spectrum benchmark); "
            f"install it with: {_INSTALL_HINT}"
        ) from exc


def _periods(periods: ArrayLike) -> np.ndarray:
    """`periods` as a 1-D float array, all finite and > 0."""
    periods = np.atleast_1d(np.asarray(periods, dtype=float))
    if periods.ndim != 1 or periods.size == 0:
        raise ValueError(f"periods: expected a non-empty 1-D array, got shape {periods.shape}")
    if not np.all(np.isfinite(periods) & (periods > 0.0)):
        raise ValueError("periods: every period must be finite and > 0 s")
    return periods


# --------------------------------------------------------------------------------------------
# eqsig
# --------------------------------------------------------------------------------------------


def eqsig_psa(record: Record, periods: ArrayLike, zeta: float) -> np.ndarray:
    """PSA from eqsig (PyPI ``eqsig``), ``AccSignal.generate_response_spectrum``.

    Method: Nigam & Jennings (1969) exact state-transition recurrence for a ground
    acceleration linear between samples (``eqsig.sdof.nigam_and_jennings_response``), looped
    over the time steps in Python with all periods as one numpy vector; memory is
    3 x n_periods x n_samples float64 arrays (the whole response histories are kept).

    Conventions: input in m/s^2 (eqsig's documented unit; the result scales with it), periods
    in s. ``s_a`` is the pseudo-acceleration (2 pi / T)^2 max|u| (``s_d`` is max|u|), not the
    total acceleration. eqsig **resamples**: when ``max(T_first / 20, dt / 4) < dt``, where
    ``T_first`` is the first period passed, it interpolates the record linearly to that step
    (up to 4 times finer) before integrating, so its peak includes points between the original
    samples (slightly above a peak taken at the samples for T below ~20 dt). The periods are
    passed sorted ascending here so that the resampling is set by the shortest one, and the
    result is returned in the caller's order. Periods below 6 x the (resampled) step are
    replaced by the PGA.

    Parameters
    ----------
    record : Record
        Ground acceleration [m/s^2] at a fixed step.
    periods : array_like, shape (n,)
        Oscillator periods [s], > 0.
    zeta : float
        Damping ratio (0.05 for 5 %).

    Returns
    -------
    ndarray, shape (n,)
        PSA [m/s^2] at `periods`.
    """
    eqsig = _require("eqsig", "eqsig")
    periods = _periods(periods)
    order = np.argsort(periods)
    signal = eqsig.AccSignal(np.array(record.samples, dtype=float), record.time_step)
    signal.generate_response_spectrum(response_times=periods[order], xi=float(zeta))
    psa = np.empty_like(periods)
    psa[order] = np.asarray(signal.s_a, dtype=float)
    return psa


# --------------------------------------------------------------------------------------------
# pyrotd
# --------------------------------------------------------------------------------------------


def _pyrotd_input(record: Record, zero_pad: bool) -> np.ndarray:
    """The record in g, optionally followed by zeros up to a power of two >= 2n samples."""
    acc = np.asarray(record.samples, dtype=float) / G
    if zero_pad:
        length = 1 << int(np.ceil(np.log2(2 * acc.size)))
        acc = np.concatenate([acc, np.zeros(length - acc.size)])
    return acc


def pyrotd_psa(
    record: Record, periods: ArrayLike, zeta: float, *, zero_pad: bool = False
) -> np.ndarray:
    """PSA from pyrotd (PyPI ``pyRotd``), ``pyrotd.calc_spec_accels``.

    Method: frequency domain. The record's FFT is multiplied by the oscillator's transfer
    function and transformed back (``calc_oscillator_resp``); the record is **not** zero padded
    in time, so the response is that of a periodically repeated record (free vibration after
    the end wraps onto the start). When 5 f_osc exceeds the Nyquist frequency the spectrum is
    zero padded, i.e. the response is band-limited-interpolated to a finer step (for
    T < 10 dt). With more than 2 CPUs it maps the frequencies over a ``multiprocessing.Pool``
    of ``cpu_count() - 1`` processes (started on every call).

    Conventions: input documented in g (the result is linear, it comes back in the input's
    unit; m/s^2 are converted to g and back here); takes oscillator **frequencies** [Hz]
    (1/T here); ``osc_type="psa"`` returns the pseudo-acceleration omega^2 max|u| (it can also
    give "sa", the total acceleration). pyrotd's frequency axis is exact for an even number of
    samples only (for odd n it is stretched by n/(n-1)).

    Parameters and returns as `eqsig_psa`: PSA [m/s^2] at `periods` [s] of `record` [m/s^2].
    """
    pyrotd = _require("pyrotd", "pyRotd")
    periods = _periods(periods)
    result = pyrotd.calc_spec_accels(
        record.time_step,
        _pyrotd_input(record, zero_pad),
        1.0 / periods,
        osc_damping=float(zeta),
        osc_type="psa",
    )
    return np.asarray(result.spec_accel, dtype=float) * G


def pyrotd_rotd(
    record1: Record,
    record2: Record,
    periods: ArrayLike,
    zeta: float,
    *,
    percentiles: Sequence[float] = (50, 100),
    zero_pad: bool = False,
) -> dict[float, np.ndarray]:
    """Orientation-independent RotDnn PSA of two horizontal components, from pyrotd.

    Uses ``pyrotd.calc_rotated_spec_accels`` (Boore 2010 RotDnn: the oscillator responses of
    the two components are combined at 180 angles 0, 1, ..., 179 deg and the percentiles of
    the per-angle peaks are taken). pyrotd's default ``method="optimized"`` looks for the
    peaks only at times where the vector response exceeds 0.7 x the smaller component peak
    (Stewart et al. 2017), which does not change the result. Same frequency-domain method and
    conventions as `pyrotd_psa`.

    Parameters
    ----------
    record1, record2 : Record
        The two orthogonal horizontal components [m/s^2], same step and length.
    periods : array_like, shape (n,)
        Oscillator periods [s], > 0.
    zeta : float
        Damping ratio.
    percentiles : sequence of float, default (50, 100)
        Percentiles over the angles (50: RotD50, 100: RotD100, 0: RotD00).
    zero_pad : bool, default False
        Zero pad both records as in `pyrotd_psa` (not part of pyrotd).

    Returns
    -------
    dict
        ``{percentile: PSA [m/s^2], shape (n,)}``, keys as given in `percentiles`.
    """
    pyrotd = _require("pyrotd", "pyRotd")
    periods = _periods(periods)
    if record1.samples.shape != record2.samples.shape:
        raise ValueError(
            f"records {record1.name} and {record2.name}: different lengths "
            f"({record1.samples.size} and {record2.samples.size} samples)"
        )
    if not np.isclose(record1.time_step, record2.time_step, rtol=1e-9, atol=0.0):
        raise ValueError(
            f"records {record1.name} and {record2.name}: different time steps "
            f"({record1.time_step:g} and {record2.time_step:g} s)"
        )
    wanted = [float(p) for p in percentiles]
    result = pyrotd.calc_rotated_spec_accels(
        record1.time_step,
        _pyrotd_input(record1, zero_pad),
        _pyrotd_input(record2, zero_pad),
        1.0 / periods,
        osc_damping=float(zeta),
        percentiles=wanted,
        osc_type="psa",
    )
    # Records come grouped by frequency (in the order given), percentiles inside each group.
    spec = np.asarray(result.spec_accel, dtype=float).reshape(periods.size, len(wanted))
    return {p: spec[:, i] * G for i, p in enumerate(percentiles)}


# --------------------------------------------------------------------------------------------
# dvars
# --------------------------------------------------------------------------------------------


def dvars_psa(record: Record, periods: ArrayLike, zeta: float) -> np.ndarray:
    """PSA from dvars (PyPI ``dvars``), ``dvars.dars``.

    Method: Nigam & Jennings (1969) exact recurrence for acceleration linear between samples,
    in C (a port of D. M. Boore's ``rdcalcdp`` from TSPP, after Roesset's ``Quake.For``), one
    oscillator at a time, peak over the samples; no resampling. The C routine takes the record,
    the step and the damping in **single precision** (float32), which limits agreement with
    a double-precision solver to about 1e-7 relative.

    Conventions: ``dars(data, sampling_rate, nfreq, freq1, freq2, damp)`` takes the sampling
    rate 1/dt [Hz] and builds its own **log-spaced frequency** grid of ``nfreq`` values from
    ``freq1`` to ``freq2`` [Hz]; it returns that grid, the relative displacement spectrum
    ``srd`` = max|u| (in the input's unit times s^2) and the **total (absolute) acceleration**
    spectrum ``saa``, not the PSA. PSA is formed here as (2 pi f)^2 srd, as
    `inerter.analysis.spectra.RecordSpectrum.psa` forms it. When the periods are log-spaced (e.g. ``np.geomspace``) one ``dars`` call
    covers them all; otherwise ``dars`` is called once per period (``nfreq=1``). Each call
    copies the record into a ctypes array element by element, which costs about as much as
    the integration for long records.

    Parameters and returns as `eqsig_psa`: PSA [m/s^2] at `periods` [s] of `record` [m/s^2].
    """
    dvars = _require("dvars", "dvars")
    periods = _periods(periods)
    freqs = 1.0 / periods
    data = np.asarray(record.samples, dtype=float)
    rate = 1.0 / record.time_step
    srd = None
    if freqs.size > 1:
        order = np.argsort(freqs)
        grid, disp, _ = dvars.dars(
            data, rate, nfreq=freqs.size, freq1=freqs[order[0]], freq2=freqs[order[-1]],
            damp=float(zeta),
        )
        if np.allclose(grid, freqs[order], rtol=1e-10, atol=0.0):
            srd = np.empty_like(freqs)
            srd[order] = disp
    if srd is None:
        srd = np.empty_like(freqs)
        for i, freq in enumerate(freqs):
            _, disp, _ = dvars.dars(data, rate, nfreq=1, freq1=freq, freq2=freq, damp=float(zeta))
            srd[i] = disp[0]
    return (2.0 * np.pi * freqs) ** 2 * srd


TOOLS: dict[str, Callable[[Record, np.ndarray, float], np.ndarray]] = {
    "eqsig": eqsig_psa,
    "pyrotd": pyrotd_psa,
    "dvars": dvars_psa,
}
"""The single-component PSA functions by tool name."""


# --------------------------------------------------------------------------------------------
# Benchmark helpers
# --------------------------------------------------------------------------------------------


def time_tool(fn: Callable[..., Any], *args: Any, repeats: int = 5) -> float:
    """Best-of-`repeats` wall time of ``fn(*args)`` [s], after one untimed warm-up call.

    The warm-up absorbs lazy imports, JIT compilation and cache effects.
    """
    if repeats < 1:
        raise ValueError(f"repeats = {repeats}: must be >= 1")
    fn(*args)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - start)
    return best


def synthetic_record(*, n: int = 100_000, dt: float = 0.005, seed: int = 0) -> Record:
    """A long, reproducible, earthquake-like record for timing.

    Gaussian white noise (``numpy.random.default_rng(seed)``) band-pass filtered to 0.1-20 Hz
    (4th-order Butterworth, zero phase), shaped by a Saragoni-Hart-like envelope
    ``(t/tp)^2 exp(2 (1 - t/tp))`` with ``tp`` a fifth of the duration, scaled to a PGA of
    0.3 g.

    Parameters
    ----------
    n : int, default 100 000
        Number of samples.
    dt : float, default 0.005
        Time step [s].
    seed : int, default 0
        Random seed.

    Returns
    -------
    Record
        ``name`` ``synthetic-n<n>-seed<seed>``, samples [m/s^2].
    """
    from scipy.signal import butter, sosfiltfilt

    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(n)
    nyquist = 0.5 / dt
    sos = butter(4, [0.1 / nyquist, min(20.0, 0.9 * nyquist) / nyquist], btype="band",
                 output="sos")
    filtered = sosfiltfilt(sos, noise)
    t = np.arange(n) * dt
    tp = 0.2 * n * dt
    envelope = (t / tp) ** 2 * np.exp(2.0 * (1.0 - t / tp))
    acc = filtered * envelope
    acc *= 0.3 * G / np.max(np.abs(acc))
    return Record(
        f"synthetic-n{n}-seed{seed}",
        dt,
        acc,
        f"white noise, seed {seed}, band-pass 0.1-20 Hz, envelope peak at {tp:g} s, PGA 0.3 g",
    )

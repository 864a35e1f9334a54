"""The paper's findings, checked on the spectra of Figs. 6 and 8: each claim with the rule
that tests it and what the reduced models give."""

from __future__ import annotations

import dataclasses
import enum
import pathlib

import numpy as np

from inerter.io.tables import write_table
from inerter.paper.figures import AXES
from inerter.analysis.spectra import PulseSpectrum

__all__ = ["Finding", "Verdict", "findings", "format_findings", "write_findings"]


class Verdict(enum.Enum):
    """How far a finding of the paper holds on the computed spectra."""

    YES = "yes"
    PARTLY = "partly"
    NO = "NO"


@dataclasses.dataclass(frozen=True)
class Finding:
    """One claim of the paper, the rule that tests it, and what the reduced models give."""

    claim: str
    measured: str
    verdict: Verdict

    @property
    def holds(self) -> bool:
        return self.verdict is Verdict.YES


def _where(s: PulseSpectrum, lo: float, hi: float) -> np.ndarray:
    return (s.period_ratio > lo) & (s.period_ratio < hi)


def _share(mask: np.ndarray) -> Verdict:
    """YES if true on the whole band, PARTLY on at least half of it, else NO."""
    share = float(np.mean(mask))
    return Verdict.YES if share == 1.0 else (Verdict.PARTLY if share >= 0.5 else Verdict.NO)


def _last_below(ratios: np.ndarray, mask: np.ndarray) -> str:
    """The largest of `ratios` up to which `mask` holds without a break from the first."""
    if not mask[0]:
        return "none"
    stop = len(mask) if mask.all() else int(np.argmin(mask))
    return f"{ratios[stop - 1]:.2f}"


def _values(spectra: dict[str, PulseSpectrum], prefix: str, field: str) -> list[float]:
    """The distinct `field` of the families whose keys start with `prefix`, in their order."""
    return list(dict.fromkeys(getattr(s.family, field) for k, s in spectra.items() if k.startswith(prefix)))


def findings(fig6_spectra: dict[str, PulseSpectrum], *, fig8_spectra: dict[str, PulseSpectrum] | None = None) -> list[Finding]:
    """Checks the paper's findings (end of equations.md) on computed spectra.

    Each claim is turned into a rule stated in its row: "suppressed" means lower than the
    bare storey (same zeta) and, for accelerations, lower than every comparison damper too.
    The sigmas and frames checked are those the spectra were computed for (`figures.fig6`,
    `figures.fig8`); the claims that name sigma = 1 against zeta_d = 0.3 need those two.
    """
    out = []
    s = fig6_spectra
    bare = s["bare"]
    dampers = [v for k, v in s.items() if k.startswith("damper")]
    sigmas = _values(s, "single_", "sigma")
    for sigma in sigmas:
        inerter = s[f"single_sigma{sigma:g}"]
        band = _where(bare, 1.5, np.inf)
        ratio = inerter.peak_u[band] / bare.peak_u[band]
        out.append(Finding(
            f"Fig 6: sigma={sigma:g} suppresses Sd for T0/Tp > 1.5",
            f"Sd/Sd_bare in [{ratio.min():.2f}, {ratio.max():.2f}] for 1.5 < T0/Tp <= {bare.period_ratio.max():g}",
            _share(ratio < 1.0)))
        band = _where(bare, 1.5, 3.0)
        best_other = np.minimum.reduce([bare.peak_total_acc] + [d.peak_total_acc for d in dampers])
        below = inerter.peak_total_acc[band] < best_other[band]
        out.append(Finding(
            f"Fig 6: sigma={sigma:g} suppresses Sa for 1.5 < T0/Tp < 3",
            f"Sa below the bare storey's and every damper's at {np.mean(below):.0%} of the band "
            f"(unbroken from 1.5 up to T0/Tp = {_last_below(bare.period_ratio[band], below)})",
            _share(below)))
    inerter, damper = s["single_sigma1"].at(2.0), s["damper_zeta0.3"].at(2.0)
    both = inerter[AXES[0]] < damper[AXES[0]] and inerter[AXES[1]] < damper[AXES[1]]
    out.append(Finding(
        "Fig 6: at T0/Tp = 2, sigma=1 beats zeta_d = 0.3 in Sa and Sd",
        f"Sa/ap {inerter[AXES[0]]:.3f} vs {damper[AXES[0]]:.3f}; "
        f"Sd {inerter[AXES[1]]:.3f} vs {damper[AXES[1]]:.3f}",
        Verdict.YES if both else Verdict.NO))
    ratio = inerter[AXES[2]] / damper[AXES[2]]
    out.append(Finding(
        "Fig 6: ... but its frame force is appreciably higher (> 1.2x)",
        f"F1/(m ap) {inerter[AXES[2]]:.3f} vs damper Fd/(m ap) {damper[AXES[2]]:.3f} ({ratio:.2f}x)",
        Verdict.YES if ratio > 1.2 else Verdict.NO))
    for sigma in sigmas:
        single, pair = s[f"single_sigma{sigma:g}"], s[f"pair_sigma{sigma:g}"]
        lower = pair.peak_u <= single.peak_u
        out.append(Finding(
            f"Fig 6 right: the pair (sigma={sigma:g}) lowers Sd for most of the spectrum",
            f"pair Sd <= single Sd at {np.mean(lower):.0%} of the T0/Tp points",
            Verdict.YES if np.mean(lower) > 0.5 else Verdict.NO))
        gain = 1.0 - pair.peak_frame_force / np.maximum(single.peak_frame_force, 1e-300)
        below, above = _where(single, 0.0, 2.0), _where(single, 2.0, np.inf)
        clear = gain[below].max() > 0.10 and gain[above].max() < 0.05
        out.append(Finding(
            f"Fig 6 right: the pair (sigma={sigma:g}) lowers F1 only up to T0/Tp = 2",
            f"F1 reduction up to {gain[below].max():.0%} below T0/Tp = 2, at most {gain[above].max():.1%} above "
            "(rule: > 10 % below, < 5 % above)",
            Verdict.YES if clear else Verdict.NO))
    if fig8_spectra is not None:
        s = fig8_spectra
        bare = s["bare"]
        band = _where(bare, 1.5, 3.0)
        sigmas, lambdas = _values(s, "single_", "sigma"), _values(s, "single_", "lambda_ratio")
        shares = {}
        for lam in lambdas:
            below = np.concatenate([
                s[f"single_sigma{sigma:g}_lambda{lam:g}"].peak_total_acc[band] < bare.peak_total_acc[band]
                for sigma in sigmas])
            shares[lam] = float(np.mean(below))
            out.append(Finding(
                f"Fig 8: lambda/T0 = {lam:g} suppresses Sa for 1.5 < T0/Tp < 3",
                f"Sa < Sa_bare (zeta = {bare.family.zeta:g}) at {shares[lam]:.0%} of the band, sigma = "
                + " and ".join(f"{sigma:g}" for sigma in sigmas),
                _share(below)))
        values = [shares[lam] for lam in lambdas]
        # the claim: stiff frames (lambda/T0 <= 0.02) suppress, the softest does not
        shrinking = (len(values) >= 2 and all(a >= b for a, b in zip(values, values[1:-1]))
                     and values[-2] > values[-1])
        out.append(Finding(
            "Fig 8: that suppression holds only for stiff frames (lambda/T0 <= 0.02)",
            "share of the band suppressed at lambda/T0 = " + ", ".join(f"{lam:g}" for lam in lambdas) + ": "
            + ", ".join(f"{v:.0%}" for v in values),
            Verdict.YES if shrinking else Verdict.NO))
    return out


def format_findings(rows: list[Finding]) -> str:
    """The findings as a plain-text table."""
    width = max(len(r.claim) for r in rows)
    lines = [f"{'finding of the paper':<{width}}  holds   measured", "-" * (width + 60)]
    for r in rows:
        lines.append(f"{r.claim:<{width}}  {r.verdict.value:<6}  {r.measured}")
    return "\n".join(lines)


def write_findings(path: pathlib.Path, rows: list[Finding]) -> None:
    """Writes the findings as a CSV table (claim, holds, measured; `inerter.io.tables`)."""
    columns = {"claim": [r.claim for r in rows], "holds": [r.verdict.value for r in rows],
               "measured": [r.measured for r in rows]}
    write_table(path, columns, dict.fromkeys(columns, "-"), comments=["the paper's findings, checked"])



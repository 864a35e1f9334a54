"""The paper's figures from the reduced models: Fig. 4, Fig. 6 and Fig. 8, and its findings.

Each `fig*` function computes its data, writes a PNG and a CSV into a folder, and returns
the data so that `findings` can check the paper's claims on it.
"""

from __future__ import annotations

import dataclasses
import enum
import pathlib

import numpy as np
from matplotlib.figure import Figure  # no pyplot: the caller's backend is left as it is

from inerter.constants import G
from inerter.design import design
from inerter.motions import SinePulse
from inerter.reduced import ReducedModel, simulate_reduced
from inerter.design import DEFAULT_BRAKING_RATIO
from inerter.hardware import GeneratorMode
from inerter.io import write_atomically, write_table
from inerter.response import Engine, Response
from inerter.spectra import DesignFamily, PulseSpectrum, pulse_spectra

__all__ = ["Finding", "fig4", "fig6", "fig6_hardware", "fig8", "findings", "format_findings", "tooth_forces",
           "write_findings"]

SIGMAS = (0.5, 1.0)
DAMPER_ZETAS_FIG6 = (0.1, 0.2, 0.3)
DAMPER_ZETAS_FIG8 = (0.1, 0.3)
LAMBDA_RATIOS = (0.01, 0.02, 0.04)
FIG8_ZETA = 0.02
FIG8_TAU_RATIO = 0.01
_AXES = ("peak_total_acc/ap", "peak_u/(ap(Tp/2pi)^2)", "peak_frame_force/(m ap)")
_YLABELS = ("$S_a / a_p$", r"$S_d / (a_p (T_p/2\pi)^2)$", "$F_{max} / (m a_p)$")


def _subplots(rows: int, cols: int, *, figsize, **kwargs):
    """A figure and its axes, as pyplot.subplots gives them, without pyplot."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **kwargs)


def _save(fig: Figure, path: pathlib.Path) -> None:
    with write_atomically(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)


# --------------------------------------------------------------------------- Fig. 4

def fig4(out_dir: pathlib.Path, *, sigma: float = 1.0) -> dict[str, Response]:
    """Fig. 4: T0 = 1 s, one-sine pulse ap = 0.5 g, Tp = 0.5 s; single inerter and pair."""
    motion = SinePulse(0.5 * G, 0.5, 0.0)
    responses = {
        "single": simulate_reduced(design(1.0, sigma), motion, duration=4.0, dt=1e-3),
        "pair": simulate_reduced(design(1.0, sigma, pair=True), motion, duration=4.0, dt=1e-3),
    }
    fig, axes = _subplots(4, 2, figsize=(10, 9), sharex=True)
    m = 1.0e5
    for col, (key, r) in enumerate(responses.items()):
        rows = (
            (r.u * 100, "u [cm]"),
            (r.v, "u' [m/s]"),
            (r.frame_force / (m * G), "$F_1 / (m g)$"),
            (r.total_acc / G, "$\\ddot u + \\ddot u_g$ [g]"),
        )
        # Shade where the chain drives the storey: its force -F1 acts along u'.
        driving = (r.frame_force * r.v) < 0.0
        for ax, (y, label) in zip(axes[:, col], rows):
            ax.plot(r.t, y, color="k", lw=1.2)
            ax.axhline(0.0, color="0.6", lw=0.6)
            ax.fill_between(r.t, 0, 1, where=driving, transform=ax.get_xaxis_transform(),
                            color="tab:red", alpha=0.15, lw=0)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        axes[0, col].set_title(
            f"{'Single inerter (eq 15)' if key == 'single' else 'Ratcheted pair (eqs 26-27)'}, sigma = {sigma:g}"
        )
        axes[-1, col].set_xlabel("t [s]")
    fig.suptitle("Fig. 4: T0 = 1.0 s, one-sine pulse ap = 0.5 g, Tp = 0.5 s "
                 "(shaded: the flywheels drive the storey)")
    fig.tight_layout()
    _save(fig, out_dir / "fig4.png")
    columns, units = {}, {}
    for key, r in responses.items():
        for channel in r.channels:
            name = channel.name if channel.name == "t" else f"{key}_{channel.name}"
            if name not in columns:
                columns[name], units[name] = channel.values, channel.unit
    write_table(out_dir / "fig4.csv", columns, units, comments=["Fig. 4 time histories; storey m = 1e5 kg"])
    return responses


# ------------------------------------------------------------------ Figs. 6 and 8

def _spectra(families: dict[str, DesignFamily], ratios: np.ndarray, jobs: int, progress: bool) -> dict[str, PulseSpectrum]:
    return pulse_spectra(families, ratios, jobs=jobs, progress=progress)


def _plot_spectra(path: pathlib.Path, title: str, panels: dict[str, dict[str, PulseSpectrum]]) -> None:
    fig, axes = _subplots(3, len(panels), figsize=(5.2 * len(panels), 9.5), sharex=True, squeeze=False)
    for col, (panel_title, spectra) in enumerate(panels.items()):
        for spectrum in spectra.values():
            data = spectrum.normalized()
            family = spectrum.family
            if family.model in (ReducedModel.DAMPER, ReducedModel.MAXWELL):
                style = dict(ls="--", lw=1.2)
            elif family.sigma == 0.0:
                style = dict(ls=":", lw=1.2, color="0.4")
            else:
                style = dict(ls="-", lw=1.5)
            for row, axis in enumerate(_AXES):
                axes[row, col].plot(data["T0/Tp"], data[axis], label=family.label, **style)
        axes[0, col].set_title(panel_title)
        axes[-1, col].set_xlabel("$T_0 / T_p$")
        for row in range(3):
            axes[row, col].set_ylabel(_YLABELS[row])
            axes[row, col].grid(alpha=0.3)
            axes[row, col].set_ylim(bottom=0.0)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)


def _write_spectra_csv(path: pathlib.Path, title: str, spectra: dict[str, PulseSpectrum]) -> None:
    first = next(iter(spectra.values()))
    columns = {"T0/Tp": first.period_ratio}
    for key, spectrum in spectra.items():
        data = spectrum.normalized()
        for axis in _AXES:
            columns[f"{key}:{axis}"] = data[axis]
    write_table(path, columns, dict.fromkeys(columns, "-"),
                comments=[f"{title}; symmetric Ricker pulse, ap = {first.ap:.6g} m/s^2, Tp = {first.Tp:g} s, "
                          f"m = {first.mass:g} kg; values are normalised as their names say"])


def fig6(out_dir: pathlib.Path, ratios: np.ndarray, *, jobs: int = 1, progress: bool = False) -> dict[str, PulseSpectrum]:
    """Fig. 6: rigid frame, symmetric Ricker; left single inerter, right ratcheted pair."""
    families = {"bare": DesignFamily(0.0, label="bare storey")}
    for sigma in SIGMAS:
        families[f"single_sigma{sigma:g}"] = DesignFamily(sigma, label=f"inerter sigma={sigma:g}")
        families[f"pair_sigma{sigma:g}"] = DesignFamily(sigma, pair=True, label=f"pair sigma={sigma:g}")
    for zeta_d in DAMPER_ZETAS_FIG6:
        families[f"damper_zeta{zeta_d:g}"] = DesignFamily(model=ReducedModel.DAMPER, zeta_d=zeta_d,
                                                          label=f"damper zeta_d={zeta_d:g}")
    spectra = _spectra(families, ratios, jobs, progress)
    left = {k: s for k, s in spectra.items() if not k.startswith("pair")}
    right = {k: s for k, s in spectra.items() if not k.startswith("single")}
    _plot_spectra(out_dir / "fig6.png", "Fig. 6: rigid frame, symmetric Ricker pulse",
                  {"Single inerter (eq 15) vs damper (eq 28)": left,
                   "Ratcheted pair (eqs 26-27) vs damper (eq 28)": right})
    _write_spectra_csv(out_dir / "fig6.csv", "Fig. 6 spectra (rigid frame)", spectra)
    return spectra


def fig8(out_dir: pathlib.Path, ratios: np.ndarray, *, jobs: int = 1, progress: bool = False,
         pair: bool = True) -> dict[str, PulseSpectrum]:
    """Fig. 8: flexible frame (zeta = 0.02, tau_f/T0 = 0.01); left single, right pair."""
    common = dict(zeta=FIG8_ZETA, tau_ratio=FIG8_TAU_RATIO)
    families = {"bare": DesignFamily(0.0, zeta=FIG8_ZETA, label="bare storey, zeta=0.02")}
    for sigma in SIGMAS:
        for lam in LAMBDA_RATIOS:
            families[f"single_sigma{sigma:g}_lambda{lam:g}"] = DesignFamily(
                sigma, lambda_ratio=lam, label=f"sigma={sigma:g}, lambda/T0={lam:g}", **common)
            if pair:
                families[f"pair_sigma{sigma:g}_lambda{lam:g}"] = DesignFamily(
                    sigma, lambda_ratio=lam, pair=True, label=f"pair sigma={sigma:g}, lambda/T0={lam:g}", **common)
    for zeta_d in DAMPER_ZETAS_FIG8:
        families[f"maxwell_zeta{zeta_d:g}"] = DesignFamily(
            model=ReducedModel.MAXWELL, zeta_d=zeta_d, lambda_ratio=0.02, frame_sigma=1.0,
            label=f"damper zeta_d={zeta_d:g} (frame of sigma=1, lambda/T0=0.02)", **common)
    spectra = _spectra(families, ratios, jobs, progress)
    panels = {"Single inerter (eqs 38-43) vs Maxwell damper (eq 44)":
              {k: s for k, s in spectra.items() if not k.startswith("pair")}}
    if pair:
        panels["Ratcheted pair (eqs 52-53) vs Maxwell damper (eq 44)"] = {
            k: s for k, s in spectra.items() if not k.startswith("single")}
    _plot_spectra(out_dir / "fig8.png", "Fig. 8: flexible frame, zeta = 0.02, tau_f/T0 = 0.01, symmetric Ricker",
                  panels)
    _write_spectra_csv(out_dir / "fig8.csv", "Fig. 8 spectra (flexible frame)", spectra)
    return spectra


def fig6_hardware(out_dir: pathlib.Path, ratios: np.ndarray, *, jobs: int = 1, progress: bool = False,
                  sigma: float = 1.0) -> dict[str, PulseSpectrum]:
    """Fig. 6 right, the idealisation (eqs 26-27) beside the multibody ratcheted pair with
    no generators, generators always on, and idle generators (real masses, rigid frame)."""
    families = {
        "idealisation": DesignFamily(sigma, pair=True, label=f"eqs 26-27, sigma={sigma:g}"),
        "hardware_none": DesignFamily(sigma, pair=True, engine=Engine.MUJOCO,
                                      label="multibody, no generators"),
        "hardware_always": DesignFamily(sigma, pair=True, engine=Engine.MUJOCO, generator=GeneratorMode.ALWAYS,
                                        label="multibody, generators always on"),
        "hardware_idle": DesignFamily(sigma, pair=True, engine=Engine.MUJOCO, generator=GeneratorMode.IDLE,
                                      label="multibody, idle generators"),
    }
    spectra = _spectra(families, ratios, jobs, progress)
    fig, axes = _subplots(3, 1, figsize=(7.5, 10), sharex=True)
    styles = {"idealisation": dict(color="k", lw=2.0), "hardware_none": dict(color="tab:red", ls="--"),
              "hardware_always": dict(color="tab:blue", ls="-."), "hardware_idle": dict(color="tab:green", ls=":",
                                                                                        lw=2.0)}
    for key, spectrum in spectra.items():
        data = spectrum.normalized()
        for row, axis in enumerate(_AXES):
            axes[row].plot(data["T0/Tp"], data[axis], label=spectrum.family.label, **styles[key])
    for row in range(3):
        axes[row].set_ylabel(_YLABELS[row])
        axes[row].grid(alpha=0.3)
        axes[row].set_ylim(bottom=0.0)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("$T_0 / T_p$")
    fig.suptitle(f"Fig. 6 right, ratcheted pair (sigma = {sigma:g}): the idealisation and the hardware\n"
                 f"symmetric Ricker; generators brake a free chain in {DEFAULT_BRAKING_RATIO:g} T0")
    fig.tight_layout()
    _save(fig, out_dir / "fig6_hardware.png")
    _write_spectra_csv(out_dir / "fig6_hardware.csv", "Fig. 6 right, idealisation and multibody pair", spectra)
    return spectra


# ------------------------------------------------------------------------ findings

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


def findings(fig6_spectra: dict[str, PulseSpectrum], *, fig8_spectra: dict[str, PulseSpectrum] | None = None) -> list[Finding]:
    """Checks the paper's findings (end of equations.md) on computed spectra.

    Each claim is turned into a rule stated in its row: "suppressed" means lower than the
    bare storey (same zeta) and, for accelerations, lower than every comparison damper too.
    """
    out = []
    s = fig6_spectra
    bare = s["bare"]
    dampers = [v for k, v in s.items() if k.startswith("damper")]
    for sigma in SIGMAS:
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
    both = inerter[_AXES[0]] < damper[_AXES[0]] and inerter[_AXES[1]] < damper[_AXES[1]]
    out.append(Finding(
        "Fig 6: at T0/Tp = 2, sigma=1 beats zeta_d = 0.3 in Sa and Sd",
        f"Sa/ap {inerter[_AXES[0]]:.3f} vs {damper[_AXES[0]]:.3f}; "
        f"Sd {inerter[_AXES[1]]:.3f} vs {damper[_AXES[1]]:.3f}",
        Verdict.YES if both else Verdict.NO))
    ratio = inerter[_AXES[2]] / damper[_AXES[2]]
    out.append(Finding(
        "Fig 6: ... but its frame force is appreciably higher (> 1.2x)",
        f"F1/(m ap) {inerter[_AXES[2]]:.3f} vs damper Fd/(m ap) {damper[_AXES[2]]:.3f} ({ratio:.2f}x)",
        Verdict.YES if ratio > 1.2 else Verdict.NO))
    for sigma in SIGMAS:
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
        shares = {}
        for lam in LAMBDA_RATIOS:
            below = np.concatenate([
                s[f"single_sigma{sigma:g}_lambda{lam:g}"].peak_total_acc[band] < bare.peak_total_acc[band]
                for sigma in SIGMAS])
            shares[lam] = float(np.mean(below))
            out.append(Finding(
                f"Fig 8: lambda/T0 = {lam:g} suppresses Sa for 1.5 < T0/Tp < 3",
                f"Sa < Sa_bare (zeta = 0.02) at {shares[lam]:.0%} of the band, sigma = 0.5 and 1",
                _share(below)))
        values = [shares[lam] for lam in LAMBDA_RATIOS]
        shrinking = values[0] >= values[1] > values[2]
        out.append(Finding(
            "Fig 8: that suppression holds only for stiff frames (lambda/T0 <= 0.02)",
            "share of the band suppressed at lambda/T0 = 0.01, 0.02, 0.04: "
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
    """Writes the findings as a CSV table (claim, holds, measured; `inerter.io`)."""
    columns = {"claim": [r.claim for r in rows], "holds": [r.verdict.value for r in rows],
               "measured": [r.measured for r in rows]}
    write_table(path, columns, dict.fromkeys(columns, "-"), comments=["the paper's findings, checked"])


# --------------------------------------------------------------------------- loads

def tooth_forces(runs: dict, path: pathlib.Path) -> None:
    """The tangential tooth force of every mesh against time, one panel per chain, for
    each run of `runs` ({label: inerter.loads.Loads}, e.g. rigid and compliant meshes);
    written as a PNG to `path`."""
    first = next(iter(runs.values()))
    chains = [c.name for c in first.hardware.chains]
    fig, axes = _subplots(len(chains), 1, figsize=(9, 3.2 * len(chains)), sharex=True, squeeze=False)
    styles = ("-", "--", ":")
    for ax, chain in zip(axes[:, 0], chains):
        for (label, loads), style in zip(runs.items(), styles):
            for k, mesh in enumerate(m for m in loads.meshes if m.name.startswith(f"{chain}_mesh")):
                ax.plot(loads.response.t, mesh.tangential / 1e3, style, color=f"C{k}", lw=1.2,
                        label=f"{mesh.name.removeprefix(chain + '_')} ({label})")
        ax.set_ylabel(f"{chain}: $W_t$ [kN]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, ncol=2)
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"{first.hardware.name}: tangential tooth forces, {first.response.motion}", fontsize=10)
    fig.tight_layout()
    _save(fig, pathlib.Path(path))


# --------------------------------------------------------------- record spectra

_SPECTRUM_PANELS = (("psa", "PSA = $\\omega_0^2 S_d$ [g]", 1.0 / G),
                    ("sd", "$S_d$ [cm]", 100.0),
                    ("sa_total", "$S_a$ (total acceleration) [g]", 1.0 / G),
                    ("frame_force", "frame force / (m g) [-]", None))


def record_spectrum(spectrum, path: pathlib.Path) -> None:
    """The field's layout: one panel per quantity against T0 on a log axis, designs as
    curves; for several records the geometric mean with the 16-84 % band (lognormal)."""
    fig, axes = _subplots(2, 2, figsize=(11, 8), sharex=True)
    many = len(spectrum.records) > 1
    stats = spectrum.statistics() if many else None
    quantities = spectrum.quantities()
    for ax, (key, label, scale) in zip(axes.flat, _SPECTRUM_PANELS):
        factor = scale if scale is not None else 1.0 / (spectrum.mass * G)
        for j, design in enumerate(spectrum.designs):
            color = f"C{j % 10}"
            if many:
                ax.fill_between(spectrum.periods, stats["p16"][key][j] * factor, stats["p84"][key][j] * factor,
                                color=color, alpha=0.15, lw=0)
                ax.plot(spectrum.periods, stats["geomean"][key][j] * factor, color=color, lw=1.6, label=design)
            else:
                ax.plot(spectrum.periods, quantities[key][0, j] * factor, color=color, lw=1.4, label=design)
        ax.set_xscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
        ax.set_ylim(bottom=0.0)
    for ax in axes[-1]:
        ax.set_xlabel("storey period $T_0$ [s]")
    axes[0, 0].legend(fontsize=8)
    what = (f"{len(spectrum.records)} records: geometric mean, 16-84 % band" if many
            else spectrum.records[0])
    fig.suptitle(f"Response spectra ({spectrum.component}), storey zeta = {spectrum.zeta:g}; {what}", fontsize=10)
    fig.tight_layout()
    _save(fig, pathlib.Path(path))

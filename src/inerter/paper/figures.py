"""The paper's figures: Fig. 4 (histories), Fig. 5 (pulse fits), Figs. 6 and 8 (pulse spectra).

Each `fig*` function computes its data, writes a PNG and a CSV into a folder, and returns
the data so that `inerter.paper.findings` can check the paper's claims on it. Their set-ups
(sigma, the dampers, the frames, the pulse) are parameters, with the paper's as defaults.
"""

from __future__ import annotations

import os
import pathlib
from collections.abc import Mapping

import numpy as np

from inerter.constants import G
from inerter.hardware.design import DEFAULT_BRAKING_RATIO, DEFAULT_MASS, design
from inerter.errors import InputError
from inerter.hardware.description import GeneratorMode
from inerter.io.tables import write_table
from inerter.motions.records import Record
from inerter.motions.pulses import SinePulse
from inerter.analysis.plots import new_figure, save_png
from inerter.analysis.pulsefit import PulseFit, PulseKind, draw_fit, fit_pulse
from inerter.reduced.simulate import simulate_reduced
from inerter.reduced.equations import ReducedModel
from inerter.response import Engine, Response
from inerter.analysis.spectra import DesignFamily, PulseSpectrum, pulse_spectra

__all__ = ["fig4", "fig5", "fig6", "fig6_hardware", "fig8"]

AXES = ("peak_total_acc/ap", "peak_u/(ap(Tp/2pi)^2)", "peak_frame_force/(m ap)")
_YLABELS = ("$S_a / a_p$", r"$S_d / (a_p (T_p/2\pi)^2)$", "$F_{max} / (m a_p)$")


def _mass_text(mass: float) -> str:
    """A storey mass [kg] as the CSV comments give it: 1e5, 2.5e4."""
    return np.format_float_scientific(mass, trim="-", exp_digits=1).replace("e+", "e")


def fig4(
    out_dir: pathlib.Path,
    *,
    sigma: float = 1.0,  # Fig. 4: sigma = 1
    period: float = 1.0,  # Fig. 4: T0 = 1.0 s
    ap: float = 0.5 * G,  # Fig. 4: a one-sine pulse of ap = 0.5 g ...
    Tp: float = 0.5,  # ... and Tp = 0.5 s
    duration: float = 4.0,  # Fig. 4's time axis: 0-4 s
    dt: float = 1e-3,
    mass: float = DEFAULT_MASS,
) -> dict[str, Response]:
    """Fig. 4: the single inerter (eq 15) and the ratcheted pair (eqs 26-27) under a
    one-sine pulse, each as four time histories (u, u', F1, total acceleration).

    Args:
        sigma: sigma = M_R / m of the chain [-].
        period: storey period T0 [s].
        ap: amplitude of the one-sine pulse [m/s^2].
        Tp: period of the one-sine pulse [s].
        duration: simulated time [s].
        dt: output step [s].
        mass: storey mass m [kg].
    """
    motion = SinePulse(ap, Tp, 0.0)
    responses = {
        "single": simulate_reduced(design(period, sigma, mass=mass), motion, duration=duration, dt=dt),
        "pair": simulate_reduced(design(period, sigma, mass=mass, pair=True), motion, duration=duration, dt=dt),
    }
    fig, axes = new_figure(4, 2, figsize=(10, 9), sharex=True)
    m = mass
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
    fig.suptitle(f"Fig. 4: T0 = {period!r} s, one-sine pulse ap = {ap / G:g} g, Tp = {Tp:g} s "
                 "(shaded: the flywheels drive the storey)")
    fig.tight_layout()
    save_png(fig, out_dir / "fig4.png")
    columns, units = {}, {}
    for key, r in responses.items():
        for channel in r.channels:
            name = channel.name if channel.name == "t" else f"{key}_{channel.name}"
            if name not in columns:
                columns[name], units[name] = channel.values, channel.unit
    write_table(out_dir / "fig4.csv", columns, units, comments=[f"Fig. 4 time histories; storey m = {_mass_text(mass)} kg"])
    return responses


# ------------------------------------------------------------------ Figs. 6 and 8

def _spectra(families: dict[str, DesignFamily], ratios: np.ndarray, jobs: int, progress: bool, ap: float,
             Tp: float) -> dict[str, PulseSpectrum]:
    return pulse_spectra(families, ratios, ap=ap, Tp=Tp, jobs=jobs, progress=progress)


def _plot_spectra(path: pathlib.Path, title: str, panels: dict[str, dict[str, PulseSpectrum]]) -> None:
    fig, axes = new_figure(3, len(panels), figsize=(5.2 * len(panels), 9.5), sharex=True, squeeze=False)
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
            for row, axis in enumerate(AXES):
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
    save_png(fig, path)


def _write_spectra_csv(path: pathlib.Path, title: str, spectra: dict[str, PulseSpectrum]) -> None:
    first = next(iter(spectra.values()))
    columns = {"T0/Tp": first.period_ratio}
    for key, spectrum in spectra.items():
        data = spectrum.normalized()
        for axis in AXES:
            columns[f"{key}:{axis}"] = data[axis]
    write_table(path, columns, dict.fromkeys(columns, "-"),
                comments=[f"{title}; symmetric Ricker pulse, ap = {first.ap:.6g} m/s^2, Tp = {first.Tp:g} s, "
                          f"m = {first.mass:g} kg; values are normalised as their names say"])


def _spectra_figure(stem: pathlib.Path, title: str, caption: str, families: dict[str, DesignFamily],
                    panels: dict[str, str], ratios, jobs, progress, ap, Tp) -> dict[str, PulseSpectrum]:
    """The spectra of `families`, drawn to `stem`.png (a panel per heading of `panels`,
    showing every family but those whose key starts with the panel's excluded prefix) and
    written to `stem`.csv under `caption`."""
    spectra = _spectra(families, ratios, jobs, progress, ap, Tp)
    _plot_spectra(stem.with_suffix(".png"), title,
                  {heading: {k: s for k, s in spectra.items() if not k.startswith(excluded)}
                   for heading, excluded in panels.items()})
    _write_spectra_csv(stem.with_suffix(".csv"), caption, spectra)
    return spectra


def fig6(
    out_dir: pathlib.Path,
    ratios: np.ndarray,
    *,
    jobs: int = 1,
    progress: bool = False,
    sigmas: tuple[float, ...] = (0.5, 1.0),  # Fig. 6: sigma = 0.5, 1.0 (solid lines)
    damper_zetas: tuple[float, ...] = (0.1, 0.2, 0.3),  # Fig. 6: zeta_d = 0.1, 0.2, 0.3 (dashed, eq 28)
    ap: float = 0.5 * G,
    Tp: float = 1.0,
) -> dict[str, PulseSpectrum]:
    """Fig. 6: rigid frame, symmetric Ricker (eq 29); left single inerter, right ratcheted pair.

    Args:
        ratios: the values of T0/Tp, (n,) [-].
        jobs: worker processes.
        progress: show progress bars.
        sigmas: sigma = M_R / m of the inerters [-], each as a single chain and as a pair.
        damper_zetas: added damping ratios zeta_d of the comparison dampers [-].
        ap: peak ground acceleration of the pulse [m/s^2] (the axes divide it out).
        Tp: period of the pulse [s] (the axes divide it out).
    """
    families = {"bare": DesignFamily(0.0, label="bare storey")}
    for sigma in sigmas:
        families[f"single_sigma{sigma:g}"] = DesignFamily(sigma, label=f"inerter sigma={sigma:g}")
        families[f"pair_sigma{sigma:g}"] = DesignFamily(sigma, pair=True, label=f"pair sigma={sigma:g}")
    for zeta_d in damper_zetas:
        families[f"damper_zeta{zeta_d:g}"] = DesignFamily(model=ReducedModel.DAMPER, zeta_d=zeta_d,
                                                          label=f"damper zeta_d={zeta_d:g}")
    return _spectra_figure(out_dir / "fig6", "Fig. 6: rigid frame, symmetric Ricker pulse",
                           "Fig. 6 spectra (rigid frame)", families,
                           {"Single inerter (eq 15) vs damper (eq 28)": "pair",
                            "Ratcheted pair (eqs 26-27) vs damper (eq 28)": "single"},
                           ratios, jobs, progress, ap, Tp)


def fig8(
    out_dir: pathlib.Path,
    ratios: np.ndarray,
    *,
    jobs: int = 1,
    progress: bool = False,
    pair: bool = True,
    sigmas: tuple[float, ...] = (0.5, 1.0),  # Fig. 8: sigma = 0.5, 1.0
    lambda_ratios: tuple[float, ...] = (0.01, 0.02, 0.04),  # Fig. 8: lambda/T0 = 0.01, 0.02, 0.04 (eq 41)
    zeta: float = 0.02,  # Fig. 8: zeta = 2 % ("say 2 %", before eq 43)
    tau_ratio: float = 0.01,  # Fig. 8: tau_f/T0 = 0.01 (eq 42)
    damper_zetas: tuple[float, ...] = (0.1, 0.3),  # Fig. 8: zeta_d = 0.1, 0.3 (eq 44)
    damper_lambda_ratio: float = 0.02,  # eq 46: the dampers' frame, as stiff as sigma = 1's at lambda/T0 = 0.02
    damper_frame_sigma: float = 1.0,
    ap: float = 0.5 * G,
    Tp: float = 1.0,
) -> dict[str, PulseSpectrum]:
    """Fig. 8: flexible frame (eqs 38-43), symmetric Ricker (eq 29); left single inerter,
    right ratcheted pair (eqs 52-53), both against Maxwell dampers (eq 44).

    Args:
        ratios: the values of T0/Tp, (n,) [-].
        jobs: worker processes.
        progress: show progress bars.
        pair: compute the ratcheted pairs too (the right panel).
        sigmas: sigma = M_R / m of the inerters [-].
        lambda_ratios: the frames' lambda / T0 [-] (eq 41).
        zeta: storey damping ratio [-].
        tau_ratio: the frames' tau_f / T0 [-] (eq 42).
        damper_zetas: added damping ratios zeta_d of the Maxwell dampers [-].
        damper_lambda_ratio: lambda / T0 [-] of the inerter whose frame the dampers share (eq 46).
        damper_frame_sigma: sigma [-] of that inerter.
        ap: peak ground acceleration of the pulse [m/s^2] (the axes divide it out).
        Tp: period of the pulse [s] (the axes divide it out).
    """
    common = dict(zeta=zeta, tau_ratio=tau_ratio)
    families = {"bare": DesignFamily(0.0, zeta=zeta, label=f"bare storey, zeta={zeta:g}")}
    for sigma in sigmas:
        for lam in lambda_ratios:
            families[f"single_sigma{sigma:g}_lambda{lam:g}"] = DesignFamily(
                sigma, lambda_ratio=lam, label=f"sigma={sigma:g}, lambda/T0={lam:g}", **common)
            if pair:
                families[f"pair_sigma{sigma:g}_lambda{lam:g}"] = DesignFamily(
                    sigma, lambda_ratio=lam, pair=True, label=f"pair sigma={sigma:g}, lambda/T0={lam:g}", **common)
    for zeta_d in damper_zetas:
        families[f"maxwell_zeta{zeta_d:g}"] = DesignFamily(
            model=ReducedModel.MAXWELL, zeta_d=zeta_d, lambda_ratio=damper_lambda_ratio,
            frame_sigma=damper_frame_sigma,
            label=f"damper zeta_d={zeta_d:g} (frame of sigma={damper_frame_sigma:g}, "
                  f"lambda/T0={damper_lambda_ratio:g})", **common)
    panels = {"Single inerter (eqs 38-43) vs Maxwell damper (eq 44)": "pair"}
    if pair:
        panels["Ratcheted pair (eqs 52-53) vs Maxwell damper (eq 44)"] = "single"
    return _spectra_figure(out_dir / "fig8",
                           f"Fig. 8: flexible frame, zeta = {zeta:g}, tau_f/T0 = {tau_ratio:g}, symmetric Ricker",
                           "Fig. 8 spectra (flexible frame)", families, panels, ratios, jobs, progress, ap, Tp)


def fig6_hardware(
    out_dir: pathlib.Path,
    ratios: np.ndarray,
    *,
    jobs: int = 1,
    progress: bool = False,
    sigma: float = 1.0,  # Fig. 6 right: sigma = 1
    braking_ratio: float = DEFAULT_BRAKING_RATIO,
    ap: float = 0.5 * G,
    Tp: float = 1.0,
) -> dict[str, PulseSpectrum]:
    """Fig. 6 right, the idealisation (eqs 26-27) beside the multibody ratcheted pair with
    no generators, generators always on, and idle generators (real masses, rigid frame).

    Args:
        ratios: the values of T0/Tp, (n,) [-].
        jobs: worker processes (the multibody points are computed one by one).
        progress: show progress bars.
        sigma: sigma = M_R / m of each chain [-].
        braking_ratio: the generators' braking time of a free chain per T0 [-] (`inerter.hardware.design`).
        ap: peak ground acceleration of the pulse [m/s^2].
        Tp: period of the pulse [s].
    """
    hardware = dict(pair=True, engine=Engine.MUJOCO, braking_ratio=braking_ratio)
    families = {
        "idealisation": DesignFamily(sigma, pair=True, label=f"eqs 26-27, sigma={sigma:g}"),
        "hardware_none": DesignFamily(sigma, label="multibody, no generators", **hardware),
        "hardware_always": DesignFamily(sigma, generator=GeneratorMode.ALWAYS, label="multibody, generators always on",
                                        **hardware),
        "hardware_idle": DesignFamily(sigma, generator=GeneratorMode.IDLE, label="multibody, idle generators",
                                      **hardware),
    }
    spectra = _spectra(families, ratios, jobs, progress, ap, Tp)
    fig, axes = new_figure(3, 1, figsize=(7.5, 10), sharex=True)
    styles = {"idealisation": dict(color="k", lw=2.0), "hardware_none": dict(color="tab:red", ls="--"),
              "hardware_always": dict(color="tab:blue", ls="-."), "hardware_idle": dict(color="tab:green", ls=":",
                                                                                        lw=2.0)}
    for key, spectrum in spectra.items():
        data = spectrum.normalized()
        for row, axis in enumerate(AXES):
            axes[row].plot(data["T0/Tp"], data[axis], label=spectrum.family.label, **styles[key])
    for row in range(3):
        axes[row].set_ylabel(_YLABELS[row])
        axes[row].grid(alpha=0.3)
        axes[row].set_ylim(bottom=0.0)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("$T_0 / T_p$")
    fig.suptitle(f"Fig. 6 right, ratcheted pair (sigma = {sigma:g}): the idealisation and the hardware\n"
                 f"symmetric Ricker; generators brake a free chain in {braking_ratio:g} T0")
    fig.tight_layout()
    save_png(fig, out_dir / "fig6_hardware.png")
    _write_spectra_csv(out_dir / "fig6_hardware.csv", "Fig. 6 right, idealisation and multibody pair", spectra)
    return spectra


def fig5(
    out_dir: str | os.PathLike[str],
    records: Mapping[str, tuple[Record, PulseKind]],
) -> dict[str, PulseFit]:
    """The paper's Fig. 5: a wavelet fitted to each record, one panel per record.

    Fits each record over its whole length with `fit_pulse` and writes into `out_dir`:

    - ``fig5.png``: one panel per record, record and wavelet in g against time;
    - ``fig5.csv``: a ``#`` line giving the units, a header, then one row per record:
      ``record,kind,polarity,ap,Tp,t0,residual`` with ap [m/s^2], Tp [s], t0 [s],
      residual [-] (`PulseFit.residual`).

    Parameters
    ----------
    out_dir : str or path-like
        Output folder (created if missing).
    records : mapping of str to (Record, PulseKind)
        Panel name (the CSV's ``record`` column) to the record and the wavelet to fit; at
        least one.

    Returns
    -------
    dict of str to PulseFit
        The fits, by the keys of `records`.
    """
    if not isinstance(records, Mapping) or not records:
        raise InputError(
            f"records = {records!r:.60}: expected a non-empty dict of name -> (Record, PulseKind)"
        )
    fits: dict[str, PulseFit] = {}
    pairs: dict[str, tuple[Record, PulseKind]] = {}
    for name, value in records.items():
        try:
            record, kind = value
        except (TypeError, ValueError):
            raise InputError(
                f"records[{name!r}]: expected a pair (Record, PulseKind), got {value!r:.60}"
            ) from None
        pairs[str(name)] = (record, PulseKind(kind))
        fits[str(name)] = fit_pulse(record, kind)

    out = pathlib.Path(out_dir)
    fig, axes = new_figure(len(fits), 1, figsize=(9, 3.0 * len(fits) + 0.4), squeeze=False)
    fig.set_layout_engine("constrained")
    axes = axes[:, 0]
    for ax, (name, fit) in zip(axes, fits.items()):
        draw_fit(ax, fit, pairs[name][0], title=name)
    axes[-1].set_xlabel("time [s]")
    save_png(fig, out / "fig5.png")

    columns = {"record": list(fits), "kind": [f.kind.value for f in fits.values()],
               "polarity": [float(f.polarity) for f in fits.values()], "ap": [f.ap for f in fits.values()],
               "Tp": [f.Tp for f in fits.values()], "t0": [f.t0 for f in fits.values()],
               "residual": [f.residual for f in fits.values()]}
    write_table(out / "fig5.csv", columns,
                dict(record="-", kind="-", polarity="-", ap="m/s^2", Tp="s", t0="s", residual="-"),
                comments=["Fig. 5 pulse fits (Makris & Kampas 2016, eq 29/30): fit = polarity * wavelet(ap, Tp, t0); "
                          "residual = ||a - fit|| / ||a||"])
    return fits

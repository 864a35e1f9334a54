"""Plots of results a user asks for: record response spectra, gear tooth forces.

Figures are `matplotlib.figure.Figure` objects, never pyplot's, so importing or calling
these leaves the caller's backend as it is; PNGs are written atomically.
"""

from __future__ import annotations

import pathlib

from matplotlib.figure import Figure

from inerter.constants import G
from inerter.io.tables import write_atomically

__all__ = ["new_figure", "record_spectrum", "save_png", "tooth_forces"]


def new_figure(rows: int, cols: int, *, figsize: tuple[float, float], **kwargs):
    """A figure of `figsize` [inch] and its (rows, cols) axes, as pyplot.subplots gives them, without pyplot."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(rows, cols, **kwargs)


def save_png(fig: Figure, path: pathlib.Path) -> None:
    """Writes `fig` as a PNG (110 dpi) to `path`, atomically."""
    with write_atomically(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=110)


# --------------------------------------------------------------------------- loads

def tooth_forces(runs: dict, path: pathlib.Path) -> None:
    """The tangential tooth force of every mesh against time, one panel per chain, for
    each run of `runs` ({label: inerter.analysis.loads.Loads}, e.g. rigid and compliant meshes);
    written as a PNG to `path`."""
    first = next(iter(runs.values()))
    chains = [c.name for c in first.hardware.chains]
    fig, axes = new_figure(len(chains), 1, figsize=(9, 3.2 * len(chains)), sharex=True, squeeze=False)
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
    save_png(fig, pathlib.Path(path))


# --------------------------------------------------------------- record spectra

_SPECTRUM_PANELS = (("psa", "PSA = $\\omega_0^2 S_d$ [g]", 1.0 / G),
                    ("sd", "$S_d$ [cm]", 100.0),
                    ("sa_total", "$S_a$ (total acceleration) [g]", 1.0 / G),
                    ("frame_force", "frame force / (m g) [-]", None))


def record_spectrum(spectrum, path: pathlib.Path) -> None:
    """The field's layout: one panel per quantity against T0 on a log axis, designs as
    curves; for several records the geometric mean with the 16-84 % band (lognormal)."""
    fig, axes = new_figure(2, 2, figsize=(11, 8), sharex=True)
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
    save_png(fig, pathlib.Path(path))

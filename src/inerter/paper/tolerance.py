"""How much backlash and tooth friction a design tolerates: the paper's pulse spectra of a
real gear train (`inerter.reduced.imperfect`, its compiled kernel) over a grid of
backlash and friction, against the ideal device, and the largest play and friction at
which each of the paper's Fig. 6 findings still holds (judged by `inerter.paper.findings`'
rules unchanged).

    from inerter.paper.tolerance import tolerance_study
    study = tolerance_study(1.0, backlash=np.linspace(0, 2e-3, 20), friction=np.linspace(0, 0.2, 20))
    study.limits()     # per amplitude and finding: the largest backlash [m] and mu

The design is the paper's single chain on a rigid frame (`DesignFamily(sigma)`, gears sized
once by `inerter.hardware.design`), realised for each T0 of the spectrum, with the play in
its rack-pinion mesh (where the lumped model is exact) and the friction mu on every mesh.
The pulse is Fig. 6's symmetric Ricker (Tp = 1 s, t0 = 2 Tp) at each amplitude ap.
"""

from __future__ import annotations

import dataclasses
import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from tqdm import tqdm

from inerter.analysis.spectra import DesignFamily, PulseSpectrum, pulse_spectra
from inerter.constants import G
from inerter.errors import InputError, NumericalError
from inerter.hardware.description import Hardware
from inerter.hardware.design import DEFAULT_MASS
from inerter.motions.pulses import RickerPulse
from inerter.paper.findings import Verdict, findings
from inerter.reduced.equations import ReducedModel
from inerter.reduced.exact import interpolation_step
from inerter.reduced.imperfect import ImperfectInerter, fastest_rate, input_grid, mode_tables
from inerter.reduced.imperfect_kernel import run_one

__all__ = ["AMPLITUDES", "BAND", "INPUT_TOLERANCE", "Limit", "ToleranceStudy", "band_departure", "format_limits", "imperfect_design",
           "plot_map", "tolerance_study", "write_tables"]

# The amplitudes at which a device with play and friction is judged [m/s^2]: its response
# depends on amplitude (the 0.1, 0.3 and 0.5 g).
AMPLITUDES = (0.1 * G, 0.3 * G, 0.5 * G)
# The pulse joined by straight lines within this fraction of its peak: a tolerance map's
# peaks need no more, and it sets the cost of each run.
INPUT_TOLERANCE = 1e-5
# The comparison dampers of Fig. 6 [-], whose spectra the findings judge against.
DAMPER_ZETAS = (0.1, 0.2, 0.3)


def imperfect_design(hardware: Hardware, backlash: float, friction: float) -> Hardware:
    """`hardware` with `backlash` [m] in its rack-pinion mesh and tooth friction `friction`
    (mu) [-] on every mesh."""
    chain = hardware.chains[0]
    stages = tuple(dataclasses.replace(s, mesh_friction=friction, backlash=backlash if j == 0 else s.backlash)
                   for j, s in enumerate(chain.stages))
    return dataclasses.replace(hardware, chains=(dataclasses.replace(chain, stages=stages),) + hardware.chains[1:])


@dataclasses.dataclass(frozen=True)
class Limit:
    """How far one finding of the paper survives play and friction, at one amplitude.

    Attributes:
        claim: the finding (`inerter.paper.findings.Finding.claim`).
        ap: the pulse amplitude [m/s^2].
        ideal: whether it holds for the ideal device.
        backlash: the largest backlash of the grid [m] up to which it holds without tooth
            friction (every smaller one too); None where it fails at the smallest.
        friction: the largest mu of the grid up to which it holds without play; None likewise.
        u_peak: the ideal device's peak drift at T0/Tp = 2 [m] (backlash / u_peak is the
            play per drift).
    """

    claim: str
    ap: float
    ideal: bool
    backlash: float | None
    friction: float | None
    u_peak: float


@dataclasses.dataclass(frozen=True, eq=False)
class ToleranceStudy:
    """The peaks of a design with play and friction over a grid, and the ideal's spectra.

    Attributes:
        sigma: the design's sigma [-].
        backlash: (nb,) backlash of the rack-pinion mesh [m], from 0.
        friction: (nf,) mu of every mesh [-], from 0.
        ratios: (nr,) T0/Tp [-].
        amplitudes: (na,) ap [m/s^2].
        Tp: the pulse period [s].
        peaks: (na, nb, nf, nr, 4) [peak u [m], peak total acceleration [m/s^2], peak F1 =
            the rack's tooth force [N], deepest tooth deflection [m]].
        reference: per amplitude, the ideal spectra of Fig. 6 (bare storey, dampers, the
            ideal inerter) the findings compare against.
        mass: the storey mass [kg].
        events: the events the kernel located over every run [-].
    """

    sigma: float
    backlash: np.ndarray
    friction: np.ndarray
    ratios: np.ndarray
    amplitudes: np.ndarray
    Tp: float
    peaks: np.ndarray
    reference: tuple[dict[str, PulseSpectrum], ...]
    mass: float
    events: int
    _verdicts: dict = dataclasses.field(default_factory=dict, init=False, repr=False)

    def departure(self, channel: int) -> np.ndarray:
        """Peak over the ideal device's, less 1, (na, nb, nf, nr) [-], for channel 0 (u),
        1 (total acceleration) or 2 (F1)."""
        ideal = self.peaks[:, :1, :1, :, channel]
        return self.peaks[..., channel] / ideal - 1.0

    def spectra(self, a: int, b: int, f: int) -> dict[str, PulseSpectrum]:
        """The Fig. 6 spectra with the ideal inerter replaced by this play and friction."""
        out = dict(self.reference[a])
        key = f"single_sigma{self.sigma:g}"
        ideal = out[key]
        p = self.peaks[a, b, f]
        out[key] = dataclasses.replace(ideal, peak_u=p[:, 0].copy(), peak_total_acc=p[:, 1].copy(),
                                       peak_frame_force=p[:, 2].copy())
        return out

    def verdicts(self, a: int, b: int, f: int) -> dict[str, bool]:
        """Each single-inerter finding of Fig. 6 (the pair's need the imperfect pair): holds?
        Judged once per grid point (the limits, tables and map all read them)."""
        key = (a, b, f)
        if key not in self._verdicts:
            rows = findings(self.spectra(a, b, f))
            self._verdicts[key] = {r.claim: r.verdict is Verdict.YES for r in rows if "pair" not in r.claim}
        return self._verdicts[key]

    def limits(self) -> list[Limit]:
        """Per amplitude and finding, the largest backlash (without friction) and mu (without
        play) of the grid up to which the finding holds."""
        out = []
        for a, ap in enumerate(self.amplitudes):
            along_b = [self.verdicts(a, b, 0) for b in range(len(self.backlash))]
            along_f = [self.verdicts(a, 0, f) for f in range(len(self.friction))]
            i2 = int(np.argmin(np.abs(self.ratios - 2.0)))
            u_peak = float(self.peaks[a, 0, 0, i2, 0])
            for claim, ideal in along_b[0].items():
                out.append(Limit(claim, float(ap), ideal, _largest(self.backlash, [v[claim] for v in along_b]),
                                 _largest(self.friction, [v[claim] for v in along_f]), u_peak))
        return out


def _largest(values: np.ndarray, holds: list[bool]) -> float | None:
    """The largest of `values` up to which `holds` is true without a break from the first."""
    if not holds[0]:
        return None
    stop = len(holds) if all(holds) else holds.index(False)
    return float(values[stop - 1])


def _check_grid(name: str, values, high: float, unit: str) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or values.size < 1 or not np.all(np.isfinite(values)):
        raise InputError(f"{name}: expected a list of finite numbers", option=name)
    if values[0] != 0.0 or np.any(np.diff(values) <= 0.0) or values[-1] > high:
        raise InputError(f"{name} = {values.tolist()}: allowed rising values from 0 up to {high:g} {unit}".rstrip(),
                         option=name)
    return values


def tolerance_study(sigma: float, *, backlash, friction, ratios=None, amplitudes=AMPLITUDES, Tp: float = 1.0,
                    mass: float = DEFAULT_MASS, progress: bool = False) -> ToleranceStudy:
    """The peaks of the design `sigma` (Fig. 6's single chain) with each backlash [m] of the
    rack-pinion mesh and each tooth friction mu [-], over T0/Tp `ratios` (default 60 points
    from 0.1 to 6, as Fig. 6's), under the symmetric Ricker of each amplitude [m/s^2]."""
    family = DesignFamily(sigma, label=f"inerter sigma={sigma:g}")
    reference_hw = family.hardware(1.0, mass=mass)
    module = reference_hw.chains[0].stages[0].module
    backlash = _check_grid("backlash", backlash, math.pi * module * 0.999, "m (below the rack's circular pitch)")
    friction = _check_grid("friction", friction, 1.0, "")
    ratios = np.linspace(0.1, 6.0, 60) if ratios is None else np.asarray(ratios, dtype=float)
    amplitudes = np.asarray(amplitudes, dtype=float)
    families = {"bare": DesignFamily(0.0, label="bare storey"), f"single_sigma{sigma:g}": family,
                f"pair_sigma{sigma:g}": DesignFamily(sigma, pair=True, label=f"pair sigma={sigma:g}")}
    for zeta_d in DAMPER_ZETAS:
        families[f"damper_zeta{zeta_d:g}"] = DesignFamily(model=ReducedModel.DAMPER, zeta_d=zeta_d,
                                                          label=f"damper zeta_d={zeta_d:g}")
    reference = tuple(pulse_spectra(families, ratios, ap=float(ap), Tp=Tp, mass=mass) for ap in amplitudes)
    peaks = np.zeros((len(amplitudes), len(backlash), len(friction), len(ratios), 4))
    events = 0
    grid_points = [(b, f) for b in range(len(backlash)) for f in range(len(friction))]
    total = len(amplitudes) * len(ratios)
    with tqdm(total=total, desc="tolerance", unit="spectrum point", disable=None if progress else True,
              leave=False) as bar, ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:  # run_one frees the GIL
        for a, ap in enumerate(amplitudes):
            motion = RickerPulse(float(ap), Tp, 2.0 * Tp)
            fine = interpolation_step(motion, tolerance=INPUT_TOLERANCE)
            for r, ratio in enumerate(ratios):
                base = family.hardware(ratio * Tp, mass=mass)
                models = {(b, f): ImperfectInerter.from_hardware(imperfect_design(base, backlash[b], friction[f]))
                          for b, f in grid_points}
                rate = max(fastest_rate(models[key]) for key in ((0, 0), (len(backlash) - 1, 0)))
                grid = input_grid(base, motion, rate, dt=min(ratio * Tp, Tp) / 400.0, fine=fine)
                keys = list(models)
                out = np.zeros((len(keys), 5))
                counters = np.zeros((len(keys), 2), dtype=np.int64)
                empty = np.zeros((0, 8))

                tables = [mode_tables(models[key], grid.hs) for key in keys]  # in Python, under the GIL

                def run(i, grid=grid, tables=tables, out=out, counters=counters, empty=empty):
                    run_one(*tables[i], grid.ag, grid.counts, grid.out_at, grid.hs, out[i], empty, counters[i])

                list(pool.map(run, range(len(keys))))  # the kernel releases the GIL: both cores
                if np.any(counters[:, 1]):
                    raise NumericalError(f"T0/Tp = {ratio:g}: a run located more than a million events "
                                         "(chatter); report this as a bug")
                events += int(counters[:, 0].sum())
                for (b, f), p in zip(keys, out):
                    peaks[a, b, f, r] = p[:4]
                bar.update(1)
    return ToleranceStudy(float(sigma), backlash, friction, ratios, amplitudes, Tp, peaks, reference, mass, events)


# The band of T0/Tp where the paper's Fig. 6 findings are judged (Sa: 1.5 to 3).
BAND = (1.5, 3.0)
CHANNEL_NAMES = ("peak u", "peak total acceleration", "peak tooth force (rack)")


def band_departure(study: ToleranceStudy, channel: int) -> np.ndarray:
    """The largest |departure| from the ideal over the band BAND of T0/Tp, signed as that
    extreme, (na, nb, nf) [-] for channel 0 (u), 1 (total acceleration) or 2 (F1)."""
    inside = (study.ratios > BAND[0]) & (study.ratios < BAND[1])
    if not inside.any():
        raise InputError(f"ratios: none inside the band {BAND[0]:g} < T0/Tp < {BAND[1]:g} the findings judge",
                         option="ratios")
    d = study.departure(channel)[..., inside]
    worst = np.take_along_axis(d, np.argmax(np.abs(d), axis=-1)[..., None], axis=-1)[..., 0]
    return worst


def write_tables(study: ToleranceStudy, folder) -> list:
    """`tolerance-map.csv` (per amplitude, backlash and mu: the band's departures and how
    many findings hold) and `tolerance-limits.csv` (`ToleranceStudy.limits`) in `folder`;
    returns their paths."""
    import pathlib

    from inerter.io.tables import write_table

    folder = pathlib.Path(folder)
    a, b, f = np.meshgrid(np.arange(len(study.amplitudes)), np.arange(len(study.backlash)),
                          np.arange(len(study.friction)), indexing="ij")
    a, b, f = a.ravel(), b.ravel(), f.ravel()
    held = np.array([sum(study.verdicts(i, j, k).values()) for i, j, k in zip(a, b, f)])
    columns = {"ap": study.amplitudes[a] / G, "backlash": study.backlash[b] * 1e3, "mu": study.friction[f]}
    for c, name in enumerate(("u", "total_acc", "tooth_force")):
        columns[f"{name}_departure"] = band_departure(study, c)[a, b, f]
    columns["findings_held"] = held
    units = {"ap": "g", "backlash": "mm", "mu": "-", "u_departure": "-", "total_acc_departure": "-",
             "tooth_force_departure": "-", "findings_held": "-"}
    comments = [f"tolerance study: sigma = {study.sigma:g}, symmetric Ricker Tp = {study.Tp:g} s; departures are "
                f"the largest over {BAND[0]:g} < T0/Tp < {BAND[1]:g} of peak / ideal peak - 1",
                "backlash in the rack-pinion mesh; mu on every mesh; findings: the single inerter's of Fig. 6"]
    paths = [folder / "tolerance-map.csv", folder / "tolerance-limits.csv"]
    write_table(paths[0], columns, units, comments=comments)
    limits = study.limits()
    write_table(paths[1], {
        "claim": [x.claim for x in limits], "ap": [x.ap / G for x in limits],
        "ideal_holds": ["yes" if x.ideal else "no" for x in limits],
        "largest_backlash": [np.nan if x.backlash is None else x.backlash * 1e3 for x in limits],
        "backlash_per_u_peak": [np.nan if x.backlash is None else x.backlash / x.u_peak for x in limits],
        "largest_mu": [np.nan if x.friction is None else x.friction for x in limits],
    }, {"claim": "-", "ap": "g", "ideal_holds": "-", "largest_backlash": "mm", "backlash_per_u_peak": "-",
        "largest_mu": "-"}, comments=comments[:1] + ["the largest of the grid up to which the finding holds "
                                                      "(backlash without friction, mu without play); nan: none"])
    return paths


def format_limits(study: ToleranceStudy) -> str:
    """`ToleranceStudy.limits` as a text table."""
    rows = study.limits()
    width = max(len(r.claim) for r in rows)
    lines = [f"{'finding (Fig. 6, single inerter)':<{width}}  ap [g]  ideal  largest backlash [mm] (/u_peak)"
             "  largest mu", "-" * (width + 70)]
    for r in rows:
        backlash = "fails at the smallest" if r.backlash is None else f"{r.backlash * 1e3:.3g} ({r.backlash / r.u_peak:.2g})"
        friction = "fails at the smallest" if r.friction is None else f"{r.friction:.3g}"
        lines.append(f"{r.claim:<{width}}  {r.ap / G:>6.2g}  {'yes' if r.ideal else 'no':>5}  {backlash:>31}  {friction}")
    return "\n".join(lines)


def plot_map(study: ToleranceStudy, path) -> None:
    """The map: per amplitude (rows) and channel (columns), the band's departure from the
    ideal over backlash [mm] and mu, with the line inside which every finding that holds
    for the ideal device still holds."""
    from inerter.analysis.plots import new_figure, save_png

    na = len(study.amplitudes)
    fig, axes = new_figure(na, 3, figsize=(12.0, 3.2 * na + 0.6), squeeze=False)
    fig.set_layout_engine("constrained")
    x, y = study.backlash * 1e3, study.friction
    for i, ap in enumerate(study.amplitudes):
        ideal = study.verdicts(i, 0, 0)
        wanted = [c for c, holds in ideal.items() if holds]
        all_hold = np.array([[all(study.verdicts(i, b, f)[c] for c in wanted) for f in range(len(y))]
                             for b in range(len(x))], dtype=float)
        for c, name in enumerate(CHANNEL_NAMES):
            ax = axes[i, c]
            d = 100.0 * band_departure(study, c)[i]
            limit = max(float(np.max(np.abs(d))), 1e-9)
            mesh = ax.pcolormesh(x, y, d.T, shading="nearest", cmap="RdBu_r", vmin=-limit, vmax=limit)
            if x[1] > 0 and x[-1] / x[1] > 50:  # log-spaced grids from 0: symmetric-log axes
                ax.set_xscale("symlog", linthresh=x[1])
            if y[1] > 0 and y[-1] / y[1] > 50:
                ax.set_yscale("symlog", linthresh=y[1])
            fig.colorbar(mesh, ax=ax, label="departure from the ideal [%]")
            if len(x) > 1 and len(y) > 1 and 0.0 < all_hold.mean() < 1.0:
                ax.contour(x, y, all_hold.T, levels=[0.5], colors="k", linewidths=1.5)
            ax.set_title(f"{name}, ap = {ap / G:.2g} g", fontsize=10)
            ax.set_xlabel("backlash of the rack-pinion mesh [mm]")
            ax.set_ylabel("tooth friction mu [-]")
    fig.suptitle(f"sigma = {study.sigma:g}: worst departure over {BAND[0]:g} < T0/Tp < {BAND[1]:g} "
                 "(black line: where the ideal's Fig. 6 findings stop holding)", fontsize=11)
    save_png(fig, path)

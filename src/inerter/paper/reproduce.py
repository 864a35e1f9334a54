"""`reproduce`: every figure and finding of the paper into one folder (`inerter paper`)."""

from __future__ import annotations

import pathlib
import time
from collections.abc import Callable
from importlib import resources

import numpy as np

from inerter.constants import G
from inerter.design import design
from inerter.motions import SinePulse, load_at2
from inerter.multibody import simulate_mujoco
from inerter.paper import figures
from inerter.paper.findings import Finding, findings, format_findings, write_findings
from inerter.pulsefit import SAN_FERNANDO_1971_FAULT_NORMAL_DEG, PulseFit, PulseKind, rotate
from inerter.recording import record

__all__ = ["PACOIMA", "fig4_recordings", "fig5_pacoima", "reproduce"]

# The 1971 San Fernando record at Pacoima Dam (PEER RSN77): its two components and azimuths [deg].
PACOIMA = ("RSN77_SFERN_PUL164-hor1.AT2", 164.0, "RSN77_SFERN_PUL254-hor2.AT2", 254.0)


def fig4_recordings(folder: pathlib.Path) -> list[pathlib.Path]:
    """The Fig. 4 set-ups in full mechanics (T0 = 1 s, sigma = 1, the one-sine pulse of
    ap = 0.5 g, Tp = 0.5 s), as Rerun recordings in `folder`; their paths."""
    motion = SinePulse(0.5 * G, 0.5)
    out = []
    for name, hardware in (("fig4-single", design(1.0, 1.0, name="fig4-single")),
                           ("fig4-pair-idle", design(1.0, 1.0, pair=True, generator="idle", name="fig4-pair-idle"))):
        path = pathlib.Path(folder) / f"{name}.rrd"
        record(simulate_mujoco(hardware, motion, duration=4.0), path)
        out.append(path)
    return out


def fig5_pacoima(out: pathlib.Path) -> dict[str, PulseFit]:
    """Fig. 5: Ricker wavelets fitted to the 1971 San Fernando record at Pacoima Dam, both
    components rotated to the fault normal (the paper's Fig. 5 also fits 1992 Erzincan NS,
    which the project does not hold)."""
    folder = resources.files("inerter") / "data"
    h1, h2 = (load_at2(folder / PACOIMA[0]), load_at2(folder / PACOIMA[2]))
    normal = rotate(h1, PACOIMA[1], h2, PACOIMA[3], SAN_FERNANDO_1971_FAULT_NORMAL_DEG)
    return figures.fig5(out, {"Pacoima Dam fault normal (antisymmetric)": (normal, PulseKind.RICKER_ANTI),
                              "Pacoima Dam fault normal (symmetric)": (normal, PulseKind.RICKER)})


def reproduce(out: pathlib.Path, *, points: int = 60, jobs: int = 2, recordings: pathlib.Path | None = None,
              fig8: bool = True, log: Callable[[str], None] = print) -> list[Finding]:
    """Figs. 4, 5, 6 (with its multibody twin) and 8 and the findings into `out`, the Rerun
    recordings of Fig. 4 into `recordings` (none if None), `points` values of T0/Tp in
    0.1-6 per spectrum over `jobs` processes; `log` gets a line per file. Returns the findings."""
    out = pathlib.Path(out)
    ratios = np.linspace(0.1, 6.0, points)
    start = time.perf_counter()
    log(f"Reproducing Makris & Kampas (2016) from the reduced models into {out}/ ...")
    figures.fig4(out)
    log("  fig4.png, fig4.csv  (one-sine pulse, single inerter and pair)")
    fits = fig5_pacoima(out)
    fn = fits["Pacoima Dam fault normal (antisymmetric)"]
    log(f"  fig5.png, fig5.csv  (pulses fitted to Pacoima Dam 1971: fault normal Tp = {fn.Tp:.3g} s, "
        f"ap = {fn.ap / G:.3g} g)")
    fig6 = figures.fig6(out, ratios, jobs=jobs, progress=True)
    log(f"  fig6.png, fig6.csv  (rigid frame spectra, {len(ratios)} periods)")
    fig8_spectra = None
    if fig8:
        fig8_spectra = figures.fig8(out, ratios, jobs=jobs, progress=True)
        log("  fig8.png, fig8.csv  (flexible frame spectra)")
    reduced_time = time.perf_counter() - start
    figures.fig6_hardware(out, ratios[::2], jobs=jobs, progress=True)
    log("  fig6_hardware.png, .csv  (Fig. 6 right: eqs 26-27 beside the multibody pair)")
    if recordings is not None:
        paths = fig4_recordings(pathlib.Path(recordings))
        log(f"  {', '.join(str(r) for r in paths)}  (Rerun recordings of the Fig. 4 set-ups)")
    rows = findings(fig6, fig8_spectra=fig8_spectra)
    write_findings(out / "findings.csv", rows)
    log("")
    log(format_findings(rows))
    log(f"\n{sum(r.holds for r in rows)} of {len(rows)} findings hold, "
        f"{sum(r.verdict.value == 'partly' for r in rows)} partly; "
        f"{time.perf_counter() - start:.0f} s (the reduced-model figures {reduced_time:.1f} s); "
        f"wrote {out}/findings.csv")
    return rows

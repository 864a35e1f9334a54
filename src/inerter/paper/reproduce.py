"""`reproduce`: every figure and finding of the paper into one folder (`inerter paper`)."""

from __future__ import annotations

import importlib.metadata
import json
import pathlib
import pickle
import time
from collections.abc import Callable
from importlib import resources

import numpy as np

from inerter.constants import G
from inerter.hardware.design import design
from inerter.errors import InputError
from inerter.io.tables import write_atomically
from inerter.motions.records import load_at2
from inerter.motions.pulses import SinePulse
from inerter.multibody.engine import simulate_mujoco
from inerter.paper import figures
from inerter.paper.experiments import REPRODUCE_JOBS, REPRODUCE_POINTS
from inerter.paper.findings import Finding, findings, format_findings, write_findings
from inerter.analysis.pulsefit import SAN_FERNANDO_1971_FAULT_NORMAL_DEG, PulseFit, PulseKind, rotate
from inerter.multibody.recording import record

__all__ = ["MANIFEST", "fig4_recordings", "fig5_pacoima", "reproduce"]


def fig4_recordings(folder: pathlib.Path, *, period: float = 1.0, sigma: float = 1.0, ap: float = 0.5 * G,
                    Tp: float = 0.5, duration: float = 4.0) -> list[pathlib.Path]:
    """The Fig. 4 set-ups in full mechanics, the single chain and the pair with idle
    generators, as Rerun recordings in `folder`; their paths.

    Args:
        folder: where the recordings go.
        period: storey period T0 [s] (Fig. 4: 1.0 s).
        sigma: sigma = M_R / m of each chain [-] (Fig. 4: 1).
        ap: amplitude of the one-sine pulse [m/s^2] (Fig. 4: 0.5 g).
        Tp: period of the one-sine pulse [s] (Fig. 4: 0.5 s).
        duration: simulated time [s] (Fig. 4: 4 s).
    """
    motion = SinePulse(ap, Tp)
    out = []
    for name, hardware in (("fig4-single", design(period, sigma, name="fig4-single")),
                           ("fig4-pair-idle", design(period, sigma, pair=True, generator="idle",
                                                     name="fig4-pair-idle"))):
        path = pathlib.Path(folder) / f"{name}.rrd"
        record(simulate_mujoco(hardware, motion, duration=duration), path)
        out.append(path)
    return out


def fig5_pacoima(
    out: pathlib.Path,
    *,
    # The 1971 San Fernando record at Pacoima Dam (PEER RSN77): its two components, each
    # with the azimuth [deg] it is positive towards (Fig. 5's near-fault record).
    components: tuple[tuple[str, float], tuple[str, float]] = (("RSN77_SFERN_PUL164-hor1.AT2", 164.0),
                                                               ("RSN77_SFERN_PUL254-hor2.AT2", 254.0)),
    azimuth_deg: float = SAN_FERNANDO_1971_FAULT_NORMAL_DEG,
) -> dict[str, PulseFit]:
    """Fig. 5: Ricker wavelets (eqs 29, 30) fitted to the 1971 San Fernando record at
    Pacoima Dam, both components rotated to the fault normal (the paper's Fig. 5 also fits
    1992 Erzincan NS, which the project does not hold).

    Args:
        out: the folder for fig5.png and fig5.csv.
        components: the two horizontal components, as (file in `inerter/data`, azimuth
            [deg clockwise from north] of its positive direction).
        azimuth_deg: the direction the record is rotated to [deg clockwise from north].
    """
    folder = resources.files("inerter") / "data"
    (first, first_azimuth), (second, second_azimuth) = components
    normal = rotate(load_at2(folder / first), first_azimuth, load_at2(folder / second), second_azimuth, azimuth_deg)
    return figures.fig5(out, {"Pacoima Dam fault normal (antisymmetric)": (normal, PulseKind.RICKER_ANTI),
                              "Pacoima Dam fault normal (symmetric)": (normal, PulseKind.RICKER)})


MANIFEST = "manifest.json"


class _Manifest:
    """`manifest.json` in the output folder: the settings of the run and the steps done,
    each with its files and, in `.resume/<step>.pickle`, its data (what the findings need).
    Written after every step, so an interrupted run leaves a mark of what is complete; a
    rerun with the same settings redoes only what is missing (after a complete run, all)."""

    def __init__(self, out: pathlib.Path, settings: dict) -> None:
        self.out, self.settings = out, settings
        self.path = out / MANIFEST
        self.steps: dict[str, dict] = {}
        try:
            old = json.loads(self.path.read_text())
        except (OSError, ValueError):
            old = None
        if (old and not old.get("complete") and old.get("settings") == settings
                and old.get("inerter") == importlib.metadata.version("inerter")):  # an interrupted run
            self.steps = {name: step for name, step in old.get("steps", {}).items()
                          if all((out / f).is_file() for f in step["files"])
                          and (out / ".resume" / f"{name}.pickle").is_file()}

    def done(self, name: str) -> tuple[bool, object]:
        """Whether a previous run finished step `name`, and its data."""
        if name not in self.steps:
            return False, None
        with open(self.out / ".resume" / f"{name}.pickle", "rb") as handle:
            return True, pickle.load(handle)

    def finish(self, name: str, files: list[str], data, seconds: float) -> None:
        with write_atomically(self.out / ".resume" / f"{name}.pickle", "wb") as handle:
            pickle.dump(data, handle)
        self.steps[name] = {"files": files, "seconds": round(seconds, 3)}
        self.write(complete=False)

    def write(self, *, complete: bool) -> None:
        with write_atomically(self.path) as handle:
            json.dump({"inerter": importlib.metadata.version("inerter"), "complete": complete,
                       "settings": self.settings, "steps": self.steps}, handle, indent=1)


def reproduce(out: pathlib.Path, *, points: int = REPRODUCE_POINTS, jobs: int = REPRODUCE_JOBS,
              recordings: pathlib.Path | None = None, fig8: bool = True, log: Callable[[str], None] = print,
              ratio_range: tuple[float, float] = (0.1, 6.0)) -> list[Finding]:
    """Figs. 4, 5, 6 (with its multibody twin) and 8 and the findings into `out`, the Rerun
    recordings of Fig. 4 into `recordings` (none if None), `points` values of T0/Tp [-] in
    `ratio_range` (the abscissa of Figs. 6 and 8: 0.1-6) per spectrum over `jobs`
    processes, every other one for the multibody twin; `log` gets a line per file. Returns
    the findings.

    `out/manifest.json` records what is complete (`complete` turns true at the end); a rerun
    with the same `points`, `ratio_range`, `fig8` and recordings folder after an
    interruption redoes only the steps that are missing."""
    out = pathlib.Path(out)
    ratios = np.linspace(*ratio_range, points)
    if not np.any((ratios > 1.5) & (ratios < 3.0)):  # the band the findings judge (Figs. 6 and 8)
        enough = next(n for n in range(2, 10_000) if np.any(np.abs(np.linspace(*ratio_range, n) - 2.25) < 0.75))
        raise InputError(f"points = {points}: no T0/Tp of {points} in {ratio_range[0]:g}-{ratio_range[1]:g} falls in "
                         f"1.5 < T0/Tp < 3, the band the paper's findings are judged on; give points >= {enough}",
                         option="points")
    start = time.perf_counter()
    settings = {"points": points, "fig8": fig8, "recordings": None if recordings is None else str(recordings)}
    if tuple(ratio_range) != (0.1, 6.0):  # the paper's range leaves the manifest as it was
        settings["ratio_range"] = [float(x) for x in ratio_range]
    manifest = _Manifest(out, settings)
    if manifest.steps:
        log(f"Resuming in {out}/: {', '.join(manifest.steps)} done before")
    log(f"Reproducing Makris & Kampas (2016) from the reduced models into {out}/ ...")

    def step(name: str, files: list[str], compute: Callable[[], object], note: str):
        found, data = manifest.done(name)
        if not found:
            begun = time.perf_counter()
            data = compute()
            manifest.finish(name, files, data, time.perf_counter() - begun)
        log(f"  {', '.join(files)}  ({note(data) if callable(note) else note})")
        return data

    step("fig4", ["fig4.png", "fig4.csv"], lambda: figures.fig4(out),
         "one-sine pulse, single inerter and pair")
    step("fig5", ["fig5.png", "fig5.csv"], lambda: fig5_pacoima(out),
         lambda f: "pulses fitted to Pacoima Dam 1971: fault normal Tp = "
                   f"{f['Pacoima Dam fault normal (antisymmetric)'].Tp:.3g} s, "
                   f"ap = {f['Pacoima Dam fault normal (antisymmetric)'].ap / G:.3g} g")
    fig6 = step("fig6", ["fig6.png", "fig6.csv"], lambda: figures.fig6(out, ratios, jobs=jobs, progress=True),
                f"rigid frame spectra, {len(ratios)} periods")
    fig8_spectra = None
    if fig8:
        fig8_spectra = step("fig8", ["fig8.png", "fig8.csv"],
                            lambda: figures.fig8(out, ratios, jobs=jobs, progress=True), "flexible frame spectra")
    reduced_time = time.perf_counter() - start
    step("fig6_hardware", ["fig6_hardware.png", "fig6_hardware.csv"],
         lambda: figures.fig6_hardware(out, ratios[::2], jobs=jobs, progress=True),
         "Fig. 6 right: eqs 26-27 beside the multibody pair")
    if recordings is not None:
        folder = pathlib.Path(recordings)
        paths = step("recordings", [], lambda: [str(p) for p in fig4_recordings(folder)],
                     "Rerun recordings of the Fig. 4 set-ups")
        log(f"  {', '.join(paths)}")
    rows = findings(fig6, fig8_spectra=fig8_spectra)
    write_findings(out / "findings.csv", rows)
    manifest.write(complete=True)
    log("")
    log(format_findings(rows))
    if fig8_spectra is None:
        log("(Fig. 8 was not computed: the findings rest on Fig. 6 alone)")
    log(f"\n{sum(r.holds for r in rows)} of {len(rows)} findings hold, "
        f"{sum(r.verdict.value == 'partly' for r in rows)} partly; "
        f"{time.perf_counter() - start:.0f} s (the reduced-model figures {reduced_time:.1f} s); "
        f"wrote {out}/findings.csv and {out}/{MANIFEST}")
    return rows

"""Tests of inerter.analysis.plots: the spectra and tooth-force figures a user asks for."""

from __future__ import annotations

import numpy as np

from inerter.hardware.design import design
from inerter.analysis.loads import simulate_loads
from inerter.motions.pulses import RickerPulse
from inerter.analysis.plots import record_spectrum, tooth_forces
from inerter.analysis.spectra import parse_design, response_spectrum

PNG = b"\x89PNG\r\n\x1a\n"


def test_record_spectrum_of_an_ensemble_writes_a_png_without_leftovers(tmp_path, elcentro):
    half = type(elcentro)("half", elcentro.time_step, 0.5 * elcentro.samples)
    spectrum = response_spectrum([elcentro, half], np.geomspace(0.1, 3.0, 12),
                                 designs=[parse_design("bare"), parse_design("inerter:sigma=1")])
    record_spectrum(spectrum, tmp_path / "s.png")
    assert (tmp_path / "s.png").read_bytes()[:8] == PNG
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.png"]


def test_tooth_forces_plots_every_run_given(tmp_path):
    hardware = design(1.0, 1.0)
    loads = simulate_loads(hardware, RickerPulse(5.0, 0.5, 1.0), duration=1.0)
    tooth_forces({"rigid": loads}, tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 10_000

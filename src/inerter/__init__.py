"""inerter: seismic protection with supplemental rotational inertia.

The reduced models of Makris & Kampas (2016) and a multibody model of the real hardware,
both derived from one hardware description; response spectra of records::

    import numpy as np
    import inerter
    hw = inerter.design(1.0, 1.0, pair=True)                  # T0 = 1 s, sigma = 1
    r = inerter.simulate(hw, "ricker:ap=0.5g,Tp=0.5,t0=1.5")  # the paper's eqs 26-27, exact
    m = inerter.simulate(hw, "ricker:ap=0.5g,Tp=0.5,t0=1.5", engine="mujoco")
    r.peaks(), m["front_clutch_torque"]                        # named channels, SI units
    record = inerter.bundled_record("RSN6_IMPVALL.I_I-ELC180-hor1.AT2")  # El Centro 1940
    s = inerter.response_spectrum(record, np.geomspace(0.05, 10, 100),
                                  [inerter.parse_design("bare"), inerter.parse_design("pair:sigma=1")])
    s.psa                                                      # (records, designs, periods) [m/s^2]
"""


__version__ = __import__("importlib.metadata").metadata.version("inerter")  # pyproject.toml's, the one source

# Every name is imported on first use, so that `import inerter` (and the command line's
# start) costs nothing until a name is asked for: numpy and scipy come with the reduced
# models, MuJoCo, Rerun and scipy.optimize with the others.
_LAZY = {
    "G": "inerter.constants",
    "at_period": "inerter.hardware.design",
    "design": "inerter.hardware.design",
    "InputError": "inerter.errors",
    "NumericalError": "inerter.errors",
    "Hardware": "inerter.hardware.description",
    "load_hardware": "inerter.hardware.files",
    "AntisymmetricRickerPulse": "inerter.motions.pulses",
    "Record": "inerter.motions.records",
    "RickerPulse": "inerter.motions.pulses",
    "SinePulse": "inerter.motions.pulses",
    "bundled_record": "inerter.motions.records",
    "load_at2": "inerter.motions.records",
    "parse_motion": "inerter.motions.specs",
    "Method": "inerter.reduced.simulate",
    "ReducedModel": "inerter.reduced.equations",
    "frequency_response": "inerter.reduced.frequency",
    "peak_responses": "inerter.reduced.batch",
    "simulate_frequency_domain": "inerter.reduced.frequency",
    "simulate_reduced": "inerter.reduced.simulate",
    "Channel": "inerter.response",
    "Engine": "inerter.response",
    "Response": "inerter.response",
    "read_response": "inerter.response",
    "simulate": "inerter.engines",
    "Domain": "inerter.engines",
    "simulate_mujoco": "inerter.multibody.engine",
    "simulate_loads": "inerter.analysis.loads",
    "compute_loads": "inerter.analysis.loads",
    "Loads": "inerter.analysis.loads",
    "read_load_channels": "inerter.analysis.loads",
    "record": "inerter.multibody.recording",
    "load_model": "inerter.multibody.model_folders",
    "response_spectrum": "inerter.analysis.spectra",
    "rotd_spectrum": "inerter.analysis.spectra",
    "pulse_spectrum": "inerter.analysis.spectra",
    "pulse_spectra": "inerter.analysis.spectra",
    "parse_design": "inerter.analysis.spectra",
    "parse_periods": "inerter.analysis.spectra",
    "DesignFamily": "inerter.analysis.spectra",
    "HardwareFamily": "inerter.analysis.spectra",
    "RecordSpectrum": "inerter.analysis.spectra",
    "read_spectrum": "inerter.analysis.spectra",
    "read_pulse_spectrum": "inerter.analysis.spectra",
    "PulseSpectrum": "inerter.analysis.spectra",
    "fit_pulse": "inerter.analysis.pulsefit",
    "PulseKind": "inerter.analysis.pulsefit",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'inerter' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))

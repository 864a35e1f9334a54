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

from inerter.constants import G as G
from inerter.hardware.design import at_period as at_period
from inerter.hardware.design import design as design
from inerter.errors import InputError as InputError
from inerter.errors import NumericalError as NumericalError
from inerter.hardware.description import Hardware as Hardware
from inerter.hardware.files import load_hardware as load_hardware
from inerter.motions.pulses import AntisymmetricRickerPulse as AntisymmetricRickerPulse
from inerter.motions.records import Record as Record
from inerter.motions.pulses import RickerPulse as RickerPulse
from inerter.motions.pulses import SinePulse as SinePulse
from inerter.motions.records import bundled_record as bundled_record
from inerter.motions.records import load_at2 as load_at2
from inerter.motions.specs import parse_motion as parse_motion
from inerter.reduced.simulate import Method as Method
from inerter.reduced.equations import ReducedModel as ReducedModel
from inerter.reduced.frequency import frequency_response as frequency_response
from inerter.reduced.batch import peak_responses as peak_responses
from inerter.reduced.frequency import simulate_frequency_domain as simulate_frequency_domain
from inerter.reduced.simulate import simulate_reduced as simulate_reduced
from inerter.response import Channel as Channel
from inerter.response import Engine as Engine
from inerter.response import Response as Response
from inerter.response import read_response as read_response

__version__ = __import__("importlib.metadata").metadata.version("inerter")  # pyproject.toml's, the one source

# Imported on first use: they bring in MuJoCo, Rerun and scipy.optimize.
_LAZY = {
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

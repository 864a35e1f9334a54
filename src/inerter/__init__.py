"""inerter: seismic protection with supplemental rotational inertia.

The reduced models of Makris & Kampas (2016) derived from one hardware description::

    import inerter
    from inerter.design import design
    hw = design(1.0, 1.0, pair=True)                  # T0 = 1 s, sigma = 1
    r = inerter.simulate_reduced(hw, inerter.parse_motion("ricker:ap=0.5g,Tp=0.5,t0=1.5"))
    r.peaks()
"""

from inerter.errors import InputError as InputError
from inerter.errors import NumericalError as NumericalError
from inerter.hardware import Hardware as Hardware
from inerter.hardware import load_hardware as load_hardware
from inerter.motions import parse_motion as parse_motion
from inerter.reduced import ReducedModel as ReducedModel
from inerter.reduced import frequency_response as frequency_response
from inerter.reduced import simulate_frequency_domain as simulate_frequency_domain
from inerter.reduced import simulate_reduced as simulate_reduced
from inerter.response import Response as Response

__version__ = "0.1.0"

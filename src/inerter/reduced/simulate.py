"""`simulate_reduced`: the response of a reduced model in time, by the exact path (the
default) or DOP853 (the independent check)."""

from __future__ import annotations

import enum


from inerter.hardware.description import Hardware
from inerter.motions.base import GroundMotion
from inerter.response import Response
from inerter.reduced.dop853 import simulate_dop853
from inerter.reduced.equations import ReducedModel, check_model, default_model
from inerter.reduced.exact import simulate_exact
from inerter.sampling import time_grid

__all__ = ['Method', 'simulate_reduced']

class Method(enum.Enum):
    """How the reduced equations are solved in time."""

    EXACT = "exact"  # exact discrete-time propagation for ag linear between samples (the default)
    DOP853 = "dop853"  # adaptive 8th-order Runge-Kutta with located events (the independent check)


def simulate_reduced(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    model: ReducedModel | None = None,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
    method: Method = Method.EXACT,
    progress: bool = False,
) -> Response:
    """The response of a reduced model in the time domain.

    Args:
        hardware: the storey and its device; sigma, lambda, tau_f come from it.
        motion: the ground motion.
        model: which equations; by default the one that describes `hardware`.
        zeta_d: added damping ratio of the comparison dampers ('damper', 'maxwell') [-].
        duration: simulated time [s]; by default the motion plus 3 periods T0 sqrt(1+sigma).
        dt: output sampling step [s]; by default T0/200 or the motion's own step, whichever
            is smaller (for a record, its step divided by a whole number).
        method: the exact discrete-time engine (default; exact for a record, within 1e-9 of
            the peak for an analytic pulse, see `interpolation_step`), or DOP853 at a
            relative tolerance of 1e-10 with located events (the independent check).
        progress: DOP853: a bar of the simulated time on stderr for runs longer than 2 s.

    Returns:
        A Response sampled at t = 0, dt, 2 dt, ...
    """
    if model is None:
        model = default_model(hardware)
    check_model(hardware, model, zeta_d)
    t_out = time_grid(hardware, motion, duration, dt)
    method = Method(method)
    if method is Method.EXACT:
        return simulate_exact(hardware, motion, model, zeta_d, t_out)
    return simulate_dop853(hardware, motion, model, zeta_d, t_out, progress=progress)

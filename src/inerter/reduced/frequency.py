"""The reduced models in the frequency domain (eqs 49-51): transfer functions and the
response by FFT, the independent check of the time domain."""

from __future__ import annotations

import math

import numpy as np

from inerter.errors import InputError, NumericalError
from inerter.hardware.description import Hardware
from inerter.motions.base import GroundMotion
from inerter.response import Engine, Response
from inerter.reduced.equations import ReducedModel, check_model, default_model, frame_transfer, maxwell_transfer
from inerter.sampling import time_grid

__all__ = ['frequency_response', 'simulate_frequency_domain']

def frequency_response(
    hardware: Hardware, omega: np.ndarray, *, model: ReducedModel | None = None, zeta_d: float | None = None
) -> np.ndarray:
    """H(w) = U(w) / Ag(w) of a linear reduced model, (n,) complex [s^2].

    Eqs 49-50 (inerter on a flexible frame; kf -> inf gives eq 15 with damping), eq 51
    (Maxwell damper) and eq 28. `omega` is (n,) [rad/s].
    """
    if model is None:
        model = default_model(hardware)
    check_model(hardware, model, zeta_d)
    if model in (ReducedModel.PAIR, ReducedModel.FLEXIBLE_PAIR):
        raise InputError(f"model '{model.value}': switches, so it has no frequency response; use the time domain")
    w = np.asarray(omega, dtype=float)
    storey = hardware.storey
    w0, zeta = storey.omega0, storey.damping_ratio
    base = w0**2 - w**2 + 2j * zeta * w0 * w
    if model is ReducedModel.DAMPER:
        denominator = base + 2j * zeta_d * w0 * w
    elif model is ReducedModel.MAXWELL:
        denominator = base + 2j * zeta_d * w0 * w * maxwell_transfer(hardware, zeta_d, w)  # eq 51
    else:
        denominator = base - hardware.sigma * w**2 * frame_transfer(hardware, w)  # eq 50
    return -1.0 / denominator


def simulate_frequency_domain(
    hardware: Hardware,
    motion: GroundMotion,
    *,
    model: ReducedModel | None = None,
    zeta_d: float | None = None,
    duration: float | None = None,
    dt: float | None = None,
    pad_factor: int = 8,
) -> Response:
    """u(t) of a linear model by FFT of the sampled ground motion through H(w) (eq 49).

    `duration` and `dt` [s] as in `simulate_reduced`; `zeta_d` [-] a damper's added damping
    ratio. The record is padded with zeros to `pad_factor` times its length so that the
    free vibration decays before it wraps around; without damping it never decays, and
    the wrap-around is an error of this method, not of the model.
    """
    if model is None:
        model = default_model(hardware)
    t = time_grid(hardware, motion, duration, dt)
    step = t[1] - t[0]
    n_fft = 1 << int(math.ceil(math.log2(pad_factor * len(t))))
    ag_full = np.asarray(motion.acceleration(np.arange(n_fft) * step), dtype=float)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n_fft, step)
    h = frequency_response(hardware, omega, model=model, zeta_d=zeta_d)
    spectrum = np.fft.rfft(ag_full)
    n = len(t)
    u_full = np.fft.irfft(h * spectrum, n_fft)
    tail = np.max(np.abs(u_full[-max(n_fft // 20, 1):]))
    if tail > 1e-6 * np.max(np.abs(u_full)):
        raise NumericalError(
            f"frequency domain: the response has not died out within the padded window "
            f"({n_fft * step:.4g} s; at its end |u| is {tail / np.max(np.abs(u_full)):.1e} of the peak), so the "
            "FFT wraps it around; add damping (zeta > 0), or use the time domain"
        )
    u = u_full[:n]
    v = np.fft.irfft(1j * omega * h * spectrum, n_fft)[:n]
    a = np.fft.irfft(-(omega**2) * h * spectrum, n_fft)[:n]
    m = hardware.storey.mass
    if model.is_damper:
        w0 = hardware.storey.omega0
        force_h = 2.0 * zeta_d * w0 * m * 1j * omega * h
        if model is ReducedModel.MAXWELL:
            force_h = force_h * maxwell_transfer(hardware, zeta_d, omega)  # eq 51
    else:  # eq 38 in the frequency domain: F1 = M_R frame_transfer (-w^2 U)
        force_h = hardware.sigma * m * frame_transfer(hardware, omega) * (-(omega**2) * h)
    f = np.fft.irfft(force_h * spectrum, n_fft)[:n]
    return Response(
        t=t, u=u, v=v, a=a, ag=ag_full[:n], frame_force=f,
        model=model.frequency_equations,
        engine=Engine.REDUCED, hardware=hardware, motion=motion.label,
        damper_force=f if model.is_damper else None,
    )

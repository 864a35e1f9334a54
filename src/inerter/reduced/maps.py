"""The reduced engine's systems and their exact discrete-time maps.

A system x' = A x + b ag(t), with outputs y = C x + d ag, is advanced between samples on
which ag is linear (a record is exactly that: PEER's samples joined by straight lines).
Over one step h the state transition is then exact (first-order hold):

    x(t + h) = Phi x(t) + G0 ag(t) + G1 ag(t + h),

with Phi, G0, G1 read off the matrix exponential of the system augmented with the input and
its slope (`first_order_hold`). It is computed once per system and step, and the per-sample
loops that apply it are the compiled kernels of `inerter.reduced.kernels`.

A switched system (the ratcheted pairs) has one (A, b, C, d) per mode. Within a step the
state of a mode is an explicit function of time, from the modal decomposition A = V diag(l) W:

    z = W x,  z_i(tau) = e^{l_i tau} z_i(0) + (W b)_i (g0 phi1(l_i, tau) + s phi2(l_i, tau)),
    phi1 = (e^{l tau} - 1) / l,  phi2 = (e^{l tau} - 1 - l tau) / l^2,

with ag = g0 + s tau. Switching functions (linear in x and ag) are watched at every step; a
sign change is located inside the step by a bracketing root-finder on that function, the
mode is switched, and the step goes on from there in the new mode.

Everything here is per unit mass and SI; the models themselves are in `inerter.reduced.equations`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.linalg import expm

from inerter.errors import NumericalError

__all__ = ["FACTORIALS", "MAX_PEAK_SUBSTEPS", "Discrete", "Modal", "StateSpace", "Switched", "fastest_rate", "first_order_hold",
           "first_order_hold_many", "modal", "peak_bound", "peak_substeps", "substeps"]

# k! for k = 0..15, for the series of phi1 and phi2 where l h is small.
FACTORIALS = np.array([float(math.factorial(k)) for k in range(16)])


@dataclasses.dataclass(frozen=True, eq=False)
class StateSpace:
    """x' = A x + b ag, y = C x + d ag.

    Attributes:
        A: (n, n) system matrix [SI, per unit storey mass].
        b: (n,) input vector (ag in m/s^2).
        C: (p, n) output matrix.
        d: (p,) direct feed-through of ag.
    """

    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    d: np.ndarray

    def padded(self, n: int) -> StateSpace:
        """The same system with zero states appended up to `n` (they stay zero)."""
        k = self.A.shape[0]
        A = np.zeros((n, n))
        A[:k, :k] = self.A
        b = np.zeros(n)
        b[:k] = self.b
        C = np.zeros((self.C.shape[0], n))
        C[:, :k] = self.C
        return StateSpace(A, b, C, np.array(self.d, dtype=float))


@dataclasses.dataclass(frozen=True, eq=False)
class Discrete:
    """The exact one-step map of a system for ag linear over the step h [s].

    Attributes:
        phi: (n, n) state transition.
        g0, g1: (n,) input gains of ag at the start and at the end of the step.
    """

    phi: np.ndarray
    g0: np.ndarray
    g1: np.ndarray


def first_order_hold(system: StateSpace, h: float) -> Discrete:
    """Phi, G0, G1 of x(t+h) = Phi x(t) + G0 ag(t) + G1 ag(t+h), exact for linear ag; `h` [s]."""
    n = system.A.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = system.A * h
    m[:n, n] = system.b * h
    m[n, n + 1] = 1.0  # d ag / d(t/h) = ag(t+h) - ag(t)
    e = expm(m)
    gamma_a, gamma_b = e[:n, n], e[:n, n + 1]
    return Discrete(e[:n, :n].copy(), gamma_a - gamma_b, gamma_b.copy())


def first_order_hold_many(systems: list[StateSpace], h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`first_order_hold` of many systems of one size at once, over step h [s]: phi (N, n, n) [-],
    g0, g1 (N, n) [state units per m/s^2].

    From stacked eigendecompositions, Phi = V e^{lam h} W, G1 = V phi2(lam, h)/h W b,
    G0 = V (phi1 - phi2/h) W b (see the module docstring); a system whose modes are nearly
    defective (eigenvector condition above 1e6) takes the matrix exponential instead.
    """
    A = np.array([s.A for s in systems], dtype=complex)
    b = np.array([s.b for s in systems], dtype=complex)
    lam, V = np.linalg.eig(A)
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(V)
        W = np.linalg.inv(V)
    z = lam * h
    small = np.abs(z) < 0.25
    series1 = np.zeros_like(z)
    series2 = np.zeros_like(z)
    for k in range(12, -1, -1):  # z^k / (k+1)! and z^k / (k+2)!, to 1e-17 (no cancellation)
        series1 = series1 * z + 1.0 / FACTORIALS[k + 1]
        series2 = series2 * z + 1.0 / FACTORIALS[k + 2]
    with np.errstate(all="ignore"):
        e = np.exp(z)
        p1 = np.where(small, h * series1, (e - 1) / lam)
        p2 = np.where(small, h * h * series2, (e - 1 - z) / lam**2)
    wb = np.einsum("nij,nj->ni", W, b)
    phi = np.einsum("nij,nj,njk->nik", V, e, W).real
    g1 = np.einsum("nij,nj->ni", V, p2 / h * wb).real
    g0 = np.einsum("nij,nj->ni", V, (p1 - p2 / h) * wb).real
    for i in np.flatnonzero(~np.isfinite(cond) | (cond > 1e6)):
        exact = first_order_hold(systems[i], h)
        phi[i], g0[i], g1[i] = exact.phi, exact.g0, exact.g1
    return np.ascontiguousarray(phi), np.ascontiguousarray(g0), np.ascontiguousarray(g1)


@dataclasses.dataclass(frozen=True, eq=False)
class Modal:
    """A = V diag(lam) W, W = V^-1, and W b: the explicit solution within a step.

    Attributes:
        lam: (n,) complex eigenvalues [1/s].
        V, W: (n, n) complex right eigenvectors and their inverse.
        wb: (n,) complex, W b.
    """

    lam: np.ndarray
    V: np.ndarray
    W: np.ndarray
    wb: np.ndarray


def modal(system: StateSpace, *, what: str = "system") -> Modal:
    """The modal decomposition of `system`, refused if it is not trustworthy (a
    defective or nearly defective A, e.g. critical damping)."""
    lam, V = np.linalg.eig(system.A.astype(complex))
    cond = np.linalg.cond(V)
    if not np.isfinite(cond) or cond > 1e8:
        raise NumericalError(f"{what}: its modes are nearly defective (eigenvector condition {cond:.1e}), "
                             "e.g. critically damped; change the damping ratio slightly")
    W = np.linalg.inv(V)
    error = np.max(np.abs(V @ np.diag(lam) @ W - system.A))
    if error > 1e-9 * max(np.max(np.abs(system.A)), 1e-300):
        raise NumericalError(f"{what}: its modal decomposition reproduces A only to {error:.1e}")
    return Modal(lam, V, W, W @ system.b.astype(complex))


@dataclasses.dataclass(frozen=True, eq=False)
class Switched:
    """A two-mode switched system: the chains free (mode 0) or engaged (mode 1).

    Attributes:
        modes: (free, engaged) systems of one state size; outputs row 1 is u' and
            row 2 is u'' (the switching functions of eq 27).
        energy: (n, n) Q of the energy a chain holds, x'Qx/2 [J/kg].
        restart: (n, n) R, the state R x with which a chain takes hold (identity on a rigid
            frame; on a flexible frame the frame relaxed, flywheels turning with the rack).
        restart_on_release: eq 52 read literally: a chain that releases restarts from R x.
        what: the equations, for messages.
    """

    modes: tuple[StateSpace, StateSpace]
    energy: np.ndarray
    restart: np.ndarray
    restart_on_release: bool
    what: str


def fastest_rate(system: StateSpace) -> float:
    """The largest |eigenvalue| of A among its oscillatory modes [1/s] (0 if it has none).

    A real mode, such as the overdamped decay of a stiff frame (rate ~ tau_f / lambda^2,
    2e8 1/s at lambda/T0 = 1e-5), is left out: the maps are exact over any step, and a
    real exponential cannot make a response cross zero twice nor crest between samples
    (beside a slow part s, a decay at rate r moves an extremum by |s'| / r at most). Only
    oscillations set how finely switching functions and peaks must be sampled.
    """
    lam = np.linalg.eigvals(system.A)
    oscillatory = np.abs(lam.imag) > 1e-9 * np.abs(lam)
    return float(np.max(np.abs(lam[oscillatory]))) if oscillatory.any() else 0.0


def substeps(system: Switched, h: float, *, continuous: bool = False, tolerance: float = 1e-6) -> int:
    """Substeps per sample of step h [s]: 16 per period of the fastest oscillatory mode (`fastest_rate`),
    so that a switching function cannot cross zero twice unseen within one; with
    `continuous`, also `peak_substeps`."""
    fastest = max(fastest_rate(m) for m in system.modes)
    n = max(1, int(math.ceil(h * fastest / (2.0 * math.pi) * 16.0)))
    return max(n, peak_substeps(fastest, h, tolerance=tolerance)) if continuous else n


MAX_PEAK_SUBSTEPS = 128


def peak_substeps(rate: float, h: float, *, tolerance: float = 1e-6) -> int:
    """Sub-steps of a sample step h [s] at which the peak of a response whose fastest mode
    has rate [1/s] is found to `tolerance` of itself: a peak sampled at step s falls short
    by at most (rate s)^2 / 8 of it (the cosine's curvature at its crest). At most
    `MAX_PEAK_SUBSTEPS`; `peak_bound` gives what is then achieved."""
    return min(MAX_PEAK_SUBSTEPS, max(1, int(math.ceil(rate * h / math.sqrt(8.0 * tolerance)))))


def peak_bound(rate: float, h: float, sub: int) -> float:
    """(rate h / sub)^2 / 8: how far below the continuous peak a peak taken every h / sub
    may fall, relative to it [-]."""
    return min(1.0, (rate * h / sub) ** 2 / 8.0)

"""Exact discrete-time propagation of linear and switched linear systems.

A system x' = A x + b ag(t), with outputs y = C x + d ag, is advanced between samples on
which ag is linear (a record is exactly that: PEER's samples joined by straight lines).
Over one step h the state transition is then exact (first-order hold):

    x(t + h) = Phi x(t) + G0 ag(t) + G1 ag(t + h),

with Phi, G0, G1 read off the matrix exponential of the system augmented with the input and
its slope (`first_order_hold`). It is computed once per system and step, and the per-sample
loop is a compiled kernel (numba) that advances many systems through one input at once.

A switched system (the ratcheted pairs) has one (A, b, C, d) per mode. Within a step the
state of a mode is an explicit function of time, from the modal decomposition A = V diag(l) W:

    z = W x,  z_i(tau) = e^{l_i tau} z_i(0) + (W b)_i (g0 phi1(l_i, tau) + s phi2(l_i, tau)),
    phi1 = (e^{l tau} - 1) / l,  phi2 = (e^{l tau} - 1 - l tau) / l^2,

with ag = g0 + s tau. Switching functions (linear in x and ag) are watched at every step; a
sign change is located inside the step by a bracketing root-finder on that function, the
mode is switched, and the step goes on from there in the new mode.

Everything here is per unit mass and SI; the models themselves are in `inerter.reduced.models`.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np
from scipy.linalg import expm

from inerter.errors import NumericalError

__all__ = ["Discrete", "Modal", "StateSpace", "fastest_rate", "first_order_hold", "first_order_hold_many", "modal", "peak_bound", "peak_substeps", "propagate_linear", "propagate_switched"]

_FACTORIAL = np.array([float(math.factorial(k)) for k in range(16)])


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
        series1 = series1 * z + 1.0 / _FACTORIAL[k + 1]
        series2 = series2 * z + 1.0 / _FACTORIAL[k + 2]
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


# --------------------------------------------------------------------------- kernels


@numba.njit(cache=True, parallel=True)
def _linear_kernel(phi, g0, g1, C, D, X, ag, k_step, ag_step, stride, skip_first, peaks,
                   hist):  # pragma: no cover (compiled)
    """Advances systems i (in parallel) through the samples `ag` (just after sample k_step,
    ag is ag_step: the step at a record's end).

    phi (N, n, n), g0/g1 (N, n), C (N, p, n), D (N, p); X (N, n) the states at sample 0,
    overwritten with those at the last sample; outputs at samples 0, stride, 2 stride, ...
    update peaks (N, p) (max |y|) and, if hist has a first dimension of N, are written to
    hist (N, n_out, p). With skip_first the output at sample 0 is left out (already had).
    """
    N, n = X.shape
    p = C.shape[1]
    m = ag.shape[0]
    keep = hist.shape[0] == N
    for i in numba.prange(N):
        x = X[i].copy()
        xn = np.empty(n)
        j = 0
        for k in range(m):
            if k > 0:
                a0 = ag_step if k - 1 == k_step else ag[k - 1]
                a1 = ag[k]
                for r in range(n):
                    acc = g0[i, r] * a0 + g1[i, r] * a1
                    for c in range(n):
                        acc += phi[i, r, c] * x[c]
                    xn[r] = acc
                for r in range(n):
                    x[r] = xn[r]
            if k % stride == 0:
                if not (k == 0 and skip_first):
                    for q in range(p):
                        y = D[i, q] * ag[k]
                        for c in range(n):
                            y += C[i, q, c] * x[c]
                        if abs(y) > peaks[i, q]:
                            peaks[i, q] = abs(y)
                        if keep:
                            hist[i, j, q] = y
                    j += 1
        for r in range(n):
            X[i, r] = x[r]


def propagate_linear(maps: tuple[np.ndarray, np.ndarray, np.ndarray], systems: list[StateSpace], X: np.ndarray,
                     ag: np.ndarray, *,
                     stride: int = 1, skip_first: bool = False, step_at: int = -1, step_to: float = 0.0,
                     peaks: np.ndarray | None = None,
                     history: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Advances every system through `ag` ((m,) [m/s^2], one value per step of the maps).

    Args:
        maps: (phi, g0, g1) of `first_order_hold_many`, for the step of `ag`.
        systems: the systems (their C, d give the outputs), all of one state size.
        X: (N, n) states at the first sample; overwritten with those at the last.
        ag: (m,) ground acceleration at the samples [m/s^2].
        stride: outputs at every stride-th sample.
        skip_first: leave out the output at sample 0 (when continuing a run).
        step_at, step_to: just after sample `step_at`, ag steps to `step_to` (a record's end).
        peaks: (N, p) running peaks to update; a new zero array if None.
        history: also return the outputs, (N, n_out, p).

    Returns:
        (peaks (N, p), history or None).
    """
    N = len(systems)
    phi, g0, g1 = maps
    C = np.ascontiguousarray([s.C for s in systems])
    D = np.ascontiguousarray([s.d for s in systems])
    p = C.shape[1]
    if peaks is None:
        peaks = np.zeros((N, p))
    n_out = len(range(0, len(ag), stride)) - (1 if skip_first else 0)
    hist = np.zeros((N, n_out, p)) if history else np.zeros((0, 1, p))
    _linear_kernel(phi, g0, g1, C, D, X, np.ascontiguousarray(ag, dtype=float), int(step_at), float(step_to),
                   int(stride), bool(skip_first), peaks, hist)
    return peaks, (hist if history else None)


# ------------------------------------------------------------------ switched systems

@numba.njit(cache=True)
def _phis(lam, tau):  # pragma: no cover (compiled)
    """phi1 = (e^{l tau} - 1)/l and phi2 = (e^{l tau} - 1 - l tau)/l^2, with their series
    where l tau is small (and l = 0)."""
    z = lam * tau
    if abs(z) < 0.25:  # Horner sums of z^k / (k+1)! and z^k / (k+2)!, k <= 12: to 1e-17
        p1 = 0j
        p2 = 0j
        for k in range(12, -1, -1):
            p1 = p1 * z + 1.0 / _FACTORIAL[k + 1]
            p2 = p2 * z + 1.0 / _FACTORIAL[k + 2]
        return np.exp(z), tau * p1, tau * tau * p2
    e = np.exp(z)
    return e, (e - 1.0) / lam, (e - 1.0 - z) / (lam * lam)


@numba.njit(cache=True)
def _state_at(lam, V, W, wb, x, g0, s, tau, out):  # pragma: no cover (compiled)
    """out = x(tau) from x(0) = x with ag = g0 + s t, in one mode."""
    n = x.shape[0]
    z0 = np.empty(n, dtype=np.complex128)
    for r in range(n):
        acc = 0j
        for c in range(n):
            acc += W[r, c] * x[c]
        z0[r] = acc
    _modal_at(lam, V, z0, wb, g0, s, tau, out)


@numba.njit(cache=True)
def _dot(row, x):  # pragma: no cover (compiled)
    acc = 0.0
    for c in range(x.shape[0]):
        acc += row[c] * x[c]
    return acc


@numba.njit(cache=True)
def _sign(v):  # pragma: no cover (compiled)
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@numba.njit(cache=True)
def _event_value(which, mode, C, D, x, ag, iv, ia):  # pragma: no cover (compiled)
    row = iv if which == 0 else ia
    return _dot(C[mode, row], x) + D[mode, row] * ag


@numba.njit(cache=True)
def _modal_at(lam, V, z0, wb, g0, s, tau, out):  # pragma: no cover (compiled)
    """out = x(tau) from the modal coordinates z0 = W x(0), with ag = g0 + s t."""
    n = z0.shape[0]
    z = np.empty(n, dtype=np.complex128)
    for r in range(n):
        e, p1, p2 = _phis(lam[r], tau)
        z[r] = e * z0[r] + wb[r] * (g0 * p1 + s * p2)
    for r in range(n):
        acc = 0j
        for c in range(n):
            acc += V[r, c] * z[c]
        out[r] = acc.real


@numba.njit(cache=True)
def _locate(which, mode, lam, V, W, wb, A, bvec, C, D, iv, ia, x, g0, s, hi, sign_lo, tmp):  # pragma: no cover
    """The time in (0, hi] where event function `which` (of mode `mode`, from state x at 0
    with ag = g0 + s t) first leaves `sign_lo`: where it is zero or has the other sign.
    Newton's method on the explicit solution (the function's rate is C (A x + b ag) + D s),
    kept inside a bracket that every iterate narrows, with bisection where Newton would
    leave it or while no point of sign_lo is known; to 1e-15 of hi."""
    n = x.shape[0]
    row = iv if which == 0 else ia
    z0 = np.empty(n, dtype=np.complex128)
    for r in range(n):
        acc = 0j
        for c in range(n):
            acc += W[mode, r, c] * x[c]
        z0[r] = acc
    a, b = 0.0, hi
    fa = _event_value(which, mode, C, D, x, g0, iv, ia)
    known = fa * sign_lo > 0.0  # a point of sign_lo is known (else: starts on the surface)
    _modal_at(lam[mode], V[mode], z0, wb[mode], g0, s, b, tmp)
    fb = _event_value(which, mode, C, D, tmp, g0 + s * b, iv, ia)
    tol = 1e-15 * hi
    c = b if not known else ((a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b))
    for _ in range(200):
        if b - a <= tol:
            break
        if not (a < c < b):
            c = 0.5 * (a + b)
        _modal_at(lam[mode], V[mode], z0, wb[mode], g0, s, c, tmp)
        g = g0 + s * c
        fc = _dot(C[mode, row], tmp) + D[mode, row] * g
        before = fc * sign_lo > 0.0
        if before:
            a = c
            known = True
        else:
            b = c
            if fc == 0.0:
                break
        rate = D[mode, row] * s
        for r in range(n):
            rate += C[mode, row, r] * (_dot(A[mode, r], tmp) + bvec[mode, r] * g)
        if not known or rate == 0.0:
            c = 0.5 * (a + b)
            continue
        step = fc / rate
        c = c - step
        if abs(step) < 0.5 * tol:  # converged: step just across the root, to close the bracket
            c += 0.5 * tol if before else -0.5 * tol
    return b


@numba.njit(cache=True)
def _switch(which, g_event, slope, y, x, mode, A, bvec, C, D, Q, R, ia, restart_on_release, near,
            out):  # pragma: no cover (compiled)
    """The switching rule at an event: which = 0 where u' vanishes, 1 where u'' vanishes,
    2 at a step in ag (u'' jumps).

    y is the state at the event in `mode`; x receives the state after it. The signs of u'
    and u'' just after follow from the engaged mode (eq 27 is well posed: u'' has the sign
    of a0 whatever eps is), u' ~ u'' dt and u'' ~ u''' dt where they vanish. A chain that
    releases, or engages from free, restarts from R y on a flexible frame (eqs 52-53); there
    u'' jumps to a0, except at an accumulation point of restarts (`near`: within t_close of
    the last event), where a0 has reached zero and u'' takes its limit, zero.
    out = [new mode, sign of u', sign of u'', harvest change, switched, trouble].
    """
    n = y.shape[0]
    restarts = restart_on_release and not (mode == 1 and which == 0)
    cand = np.empty(n)
    for r in range(n):
        cand[r] = _dot(R[r], y) if restarts else y[r]
    a_e = _dot(C[1, ia], cand) + D[1, ia] * g_event
    dx = np.empty(n)
    for r in range(n):
        dx[r] = _dot(A[1, r], cand) + bvec[1, r] * g_event
    jerk = _dot(C[1, ia], dx) + D[1, ia] * slope
    v_e = cand[1]
    zero_v = which == 0 or v_e == 0.0
    zero_a = (which == 1 and not (restarts and mode == 1 and not near)) or a_e == 0.0
    s_a = _sign(jerk) if zero_a else _sign(a_e)
    s_v = s_a if zero_v else _sign(v_e)
    out[5] = 2.0 if (zero_v and zero_a and s_a == 0.0) else 0.0
    engaged = s_v * s_a > 0.0 or (zero_v and s_a == 0.0)
    for r in range(n):
        x[r] = cand[r] if engaged else (_dot(R[r], y) if restart_on_release else y[r])
    released = mode == 1 and (restarts or not engaged)
    taken = engaged and (restarts or mode == 0)
    dh = 0.0
    if released:
        for r in range(n):
            dh += 0.5 * y[r] * _dot(Q[r], y)
    if taken:
        for r in range(n):
            dh -= 0.5 * x[r] * _dot(Q[r], x)
    out[0] = 1.0 if engaged else 0.0
    out[1] = s_v
    out[2] = s_a
    out[3] = dh
    out[4] = 1.0 if (released or taken) else 0.0


@numba.njit(cache=True)
def _record_event(t_event, which, mode, events, counters):  # pragma: no cover (compiled)
    c = counters[1]
    if c < events.shape[0]:
        events[c, 0] = t_event
        events[c, 1] = which
        events[c, 2] = mode
    counters[1] += 1


@numba.njit(cache=True)
def _switched_kernel(phi, g0m, g1m, lam, V, W, wb, A, bvec, C, D, Q, R, iv, ia, restart_on_release,
                     n_sub, ag, h, t_start, t_close, event_limit, k_first, k_step, ag_step, stride, skip_first, X, state,
                     peaks, hist, engaged_hist, harvest_hist, events, counters,
                     peak_substeps=False):  # pragma: no cover (compiled)
    """One switched system with two modes (0: chains free, 1: engaged) through `ag`.

    phi/g0m/g1m (2, n, n)/(2, n): the exact maps over the substep h / n_sub; lam, V, W, wb
    the modal data; A, bvec the modes' matrices (for u''' at an event); C, D the outputs
    (row iv is u', row ia is u''); Q (n, n) the chain's energy form x'Qx/2; R (n, n) the
    state with which a chain takes hold. Samples up to k_first stay at rest. ag (m,) at
    t_start + k h; just after sample k_step ag is ag_step (a record's end: a step).
    state = [mode, sign of u', sign of u'', harvested], carried between calls.
    counters: [0] switches, [1] events (stored in `events` as time, kind, new mode while
    there is room), [2] trouble (1: Zeno switching, 2: no direction), [3] its sample.
    """
    n = X.shape[0]
    p = C.shape[1]
    x = X.copy()
    y = np.empty(n)
    xn = np.empty(n)
    out = np.empty(6)
    mode = int(state[0])
    sv = state[1]
    sa = state[2]
    harvested = state[3]
    keep = hist.shape[0] > 0
    hs = h / n_sub
    j = 0
    last_t = -1e300
    close = 0
    m = ag.shape[0]
    for k in range(m):
        if k > k_first:
            ga = ag_step if k - 1 == k_step else ag[k - 1]
            gb = ag[k]
            slope = (gb - ga) / h
            for q in range(n_sub):
                t0 = t_start + (k - 1) * h + q * hs
                ag0 = ga + slope * q * hs
                ag1 = ga + slope * (q + 1) * hs if q + 1 < n_sub else gb
                for r in range(n):
                    acc = g0m[mode, r] * ag0 + g1m[mode, r] * ag1
                    for c in range(n):
                        acc += phi[mode, r, c] * x[c]
                    xn[r] = acc
                tau0 = 0.0  # x is the state at t0 + tau0, xn the state at the substep's end
                while True:
                    fv = _event_value(0, mode, C, D, xn, ag1, iv, ia)
                    fa = _event_value(1, mode, C, D, xn, ag1, iv, ia)
                    cross_v = fv * sv <= 0.0
                    cross_a = fa * sa <= 0.0
                    if not (cross_v or cross_a):
                        break
                    g_start = ag0 + slope * tau0
                    rest = hs - tau0
                    tv = rest
                    ta = rest
                    if cross_v:
                        tv = _locate(0, mode, lam, V, W, wb, A, bvec, C, D, iv, ia, x, g_start, slope, rest, sv, y)
                    if cross_a:
                        ta = _locate(1, mode, lam, V, W, wb, A, bvec, C, D, iv, ia, x, g_start, slope, rest, sa, y)
                    which = 0 if (cross_v and (not cross_a or tv <= ta)) else 1
                    dt_e = tv if which == 0 else ta
                    _state_at(lam[mode], V[mode], W[mode], wb[mode], x, g_start, slope, dt_e, y)
                    tau0 += dt_e
                    t_event = t0 + tau0
                    g_event = ag0 + slope * tau0
                    near = t_event - last_t < t_close
                    if near:
                        close += 1
                        if close > 50:
                            counters[2] = 1
                            counters[3] = k
                            X[:] = x
                            return
                    else:
                        close = 0
                    last_t = t_event
                    _switch(which, g_event, slope, y, x, mode, A, bvec, C, D, Q, R, ia,
                            restart_on_release, near, out)
                    if out[5] != 0.0:
                        counters[2] = int(out[5])
                        counters[3] = k
                        X[:] = x
                        return
                    mode = int(out[0])
                    sv = out[1]
                    sa = out[2]
                    harvested += out[3]
                    counters[0] += int(out[4])
                    _record_event(t_event, which, mode, events, counters)
                    if counters[1] > event_limit:
                        counters[2] = 3
                        counters[3] = k
                        X[:] = x
                        return
                    if tau0 >= hs:
                        for r in range(n):
                            xn[r] = x[r]
                        break
                    _state_at(lam[mode], V[mode], W[mode], wb[mode], x, g_event, slope, hs - tau0, xn)
                for r in range(n):
                    x[r] = xn[r]
                if peak_substeps and q + 1 < n_sub:  # continuous peaks: between samples too
                    for qq in range(p):
                        yq = D[mode, qq] * ag1
                        for c in range(n):
                            yq += C[mode, qq, c] * x[c]
                        if abs(yq) > peaks[qq]:
                            peaks[qq] = abs(yq)
                fv = _event_value(0, mode, C, D, x, ag1, iv, ia)
                fa = _event_value(1, mode, C, D, x, ag1, iv, ia)
                if fv != 0.0:
                    sv = _sign(fv)
                if fa != 0.0:
                    sa = _sign(fa)
        if k % stride == 0 and not (k == 0 and skip_first):
            for q in range(p):
                yq = D[mode, q] * ag[k]
                for c in range(n):
                    yq += C[mode, q, c] * x[c]
                if abs(yq) > peaks[q]:
                    peaks[q] = abs(yq)
                if keep:
                    hist[j, q] = yq
            if keep:
                engaged_hist[j] = mode
                harvest_hist[j] = harvested
            j += 1
        if k == k_step and k >= k_first:
            # a step in ag (a record's end): u'' jumps, and a change of its sign is an event
            fa = _event_value(1, mode, C, D, x, ag_step, iv, ia)
            if fa * sa <= 0.0:
                t_event = t_start + k * h
                nxt = ag[k + 1] if k + 1 < m else ag_step
                for r in range(n):
                    y[r] = x[r]
                _switch(2, ag_step, (nxt - ag_step) / h, y, x, mode, A, bvec, C, D, Q, R, ia,
                        restart_on_release, False, out)
                mode = int(out[0])
                sv = out[1]
                sa = out[2]
                harvested += out[3]
                counters[0] += int(out[4])
                _record_event(t_event, 2, mode, events, counters)
    X[:] = x
    state[0] = mode
    state[1] = sv
    state[2] = sa
    state[3] = harvested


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


@dataclasses.dataclass
class SwitchedRun:
    """What a switched run returns; the mutable carry-over state of a run in pieces."""

    X: np.ndarray
    state: np.ndarray  # [mode, sign u', sign u'', harvested]
    peaks: np.ndarray
    switches: int = 0
    events: list = dataclasses.field(default_factory=list)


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
    """Substeps per sample: 16 per period of the fastest oscillatory mode (`fastest_rate`),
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


def start_switched(system: Switched, ag_first: float, slope: float, n_outputs: int) -> SwitchedRun:
    """A run at rest, its chains engaged: at rest u' = 0, and u' then takes the sign of u''
    (of u''' where u'' vanishes), so u' u'' >= 0 (eq 27)."""
    engaged = system.modes[1]
    a = engaged.d[2] * ag_first
    jerk = float(engaged.C[2] @ (engaged.b * ag_first)) + engaged.d[2] * slope
    s_a = float(np.sign(a)) if a != 0.0 else float(np.sign(jerk))
    if s_a == 0.0:
        raise NumericalError(f"{system.what}: u', u'' and u''' all vanish at the start; "
                             "the switching rule (eq 27) has no direction there")
    n = engaged.A.shape[0]
    return SwitchedRun(np.zeros(n), np.array([1.0, s_a, s_a, 0.0]), np.zeros(n_outputs))


def propagate_switched(system: Switched, run: SwitchedRun, ag: np.ndarray, h: float, *, t_start: float = 0.0,
                       t_close: float = 0.0, event_limit: int = 100_000_000,
                       first: int = 0, stride: int = 1, skip_first: bool = False, step_at: int = -1,
                       step_to: float = 0.0, history: bool = False, max_events: int = 0):
    """Advances a switched run through `ag` ((m,) [m/s^2] at t_start + k h), in place.

    Samples up to `first` stay at rest; events closer than `t_close` [s] to the one before
    are an accumulation of switches (50 in a row are refused as Zeno). Returns (outputs (n_out, p), engaged (n_out,),
    harvested (n_out,) [J/kg]) if `history`, else None; `run` carries the peaks, the
    switch count and up to `max_events` events (time [s], kind, new mode).
    """
    n_sub = substeps(system, h)
    maps = [first_order_hold(m, h / n_sub) for m in system.modes]
    modes = [modal(m, what=system.what) for m in system.modes]
    stack = lambda f: np.ascontiguousarray([f(i) for i in range(2)])  # noqa: E731
    n_out = len(range(0, len(ag), stride)) - (1 if skip_first else 0)
    p = system.modes[0].C.shape[0]
    hist = np.zeros((n_out, p)) if history else np.zeros((0, p))
    engaged = np.zeros(n_out if history else 0)
    harvest = np.zeros(n_out if history else 0)
    events = np.zeros((max_events, 3))
    counters = np.zeros(4, dtype=np.int64)
    _switched_kernel(
        stack(lambda i: maps[i].phi), stack(lambda i: maps[i].g0), stack(lambda i: maps[i].g1),
        stack(lambda i: modes[i].lam), stack(lambda i: modes[i].V), stack(lambda i: modes[i].W),
        stack(lambda i: modes[i].wb), stack(lambda i: system.modes[i].A), stack(lambda i: system.modes[i].b),
        stack(lambda i: system.modes[i].C), stack(lambda i: system.modes[i].d),
        np.ascontiguousarray(system.energy, dtype=float), np.ascontiguousarray(system.restart, dtype=float),
        1, 2, bool(system.restart_on_release), int(n_sub), np.ascontiguousarray(ag, dtype=float), float(h),
        float(t_start), float(t_close), int(event_limit), int(first), int(step_at), float(step_to), int(stride), bool(skip_first),
        run.X, run.state, run.peaks, hist, engaged, harvest, events, counters)
    run.events.extend(map(tuple, events[: min(int(counters[1]), max_events)]))
    if counters[2] == 1:
        raise NumericalError(f"{system.what}: switching accumulates at t = {t_start + counters[3] * h:.9g} s "
                             "(Zeno behaviour); the pair cannot be resolved there")
    if counters[2] == 3:
        raise NumericalError(f"{system.what}: more than {event_limit} switches by t = "
                             f"{t_start + counters[3] * h:.9g} s; the pair chatters there")
    if counters[2] == 2:
        raise NumericalError(f"{system.what}: u', u'' and u''' all vanish at t = {t_start + counters[3] * h:.9g} s; "
                             "the switching rule (eq 27) has no direction there")
    run.switches += int(counters[0])
    if history:
        return hist, engaged.astype(bool), harvest
    return None


# ------------------------------------------------------------- many cases at once

@numba.njit(cache=True, inline="always")
def _map(n, P, u, v):
    """The maps of one segment as scalars, (P (4, 4) row by row, u (4,), v (4,)), for n = 2
    or 4 states (zeros past n): read once, ahead of the loop over its samples."""
    if n == 4:
        return (P[0, 0], P[0, 1], P[0, 2], P[0, 3], P[1, 0], P[1, 1], P[1, 2], P[1, 3],
                P[2, 0], P[2, 1], P[2, 2], P[2, 3], P[3, 0], P[3, 1], P[3, 2], P[3, 3],
                u[0], u[1], u[2], u[3], v[0], v[1], v[2], v[3])
    return (P[0, 0], P[0, 1], 0.0, 0.0, P[1, 0], P[1, 1], 0.0, 0.0,
            0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            u[0], u[1], 0.0, 0.0, v[0], v[1], 0.0, 0.0)


@numba.njit(cache=True, inline="always")
def _step_state(n, M, a, g, x0, x1, x2, x3):
    """One exact step of a case of n = 2 or 4 states (n a constant where it is inlined, so
    that the terms of states 2 and 3 vanish for n = 2): x <- P x + u a + v g with M = `_map`,
    the maps of a first-order hold (ag linear from a to g)."""
    s0 = M[0] * x0 + M[1] * x1
    s1 = M[4] * x0 + M[5] * x1
    if n == 4:
        s0 += M[2] * x2 + M[3] * x3
        s1 += M[6] * x2 + M[7] * x3
        s2 = (M[18] * a + M[22] * g) + ((M[8] * x0 + M[9] * x1) + (M[10] * x2 + M[11] * x3))
        s3 = (M[19] * a + M[23] * g) + ((M[12] * x0 + M[13] * x1) + (M[14] * x2 + M[15] * x3))
        return (M[16] * a + M[20] * g) + s0, (M[17] * a + M[21] * g) + s1, s2, s3
    return (M[16] * a + M[20] * g) + s0, (M[17] * a + M[21] * g) + s1, 0.0, 0.0


@numba.njit(cache=True, inline="always")
def _output(n, c0, c1, c2, c3, d, x0, x1, x2, x3, g):
    """|c x + d g| of a case of n = 2 or 4 states (n a constant where it is inlined)."""
    y = c0 * x0 + c1 * x1 + d * g
    if n == 4:
        y += c2 * x2 + c3 * x3
    return abs(y)


@numba.njit(cache=True, inline="always")
def _linear_case(n, i, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first, seg_sub,
                 case_seg, ag_all, peaks):  # pragma: no cover (compiled)
    """`_linear_cases` for one case of n = 2 (the storey, eqs 15 and 28) or 4 states (the
    frame, eqs 38-43), in scalars; n is a constant where it is inlined."""
    p = C.shape[1]
    x0, x1, x2, x3 = 0.0, 0.0, 0.0, 0.0
    pk = np.zeros(p)
    for s in range(case_seg[i], case_seg[i + 1]):
        off = seg_off[s]
        m = seg_len[s]
        stride = seg_stride[s]
        M = _map(n, phi[s], g0[s], g1[s])
        sub = seg_sub[s]
        prev = ag_all[off]
        for k in range(m):
            g = ag_all[off + k]
            if k > seg_first[s]:
                start = 0.0 if k - 1 == seg_step[s] else prev
                a0 = start
                for j in range(1, sub + 1):  # sub-steps of an interval, on which ag is linear
                    a1 = start + (g - start) * (j / sub) if j < sub else g
                    x0, x1, x2, x3 = _step_state(n, M, a0, a1, x0, x1, x2, x3)
                    if j < sub:  # continuous peaks: between the samples too
                        for q in range(p):
                            y = _output(n, C[i, q, 0], C[i, q, 1], C[i, q, 2 % n], C[i, q, 3 % n], D[i, q],
                                        x0, x1, x2, x3, a1)
                            if y > pk[q]:
                                pk[q] = y
                    a0 = a1
            prev = g
            if (stride == 1 or k % stride == 0) and not (k == 0 and seg_skip[s]):
                for q in range(p):
                    y = _output(n, C[i, q, 0], C[i, q, 1], C[i, q, 2 % n], C[i, q, 3 % n], D[i, q], x0, x1, x2, x3, g)
                    if y > pk[q]:
                        pk[q] = y
    for q in range(p):
        if pk[q] > peaks[i, q]:
            peaks[i, q] = pk[q]


@numba.njit(cache=True)
def _pairable(i, j, seg_len, seg_off, seg_stride, seg_skip, seg_step, seg_first, seg_sub, case_seg):
    """Whether cases i and j run through the same samples, one map per sample and a peak at
    each (a record's spectrum), so that `_linear_pair` can run them together."""
    if case_seg[i + 1] - case_seg[i] != case_seg[j + 1] - case_seg[j]:
        return False
    for k in range(case_seg[i + 1] - case_seg[i]):
        s, r = case_seg[i] + k, case_seg[j] + k
        if (seg_off[s] != seg_off[r] or seg_len[s] != seg_len[r] or seg_first[s] != seg_first[r]
                or seg_step[s] != seg_step[r] or seg_skip[s] != seg_skip[r] or seg_sub[s] != 1 or seg_sub[r] != 1
                or seg_stride[s] != 1 or seg_stride[r] != 1):
            return False
    return True


@numba.njit(cache=True)
def _raise_peaks(peaks, i, q0, q1, q2):
    """peaks[i, :p] = max(peaks[i, :p], (q0, q1, q2)[:p])."""
    p = peaks.shape[1]
    if p > 0 and q0 > peaks[i, 0]:
        peaks[i, 0] = q0
    if p > 1 and q1 > peaks[i, 1]:
        peaks[i, 1] = q1
    if p > 2 and q2 > peaks[i, 2]:
        peaks[i, 2] = q2


@numba.njit(cache=True)
def _row(C, D, i, q, n):
    """Output row q of case i as n + 1 scalars (C[i, q, :n], D[i, q]); zeros past the rows."""
    if q < C.shape[1]:
        if n == 2:
            return C[i, q, 0], C[i, q, 1], 0.0, 0.0, D[i, q]
        return C[i, q, 0], C[i, q, 1], C[i, q, 2], C[i, q, 3], D[i, q]
    return 0.0, 0.0, 0.0, 0.0, 0.0


@numba.njit(cache=True)
def _rows(C, D, i, n):
    """Output rows 0, 1, 2 of case i (`_row`), the 15 scalars of three rows in turn."""
    return _row(C, D, i, 0, n) + _row(C, D, i, 1, n) + _row(C, D, i, 2, n)


@numba.njit(cache=True, inline="always")
def _peaks3(n, R, x0, x1, x2, x3, g, q0, q1, q2):
    """The peaks q0, q1, q2 raised to the outputs |R x + d g| of the three rows R (`_rows`)."""
    return (max(q0, _output(n, R[0], R[1], R[2], R[3], R[4], x0, x1, x2, x3, g)),
            max(q1, _output(n, R[5], R[6], R[7], R[8], R[9], x0, x1, x2, x3, g)),
            max(q2, _output(n, R[10], R[11], R[12], R[13], R[14], x0, x1, x2, x3, g)))


@numba.njit(cache=True, inline="always")
def _linear_pair(n, i, j, phi, g0, g1, C, D, seg_off, seg_len, seg_skip, seg_step, seg_first, case_seg, ag_all,
                 peaks):  # pragma: no cover (compiled)
    """Cases i and j of n = 2 or 4 states (`_pairable`; n a constant where it is inlined)
    through their samples together, up to 3 outputs: the recurrence is bound by the latency
    of its multiplications, so two independent ones in one loop take the time of one (1.9x,
    measured on El Centro)."""
    q0, q1, q2, r0, r1, r2 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    Ri, Rj = _rows(C, D, i, n), _rows(C, D, j, n)
    x0, x1, x2, x3, z0, z1, z2, z3 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(case_seg[i + 1] - case_seg[i]):
        s, r = case_seg[i] + k, case_seg[j] + k
        M, N = _map(n, phi[s], g0[s], g1[s]), _map(n, phi[r], g0[r], g1[r])
        off, m, first, step = seg_off[s], seg_len[s], seg_first[s], seg_step[s]
        for t in range(min(first + 1, m)):  # at rest (or carried over) up to sample `first`
            if t == 0 and seg_skip[s]:
                continue
            g = ag_all[off + t]
            q0, q1, q2 = _peaks3(n, Ri, x0, x1, x2, x3, g, q0, q1, q2)
            r0, r1, r2 = _peaks3(n, Rj, z0, z1, z2, z3, g, r0, r1, r2)
        prev = ag_all[off + first] if first < m else 0.0
        for t in range(first + 1, m):
            g = ag_all[off + t]
            a = 0.0 if t - 1 == step else prev
            x0, x1, x2, x3 = _step_state(n, M, a, g, x0, x1, x2, x3)
            z0, z1, z2, z3 = _step_state(n, N, a, g, z0, z1, z2, z3)
            q0, q1, q2 = _peaks3(n, Ri, x0, x1, x2, x3, g, q0, q1, q2)
            r0, r1, r2 = _peaks3(n, Rj, z0, z1, z2, z3, g, r0, r1, r2)
            prev = g
    _raise_peaks(peaks, i, q0, q1, q2)
    _raise_peaks(peaks, j, r0, r1, r2)


@numba.njit(cache=True, parallel=True)
def _linear_cases(phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first, seg_sub, case_seg,
                  ag_all, peaks):  # pragma: no cover (compiled)
    """Peaks (N, p) of N linear cases; case i runs segments case_seg[i]..case_seg[i+1]-1 in
    turn (state carried over), segment s on ag_all[seg_off[s]: seg_off[s] + seg_len[s]]
    with its own maps phi[s], g0[s], g1[s]; C (N, p, n), D (N, p), n = 2 or 4 (pad others,
    `StateSpace.padded`). The state stays at rest
    up to sample seg_first[s]; just after sample seg_step[s], ag steps to zero. With
    seg_sub[s] > 1 the maps are for a sub-step h / seg_sub[s] and peaks are taken at every
    sub-step (continuous peaks), else at every stride-th sample. Cases go in pairs, run
    together where they share their samples (`_pairable`)."""
    N = C.shape[0]
    n = phi.shape[1]
    for b in numba.prange((N + 1) // 2):
        i = 2 * b
        j = min(i + 1, N - 1)  # an odd last case runs as its own pair: its peaks are the same
        if C.shape[1] <= 3 and _pairable(i, j, seg_len, seg_off, seg_stride, seg_skip, seg_step, seg_first, seg_sub,
                                         case_seg):
            if n == 2:
                _linear_pair(2, i, j, phi, g0, g1, C, D, seg_off, seg_len, seg_skip, seg_step, seg_first, case_seg,
                             ag_all, peaks)
            else:
                _linear_pair(4, i, j, phi, g0, g1, C, D, seg_off, seg_len, seg_skip, seg_step, seg_first, case_seg,
                             ag_all, peaks)
            continue
        for c in range(i, j + 1):
            if n == 2:
                _linear_case(2, c, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first,
                             seg_sub, case_seg, ag_all, peaks)
            else:
                _linear_case(4, c, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first,
                             seg_sub, case_seg, ag_all, peaks)


@numba.njit(cache=True, parallel=True)
def _switched_cases(phi, g0m, g1m, lam, V, W, wb, A, bvec, C, D, Q, R, restart, n_sub, seg_h, seg_t0, seg_off,
                    seg_len, seg_stride, seg_skip, seg_step, seg_first, case_seg, t_close, ag_all, state0,
                    peaks, counters, peak_substeps):  # pragma: no cover (compiled)
    """`_switched_kernel` for N cases in parallel, each through its segments; per case:
    lam, V, W, wb, A, bvec, C, D, Q, R, restart (modal data and matrices of its two modes),
    state0 (4,) its start; per segment: the maps phi, g0m, g1m (2, n, n)/(2, n) over the
    substep seg_h / n_sub. counters (N, 4) as in `_switched_kernel`."""
    N = C.shape[0]
    n = phi.shape[2]
    for i in numba.prange(N):
        X = np.zeros(n)
        state = state0[i].copy()
        pk = np.zeros(peaks.shape[1])
        hist = np.zeros((0, peaks.shape[1]))
        eh = np.zeros(0)
        hh = np.zeros(0)
        events = np.zeros((0, 3))
        cnt = np.zeros(4, dtype=np.int64)
        for s in range(case_seg[i], case_seg[i + 1]):
            off = seg_off[s]
            _switched_kernel(phi[s], g0m[s], g1m[s], lam[i], V[i], W[i], wb[i], A[i], bvec[i], C[i], D[i], Q[i],
                             R[i], 1, 2, restart[i], n_sub[s], ag_all[off:off + seg_len[s]], seg_h[s], seg_t0[s],
                             t_close, 100_000_000, seg_first[s], seg_step[s], 0.0, seg_stride[s], seg_skip[s], X,
                             state, pk, hist, eh, hh, events, cnt, peak_substeps)
            if cnt[2] != 0:
                break
        for q in range(pk.shape[0]):
            peaks[i, q] = pk[q]
        for q in range(4):
            counters[i, q] = cnt[q]

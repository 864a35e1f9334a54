"""The compiled discrete-time kernels (numba) of one run: the per-sample loops that advance
a linear or a switched system through a sampled ground motion with the exact maps of
`inerter.reduced.maps` (`propagate_linear`, `propagate_switched`; many cases at once are
`inerter.reduced.batch_kernels`).

A switched system's state within a step is an explicit function of time (see
`inerter.reduced.maps`); its switching functions are watched at every substep and a sign
change is located inside it by a bracketing root-finder, the mode switched, and the step
goes on from there in the new mode.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numba
import numpy as np

from inerter.errors import NumericalError
from inerter.reduced.maps import FACTORIALS, StateSpace, Switched, first_order_hold, modal, substeps

__all__ = ["SampledInput", "SwitchedCarry", "SwitchedHistory", "SwitchedModes", "advance_switched", "propagate_linear",
           "propagate_switched", "start_switched"]


class SwitchedModes(NamedTuple):
    """The arrays of a two-mode switched system the kernels read (mode 0: chains free,
    1: engaged), each stacked over the two modes.

    Attributes:
        phi, g0, g1: (2, n, n), (2, n), (2, n) the exact maps over one substep
            (`inerter.reduced.maps.first_order_hold`) [-, state units per m/s^2].
        lam: (2, n) complex eigenvalues [1/s]; V, W: (2, n, n) complex eigenvectors and
            their inverse; wb: (2, n) complex, W b (`inerter.reduced.maps.modal`).
        A, b: (2, n, n), (2, n) the modes' matrices; C, D: (2, p, n), (2, p) their outputs.
        Q: (n, n) the energy form of a chain, x'Qx/2 [J/kg]; R: (n, n) the state with
            which a chain takes hold.
    """

    phi: np.ndarray
    g0: np.ndarray
    g1: np.ndarray
    lam: np.ndarray
    V: np.ndarray
    W: np.ndarray
    wb: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Q: np.ndarray
    R: np.ndarray


class SampledInput(NamedTuple):
    """The ground motion of one piece of a run, as the kernels take it.

    Attributes:
        ag: (m,) ground acceleration at t_start + k h [m/s^2].
        h: the sample step [s]; t_start: the time of sample 0 [s].
        first: samples up to this one stay at rest.
        step_at, step_to: just after sample `step_at` ag is `step_to` [m/s^2] (a record's
            end); -1 for none.
        stride: outputs at every stride-th sample; skip_first: not at sample 0.
    """

    ag: np.ndarray
    h: float
    t_start: float
    first: int
    step_at: int
    step_to: float
    stride: int
    skip_first: bool


class SwitchedCarry(NamedTuple):
    """What a switched run carries from one piece to the next, updated in place.

    Attributes:
        X: (n,) the state [SI, per unit mass].
        state: (4,) [mode, sign of u', sign of u'', harvested energy [J/kg]].
        peaks: (p,) the running peaks of |outputs|.
    """

    X: np.ndarray
    state: np.ndarray
    peaks: np.ndarray


class SwitchedHistory(NamedTuple):
    """What a switched run writes, in place.

    Attributes:
        outputs: (n_out, p) the outputs at the output samples, or (0, p) for none.
        engaged: (n_out,) 1 where the chains are engaged; harvested: (n_out,) [J/kg].
        events: (k, 3) time [s], kind and new mode of the first k events.
        counters: (4,) int: switches, events, trouble (1: Zeno, 2: no direction, 3: more
            than the event limit) and the sample where it arose.
    """

    outputs: np.ndarray
    engaged: np.ndarray
    harvested: np.ndarray
    events: np.ndarray
    counters: np.ndarray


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


def _writable(ag) -> np.ndarray:
    """`ag` as a C-contiguous, writable float array (a copy only where it is not one): a
    read-only array is another type to numba, and would compile a kernel a second time
    (3 to 16 s on a cold cache)."""
    return np.require(ag, dtype=float, requirements=["C", "W"])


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
    _linear_kernel(phi, g0, g1, C, D, X, _writable(ag), int(step_at), float(step_to), int(stride), bool(skip_first),
                   peaks, hist)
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
            p1 = p1 * z + 1.0 / FACTORIALS[k + 1]
            p2 = p2 * z + 1.0 / FACTORIALS[k + 2]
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
def advance_switched(modes, samples, carry, history, iv, ia, restart_on_release, n_sub, t_close, event_limit,
                     peak_substeps=False):  # pragma: no cover (compiled)
    """One switched system with two modes (0: chains free, 1: engaged) through the samples.

    modes (`SwitchedModes`): phi/g0/g1 (2, n, n)/(2, n) the exact maps over the substep
    h / n_sub; lam, V, W, wb the modal data; A, b the modes' matrices (for u''' at an event);
    C, D the outputs (row iv is u', row ia is u''); Q (n, n) the chain's energy form
    x'Qx/2; R (n, n) the state with which a chain takes hold. samples (`SampledInput`):
    ag (m,) at t_start + k h; samples up to `first` stay at rest; just after sample
    `step_at` ag is `step_to` (a record's end: a step). carry (`SwitchedCarry`): X, and
    state = [mode, sign of u', sign of u'', harvested], carried between calls, and the
    running peaks. history (`SwitchedHistory`): the outputs, engaged and harvested per
    output sample (empty for none), the events and the counters: [0] switches, [1] events
    (stored in `events` as time, kind, new mode while there is room), [2] trouble (1: Zeno
    switching, 2: no direction), [3] its sample.
    """
    phi, g0m, g1m, lam, V, W, wb, A, bvec, C, D, Q, R = modes
    ag, h, t_start, k_first, k_step, ag_step, stride, skip_first = samples
    X, state, peaks = carry
    hist, engaged_hist, harvest_hist, events, counters = history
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


@dataclasses.dataclass
class SwitchedRun:
    """What a switched run returns; the mutable carry-over state of a run in pieces."""

    X: np.ndarray
    state: np.ndarray  # [mode, sign u', sign u'', harvested]
    peaks: np.ndarray
    switches: int = 0
    events: list = dataclasses.field(default_factory=list)


def start_switched(system: Switched, ag_first: float, slope: float, n_outputs: int) -> SwitchedRun:
    """A run at rest, its chains engaged, with `n_outputs` outputs, for a motion that starts
    with ag = ag_first [m/s^2] rising at `slope` [m/s^3]: at rest u' = 0, and u' takes the sign of u''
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
    modes_arrays = SwitchedModes(
        stack(lambda i: maps[i].phi), stack(lambda i: maps[i].g0), stack(lambda i: maps[i].g1),
        stack(lambda i: modes[i].lam), stack(lambda i: modes[i].V), stack(lambda i: modes[i].W),
        stack(lambda i: modes[i].wb), stack(lambda i: system.modes[i].A), stack(lambda i: system.modes[i].b),
        stack(lambda i: system.modes[i].C), stack(lambda i: system.modes[i].d),
        np.ascontiguousarray(system.energy, dtype=float), np.ascontiguousarray(system.restart, dtype=float))
    samples = SampledInput(_writable(ag), float(h), float(t_start), int(first), int(step_at), float(step_to),
                           int(stride), bool(skip_first))
    advance_switched(modes_arrays, samples, SwitchedCarry(run.X, run.state, run.peaks),
                     SwitchedHistory(hist, engaged, harvest, events, counters), 1, 2, bool(system.restart_on_release),
                     int(n_sub), float(t_close), int(event_limit), False)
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

"""The compiled discrete-time kernels (numba) of many cases at once: the peaks of N linear
or switched runs under one motion, in parallel over the cores (`linear_case_peaks`,
`switched_case_peaks`), each case through its segments with the maps of
`inerter.reduced.maps`; two linear cases that share their samples run together."""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from inerter.reduced.kernels import SampledInput, SwitchedCarry, SwitchedHistory, SwitchedModes, advance_switched

__all__ = ["SegmentPlan", "linear_case_peaks", "switched_case_peaks"]

# The switched kernel's constant arguments as int64, not literals: a call with literal ints
# compiles a second specialization of `advance_switched` (7 s on a cold cache) beside the one
# `propagate_switched` uses.
ROW_V, ROW_A = np.int64(1), np.int64(2)  # the output rows of u' and u''
EVENT_LIMIT = np.int64(100_000_000)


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


@numba.njit(cache=True)
def _linear_block(b, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first, seg_sub,
                  case_seg, ag_all, peaks):  # pragma: no cover (compiled)
    """Cases 2 b and 2 b + 1 of `_linear_cases` (an odd last case runs as its own pair: its
    peaks are the same), together where they share their samples (`_pairable`). A function
    of its own, not the parallel loop's body: numba's parallel pass then compiles a call,
    not the four inlined kernels (33 s to compile on a cold cache, 3 s as this)."""
    N = C.shape[0]
    n = phi.shape[1]
    i = 2 * b
    j = min(i + 1, N - 1)
    if C.shape[1] <= 3 and _pairable(i, j, seg_len, seg_off, seg_stride, seg_skip, seg_step, seg_first, seg_sub,
                                     case_seg):
        if n == 2:
            _linear_pair(2, i, j, phi, g0, g1, C, D, seg_off, seg_len, seg_skip, seg_step, seg_first, case_seg,
                         ag_all, peaks)
        else:
            _linear_pair(4, i, j, phi, g0, g1, C, D, seg_off, seg_len, seg_skip, seg_step, seg_first, case_seg,
                         ag_all, peaks)
        return
    for c in range(i, j + 1):
        if n == 2:
            _linear_case(2, c, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first,
                         seg_sub, case_seg, ag_all, peaks)
        else:
            _linear_case(4, c, phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first,
                         seg_sub, case_seg, ag_all, peaks)


@numba.njit(cache=True, parallel=True)
def _linear_cases(phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first, seg_sub, case_seg,
                  ag_all, peaks):  # pragma: no cover (compiled)
    """Peaks (N, p) of N linear cases; case i runs segments case_seg[i]..case_seg[i+1]-1 in
    turn (state carried over), segment s on ag_all[seg_off[s]: seg_off[s] + seg_len[s]]
    with its own maps phi[s], g0[s], g1[s]; C (N, p, n), D (N, p), n = 2 or 4 (pad others,
    `StateSpace.padded`). The state stays at rest
    up to sample seg_first[s]; just after sample seg_step[s], ag steps to zero. With
    seg_sub[s] > 1 the maps are for a sub-step h / seg_sub[s] and peaks are taken at every
    sub-step (continuous peaks), else at every stride-th sample. Cases go in pairs
    (`_linear_block`)."""
    for b in numba.prange((C.shape[0] + 1) // 2):
        _linear_block(np.int64(b), phi, g0, g1, C, D, seg_off, seg_len, seg_stride, seg_skip, seg_step, seg_first, seg_sub,
                      case_seg, ag_all, peaks)


@numba.njit(cache=True, parallel=True)
def _switched_cases(phi, g0m, g1m, lam, V, W, wb, A, bvec, C, D, Q, R, restart, n_sub, seg_h, seg_t0, seg_off,
                    seg_len, seg_stride, seg_skip, seg_step, seg_first, case_seg, t_close, ag_all, state0,
                    peaks, counters, peak_substeps):  # pragma: no cover (compiled)
    """`advance_switched` for N cases in parallel, each through its segments; per case:
    lam, V, W, wb, A, bvec, C, D, Q, R, restart (modal data and matrices of its two modes),
    state0 (4,) its start; per segment: the maps phi, g0m, g1m (2, n, n)/(2, n) over the
    substep seg_h / n_sub. counters (N, 4) as in `advance_switched`."""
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
            advance_switched(SwitchedModes(phi[s], g0m[s], g1m[s], lam[i], V[i], W[i], wb[i], A[i], bvec[i], C[i],
                                           D[i], Q[i], R[i]),
                             SampledInput(ag_all[off:off + seg_len[s]], seg_h[s], seg_t0[s], seg_first[s], seg_step[s],
                                          0.0, seg_stride[s], seg_skip[s]),
                             SwitchedCarry(X, state, pk), SwitchedHistory(hist, eh, hh, events, cnt), ROW_V, ROW_A,
                             restart[i], n_sub[s], t_close, EVENT_LIMIT, peak_substeps)
            if cnt[2] != 0:
                break
        for q in range(pk.shape[0]):
            peaks[i, q] = pk[q]
        for q in range(4):
            counters[i, q] = cnt[q]


class SegmentPlan(NamedTuple):
    """How N cases run through their segments of one concatenated motion, for the batch
    kernels: case i runs segments case_segments[i] .. case_segments[i + 1] - 1 in turn (its
    state carried over), segment s on ag_all[offsets[s]: offsets[s] + lengths[s]].

    Attributes:
        offsets, lengths: (S,) int, where each segment's samples lie in ag_all.
        strides: (S,) int, outputs at every stride-th sample; skip_first: (S,) bool, not
            at sample 0 (it continues the segment before).
        step_at: (S,) int, just after this sample ag steps to zero (a record's end), -1 for none.
        first: (S,) int, the state stays at rest up to this sample.
        substeps: (S,) int, the maps are over h / substeps, peaks taken at every substep.
        h, t_start: (S,) the sample step and the time of sample 0 [s].
        case_segments: (N + 1,) int, the cases' first segments, cumulative.
    """

    offsets: np.ndarray
    lengths: np.ndarray
    strides: np.ndarray
    skip_first: np.ndarray
    step_at: np.ndarray
    first: np.ndarray
    substeps: np.ndarray
    h: np.ndarray
    t_start: np.ndarray
    case_segments: np.ndarray


def linear_case_peaks(maps: tuple[np.ndarray, np.ndarray, np.ndarray], C: np.ndarray, D: np.ndarray,
                      plan: SegmentPlan, ag_all: np.ndarray, peaks: np.ndarray) -> None:
    """Peaks of N linear cases of 2 or 4 states (pad others, `StateSpace.padded`), in
    parallel over the cores, into `peaks` (N, p) (max |y| over the output samples).

    Args:
        maps: (phi (S, n, n), g0 (S, n), g1 (S, n)), each segment's exact maps over its
            step h / plan.substeps.
        C, D: (N, p, n), (N, p) the outputs of each case (p <= 3 lets two cases that share
            their samples run together).
        plan: the segments of every case.
        ag_all: (M,) the concatenated samples [m/s^2].
        peaks: (N, p), written.
    """
    phi, g0, g1 = maps
    _linear_cases(phi, g0, g1, C, D, plan.offsets, plan.lengths, plan.strides, plan.skip_first, plan.step_at,
                  plan.first, plan.substeps, plan.case_segments, ag_all, peaks)


def switched_case_peaks(maps: tuple[np.ndarray, np.ndarray, np.ndarray], modes: SwitchedModes,
                        restart_on_release: np.ndarray, plan: SegmentPlan, ag_all: np.ndarray, state0: np.ndarray,
                        peaks: np.ndarray, counters: np.ndarray, *, t_close: float, continuous: bool) -> None:
    """Peaks of N switched cases (the ratcheted pairs), in parallel over the cores, each
    through its segments with its switches located, into `peaks` (N, p).

    Args:
        maps: (phi (S, 2, n, n), g0 (S, 2, n), g1 (S, 2, n)), each segment's maps of both
            modes over its substep h / plan.substeps.
        modes: the cases' modal data and matrices, each field stacked over the N cases
            (its phi, g0, g1 are not read: `maps` gives them per segment).
        restart_on_release: (N,) bool, eq 52 read literally (a releasing chain restarts).
        plan: the segments of every case.
        ag_all: (M,) the concatenated samples [m/s^2].
        state0: (N, 4) each case's start [mode, sign u', sign u'', harvested].
        peaks: (N, p), written; counters: (N, 4) int, as `SwitchedHistory.counters`.
        t_close: events closer than this to the one before accumulate [s].
        continuous: peaks at every substep (between the samples) too.
    """
    phi, g0, g1 = maps
    _switched_cases(phi, g0, g1, modes.lam, modes.V, modes.W, modes.wb, modes.A, modes.b, modes.C, modes.D, modes.Q,
                    modes.R, restart_on_release, plan.substeps, plan.h, plan.t_start, plan.offsets, plan.lengths,
                    plan.strides, plan.skip_first, plan.step_at, plan.first, plan.case_segments, float(t_close),
                    ag_all, state0, peaks, counters, bool(continuous))

"""The compiled (numba) loop of the imperfect inerter (`inerter.reduced.imperfect`): the same
modes, switching functions and events as its reference loop in Python, on tables of linear
forms built once per hardware (`ModeTables`), for one run (many at once in threads: it releases the GIL).

Within a substep the state of a mode is propagated by its exact map (the matrix
exponential over the substep, computed by scipy); where a switching function changes sign
inside it, the state as a function of time, x(tau) = sum_k tau^k M^k x0 / k! (the series of
the matrix exponential, to TAYLOR_TERMS terms over at most a substep, 1/16 of the fastest mode's
period, so that |M tau| <= 0.4 and the series is exact to round-off), locates the root by
the Illinois method (regula falsi that halves a stale end), keeping the crossed side.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

__all__ = ["ModeTables", "TAYLOR_TERMS", "run_one"]

# Terms of the series of the matrix exponential over part of a substep: |lambda tau| <= 2 pi /
# 16 = 0.39 gives 0.39^k / k! < 1e-17 from k = 15 on.
TAYLOR_TERMS = 18
# An event's time is located to this fraction of the substep (the root on its crossed side).
ROOT_TOLERANCE = 1e-13
# Events one run may locate before it stops (stick-slip chatter, Zeno): counters[1] says so.
MAX_KERNEL_EVENTS = 1_000_000


class ModeTables(NamedTuple):
    """One hardware's modes as the kernel reads them (mode index = ((contact + 1) 3 +
    slip + 1) n_flows + flow), each a linear form of the augmented state z = [x, ag, ag', 1]
    (N = n + 3 entries, n = 2 without play, 4 with).

    Attributes:
        M: (n_modes, N, N) z' = M z; E: (n_modes, N, N) its exact map over a substep.
        force: (n_modes, N) the contact force f (what the rack pushes into the chain) [N].
        storey_acc: (n_modes, N) u'' [m/s^2]; chain_acc: (n_modes, N) y'' [m/s^2].
        loads: (n_modes, S, N) each mesh's load L_j [N].
        flows: (n_flows, S) +1 / -1 per mesh (one row of zeros without tooth friction).
        scalars: (6,) [rigid (1/0), half gap [m], breakaway force [N], drags (1/0),
            friction (1/0), n (2 or 4)].
    """

    M: np.ndarray
    E: np.ndarray
    force: np.ndarray
    storey_acc: np.ndarray
    chain_acc: np.ndarray
    loads: np.ndarray
    flows: np.ndarray
    scalars: np.ndarray


@numba.njit(cache=True)
def _index(contact, slip, flow, n_flows):  # pragma: no cover (compiled)
    return ((contact + 1) * 3 + slip + 1) * n_flows + flow


@numba.njit(cache=True)
def _dot(row, z):  # pragma: no cover (compiled)
    acc = 0.0
    for i in range(z.shape[0]):
        acc += row[i] * z[i]
    return acc


@numba.njit(cache=True)
def _switching(mode, contact, slip, flow, z, force, loads, chain_acc, flows, scalars, out):  # pragma: no cover
    """The switching functions of the mode at z into `out`; returns how many."""
    rigid = scalars[0] > 0.5
    half = scalars[1]
    k = 0
    w = z[1] if rigid else z[3]
    if not rigid:
        delta = z[0] - z[2]
        if contact == 0:
            out[k] = half - delta
            out[k + 1] = delta + half
            k += 2
        else:
            out[k] = contact * delta - half
            k += 1
    stuck = scalars[3] > 0.5 and slip == 0
    if scalars[3] > 0.5:
        if slip != 0:
            out[k] = slip * w
            k += 1
        else:
            f = _dot(force[mode], z)
            out[k] = scalars[2] - f
            out[k + 1] = scalars[2] + f
            k += 2
    if scalars[4] > 0.5 and not stuck:
        for j in range(flows.shape[1]):
            out[k] = flows[flow, j] * _dot(loads[mode, j], z) * w
            k += 1
    return k


@numba.njit(cache=True)
def _taylor(M, z, powers):  # pragma: no cover (compiled)
    """powers[k] = M^k z / k! for k < TAYLOR_TERMS."""
    n = z.shape[0]
    for i in range(n):
        powers[0, i] = z[i]
    for k in range(1, powers.shape[0]):
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += M[i, j] * powers[k - 1, j]
            powers[k, i] = acc / k


@numba.njit(cache=True)
def _at(powers, tau, out):  # pragma: no cover (compiled)
    """out = sum_k tau^k powers[k] (Horner)."""
    n = out.shape[0]
    K = powers.shape[0]
    for i in range(n):
        acc = powers[K - 1, i]
        for k in range(K - 2, -1, -1):
            acc = acc * tau + powers[k, i]
        out[i] = acc


@numba.njit(cache=True)
def _next_mode(contact, slip, flow, z, force, loads, chain_acc, flows, scalars):  # pragma: no cover
    """(contact, slip, flow) just after an event at z (as `_Solver.next_mode`)."""
    rigid = scalars[0] > 0.5
    half = scalars[1]
    n_flows = flows.shape[0]
    new_contact = contact
    if not rigid:
        delta = z[0] - z[2]
        rate = z[1] - z[3]
        if contact == 0:
            if delta >= half * (1.0 - 1e-12) and rate > 0.0:
                new_contact = 1
            elif delta <= -half * (1.0 - 1e-12) and rate < 0.0:
                new_contact = -1
        elif contact * rate <= 0.0 and abs(abs(delta) - half) <= 1e-9 * max(half, 1e-300):
            new_contact = 0
    new_slip = slip
    drags = scalars[3] > 0.5
    if drags:
        f = _dot(force[_index(new_contact, 0, flow, n_flows)], z)
        w = z[1] if rigid else z[3]
        if slip != 0:
            if slip * w <= 0.0:
                if abs(f) <= scalars[2]:
                    new_slip = 0
                else:
                    new_slip = 1 if f > 0.0 else -1
        elif abs(f) > scalars[2]:
            new_slip = 1 if f > 0.0 else -1
    new_flow = flow
    if scalars[4] > 0.5 and not (drags and new_slip == 0):
        new_flow = n_flows - 1
        for fi in range(n_flows):
            mode = _index(new_contact, new_slip, fi, n_flows)
            a = _dot(chain_acc[mode], z)
            w = z[1] if rigid else z[3]
            sense = w if w != 0.0 else a
            if sense == 0.0:
                break
            ok = True
            for j in range(flows.shape[1]):
                if flows[fi, j] * _dot(loads[mode, j], z) * sense < 0.0:
                    ok = False
                    break
            if ok:
                new_flow = fi
                break
    return new_contact, new_slip, new_flow


@numba.njit(cache=True)
def _run(M, E, force, storey_acc, chain_acc, loads, flows, scalars, ag, counts, out_at, hs, peaks, hist,
         counters):  # pragma: no cover (compiled)
    """One run from rest through the input ag (m,) [m/s^2], linear between samples i - 1
    and i over counts[i] substeps of hs [s]; the outputs at the samples where out_at (m,)
    is >= 0 (their index): peaks (5,) [max |u|, max |u'' + ag|, max |f|, the deepest tooth
    deflection max(|delta| - g/2) [m], number of contact changes] over every sample, and
    with hist of shape (n_out, 8) the histories [u, u', u'', ag, f, y, contact, stuck].
    counters (2,): events, trouble (1: more than MAX_KERNEL_EVENTS)."""
    n_aug = M.shape[1]
    n = n_aug - 3
    rigid = scalars[0] > 0.5
    drags = scalars[3] > 0.5
    n_flows = flows.shape[0]
    z = np.zeros(n_aug)
    z[n + 2] = 1.0
    contact, slip, flow = 0, 0, n_flows - 1
    mode = _index(contact, slip, flow, n_flows)
    g_end = np.zeros(16)
    g0 = np.zeros(16)
    g_try = np.zeros(16)
    trial = np.zeros(n_aug)
    powers = np.zeros((TAYLOR_TERMS, n_aug))
    nxt = np.zeros(n_aug)
    keep = hist.shape[0] > 0
    events = 0
    for i in range(ag.shape[0]):
        if i > 0:
            z[n] = ag[i - 1]
            z[n + 1] = (ag[i] - ag[i - 1]) / (counts[i] * hs)
            for _ in range(counts[i]):
                left = hs
                while left > 0.0:
                    full = left == hs
                    if full:
                        for r in range(n_aug):
                            acc = 0.0
                            for c in range(n_aug):
                                acc += E[mode, r, c] * z[c]
                            nxt[r] = acc
                    else:
                        _taylor(M[mode], z, powers)
                        _at(powers, left, nxt)
                    k_end = _switching(mode, contact, slip, flow, nxt, force, loads, chain_acc, flows, scalars, g_end)
                    crossed = False
                    for q in range(k_end):  # strictly: a function that is 0 throughout (a chain coasting free) is no event
                        if g_end[q] < 0.0:
                            crossed = True
                    if not crossed:
                        for r in range(n_aug):
                            z[r] = nxt[r]
                        break
                    k0 = _switching(mode, contact, slip, flow, z, force, loads, chain_acc, flows, scalars, g0)
                    _taylor(M[mode], z, powers)
                    tau = left
                    for q in range(k0):
                        if g_end[q] >= 0.0:
                            continue
                        if g0[q] <= 0.0:
                            tau = 0.0
                            break
                        lo, hi = 0.0, min(tau, left)
                        # the root of function q in (lo, hi], by the Illinois method on the series
                        _at(powers, hi, trial)
                        _switching(mode, contact, slip, flow, trial, force, loads, chain_acc, flows, scalars, g_try)
                        if g_try[q] > 0.0:
                            continue  # it crosses after an earlier root already found
                        g_lo, g_hi = g0[q], g_try[q]
                        side = 0
                        for _it in range(100):
                            if hi - lo <= ROOT_TOLERANCE * left:
                                break
                            mid = hi - g_hi * (hi - lo) / (g_hi - g_lo) if g_hi != g_lo else 0.5 * (lo + hi)
                            if not (lo < mid < hi):
                                mid = 0.5 * (lo + hi)
                            _at(powers, mid, trial)
                            _switching(mode, contact, slip, flow, trial, force, loads, chain_acc, flows, scalars,
                                       g_try)
                            if g_try[q] > 0.0:
                                lo, g_lo = mid, g_try[q]
                                if side == -1:
                                    g_hi *= 0.5
                                side = -1
                            else:
                                hi, g_hi = mid, g_try[q]
                                if side == 1:
                                    g_lo *= 0.5
                                side = 1
                        tau = hi
                    if tau > 0.0:
                        _at(powers, tau, nxt)
                        for r in range(n_aug):
                            z[r] = nxt[r]
                    left -= tau
                    contact_new, slip_new, flow_new = _next_mode(contact, slip, flow, z, force, loads, chain_acc,
                                                                 flows, scalars)
                    events += 1
                    if events > MAX_KERNEL_EVENTS:
                        counters[0] = events
                        counters[1] = 1
                        return
                    if contact_new != contact:
                        peaks[4] += 1.0
                    if contact_new == contact and slip_new == slip and flow_new == flow:
                        if left > 0.0:  # a root on the boundary that changes nothing: step past it
                            _taylor(M[mode], z, powers)
                            _at(powers, left, nxt)
                            for r in range(n_aug):
                                z[r] = nxt[r]
                        break
                    contact, slip, flow = contact_new, slip_new, flow_new
                    mode = _index(contact, slip, flow, n_flows)
                    if drags and slip == 0:
                        z[1 if rigid else 3] = 0.0
        z[n] = ag[i]
        u = z[0]
        a = _dot(storey_acc[mode], z)
        f = _dot(force[mode], z)
        if abs(u) > peaks[0]:
            peaks[0] = abs(u)
        if abs(a + z[n]) > peaks[1]:
            peaks[1] = abs(a + z[n])
        if abs(f) > peaks[2]:
            peaks[2] = abs(f)
        if not rigid and contact != 0:
            pen = abs(z[0] - z[2]) - scalars[1]
            if pen > peaks[3]:
                peaks[3] = pen
        if keep and out_at[i] >= 0:
            k = out_at[i]
            hist[k, 0] = u
            hist[k, 1] = z[1]
            hist[k, 2] = a
            hist[k, 3] = z[n]
            hist[k, 4] = f
            hist[k, 5] = z[0] if rigid else z[2]
            hist[k, 6] = contact
            hist[k, 7] = 1.0 if (drags and slip == 0) else 0.0
    counters[0] = events


@numba.njit(cache=True, nogil=True)
def run_one(M, E, force, storey_acc, chain_acc, loads, flows, scalars, ag, counts, out_at, hs, peaks, hist,
            counters):  # pragma: no cover (compiled)
    """One run (`_run`), with its histories where hist has rows; it releases the GIL, so
    threads run many at once (`inerter.paper.tolerance`)."""
    _run(M, E, force, storey_acc, chain_acc, loads, flows, scalars, ag, counts, out_at, hs, peaks, hist, counters)

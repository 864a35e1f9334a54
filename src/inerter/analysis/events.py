"""Events of sampled time histories: the jumps of a signal, the changes of a 0/1 state, and
two engines' events paired by time.

Where a history jumps (the total acceleration of a ratcheted pair at each clutch
engagement), two engines that take the jump at neighbouring samples differ there by the
jump, though both are right to the sample: that is a difference of event time, not of
value. `shifted_difference` is the pointwise difference that counts it as such.

All histories are uniformly sampled, (n,) arrays; an event is named by its sample index k,
the first sample past it (it happened between samples k - 1 and k).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["JUMP_FLOOR", "JUMP_RATIO", "JUMP_WINDOW", "PAIRING_WINDOW", "Event", "Events", "find_jumps",
           "pair_events", "shifted_difference", "state_changes"]

# A jump is a sample-to-sample change that neither side's smooth trend predicts, by more
# than JUMP_RATIO times what the trend misses by around it, and by more than JUMP_FLOOR of
# the history's peak |x| (`find_jumps`). Measured on the braked Fig. 4 pair (Ricker 0.5 g,
# Tp = 0.5 s, 5 ms samples, both engines, u, total acceleration and F1): the clutch
# engagements' jumps score 9.6 to 3500, every other sample above the floor 0.38 or less
# (a kink between samples scores 0.5 at most); the smallest engagement jump is 1.2e-2 of
# the peak.
JUMP_RATIO = 4.0
JUMP_FLOOR = 1e-3
# The differences on either side of one whose trend residuals give its local scale.
JUMP_WINDOW = 4
# Events of two engines farther apart than this many samples are not paired.
PAIRING_WINDOW = 5


def find_jumps(x: np.ndarray, *, ratio: float = JUMP_RATIO, floor: float = JUMP_FLOOR,
               window: int = JUMP_WINDOW) -> np.ndarray:
    """The jumps of a uniformly sampled history `x` (n,): the sample index k [-] of each,
    the first sample past it, (m,) int, in order.

    With the differences d_k = x[k+1] - x[k], a smooth history's d_k is predicted by the
    linear trend of its neighbours on either side, p- = 2 d_(k-1) - d_(k-2) and
    p+ = 2 d_(k+1) - d_(k+2), to O(h^3) (h the sample step). The residual

        r_k = min(|d_k - p-|, |d_k - p+|)

    (of the side that exists, near the ends) is about |J| for a jump J of x, which neither
    side predicts. It is small for a kink at a sample (a jump of the slope, as of u' at an
    engagement), which one side predicts, and at most |d_(k+1) - d_(k-1)| / 2 for a kink
    between samples. So d_k is a jump where

        r_k > ratio * max(median of r_j over the `window` differences on either side of k,
                          |d_(k+1) - d_(k-1)|)
        and r_k > floor * max |x|.

    (r_j next to a jump stays small: the side away from it predicts d_j.) Consecutive jumps
    (a jump with a sample of settling after it) are one, at the sample of the largest |d_k|.
    A history shorter than 5 samples has no jumps.
    """
    x = np.asarray(x, dtype=float)
    if len(x) < 5:
        return np.zeros(0, dtype=int)
    d = np.diff(x)
    m = len(d)
    left = np.full(m, np.nan)
    right = np.full(m, np.nan)
    left[2:] = 2.0 * d[1:-1] - d[:-2]  # d[k] predicted from d[k-1], d[k-2]
    right[:-2] = 2.0 * d[1:-1] - d[2:]  # d[k] predicted from d[k+1], d[k+2]
    residual = np.fmin(np.abs(d - left), np.abs(d - right))
    around = np.lib.stride_tricks.sliding_window_view(np.pad(residual, window, mode="edge"), 2 * window + 1)
    scale = np.median(np.delete(around, window, axis=1), axis=1)
    scale[1:-1] = np.maximum(scale[1:-1], np.abs(d[2:] - d[:-2]))
    big = (residual > ratio * scale) & (residual > floor * float(np.max(np.abs(x))))
    found = np.flatnonzero(big)
    if not found.size:
        return np.zeros(0, dtype=int)
    runs = np.split(found, np.flatnonzero(np.diff(found) > 1) + 1)
    return np.array([run[np.argmax(np.abs(d[run]))] + 1 for run in runs], dtype=int)


def state_changes(state: np.ndarray) -> np.ndarray:
    """The samples where a 0/1 (or any stepwise) history `state` (n,) changes: the index
    k [-] of the first sample with the new value, (m,) int, in order."""
    return np.flatnonzero(np.diff(np.asarray(state, dtype=float)) != 0.0) + 1


def pair_events(first: np.ndarray, second: np.ndarray, *, window: int = PAIRING_WINDOW) -> list[tuple[int, int]]:
    """Pairs two engines' events by nearest time: `first` (m1,) and `second` (m2,) sample
    indices [-]; returns (i, j) positions into them, in the order of first[i]. Pairs are
    taken closest first (ties: the earlier), each event in at most one pair, none farther
    apart than `window` samples; the events left over have no partner."""
    first, second = np.asarray(first, dtype=int), np.asarray(second, dtype=int)
    if not (first.size and second.size):
        return []
    gap = np.abs(first[:, None] - second[None, :])
    i, j = np.nonzero(gap <= window)
    order = np.lexsort((np.minimum(first[i], second[j]), gap[i, j]))
    used_first, used_second, pairs = set(), set(), []
    for a, b in zip(i[order], j[order]):
        if a not in used_first and b not in used_second:
            used_first.add(a)
            used_second.add(b)
            pairs.append((int(a), int(b)))
    return sorted(pairs)


def shifted_difference(a: np.ndarray, b: np.ndarray, events: list[tuple[int, int]]) -> np.ndarray:
    """|a - b| sample by sample (n,), in their unit, where a jump taken at different samples
    counts as a difference of time: around each matched pair of events (ka, kb) (sample
    indices [-] of the same jump in `a` and in `b`), at the samples k from min(ka, kb) - 1
    to max(ka, kb) (the last before the earlier jump to the first after the later), it is

        min(|a[k] - b[k]|, |a[k +- 1] - b[k]|, |a[k] - b[k +- 1]|),

    either history's sample shifted by one (within 0..n-1); elsewhere |a[k] - b[k]|.
    `a` and `b` have the same length."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = len(a)
    out = np.abs(a - b)
    for ka, kb in events:
        k = np.arange(max(min(ka, kb) - 1, 0), min(max(ka, kb), n - 1) + 1)
        for shift in (-1, 1):
            s = np.clip(k + shift, 0, n - 1)
            out[k] = np.minimum(out[k], np.minimum(np.abs(a[s] - b[k]), np.abs(a[k] - b[s])))
    return out


@dataclasses.dataclass(frozen=True)
class Event:
    """One event of a history: a jump, or a change of state.

    Attributes:
        index: the first sample past it [-] (it happened between index - 1 and index).
        time: that sample's time [s].
        size: x[index] - x[index - 1], the jump (SI, the channel's unit).
    """

    index: int
    time: float
    size: float


@dataclasses.dataclass(frozen=True)
class Events:
    """One channel's events in the reduced and the multibody histories, paired by time.

    Attributes:
        reduced: the reduced model's events, in time order.
        multibody: the multibody model's events, in time order.
        pairs: (i, j): reduced[i] and multibody[j] are the same event (`pair_events`).
        sample: the sample step of both histories [s].
    """

    reduced: tuple[Event, ...]
    multibody: tuple[Event, ...]
    pairs: tuple[tuple[int, int], ...]
    sample: float

    @property
    def matched(self) -> list[tuple[Event, Event]]:
        """The paired events, (reduced, multibody), in time order."""
        return [(self.reduced[i], self.multibody[j]) for i, j in self.pairs]

    @property
    def offsets(self) -> np.ndarray:
        """Per pair, multibody's sample minus reduced's [samples], (n_pairs,) int."""
        return np.array([b.index - a.index for a, b in self.matched], dtype=int)

    @property
    def time_differences(self) -> np.ndarray:
        """Per pair, multibody's event time minus reduced's [s], (n_pairs,)."""
        return np.array([b.time - a.time for a, b in self.matched], dtype=float)

    @property
    def unmatched(self) -> tuple[int, int]:
        """How many events of the reduced and of the multibody history have no partner [-]."""
        return len(self.reduced) - len(self.pairs), len(self.multibody) - len(self.pairs)

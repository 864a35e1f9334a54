"""Recorded ground motions: `Record`, interpolated linearly between its samples, and its
readers (PEER NGA ``.AT2`` files, two-column CSV files, the records shipped with the
package and a folder of records)."""

from __future__ import annotations

import io
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from inerter.constants import G
from inerter.errors import InputError, check_positive
from inerter.motions.base import GroundMotion, MAX_ACCELERATION_G, NUMBER, as_float, short_text

__all__ = ['MAX_RECORD_FILE_SIZE', 'MAX_RECORD_STEP', 'PEER_SUFFIXES', 'PEER_UNITS', 'PeerSeries', 'RECORD_SUFFIXES', 'Record',
           'bundled_record', 'bundled_record_names', 'load_at2', 'load_csv', 'load_peer', 'load_records']


@dataclass(frozen=True, eq=False)
class Record(GroundMotion):
    """A recorded ground acceleration, sampled at a fixed time step.

    Sample i is at t = i * time_step, i = 0 .. n-1; between samples ag is interpolated
    linearly, outside [0, (n-1) time_step] it is zero. Equality and hashing are by identity.

    Parameters
    ----------
    name : str
        Short name, e.g. the file name.
    time_step : float
        Sampling interval dt [s], finite and > 0.
    samples : array_like, shape (n,)
        Ground acceleration [m/s^2], n >= 2, all finite. Stored as a read-only float64 copy.
    source : str, default ""
        Where the record comes from (file path, event and station).
    """

    name: str
    time_step: float
    samples: np.ndarray = field(repr=False)
    source: str = ""
    _times: np.ndarray = field(init=False, repr=False)
    _slopes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        prefix = f"record {self.name}: "
        try:
            dt = check_positive("time_step", as_float(self.time_step))
        except InputError as exc:
            raise InputError(prefix + str(exc)) from None
        try:
            samples = np.array(self.samples, dtype=float, copy=True)
        except (TypeError, ValueError):
            raise InputError(prefix + "samples: expected an array of numbers") from None
        if samples.ndim != 1:
            raise InputError(prefix + f"samples: expected a 1-D array, got shape {samples.shape}")
        if samples.size < 2:
            raise InputError(prefix + f"samples: need at least 2, got {samples.size}")
        bad = np.flatnonzero(~np.isfinite(samples))
        if bad.size:
            i = int(bad[0])
            raise InputError(
                prefix + f"samples[{i}] = {float(samples[i])!r}: expected a finite number"
            )
        samples.setflags(write=False)
        times = dt * np.arange(samples.size)
        times.setflags(write=False)
        slopes = np.diff(samples) / dt
        slopes.setflags(write=False)
        object.__setattr__(self, "time_step", dt)
        object.__setattr__(self, "samples", samples)
        object.__setattr__(self, "_times", times)
        object.__setattr__(self, "_slopes", slopes)

    @property
    def npts(self) -> int:
        """Number of samples n."""
        return int(self.samples.size)

    @property
    def times(self) -> np.ndarray:
        """Sample times i * time_step [s], shape (n,), read-only."""
        return self._times

    @property
    def start_time(self) -> float:
        """0 [s]."""
        return 0.0

    @property
    def end_time(self) -> float:
        """(n - 1) * time_step [s]."""
        return float(self._times[-1])

    @property
    def peak(self) -> float:
        """max |samples| [m/s^2]."""
        return float(np.max(np.abs(self.samples)))

    @property
    def max_step(self) -> float:
        """The record's time step [s]."""
        return self.time_step

    @property
    def breakpoints(self) -> np.ndarray:
        """[0, end_time] [s], shape (2,); the interior samples (kinks of ag) are omitted."""
        return np.array([0.0, self.end_time])

    def _interval(self, t: np.ndarray) -> np.ndarray:
        """k with times[k] <= t < times[k + 1], clipped to 0 .. n-2: O(1) per time, from
        the uniform step (np.interp's search costs O(n) a call: 1.3 ms on a million samples)."""
        last = self._slopes.size - 1
        x = np.nan_to_num(t / self.time_step, nan=0.0)
        k = np.clip(np.floor(np.clip(x, -1.0, last + 1.0)), 0, last).astype(np.int64)
        times = self._times
        k = np.where((t < times[k]) & (k > 0), k - 1, k)  # the rounding of i * dt, either way
        return np.where((t >= times[np.minimum(k + 1, last + 1)]) & (k < last), k + 1, k)

    def acceleration(self, t: ArrayLike) -> np.ndarray:
        """ag [m/s^2] at times `t` [s] (any shape): linear between the samples (as np.interp
        gives it, to the bit), zero before the first sample and after the last."""
        t = np.asarray(t, dtype=float)
        k = self._interval(t)
        times, samples = self._times, self.samples
        slope = (samples[k + 1] - samples[k]) / (times[k + 1] - times[k])
        value = np.where(t == times[-1], samples[-1], slope * (t - times[k]) + samples[k])
        return np.where((t >= 0.0) & (t <= times[-1]), value, np.where(np.isnan(t), np.nan, 0.0))

    def jerk(self, t: ArrayLike) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        k = self._interval(t)
        inside = (t >= 0.0) & (t < self.end_time)
        return np.where(inside, self._slopes[k], 0.0)

    @property
    def label(self) -> str:
        return (
            f"record {self.name} (peak {self.peak / G:.3g} g, dt={self.time_step:g} s, "
            f"{self.end_time:g} s)"
        )


_AT2_LINE4 = re.compile(
    rf"^\s*NPTS\s*=\s*(\d+)\s*,\s*DT\s*=\s*({NUMBER})\s*(?:SEC)?\s*,?\s*$", re.IGNORECASE
)
# The older PEER layout of line 4 (the strong motion database before NGA): the numbers first.
_AT2_LINE4_OLD = re.compile(rf"^\s*(\d+)\s+({NUMBER})\s+NPTS\s*,\s*DT\b.*$", re.IGNORECASE)
_LINE4_EXPECTED = "'NPTS=<int>, DT=<seconds>' (NGA) or '<int> <seconds> NPTS, DT' (the older layout)"
# Line 3 of a PEER file: what it holds and in which unit.
_PEER_KIND = re.compile(r"\b(ACCELERATION|VELOCITY|DISPLACEMENT)\b.*\bIN UNITS OF\s+([A-Z/0-9^*]+)", re.IGNORECASE)
# The units PEER writes per kind, to SI.
PEER_UNITS = {
    "acceleration": {"G": G},
    "velocity": {"CM/S": 0.01, "CM/SEC": 0.01},
    "displacement": {"CM": 0.01},
}
PEER_SUFFIXES = {"acceleration": ".AT2", "velocity": ".VT2", "displacement": ".DT2"}
# The coarsest sample step a record may have [s]: strong-motion records are sampled at
# 0.001-0.05 s; a larger DT is a broken header (DT = 1e300 would ask for 1e300 s).
MAX_RECORD_STEP = 1.0


@dataclass(frozen=True, eq=False)
class PeerSeries:
    """A PEER time series (AT2, VT2 or DT2), in SI.

    Attributes:
        name: the file name.
        kind: 'acceleration' [m/s^2], 'velocity' [m/s] or 'displacement' [m].
        time_step: DT [s].
        values: (NPTS,) the samples in SI.
        source: the path and header line 2 (event, station, component).
    """

    name: str
    kind: str
    time_step: float
    values: np.ndarray = field(repr=False)
    source: str = ""

    @property
    def unit(self) -> str:
        return {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}[self.kind]


def load_peer(path: str | os.PathLike[str]) -> PeerSeries:
    """Reads a PEER time series: acceleration (.AT2, in g), velocity (.VT2, cm/s) or
    displacement (.DT2, cm), with either header layout:

        line 1  PEER NGA STRONG MOTION DATABASE RECORD      (or PEER STRONG MOTION DATABASE RECORD. ...)
        line 2  event, date, station, component
        line 3  ACCELERATION TIME SERIES IN UNITS OF G      (VELOCITY ... CM/S, DISPLACEMENT ... CM;
                                                             older files: TIME HISTORY, CM/SEC)
        line 4  NPTS=   5372, DT=   .0100 SEC               (older files: '  5372    0.0100    NPTS, DT')

    then NPTS values, whitespace separated. Returns the samples in SI (`PeerSeries`).

    Raises:
        InputError: one line, ``record <filename>: line <n>: ...``, naming what was expected.
    """
    name = Path(path).name
    prefix = f"record {name}: "
    lines = _read_text(path, prefix).splitlines()
    if len(lines) < 4:
        raise InputError(f"{prefix}expected a 4-line PEER header, the file has only {len(lines)} lines")
    kind_match = _PEER_KIND.search(lines[2])
    if kind_match is None:
        raise InputError(f"{prefix}line 3: expected 'ACCELERATION (or VELOCITY, DISPLACEMENT) ... IN UNITS OF "
                         f"<unit>', got '{short_text(lines[2])}'")
    kind, unit = kind_match.group(1).lower(), kind_match.group(2).upper().rstrip(".,")
    units = PEER_UNITS[kind]
    if unit not in units:
        raise InputError(f"{prefix}line 3: {kind} in units of {unit}: allowed {' or '.join(units)} (PEER's)")
    match = _AT2_LINE4.match(lines[3]) or _AT2_LINE4_OLD.match(lines[3])
    if match is None:
        raise InputError(f"{prefix}line 4: expected {_LINE4_EXPECTED}, got '{short_text(lines[3])}'")
    npts = int(match.group(1))
    dt = float(match.group(2))
    if not dt > 0.0:
        raise InputError(f"{prefix}line 4: DT = {match.group(2)}: must be > 0 s")
    if dt > MAX_RECORD_STEP:
        raise InputError(f"{prefix}line 4: DT = {match.group(2)} s: allowed up to {MAX_RECORD_STEP:g} s "
                         "(strong-motion records are sampled at 0.001-0.05 s)")
    if npts < 2:
        raise InputError(f"{prefix}line 4: NPTS = {npts}: need at least 2 samples")
    values: list[float] = []
    for lineno, line in enumerate(lines[4:], start=5):
        for token in line.split():
            value = _parse_value(token, prefix, lineno)
            values.append(_check_acceleration(value, 1.0, token, prefix, lineno) if kind == "acceleration" else value)
    if len(values) != npts:
        raise InputError(f"{prefix}line 4 says NPTS = {npts} but the file has {len(values)} values")
    source = f"{os.fspath(path)}: {lines[1].strip()}"
    return PeerSeries(name, kind, dt, np.array(values) * units[unit], source)


# The largest record file read [bytes]. Ten million CSV rows (a 1 kHz record of almost three
# hours) take about 170 MB, and an hour of a 200 Hz AT2 record about 11 MB; a larger file
# is no record (or a device such as /dev/zero), and would only fill the memory.
MAX_RECORD_FILE_SIZE = 512 << 20


def _read_text(path: str | os.PathLike[str], prefix: str) -> str:
    """The text of a record file (UTF-8, undecodable bytes replaced, newlines made \\n)."""
    from inerter.io.tables import read_limited

    try:
        data = read_limited(path, MAX_RECORD_FILE_SIZE)
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(f"{prefix}cannot read file '{os.fspath(path)}': {reason}") from None
    if len(data) > MAX_RECORD_FILE_SIZE:
        raise InputError(f"{prefix}is larger than {MAX_RECORD_FILE_SIZE >> 20} MiB, more than any record "
                         "(ten million CSV rows take about 170 MB)")
    # as open(..., encoding="utf-8-sig", errors="replace").read() gives it
    return data.decode("utf-8-sig", errors="replace").replace("\r\n", "\n").replace("\r", "\n")


def _check_acceleration(value: float, g_per_unit: float, token: str, prefix: str, lineno: int) -> float:
    """`value` [in units of g_per_unit g] if within MAX_ACCELERATION_G, else InputError naming the line."""
    if abs(value) * g_per_unit > MAX_ACCELERATION_G:
        raise InputError(f"{prefix}line {lineno}: acceleration '{short_text(token)}' is {abs(value) * g_per_unit:.3g} g; "
                         f"allowed up to {MAX_ACCELERATION_G:g} g (is the unit right?)")
    return value


def _parse_value(token: str, prefix: str, lineno: int, what: str = "value") -> float:
    try:
        value = float(token.replace("D", "E").replace("d", "e"))
    except ValueError:
        raise InputError(
            f"{prefix}line {lineno}: {what} '{short_text(token)}' is not a number"
        ) from None
    if not math.isfinite(value):
        raise InputError(f"{prefix}line {lineno}: {what} '{short_text(token)}' is not finite")
    return value


def bundled_record(name: str) -> Record:
    """One of the PEER NGA records shipped in the package (`inerter/data`, their sources in
    its README), by file name, e.g. ``RSN6_IMPVALL.I_I-ELC180-hor1.AT2`` (El Centro 1940),
    read by `load_at2`: samples [m/s^2]."""
    from importlib import resources

    names = bundled_record_names()
    if name not in names:
        raise InputError(f"record {name!r}: not one shipped with inerter; those are {', '.join(names)}")
    return load_at2(resources.files("inerter") / "data" / name)


def bundled_record_names() -> tuple[str, ...]:
    """The file names of the records shipped in the package (`bundled_record`), sorted."""
    from importlib import resources

    return tuple(sorted(p.name for p in (resources.files("inerter") / "data").iterdir() if p.name.endswith(".AT2")))


def load_at2(path: str | os.PathLike[str]) -> Record:
    """Reads a PEER NGA ``.AT2`` acceleration record.

    Format (`load_peer`): line 1 ``PEER NGA STRONG MOTION DATABASE RECORD``, line 2 event and
    station, line 3 ``ACCELERATION TIME SERIES IN UNITS OF G``, line 4 ``NPTS=   5372, DT=
    .0100 SEC,`` (or ``NPTS=  16396, DT=   0.005 SEC``, or the older ``5372  0.0100  NPTS,
    DT``), then NPTS values in g, whitespace separated.

    Parameters
    ----------
    path : str or path-like
        The ``.AT2`` file.

    Returns
    -------
    Record
        ``name`` is the file name, ``samples`` shape (NPTS,) in m/s^2 (values times `G`),
        ``time_step`` = DT [s], ``source`` the path and header line 2.

    Raises
    ------
    InputError
        One-line message ``record <filename>: ...`` if the file cannot be read, the header is
        malformed (no NPTS/DT, unit not g, DT <= 0), a value is not a finite number, or the
        number of values differs from NPTS.
    """
    series = load_peer(path)
    if series.kind != "acceleration":
        raise InputError(f"record {series.name}: line 3: a {series.kind} record ({PEER_SUFFIXES[series.kind]}); "
                         "a ground motion is its acceleration: give the .AT2 file")
    return Record(series.name, series.time_step, series.values, series.source)


_ACCELERATION_UNITS = {"g": G, "m/s^2": 1.0, "m/s2": 1.0}


_UNIT = re.compile(r"\[([^\]]*)\]")


# Line breaks that str.splitlines knows besides \n: a file holding one is read line by line.
_OTHER_LINE_BREAKS = "\v\f\x1c\x1d\x1e\x85\u2028\u2029"


def _load_csv_fast(text: str) -> tuple[float, np.ndarray] | None:
    """`load_csv`'s (time step, samples in m/s^2) of a well-formed CSV record, parsed by numpy's
    C reader (a million rows in a fraction of a second, where the line-by-line reader takes
    seconds); None for anything else, which the line-by-line reader then reads or refuses
    with its message. It accepts no more than that reader does: numpy's parser takes a subset
    of what float() takes (no '1_0', no Fortran 'D' exponents), a comment or blank line among
    the rows makes it fail, and the checks below are those of `load_csv`; the doubles are the
    same (both round correctly)."""
    if any(ch in text for ch in _OTHER_LINE_BREAKS):
        return None
    start = 0
    while True:  # the header: the first line that is neither blank nor a comment
        end = text.find("\n", start)
        line = (text[start:] if end < 0 else text[start:end]).strip()
        if line and not line.startswith("#"):
            break
        if end < 0:
            return None
        start = end + 1
    cells = [cell.strip() for cell in line.split(",")]
    if len(cells) != 2:
        return None
    time_unit, acc_unit = _UNIT.search(cells[0]), _UNIT.search(cells[1])
    if time_unit is None or time_unit.group(1).strip() != "s" or acc_unit is None:
        return None
    scale = _ACCELERATION_UNITS.get(acc_unit.group(1).replace(" ", "").lower())
    body = "" if end < 0 else text[end + 1:]
    if scale is None or not body or body.isspace() or "#" in body:
        return None
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, dtype=float, ndmin=2)
    except ValueError:
        return None
    if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < 2 or not np.all(np.isfinite(data)):
        return None
    if np.max(np.abs(data[:, 1])) * scale > MAX_ACCELERATION_G * G:  # the line reader names the line
        return None
    times = data[:, 0]
    if abs(times[0]) > 1e-9:
        return None
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        return None
    mean_step = (times[-1] - times[0]) / (times.size - 1)
    if np.max(np.abs(steps - mean_step) / mean_step) > 1e-6:
        return None
    return float(mean_step), data[:, 1] * scale


def load_csv(path: str | os.PathLike[str]) -> Record:
    """Reads a two-column CSV acceleration record.

    Lines starting with ``#`` and blank lines are ignored. The first other line is the header,
    two comma-separated column names carrying their units in square brackets: the time in
    ``[s]``, the acceleration in ``[g]``, ``[m/s^2]`` or ``[m/s2]``, e.g.
    ``time [s],acceleration [g]``. Then one ``time,acceleration`` row per sample; the times
    must start at 0 (within 1e-9 s) and be evenly spaced (every step within a relative 1e-6 of
    the mean step).

    Parameters
    ----------
    path : str or path-like
        The CSV file.

    Returns
    -------
    Record
        ``name`` is the file name, ``samples`` shape (n,) in m/s^2, ``time_step`` the mean
        step [s], ``source`` the path.

    Raises
    ------
    InputError
        One-line message ``record <filename>: line <k>: ...`` on a missing or unknown unit,
        a wrong number of columns, a non-numeric or non-finite value, fewer than 2 rows, a
        first time other than 0, times not strictly increasing, or an uneven time step.
    """
    name = Path(path).name
    prefix = f"record {name}: "
    allowed = ", ".join(f"[{unit}]" for unit in _ACCELERATION_UNITS)
    header: tuple[int, list[str]] | None = None
    rows: list[tuple[int, float, float]] = []
    text = _read_text(path, prefix)
    fast = _load_csv_fast(text)
    if fast is not None:
        return Record(name, fast[0], fast[1], os.fspath(path))
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        cells = [cell.strip() for cell in stripped.split(",")]
        if header is None:
            header = (lineno, cells)
            if len(cells) != 2:
                raise InputError(
                    f"{prefix}line {lineno}: header has {len(cells)} columns, expected 2 "
                    f"like 'time [s],acceleration [g]'"
                )
            time_unit = _UNIT.search(cells[0])
            if time_unit is None or time_unit.group(1).strip() != "s":
                got = "no unit" if time_unit is None else f"unit '[{time_unit.group(1)}]'"
                raise InputError(
                    f"{prefix}line {lineno}: time column '{short_text(cells[0])}' has {got}; "
                    f"expected [s], e.g. 'time [s],acceleration [g]'"
                )
            acc_unit = _UNIT.search(cells[1])
            if acc_unit is None:
                raise InputError(
                    f"{prefix}line {lineno}: acceleration column '{short_text(cells[1])}' has no "
                    f"unit in square brackets; allowed units: {allowed}"
                )
            unit_key = acc_unit.group(1).replace(" ", "").lower()
            if unit_key not in _ACCELERATION_UNITS:
                raise InputError(
                    f"{prefix}line {lineno}: acceleration unit '[{acc_unit.group(1)}]' is not "
                    f"allowed; allowed units: {allowed}"
                )
            scale = _ACCELERATION_UNITS[unit_key]
            continue
        if len(cells) != 2:
            raise InputError(
                f"{prefix}line {lineno}: expected 2 comma-separated columns, got {len(cells)}"
            )
        time = _parse_value(cells[0], prefix, lineno, "time")
        acc = _check_acceleration(_parse_value(cells[1], prefix, lineno, "acceleration"), scale / G, cells[1], prefix,
                                  lineno)
        rows.append((lineno, time, acc))
    if header is None:
        raise InputError(
            f"{prefix}no header line, expected e.g. 'time [s],acceleration [g]'"
        )
    if len(rows) < 2:
        raise InputError(f"{prefix}need at least 2 data rows, got {len(rows)}")
    linenos = [row[0] for row in rows]
    times = np.array([row[1] for row in rows])
    accs = np.array([row[2] for row in rows])
    if abs(times[0]) > 1e-9:
        raise InputError(
            f"{prefix}line {linenos[0]}: first time is {times[0]:g} s; the record must start "
            f"at t = 0 s (within 1e-9 s)"
        )
    steps = np.diff(times)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        i = int(bad[0])
        raise InputError(
            f"{prefix}line {linenos[i + 1]}: time {times[i + 1]:.17g} s is not greater than "
            f"the previous time {times[i]:.17g} s (times must be strictly increasing)"
        )
    mean_step = (times[-1] - times[0]) / (times.size - 1)
    deviation = np.abs(steps - mean_step) / mean_step
    if np.max(deviation) > 1e-6:
        i = int(np.argmax(deviation))  # the worst step, against the most different one
        other = int(np.argmin(steps)) if steps[i] > mean_step else int(np.argmax(steps))
        raise InputError(
            f"{prefix}line {linenos[i + 1]}: uneven time step: {steps[i]:.9g} s here against "
            f"{steps[other]:.9g} s (line {linenos[other + 1]}), mean step {mean_step:.9g} s; "
            f"every step must be within a relative 1e-6 of the mean"
        )
    return Record(name, float(mean_step), accs * scale, os.fspath(path))


RECORD_SUFFIXES = (".at2", ".csv")
"""The file endings `load_records` reads (any case): PEER's AT2 files and CSV records."""


def load_records(folder: str | os.PathLike[str]) -> list[Record]:
    """Every record in `folder`: the entries of the folder itself (not of its subfolders)
    whose names end in ``.AT2`` or ``.csv`` (any case; `RECORD_SUFFIXES`), each read by
    `load_at2` or `load_csv` (accelerations [m/s^2] at a time step [s]), in
    the order of their paths sorted (by name, as Python compares text: ``A.AT2`` before
    ``B.csv`` before ``a.AT2``). Other files are left out.

    Raises:
        InputError: `folder` is not a folder, or holds no record (its `option` is "folder");
            or a record that does not read (as its reader says).
    """
    path = Path(folder)
    if not path.is_dir():
        raise InputError(f"folder {path}: not a folder", option="folder")
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in RECORD_SUFFIXES)
    if not files:
        raise InputError(f"folder {path}: holds no records (*.AT2, *.csv)", option="folder")
    return [load_at2(p) if p.suffix.lower() == ".at2" else load_csv(p) for p in files]

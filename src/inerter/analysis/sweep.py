"""Sweeps: response spectra of many records and designs, on a dask.distributed cluster.

A study file (TOML) names the records, the storey periods and the designs::

    name = "demo"
    records = ["../RSN6_IMPVALL.I_I-ELC180-hor1.AT2",   # paths relative to the study file,
               "ricker:ap=0.5g,Tp=0.5,t0=1.5"]           # or motion specs (`parse_motion`)
    periods = "0.05:10:100"      # 'a:b:n' (n log-spaced), 'T1,T2,...', or a list [0.1, 0.2] [s]
    zeta = 0.05                  # storey damping ratio (default 0.05)
    designs = ["bare", "inerter:sigma=1", "pair:sigma=1"]   # `parse_design` specs
    engines = ["reduced"]        # default; or ["reduced", "mujoco"] (the multibody model)
    mass = 1.0e5                 # storey mass [kg] (default 1e5)

Every key is optional but `records`, `periods` and `designs`; `name` defaults to the file's
stem. `load_study` checks everything (unknown keys, periods, design specs, record files:
each is read and parsed) and raises `InputError` with a one-line message naming the field.

A *case* is one record x one design x one engine: one `response_spectrum` call over all
the periods. Its key is the first 16 hex digits of the sha256 of what its rows depend on:
the record as written in the study and the sha256 of its file's bytes (of its spec text
for a pulse), the design spec, zeta, the periods' float64 bytes, the mass, the engine and
the installed version (`importlib.metadata.version('inerter')`).

`run_sweep` streams the cases through a cluster (a `LocalCluster` of worker processes by
default, or the scheduler at an address) with a bounded number in flight, and writes each
result as it arrives, by the client, as one Parquet file of the dataset directory
`output`: ``part-<key>.parquet`` for a case that was computed, ``error-<key>.parquet`` for
one that failed (any exception in the worker, or a response that is not finite; its rows
carry NaN peaks, status 'error' and the message). Each file is written under a temporary
name starting with '.' and renamed into place, so a killed run leaves only whole files
(pyarrow ignores names starting with '.' or '_').

Resume rules: a case whose ``part-<key>`` exists is skipped. A failed case is retried on
the next run (its error file is replaced by the new result) unless ``keep_errors``; files
of keys that are no case of the study (an edited study) are kept, counted as `stale`, and
left out by ``read_sweep(output, study=study)``. One run per output directory at a time.

Records are read by the client and sent to the workers once each (scattered), so the
workers of a remote cluster need inerter (the same version) but not the record files.

The rows (tidy, one per case x period) are those of `SCHEMA`; units are in its metadata.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import gc
import hashlib
import itertools
import importlib.metadata
import json
import os
import re
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as pads
import pyarrow.parquet as pq

from inerter.analysis.cluster import connect, local_cluster, quiet_dask
from inerter.errors import InputError, NumericalError, check_nonnegative, check_positive, exception_line
from inerter.hardware.description import MAX_DAMPING_RATIO, MAX_MASS, MAX_PERIOD, MIN_PERIOD
from inerter.hardware.design import DEFAULT_MASS
from inerter.motions.specs import parse_motion
from inerter.motions.base import GroundMotion, short_text
from inerter.io.tables import write_atomically
from inerter.response import Engine
from inerter.analysis.spectra import DEFAULT_ZETA, MAX_PERIODS, parse_design, parse_periods, response_spectrum

__all__ = ["SCHEMA", "SMALL_SWEEP", "Study", "StudyRecord", "SweepAborted", "SweepCase", "SweepSummary",
           "load_study", "read_sweep", "run_from_cli", "run_sweep"]

STUDY_KEYS = ("name", "records", "periods", "zeta", "designs", "engines", "mass")
ENGINES = ("reduced", "mujoco")
"""reduced: the paper's equations, all periods at once; mujoco: the multibody model with real
masses, one run per period (bare, inerter, pair, flexible, flexible-pair designs only)."""

_UNITS = {"key": "-", "record": "-", "design": "-", "engine": "-", "period": "s", "sd": "m", "psa": "m/s^2",
          "sa_total": "m/s^2", "frame_force": "N", "status": "-", "error": "-"}
_QUANTITIES = ("sd", "psa", "sa_total", "frame_force")
_TEXT = ("key", "record", "design", "engine")


def _schema() -> pa.Schema:
    fields = [pa.field(name, pa.string() if name in _TEXT + ("status", "error") else pa.float64(),
                       nullable=name == "error", metadata={"unit": unit}) for name, unit in _UNITS.items()]
    __version__ = importlib.metadata.version("inerter")
    return pa.schema(fields, metadata={
        "inerter.units": json.dumps(_UNITS),
        "inerter.version": __version__,
        "inerter.description": "inerter sweep: peaks of one case (record x design x engine) per storey "
                               "period T0; sd: peak |u|, psa: (2 pi/T0)^2 sd, sa_total: peak |u'' + ag|, "
                               "frame_force: peak force to the frame (F1, or Fd of a damper); "
                               "status 'ok' or 'error' (then the peaks are NaN and error says why)",
    })


SCHEMA: pa.Schema = _schema()
"""Columns of the dataset: key, record, design, engine [text], period [s], sd [m], psa,
sa_total [m/s^2], frame_force [N], status ('ok'/'error'), error (message, null if ok)."""

_COLLECT_EVERY = 25
"""Cases between the client's full garbage collections: dask's comms leave ~4 kB of cyclic
garbage a case, so at most ~0.1 MiB piles up between two (a collection costs ~1 ms)."""

_PART = re.compile(r"^(part|error)-([0-9a-f]{16})\.parquet$")
_TEMP = re.compile(r"^\.(part|error)-[0-9a-f]{16}\.parquet\..*\.tmp$")


# ------------------------------------------------------------------------ study


@dataclasses.dataclass(frozen=True)
class StudyRecord:
    """One record of a study.

    Attributes:
        label: as written in the study (path or motion spec); the `record` column.
        path: the resolved file, or None for a motion spec.
        digest: sha256 hex of the file's bytes, or of the spec text.
    """

    label: str
    path: Path | None
    digest: str

    def load(self) -> GroundMotion:
        """The motion; a file is read again, and must not have changed since `load_study`."""
        if self.path is None:
            return parse_motion(self.label)
        if _file_digest(self.path, self.label) != self.digest:
            raise InputError(f"records: {self.label}: the file changed since the study was loaded")
        return parse_motion(str(self.path))


@dataclasses.dataclass(frozen=True)
class SweepCase:
    """One record x one design x one engine: a `response_spectrum` call over the periods."""

    key: str
    record: int
    design: str
    engine: str


@dataclasses.dataclass(frozen=True, eq=False)
class Study:
    """A validated study (`load_study`).

    Attributes:
        path: the study file.
        name: its name.
        records: the records, in the study's order.
        periods: storey periods T0, (P,) read-only [s].
        zeta: storey damping ratio [-].
        designs: design specs (`parse_design`), also the `design` labels.
        engines: engines ('reduced', 'mujoco').
        mass: storey mass [kg].
    """

    path: Path
    name: str
    records: tuple[StudyRecord, ...]
    periods: np.ndarray
    zeta: float
    designs: tuple[str, ...]
    engines: tuple[str, ...] = ("reduced",)
    mass: float = DEFAULT_MASS

    @property
    def n_cases(self) -> int:
        return len(self.records) * len(self.designs) * len(self.engines)

    def cases(self) -> Iterator[SweepCase]:
        """The cases, record by record (lazily: a study may have millions)."""
        __version__ = importlib.metadata.version("inerter")
        common = json.dumps({"schema": 1, "inerter": __version__, "zeta": float(self.zeta).hex(),
                             "mass": float(self.mass).hex(),
                             "periods_sha256": hashlib.sha256(
                                 np.ascontiguousarray(self.periods, dtype="<f8").tobytes()).hexdigest()},
                            sort_keys=True)
        for i, record in enumerate(self.records):
            head = json.dumps({"record": record.label, "record_sha256": record.digest}, sort_keys=True)
            for design, engine in itertools.product(self.designs, self.engines):
                text = "\n".join((common, head, json.dumps({"design": design, "engine": engine}, sort_keys=True)))
                yield SweepCase(hashlib.sha256(text.encode()).hexdigest()[:16], i, design, engine)


def _file_digest(path: Path, label: str) -> str:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise InputError(f"records: {label}: cannot read {path}: {exc.strerror or exc}") from None
    return digest.hexdigest()


def _strings(where: str, field: str, value: object, example: str) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise InputError(f"{where}: {field} = {short_text(repr(value))}: expected a list of strings, e.g. {example}")
    items = [v.strip() for v in value]
    if not items:
        raise InputError(f"{where}: {field} = []: give at least one, e.g. {example}")
    for i, item in enumerate(items):
        if not item:
            raise InputError(f"{where}: {field}[{i}] = '': empty")
        if item in items[:i]:
            raise InputError(f"{where}: {field}[{i}] = {item!r}: listed twice")
    return items


def _as_field(where: str, field: str, error: InputError) -> InputError:
    """`error` of a library function, its leading option (`error.option`) named as the study's
    `field` instead: "periods '0:1': ..." becomes "study S: periods '0:1': ..."."""
    text = str(error)
    if error.option is not None and text.startswith(error.option):
        return InputError(f"{where}: {field}{text[len(error.option):]}")
    return InputError(f"{where}: {field}: {text}")


def _periods(where: str, value: object) -> np.ndarray:
    if isinstance(value, str):
        try:
            periods = parse_periods(value)
        except InputError as exc:
            raise _as_field(where, "periods", exc) from None
    elif isinstance(value, list):
        if not value:
            raise InputError(f"{where}: periods = []: give at least one period [s]")
        for i, v in enumerate(value):
            try:
                check_positive(f"{where}: periods[{i}]", v)
            except InputError as exc:
                raise InputError(f"{exc} [s]") from None
        periods = np.array(value, dtype=float)
        if periods.size > MAX_PERIODS:
            raise InputError(f"{where}: periods: {periods.size} given; allowed 1 to {MAX_PERIODS}")
        for i, v in enumerate(periods):
            if not MIN_PERIOD <= v <= MAX_PERIOD:
                raise InputError(f"{where}: periods[{i}] = {v:g} s: allowed {MIN_PERIOD:g} to {MAX_PERIOD:g} s "
                                 "(the storey periods a hardware file may have)")
    else:
        raise InputError(f"{where}: periods = {short_text(repr(value))}: expected 'a:b:n' (n log-spaced periods), "
                         "'T1,T2,...' or a list of numbers [s]")
    periods = np.array(periods, dtype=float)
    periods.setflags(write=False)
    return periods


def _record(where: str, index: int, label: str, base: Path) -> StudyRecord:
    field = f"records[{index}] = {label!r}"
    if label.lower().endswith((".at2", ".csv")):
        path = Path(label).expanduser()
        path = path if path.is_absolute() else base / path
        if not path.is_file():
            raise InputError(f"{where}: {field}: no such file ({path}); paths are relative to the study file")
        try:
            parse_motion(str(path))
        except InputError as exc:
            raise InputError(f"{where}: {field}: {exc}") from None
        return StudyRecord(label, path.resolve(), _file_digest(path, label))
    try:
        parse_motion(label)
    except InputError as exc:
        raise InputError(f"{where}: {field}: {exc} (or a record file ending in .AT2 or .csv)") from None
    return StudyRecord(label, None, hashlib.sha256(label.encode()).hexdigest())


def load_study(path: str | os.PathLike[str]) -> Study:
    """Reads and checks a study file (the module docstring gives the format).

    Raises:
        InputError: one line naming the study file and the field, e.g. an unknown key (with
            the allowed ones), bad periods, an unknown design kind or key, a missing or
            unreadable record file, an empty list, an unknown engine, a damper design with
            the mujoco engine.
    """
    path = Path(path)
    where = f"study {path}"
    from inerter.io.toml_files import parse_toml, read_toml_text

    data = parse_toml(read_toml_text(path, what="study file", where=where), what="study file", where=where)
    unknown = [k for k in data if k not in STUDY_KEYS]
    if unknown:
        near = difflib.get_close_matches(unknown[0], STUDY_KEYS, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise InputError(f"{where}: unknown key {unknown[0]!r}{hint}; allowed: {', '.join(STUDY_KEYS)}")
    missing = [k for k in ("records", "periods", "designs") if k not in data]
    if missing:
        raise InputError(f"{where}: missing {', '.join(missing)} (required: records, periods, designs)")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"{where}: name = {short_text(repr(name))}: expected a non-empty string")
    zeta = check_nonnegative(f"{where}: zeta", data.get("zeta", DEFAULT_ZETA))
    if zeta > MAX_DAMPING_RATIO:
        raise InputError(f"{where}: zeta = {zeta:g}: allowed 0 to {MAX_DAMPING_RATIO:g}")
    mass = check_positive(f"{where}: mass", data.get("mass", DEFAULT_MASS))
    if mass > MAX_MASS:
        raise InputError(f"{where}: mass = {mass:g} kg: allowed > 0 and up to {MAX_MASS:g} kg")
    periods = _periods(where, data["periods"])
    designs = _strings(where, "designs", data["designs"], '["bare", "inerter:sigma=1"]')
    for i, spec in enumerate(designs):
        try:
            parse_design(spec, zeta=zeta)
        except InputError as exc:
            raise _as_field(where, f"designs[{i}]", exc) from None
    engines = _strings(where, "engines", data.get("engines", ["reduced"]), '["reduced"]')
    for i, engine in enumerate(engines):
        if engine not in ENGINES:
            raise InputError(f"{where}: engines[{i}] = {engine!r}: unknown engine; allowed: {', '.join(ENGINES)}")
    if "mujoco" in engines:
        for i, spec in enumerate(designs):
            if parse_design(spec, zeta=zeta).model is not None:  # a damper: only the reduced equations have it
                raise InputError(f"{where}: designs[{i}] = {spec!r} with engines 'mujoco': the multibody model "
                                 "has no damper; with 'mujoco' allowed: bare, inerter, pair, flexible, "
                                 "flexible-pair (or sweep the dampers in a study with engines = ['reduced'])")
    labels = _strings(where, "records", data["records"], '["record.AT2", "ricker:ap=0.5g,Tp=0.5,t0=1.5"]')
    records = tuple(_record(where, i, label, path.parent) for i, label in enumerate(labels))
    return Study(path, name.strip(), records, periods, zeta, tuple(designs), tuple(engines), mass)


# ------------------------------------------------------------------------ worker


def _compute_case(motion: GroundMotion, design: str, zeta: float, periods: np.ndarray, mass: float,
                  engine: str) -> dict:
    """Runs on a worker: the peaks of one case, or its error (never raises)."""
    try:
        with np.errstate(all="ignore"):  # an overflow is reported below, as the case's error
            spectrum = response_spectrum(motion, periods, designs=parse_design(design, zeta=zeta), mass=mass,
                                         engine=Engine(engine), jobs=1)
        out = {"status": "ok"}
        for name, value in spectrum.quantities().items():
            value = np.asarray(value[0, 0], dtype=float)
            bad = np.flatnonzero(~np.isfinite(value))
            if bad.size:
                raise NumericalError(f"{name} = {value[bad[0]]} at T0 = {periods[bad[0]]:g} s: not finite "
                                     "(overflow?); check the motion")
            out[name] = value
        return out
    except Exception as exc:  # noqa: BLE001 -- any failure is recorded with the case
        return {"status": "error", "error": exception_line(exc)}


# ------------------------------------------------------------------------ output


def _case_table(study: Study, case: SweepCase, result: dict) -> pa.Table:
    n = len(study.periods)
    ok = result["status"] == "ok"
    columns = {
        "key": [case.key] * n,
        "record": [study.records[case.record].label] * n,
        "design": [case.design] * n,
        "engine": [case.engine] * n,
        "period": study.periods,
    }
    for name in _QUANTITIES:
        columns[name] = result[name] if ok else np.full(n, np.nan)
    columns["status"] = [result["status"]] * n
    columns["error"] = [None if ok else result["error"]] * n
    return pa.table(columns, schema=SCHEMA)


def _write_part(output: Path, kind: str, key: str, table: pa.Table) -> Path:
    path = output / f"{kind}-{key}.parquet"
    with write_atomically(path, "wb") as handle:
        pq.write_table(table, handle)
    return path


def _scan(output: Path) -> tuple[set[str], set[str]]:
    """Keys of the computed and of the failed cases in `output`; removes temporary files
    of a killed run and error files superseded by a result."""
    done, failed = set(), set()
    if not output.exists():
        return done, failed
    for entry in os.scandir(output):
        if _TEMP.match(entry.name):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(entry.path)
            continue
        match = _PART.match(entry.name)
        if match:
            (done if match[1] == "part" else failed).add(match[2])
    for key in failed & done:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(output / f"error-{key}.parquet")
    return done, failed - done


def _check_output(output: Path) -> None:
    if output.exists() and not output.is_dir():
        raise InputError(f"output {output}: is not a directory (a sweep writes a directory of Parquet parts)",
                         option="output")
    for parent in output.parents:
        if parent.exists() and not parent.is_dir():
            raise InputError(f"output {output}: {parent} is not a directory", option="output")
        if parent.exists():
            break


def read_sweep(output: str | os.PathLike[str], *, study: Study | None = None) -> pa.Table:
    """The dataset at `output` as one table (columns of `SCHEMA`).

    With `study`, only its cases, in its order (record, design, engine), each in the order
    of the periods; without, every part, sorted by record, design, engine and period.
    """
    output = Path(output)
    if not output.is_dir():
        raise InputError(f"output {output}: no such sweep directory", option="output")
    files = sorted(str(output / name) for name in os.listdir(output) if _PART.match(name))
    if not files:
        return SCHEMA.empty_table()
    table = pads.dataset(files, schema=SCHEMA, format="parquet").to_table()
    if study is None:
        return table.sort_by([("record", "ascending"), ("design", "ascending"), ("engine", "ascending"),
                              ("period", "ascending")])
    keys = pa.array([c.key for c in study.cases()], pa.string())
    order = pc.index_in(table["key"], value_set=keys)
    table = table.append_column("_case", order).filter(pc.is_valid(order))
    position = pa.array(np.arange(len(table)))
    table = table.append_column("_row", position).sort_by([("_case", "ascending"), ("_row", "ascending")])
    return table.drop_columns(["_case", "_row"])


# ------------------------------------------------------------------------ running


class SweepAborted(RuntimeError):
    """A sweep stopped before its end (the scheduler went away, the disk filled up...); the
    cases written so far stay, and a rerun resumes."""


@dataclasses.dataclass(frozen=True)
class SweepSummary:
    """What `run_sweep` did.

    Attributes:
        study: the study's name.
        output: the dataset directory.
        total: cases of the study.
        computed: cases computed by this run.
        skipped: cases already in `output` (with keep_errors, also earlier failures).
        failed: cases that failed in this run (written as error rows).
        retried: of the cases run, how many had failed before.
        stale: parts in `output` that are no case of the study (kept).
        seconds: wall time [s].
    """

    study: str
    output: Path
    total: int
    computed: int
    skipped: int
    failed: int
    retried: int = 0
    stale: int = 0
    seconds: float = 0.0

    def line(self) -> str:
        text = (f"{self.total} cases: {self.computed} computed, {self.skipped} skipped (already done), "
                f"{self.failed} failed; wrote {self.output}")
        if self.stale:
            text += f" (also holds {self.stale} parts of cases not in this study; read_sweep(output, study=study) omits them)"
        return text


def run_sweep(
    study: Study,
    output: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    keep_errors: bool = False,
) -> SweepSummary:
    """Computes the cases of `study` not yet in `output` and writes each as it arrives.

    Args:
        study: from `load_study`.
        output: the Parquet dataset directory (made if missing).
        scheduler: a dask scheduler address (e.g. 'tcp://host:8786'); None for a
            LocalCluster of `workers` processes (default: the cores), one thread each, or,
            for at most SMALL_SWEEP pending cases and no `workers`, none: they run here.
        workers: local workers; not with `scheduler`.
        progress: a progress bar on stderr (only when it is a terminal).
        keep_errors: do not retry cases that failed in an earlier run.

    At most twice as many cases as the cluster has threads are in flight; each result is
    written and dropped, so the client's memory does not grow with the study.

    Raises:
        InputError: bad `workers`, an unreachable scheduler, an output that is a file.
    """
    from distributed import as_completed
    from tqdm import tqdm

    start = time.perf_counter()
    output = Path(output)
    if workers is not None:
        if scheduler is not None:
            raise InputError(f"workers {workers!r}: only for the local cluster; with `scheduler` the "
                             "cluster's own workers are used", option="workers")
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise InputError(f"workers {workers!r}: expected a whole number >= 1", option="workers")
    _check_output(output)
    created = not output.exists()
    output.mkdir(parents=True, exist_ok=True)
    done, failed_before = _scan(output)
    skip = done | failed_before if keep_errors else done
    skipped = retried_total = 0
    for case in study.cases():
        if case.key in skip:
            skipped += 1
        elif case.key in failed_before:
            retried_total += 1
    matched = sum(1 for case in study.cases() if case.key in done or case.key in failed_before)
    stale = len(done) + len(failed_before) - matched
    pending = study.n_cases - skipped
    counts = {"computed": 0, "failed": 0}
    if pending and scheduler is None and workers is None and pending <= SMALL_SWEEP:
        # a small sweep: starting a cluster (5-40 s) would cost more than its cases
        _run_here(study, output, (c for c in study.cases() if c.key not in skip), failed_before, counts,
                  tqdm(total=pending, desc=study.name, unit="case", file=sys.stderr, leave=False,
                       disable=None if progress else True))
    elif pending:
        try:
            client, cluster = connect(scheduler, workers)
        except BaseException:  # no scheduler to reach: leave no empty dataset folder behind
            if created:
                with contextlib.suppress(OSError):
                    output.rmdir()
            raise
        try:
            threads = sum(client.nthreads().values()) or (workers or 1)
            _stream(client, study, output, (c for c in study.cases() if c.key not in skip), failed_before,
                    2 * threads, counts, tqdm(total=pending, desc=study.name, unit="case", file=sys.stderr,
                                               leave=False, disable=None if progress else True),
                    as_completed)
        except OSError as exc:  # the scheduler went away, the disk is full, ...
            raise SweepAborted(f"sweep {study.name} stopped after {counts['computed'] + counts['failed']} of "
                               f"{pending} cases: {exception_line(exc)}; the finished cases are in {output}: run "
                               "again to resume") from exc
        finally:
            with contextlib.suppress(Exception):
                client.close()
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close()
    return SweepSummary(study.name, output, study.n_cases, counts["computed"], skipped, counts["failed"],
                        retried_total, stale, time.perf_counter() - start)


def _finish(study, output, case: SweepCase, result: dict, failed_before, counts, bar) -> None:
    """Writes a finished case's part (or its error part), counts it and moves the bar."""
    table = _case_table(study, case, result)
    if result["status"] == "ok":
        _write_part(output, "part", case.key, table)
        if case.key in failed_before:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(output / f"error-{case.key}.parquet")
        counts["computed"] += 1
    else:
        _write_part(output, "error", case.key, table)
        counts["failed"] += 1
        bar.set_postfix(failed=counts["failed"], refresh=False)
    bar.update()


def _run_here(study, output, cases, failed_before, counts, bar) -> None:
    """The cases one after the other in this process, without a cluster (a small sweep),
    written as `_stream` writes them."""
    motions: dict[int, object] = {}
    with bar:
        for case in cases:
            if case.record not in motions:
                motions.clear()  # the cases go record by record
                try:
                    motions[case.record] = study.records[case.record].load()
                except InputError as exc:
                    motions[case.record] = exc
            motion = motions[case.record]
            if isinstance(motion, Exception):
                result = {"status": "error", "error": exception_line(motion)}
            else:
                result = _compute_case(motion, case.design, study.zeta, study.periods, study.mass, case.engine)
            _finish(study, output, case, result, failed_before, counts, bar)


def _stream(client, study, output, cases, failed_before, limit, counts, bar, as_completed) -> None:
    """Keeps `limit` cases in flight; writes each result as it arrives."""
    from distributed.utils import CancelledError

    motions: dict[int, list] = {}  # record -> [future of the scattered motion, cases in flight]
    in_flight: dict = {}
    current = [-1]
    queue = as_completed(loop=client.loop)

    def record_future(index: int):
        if index not in motions:
            for old in [i for i, (_, n) in motions.items() if n == 0]:
                del motions[old]
            try:
                motion = study.records[index].load()
            except InputError as exc:
                motions[index] = [exc, 0]
            else:
                motions[index] = [client.scatter(motion, hash=False), 0]
            current[0] = index
        return motions[index]

    def submit(case: SweepCase) -> bool:
        entry = record_future(case.record)
        if isinstance(entry[0], Exception):  # the record file changed under us: an error case
            finish(case, {"status": "error", "error": exception_line(entry[0])})
            return False
        future = client.submit(_compute_case, entry[0], case.design, study.zeta, study.periods, study.mass,
                               case.engine, key=f"inerter-sweep-{case.key}", pure=False)
        entry[1] += 1
        in_flight[future] = case
        queue.add(future)
        return True

    def finish(case: SweepCase, result: dict) -> None:
        _finish(study, output, case, result, failed_before, counts, bar)

    def fill() -> None:
        while len(in_flight) < limit:
            case = next(cases, None)
            if case is None:
                return
            submit(case)

    finished = 0
    with bar:
        fill()
        for future in queue:
            case = in_flight.pop(future)
            try:
                result = future.result()
            except CancelledError as exc:  # the scheduler went away or restarted: stop, not an error case
                raise ConnectionError(exception_line(exc)) from exc
            except Exception as exc:  # noqa: BLE001 -- a lost worker, a task that could not run
                result = {"status": "error", "error": exception_line(exc)}
            future.release()
            del future
            entry = motions.get(case.record)
            if entry is not None:
                entry[1] -= 1
                if entry[1] == 0 and case.record != current[0]:
                    del motions[case.record]
            finish(case, result)
            fill()
            finished += 1
            if finished % _COLLECT_EVERY == 0:
                gc.collect()  # the client's comms leave cyclic garbage (~4 kB a case) that would pile up


# Sweeps of at most this many pending cases run in this process, without a cluster, unless a
# scheduler or a number of workers is given.
SMALL_SWEEP = 20


def run_from_cli(study_path, output, *, scheduler: str | None = None, workers: int | None = None,
                 quiet: bool = False, keep_errors: bool = False) -> int:
    """`inerter sweep STUDY -o OUTPUT [--scheduler ADDRESS] [--workers N] [--quiet] [--keep-errors]`.

    Prints "N cases: X computed, Y skipped (already done), Z failed; wrote OUTPUT" on stdout.
    Returns 0, or 1 if a case failed (its rows hold the error) or the sweep stopped early (a
    message on stderr). Raises InputError on bad input.
    """
    study = load_study(study_path)
    try:
        with quiet_dask():
            summary = run_sweep(study, Path(output), scheduler=scheduler, workers=workers, progress=not quiet,
                                keep_errors=keep_errors)
    except SweepAborted as exc:
        print(f"inerter: error: {exc}", file=sys.stderr)
        return 1
    print(summary.line())
    return 1 if summary.failed else 0

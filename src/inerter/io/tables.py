"""Files the project writes and reads: atomic writes, bounded reads and one CSV convention.

Every CSV `inerter` writes (time histories, loads, spectra, figures' data) is a table:

    # <comment lines: what it is, its source>
    # units: t [s], u [m], ...
    t,u,...
    0,0.0012,...

Numbers are written with 17 significant digits, so that `read_table` gives back the same
doubles to the bit; text columns are quoted as the csv module quotes them.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import pathlib
import tempfile
from collections.abc import Mapping, Sequence

import numpy as np

from inerter.errors import InputError

__all__ = ["Table", "read_limited", "read_table", "write_atomically", "write_table"]

UNITS_PREFIX = "# units: "


class write_atomically:  # noqa: N801 (used as a context manager, like open)
    """Opens a temporary file beside `path`; renames it to `path` only on success.

    So a failure half-way leaves no partial output, and an existing file is replaced in one
    step (or left as it was). The temporary file is removed on every way out.
    """

    def __init__(self, path: str | os.PathLike[str], mode: str = "w") -> None:
        self.path = pathlib.Path(path)
        self.mode = mode

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, self.tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp")
        self.handle = os.fdopen(fd, self.mode)
        return self.handle

    def __exit__(self, kind, value, traceback) -> None:
        try:
            self.handle.close()
            if kind is None:
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(self.tmp, 0o666 & ~umask)  # as open() would have made it
                os.replace(self.tmp, self.path)
        finally:
            if os.path.exists(self.tmp):
                os.unlink(self.tmp)


def read_limited(path: str | os.PathLike[str], limit: int) -> bytes:
    """The bytes of the file at `path`, at most `limit` + 1 of them (more means too large).

    A named pipe is opened without waiting for a writer: with none, it reads as empty
    instead of blocking for ever (`inerter info PIPE`); with one (`<(...)`), as usual.
    Raises OSError as `open` does (a folder: IsADirectoryError).
    """
    nonblocking = getattr(os, "O_NONBLOCK", 0)
    fd = os.open(path, os.O_RDONLY | nonblocking)
    try:
        if nonblocking:  # back to blocking reads: a pipe's writer may be slower than its reader
            import fcntl

            fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~nonblocking)
        with open(fd, "rb", closefd=False) as file:
            return file.read(limit + 1)
    finally:
        os.close(fd)


@dataclasses.dataclass(frozen=True, eq=False)
class Table:
    """A CSV table as `read_table` gives it back.

    Attributes:
        comments: the comment lines above the units line, without their '# '.
        columns: name -> values, (n,): float arrays, or lists of str for text columns.
        units: name -> unit ('-' for none).
    """

    comments: tuple[str, ...]
    columns: Mapping[str, np.ndarray | list[str]]
    units: Mapping[str, str]


def _cell(value) -> str:
    if isinstance(value, str):
        return value
    return format(float(value), ".17g")


def write_table(path: str | os.PathLike[str], columns: Mapping[str, Sequence], units: Mapping[str, str], *,
                comments: Sequence[str] = ()) -> None:
    """Writes `columns` (name -> values of one length; numbers or text) with their `units`
    (name -> unit, every column) below `comments`, atomically."""
    names = list(columns)
    missing = [name for name in names if name not in units]
    if missing:
        raise ValueError(f"write_table: no unit for column {missing[0]!r}")
    lengths = {len(columns[name]) for name in names}
    if len(lengths) > 1:
        raise ValueError(f"write_table: columns of lengths {sorted(lengths)}; all must have one length")
    buffer = io.StringIO()
    for line in comments:
        for part in str(line).splitlines() or [""]:
            buffer.write(f"# {part}\n".replace("# \n", "#\n"))
    buffer.write(UNITS_PREFIX + ", ".join(f"{name} [{units[name]}]" for name in names) + "\n")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(names)
    cols = [columns[name] for name in names]
    numeric = all(isinstance(c, np.ndarray) and c.dtype.kind in "biuf" for c in cols)
    if not numeric:  # text cells: the csv module quotes them
        for row in zip(*cols):
            writer.writerow([_cell(v) for v in row])
    rows = lengths.pop() if lengths else 0
    with write_atomically(path) as handle:
        handle.write(buffer.getvalue())
        if numeric and rows:
            _write_numbers(handle, cols, rows, pathlib.Path(path).name)


# Rows formatted at a time by `_write_numbers`: a few MB of text.
_CHUNK_ROWS = 50_000


def _write_numbers(handle, cols: list[np.ndarray], rows: int, name: str) -> None:
    """The rows of numeric columns as `_cell` and the csv module write them ('%.17g' is
    format(x, '.17g'); such cells need no quotes), a chunk at a time: twice as fast, and
    with a progress bar (on a terminal) for the tables of long runs, which take seconds."""
    from tqdm import tqdm

    line = ",".join(["%.17g"] * len(cols)) + "\n"
    table = np.column_stack([np.asarray(c, dtype=float) for c in cols])
    with tqdm(total=rows, desc=f"writing {name}", unit="row", unit_scale=True, delay=2.0, leave=False,
              disable=None) as bar:
        for start in range(0, rows, _CHUNK_ROWS):
            chunk = table[start:start + _CHUNK_ROWS].tolist()
            handle.write("".join([line % tuple(row) for row in chunk]))
            bar.update(len(chunk))


def _units(line: str) -> dict[str, str]:
    units = {}
    for item in line[len(UNITS_PREFIX):].split(", "):
        name, _, unit = item.rpartition(" [")
        units[name] = unit.rstrip("]")
    return units


def read_table(path: str | os.PathLike[str]) -> Table:
    """Reads a table that `write_table` wrote (any project CSV); numeric columns come back
    as float arrays equal to the written values to the bit."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"{path}: cannot be read as a CSV table ({error})") from None
    lines = text.splitlines()
    comments, units, k = [], None, 0
    while k < len(lines) and lines[k].startswith("#"):
        if lines[k].startswith(UNITS_PREFIX):
            units = _units(lines[k])
        else:
            comments.append(lines[k][2:] if lines[k].startswith("# ") else lines[k][1:])
        k += 1
    if units is None or k >= len(lines):
        raise InputError(f"{path}: not a table written by inerter (no '{UNITS_PREFIX.strip()}' line and header)")
    rows = list(csv.reader(lines[k:]))
    names = rows[0]
    if set(names) != set(units):
        raise InputError(f"{path}: the header's columns {names} are not those of its units line {list(units)}")
    values = list(zip(*rows[1:])) if len(rows) > 1 else [() for _ in names]
    columns: dict[str, np.ndarray | list[str]] = {}
    for name, cells in zip(names, values):
        try:
            columns[name] = np.array([float(c) for c in cells], dtype=float)
        except ValueError:
            columns[name] = list(cells)
    return Table(tuple(comments), columns, units)

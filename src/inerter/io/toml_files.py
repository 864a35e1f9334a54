"""TOML input files (hardware and study files): a bounded UTF-8 read and a parse whose
errors name the file."""

from __future__ import annotations

import pathlib
import tomllib

from inerter.errors import InputError
from inerter.io.tables import read_limited

__all__ = ["MAX_FILE_SIZE", "parse_toml", "read_toml_text"]

# Size of a TOML input file [bytes]: a hardware or study file is a few kB.
MAX_FILE_SIZE = 1 << 20


def read_toml_text(path: str | pathlib.Path, *, what: str, where: str | None = None) -> str:
    """The text of a TOML input file, a `what` ("hardware file", "study file") of at most
    MAX_FILE_SIZE bytes, UTF-8; InputError naming `where` (default: the path) if it
    cannot be read, is larger or is not UTF-8 text."""
    where = str(path) if where is None else where
    try:
        data = read_limited(path, MAX_FILE_SIZE)
    except OSError as error:
        raise InputError(f"{where}: cannot read the {what} ({error.strerror or type(error).__name__})") from None
    if len(data) > MAX_FILE_SIZE:
        raise InputError(f"{where}: is larger than {MAX_FILE_SIZE >> 20} MiB; a {what} is a few kB of TOML")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise InputError(
            f"{where}: not a UTF-8 text file (byte 0x{data[error.start]:02x} at offset {error.start}); "
            f"a {what} is TOML: save it as UTF-8 text"
        ) from None


def parse_toml(text: str, *, what: str, where: str) -> dict:
    """The table of TOML `text`, a `what` ("hardware file", "study file"); InputError
    naming `where` if it is not valid TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{where}: not valid TOML ({error})") from None
    except RecursionError:
        raise InputError(f"{where}: not valid TOML for a {what} (arrays or tables nested too deeply)") from None



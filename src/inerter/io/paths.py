"""Checks that an output path can be written without clobbering an input, before any work.

Each check takes the output's `name` (the keyword argument or field it came from, e.g.
"output", "csv", "plot") and raises `InputError` with `option` that name, the message
starting with it (`"output results.toml: is an input of this run (...)"`), so that the
command line can name its flag instead.
"""

from __future__ import annotations

import os
import pathlib
import tempfile
from collections.abc import Iterable

from inerter.errors import InputError

__all__ = ["check_output_file", "check_output_folder"]


def _existing(inputs: Iterable[str | os.PathLike[str]]) -> list[pathlib.Path]:
    """The inputs that exist, as paths (an input that does not exist cannot be clobbered)."""
    return [p for p in (pathlib.Path(i) for i in inputs) if p.exists()]


def _writable_folder(name: str, path: pathlib.Path, start: pathlib.Path) -> None:
    """Refuses `path` unless the nearest existing folder of `start` or its parents is a
    folder that can be written and entered."""
    existing = next((p for p in (start, *start.parents) if p.exists()), pathlib.Path("."))
    if not existing.is_dir():
        raise InputError(f"{name} {path}: {existing} is not a folder", option=name)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"{name} {path}: folder {existing} is not writable", option=name)
    try:  # permissions can say yes where the file system says no (/sys, /proc, a read-only mount, as root)
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as error:
        raise InputError(f"{name} {path}: folder {existing} takes no files ({error.strerror or error}); choose "
                         "another path", option=name) from None


def check_output_folder(name: str, path: str | os.PathLike[str], *,
                        inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Refuses an output folder `path` that is empty text, an existing file (or pipe,
    device), one of the run's `inputs` (paths; those that do not exist are ignored), or
    under a file or in a folder that is not writable. A folder that does not exist yet is
    allowed: the run makes it.

    Raises:
        InputError: naming `name` (its `option`), the path and what is wrong.
    """
    if not str(path).strip():
        raise InputError(f"{name} '': an empty path; give the path of a folder", option=name)
    path = pathlib.Path(path)
    if any(path.resolve() == source.resolve() for source in _existing(inputs)):
        raise InputError(f"{name} {path}: is an input of this run; choose another folder", option=name)
    if path.exists() and not path.is_dir():
        raise InputError(f"{name} {path}: is a file, not a folder; give the path of a folder", option=name)
    _writable_folder(name, path, path)


def check_output_file(name: str, path: str | os.PathLike[str], *,
                      inputs: Iterable[str | os.PathLike[str]] = ()) -> None:
    """Refuses an output file `path` that is one of the run's `inputs` (paths, compared as
    the same file or the same resolved path; those that do not exist are ignored), a
    symbolic link, a directory, pipe or device, or in a folder that is not writable (or
    under a file). A file that does not exist yet is allowed; one that does is replaced.

    Raises:
        InputError: naming `name` (its `option`), the path and what is wrong.
    """
    path = pathlib.Path(path)
    for source in _existing(inputs):
        if path.exists() and os.path.samefile(path, source) or path.resolve() == source.resolve():
            raise InputError(f"{name} {path}: is an input of this run ({source}); choose another output path",
                             option=name)
    if path.is_symlink():
        raise InputError(f"{name} {path}: is a symbolic link; give the path of a regular file", option=name)
    if path.exists() and not path.is_file():
        raise InputError(f"{name} {path}: is not a regular file (a directory, pipe or device); give the path of a "
                         "file", option=name)
    _writable_folder(name, path, path.parent if str(path.parent) else pathlib.Path("."))

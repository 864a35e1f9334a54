"""What the motions tests share: the records in tests/data and how a refusal is checked."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from conftest import DATA
from inerter.errors import InputError
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse



PACOIMA = DATA / "RSN77_SFERN_PUL164-hor1.AT2"


CHINO_HILLS = DATA / "RSN8883_14383980_13849090.AT2"


PULSES = [
    RickerPulse(ap=0.5 * 9.80665, Tp=0.5, t0=1.5),
    AntisymmetricRickerPulse(ap=0.3 * 9.80665, Tp=1.0, t0=3.0),
]


def raw_at2_values(path: Path) -> np.ndarray:
    """The numbers after the 4 header lines of an .AT2 file, parsed independently of the code."""
    lines = path.read_text().splitlines()
    return np.array(" ".join(lines[4:]).split(), dtype=float)


def raises_one_line(match: str):
    """pytest.raises(InputError, match=match) whose message must also be a single line."""

    class _Checker:
        def __enter__(self):
            self._ctx = pytest.raises(InputError, match=match)
            self._info = self._ctx.__enter__()
            return self._info

        def __exit__(self, *exc):
            result = self._ctx.__exit__(*exc)
            assert "\n" not in str(self._info.value)
            assert "\r" not in str(self._info.value)
            return result

    return _Checker()


AT2_HEADER = (
    "PEER NGA STRONG MOTION DATABASE RECORD\n"
    "Somewhere, 1/1/2000, Station, 90\n"
    "ACCELERATION TIME SERIES IN UNITS OF G\n"
)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def assert_refused(reader, tmp_path: Path, name: str, text: str, match: str) -> None:
    """`reader` refuses a file `name` holding `text` with one line that names the record
    and matches `match`."""
    path = write(tmp_path, name, text)
    with raises_one_line(rf"^record {re.escape(name)}: ") as info:
        reader(path)
    assert re.search(match, str(info.value)), str(info.value)

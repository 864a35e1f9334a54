"""Tests of inerter.constants: each physical constant is written once, and every unit "g"
of the package means it."""

from __future__ import annotations

import pathlib
import re

import numpy as np
import pytest

import inerter
from inerter import constants
from inerter.motions.records import load_at2
from inerter.motions.specs import parse_motion

SRC = pathlib.Path(inerter.__file__).parent
STANDARD_GRAVITY = 9.80665  # m/s^2: 980.665 cm/s^2, fixed by the 3rd CGPM (1901)


def _lines(pattern: str) -> list[str]:
    """Every line of the package's source that matches `pattern`, as 'file:line'."""
    return [f"{path.relative_to(SRC)}:{number}" for path in sorted(SRC.rglob("*.py"))
            for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1)
            if re.search(pattern, line)]


@pytest.mark.parametrize("name", constants.__all__)
def test_every_constant_is_written_once_in_the_source(name):
    value = getattr(constants, name)
    defined = _lines(rf"^{name}\b")
    assert len(defined) == 1 and defined[0].startswith("constants.py:")
    written = "|".join({re.escape(repr(value)), re.escape(repr(value).replace("'", '"'))})  # either quotes
    assert _lines(rf"(?<![\d.])({written})(?!\d)") == defined  # nowhere else


def test_no_module_rounds_gravity_to_9_81_or_writes_it_in_cm():
    assert _lines(r"(?<![\d.])(9\.81|9\.8|980\.665|981)(?![\d])") == []


def test_a_motion_in_g_and_a_record_in_g_read_in_standard_gravities(tmp_path):
    assert parse_motion("sine:ap=1g,Tp=1").ap == STANDARD_GRAVITY * 1.0
    path = tmp_path / "r.AT2"
    path.write_text("PEER NGA STRONG MOTION DATABASE RECORD\nx\nACCELERATION TIME SERIES IN UNITS OF G\n"
                    "NPTS=    2, DT=   .0100 SEC\n  .5000000E+00 -.2500000E+00\n")
    np.testing.assert_array_equal(load_at2(path).samples, np.array([0.5, -0.25]) * STANDARD_GRAVITY)

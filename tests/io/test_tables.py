"""Tests of inerter.io.tables: the project's one CSV convention and atomic writes."""

from __future__ import annotations

import os

import numpy as np
import pytest

from inerter.errors import InputError
from inerter.io.tables import read_table, write_atomically, write_table


def test_table_round_trips_doubles_to_the_bit_and_text_as_text(tmp_path):
    rng = np.random.default_rng(1)
    x = np.r_[rng.standard_normal(50) * 10.0 ** rng.integers(-300, 300, 50), 0.0, -0.0, 5e-324, np.pi]
    names = [f"r,{i}" for i in range(len(x))]  # text with the separator in it
    write_table(tmp_path / "t.csv", {"name": names, "x": x}, {"name": "-", "x": "m/s^2"},
                comments=["a table", "two lines"])
    table = read_table(tmp_path / "t.csv")
    assert table.comments == ("a table", "two lines")
    assert table.units == {"name": "-", "x": "m/s^2"}
    assert table.columns["name"] == names
    assert table.columns["x"].tobytes() == x.tobytes()


def test_units_line_sits_above_the_header(tmp_path):
    write_table(tmp_path / "t.csv", {"t": [0.0, 1.0]}, {"t": "s"}, comments=["c"])
    assert (tmp_path / "t.csv").read_text().splitlines()[:3] == ["# c", "# units: t [s]", "t"]


def test_a_column_without_a_unit_is_refused_before_writing(tmp_path):
    with pytest.raises(ValueError, match="no unit for column 'x'"):
        write_table(tmp_path / "t.csv", {"x": [1.0]}, {})
    assert not (tmp_path / "t.csv").exists()


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")
    with pytest.raises(RuntimeError):
        with write_atomically(path) as handle:
            handle.write("half")
            raise RuntimeError("interrupted")
    assert path.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["out.csv"]


def test_a_file_without_the_units_line_is_refused(tmp_path):
    (tmp_path / "t.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="units"):
        read_table(tmp_path / "t.csv")

"""Tests of inerter.errors: the checks that name the field, the value and what is allowed."""

from __future__ import annotations

import math

import pytest

from inerter.errors import InputError, check_finite, check_nonnegative, check_positive


@pytest.mark.parametrize("value, pattern", [
    ("3", "storey.mass = '3': expected a number"), (True, "expected a number"),
    (math.nan, "storey.mass = nan"), (math.inf, "storey.mass = inf"),
])
def test_check_finite_names_the_field_and_the_value(value, pattern):
    with pytest.raises(InputError, match=pattern):
        check_finite("storey.mass", value)


def test_positive_and_nonnegative_draw_the_line_at_zero():
    assert check_nonnegative("zeta", 0) == 0.0 and isinstance(check_positive("m", 2), float)
    with pytest.raises(InputError, match="m = 0"):
        check_positive("m", 0)
    with pytest.raises(InputError, match="zeta = -0.1"):
        check_nonnegative("zeta", -0.1)


def test_an_input_error_is_a_value_error_that_can_name_its_option():
    error = InputError("dt: too long", option="dt")
    assert isinstance(error, ValueError) and error.option == "dt" and str(error) == "dt: too long"

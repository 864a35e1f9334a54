"""Errors raised on bad input and on numerical trouble."""

from __future__ import annotations

import math

__all__ = ["InputError", "NumericalError", "check_bounded", "check_finite", "check_nonnegative", "check_positive"]


class InputError(ValueError):
    """Bad user input: the message names the field, the value and what is allowed.

    The CLI prints the message on one line and exits with status 2. `option` names the
    keyword argument at fault, where there is one, so that the CLI can name its flag instead.
    """

    def __init__(self, message: str, *, option: str | None = None) -> None:
        super().__init__(message)
        self.option = option


class NumericalError(RuntimeError):
    """A computation could not be trusted; the message says what to change."""


def check_finite(field: str, value: object) -> float:
    """Returns `value` as a float [in the unit of `field`], or raises InputError naming `field`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{field} = {value!r}: expected a number")
    try:
        value = float(value)
    except OverflowError:
        raise InputError(f"{field} = {value}: too large for a floating-point number") from None
    if not math.isfinite(value):
        raise InputError(f"{field} = {value!r}: expected a finite number")
    return value


def check_positive(field: str, value: object) -> float:
    """Returns `value` as a float [in the unit of `field`] if it is finite and > 0, else raises InputError."""
    value = check_finite(field, value)
    if value <= 0.0:
        raise InputError(f"{field} = {value:g}: must be > 0")
    return value


def check_nonnegative(field: str, value: object) -> float:
    """Returns `value` as a float [in the unit of `field`] if it is finite and >= 0, else raises InputError."""
    value = check_finite(field, value)
    if value < 0.0:
        raise InputError(f"{field} = {value:g}: must be >= 0")
    return value



def check_bounded(field: str, value: object, high: float, unit: str, *, low: float = 0.0,
                  zero: bool = False) -> float:
    """`value` as a float [in `unit`, the unit of `field`, "" for none], > 0 (>= 0 with
    `zero`), >= `low` and <= `high` [same unit]; else an InputError naming the field, the value and the
    allowed range."""
    value = check_nonnegative(field, value) if zero else check_positive(field, value)
    if not low <= value <= high:
        unit = f" {unit}" if unit else ""
        allowed = f"{low:g} to {high:g}" if low > 0.0 else f"0 to {high:g}" if zero else f"> 0 and up to {high:g}"
        raise InputError(f"{field} = {value:g}{unit}: allowed {allowed}{unit}")
    return value

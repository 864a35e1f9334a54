"""Errors raised on bad input and on numerical trouble."""

from __future__ import annotations

import math

__all__ = ["InputError", "NumericalError", "check_bounded", "check_finite", "exception_line", "check_nonnegative", "check_positive",
           "exception_line", "one_line"]


class InputError(ValueError):
    """Bad user input: the message names the field, the value and what is allowed.

    A library message speaks the library's terms, never a command-line flag. Where a keyword
    argument is at fault the message starts with its name and `option` is that name
    (``InputError("periods '0:1': expected 0 < a <= b", option="periods")``), so that the
    command line can name its flag and a study reader its field instead. Advice that names a
    keyword argument puts it in backticks, with the value to give where there is one
    (```engine='mujoco'```, ```mass```), so that the command line can name the flag there
    too. The CLI prints the message on one line and exits with status 2.
    """

    def __init__(self, message: str, *, option: str | None = None) -> None:
        super().__init__(message)
        self.option = option


class NumericalError(RuntimeError):
    """A computation could not be trusted; the message says what to change."""


def one_line(text: object) -> str:
    """`text` (a message, an exception) on one line: its non-blank lines, stripped, joined by spaces."""
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


def exception_line(exc: BaseException) -> str:
    """`exc` as 'TypeName: its message' on one line (the type alone without a message)."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def check_finite(field: str, value: object, *, option: str | None = None) -> float:
    """Returns `value` as a float [in the unit of `field`], or raises InputError naming `field`
    (with `option`, the keyword argument `field` is, as the error's `option`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{field} = {value!r}: expected a number", option=option)
    try:
        value = float(value)
    except OverflowError:
        raise InputError(f"{field} = {value}: too large for a floating-point number", option=option) from None
    if not math.isfinite(value):
        raise InputError(f"{field} = {value!r}: expected a finite number", option=option)
    return value


def check_positive(field: str, value: object, *, option: str | None = None) -> float:
    """Returns `value` as a float [in the unit of `field`] if it is finite and > 0, else raises
    InputError (`option` as for `check_finite`)."""
    value = check_finite(field, value, option=option)
    if value <= 0.0:
        raise InputError(f"{field} = {value:g}: must be > 0", option=option)
    return value


def check_nonnegative(field: str, value: object, *, option: str | None = None) -> float:
    """Returns `value` as a float [in the unit of `field`] if it is finite and >= 0, else raises
    InputError (`option` as for `check_finite`)."""
    value = check_finite(field, value, option=option)
    if value < 0.0:
        raise InputError(f"{field} = {value:g}: must be >= 0", option=option)
    return value


def check_bounded(field: str, value: object, high: float, unit: str, *, low: float = 0.0,
                  zero: bool = False, option: str | None = None) -> float:
    """`value` as a float [in `unit`, the unit of `field`, "" for none], > 0 (>= 0 with
    `zero`), >= `low` and <= `high` [same unit]; else an InputError naming the field, the value and the
    allowed range (`option` as for `check_finite`)."""
    value = check_nonnegative(field, value, option=option) if zero else check_positive(field, value, option=option)
    if not low <= value <= high:
        unit = f" {unit}" if unit else ""
        allowed = f"{low:g} to {high:g}" if low > 0.0 else f"0 to {high:g}" if zero else f"> 0 and up to {high:g}"
        raise InputError(f"{field} = {value:g}{unit}: allowed {allowed}{unit}", option=option)
    return value

"""Motion specs: `parse_motion` turns ``ricker:ap=0.5g,Tp=0.5,t0=1.5``, ``sine:...`` or a
record's path (or a bundled record's name) into a `GroundMotion`, with one-line errors
starting ``motion '<spec>': ``."""

from __future__ import annotations

import math
import os
import re


from inerter.constants import G
from inerter.errors import InputError
from inerter.motions.base import GroundMotion, MAX_ACCELERATION_G, NUMBER, short_text
from inerter.motions.pulses import AntisymmetricRickerPulse, MAX_PULSE_PERIOD, MIN_PULSE_PERIOD, Ricker, RickerPulse, SinePulse, TRUNCATION_TOLERANCE
from inerter.motions.records import bundled_record, bundled_record_names, load_at2, load_csv

__all__ = ['parse_motion']


_PULSE_KINDS: dict[str, tuple[type[RickerPulse | AntisymmetricRickerPulse | SinePulse], tuple[str, ...], tuple[str, ...]]] = {
    # kind: (class, required keys, optional keys)
    "ricker": (RickerPulse, ("ap", "Tp", "t0"), ()),
    "ricker-anti": (AntisymmetricRickerPulse, ("ap", "Tp", "t0"), ()),
    "sine": (SinePulse, ("ap", "Tp"), ("t0",)),
}


_ALLOWED_KINDS = "ricker, ricker-anti, sine, or a path ending in .AT2 or .csv"


_AP = re.compile(rf"^({NUMBER})\s*(g|m/s\^?2)?$", re.IGNORECASE)


_SECONDS = re.compile(rf"^({NUMBER})\s*(s)?$", re.IGNORECASE)


def _parse_ap(text: str, prefix: str) -> float:
    match = _AP.match(text)
    if match is None:
        raise InputError(
            f"{prefix}ap = '{short_text(text)}': expected a number with optional unit g or m/s^2 "
            f"(e.g. 0.5g, 4.9m/s2, 4.9)"
        )
    value = float(match.group(1))
    unit = (match.group(2) or "").lower()
    return value * G if unit == "g" else value


def _parse_seconds(key: str, text: str, prefix: str) -> float:
    match = _SECONDS.match(text)
    if match is None:
        raise InputError(
            f"{prefix}{key} = '{short_text(text)}': expected a number of seconds, optional unit s "
            f"(e.g. 0.5 or 0.5s)"
        )
    return float(match.group(1))


def parse_motion(spec: str) -> GroundMotion:
    """Builds a ground motion from a command-line spec.

    Forms:

    - ``ricker:ap=0.5g,Tp=0.5,t0=1.5``: symmetric Ricker pulse (`RickerPulse`);
    - ``ricker-anti:ap=0.3g,Tp=1.0,t0=3``: antisymmetric Ricker pulse
      (`AntisymmetricRickerPulse`);
    - ``sine:ap=0.5g,Tp=0.5`` (optional ``t0``, default 0): one-cycle `SinePulse`;
    - a path ending in ``.AT2`` (any case, `load_at2`) or ``.csv`` (`load_csv`); a bare
      file name that is not a file here but one of `bundled_record_names` reads the record
      shipped with the package (``RSN6_IMPVALL.I_I-ELC180-hor1.AT2``, El Centro 1940).

    ``ap`` is a number with unit ``g``, ``m/s2`` or ``m/s^2`` (bare number: m/s^2); ``Tp``
    and ``t0`` are seconds with an optional ``s``. Key names are matched case-insensitively.
    ``ap`` and ``Tp`` must be > 0 and ``t0`` >= 0; a Ricker pulse must not be truncated at
    t = 0: |ag(0)| <= `TRUNCATION_TOLERANCE` * ap, i.e. ``t0 >= cls.min_t0(Tp)`` (about
    1.33 Tp for the symmetric, 1.69 Tp for the antisymmetric pulse).

    Parameters
    ----------
    spec : str
        The motion spec.

    Returns
    -------
    GroundMotion
        The pulse or record.

    Raises
    ------
    InputError
        One-line message starting with ``motion '<spec>': `` (or ``record <filename>: `` for
        a file that cannot be read or parsed).
    """
    spec = str(spec).strip()
    prefix = f"motion '{short_text(spec, limit=80)}': "
    lowered = spec.lower()
    if lowered.endswith(".at2"):
        if not os.path.exists(spec) and os.path.basename(spec) == spec:  # a bare name: a shipped record?
            names = bundled_record_names()
            if spec in names:
                return bundled_record(spec)
            raise InputError(f"{prefix}no such file here, and not a record shipped with inerter "
                             f"({', '.join(names)})")
        return load_at2(spec)
    if lowered.endswith(".csv"):
        return load_csv(spec)
    if not spec:
        raise InputError(f"{prefix}empty spec; expected {_ALLOWED_KINDS}")
    kind, _, params = spec.partition(":")
    kind = kind.strip().lower()
    if kind not in _PULSE_KINDS:
        raise InputError(f"{prefix}unknown kind '{short_text(kind)}'; allowed: {_ALLOWED_KINDS}")
    cls, required, optional = _PULSE_KINDS[kind]
    allowed_keys = required + optional
    canonical = {key.lower(): key for key in allowed_keys}
    values: dict[str, str] = {}
    unknown: list[str] = []
    items = [item.strip() for item in params.split(",")] if params.strip() else []
    for item in items:
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise InputError(
                f"{prefix}expected key=value, got '{short_text(item)}'; keys for {kind}: "
                f"{', '.join(allowed_keys)}"
            )
        if key.lower() not in canonical:
            unknown.append(key)
            continue
        key = canonical[key.lower()]
        if key in values:
            raise InputError(f"{prefix}key {key} given more than once")
        values[key] = value.strip()
    if unknown:
        raise InputError(
            f"{prefix}unknown key(s) {', '.join(unknown)}; allowed for {kind}: "
            f"{', '.join(allowed_keys)}"
        )
    missing = [key for key in required if key not in values]
    if missing:
        raise InputError(
            f"{prefix}missing key(s) {', '.join(missing)}; required for {kind}: "
            f"{', '.join(required)}"
            + (f" (optional: {', '.join(optional)})" if optional else "")
        )
    ap = _parse_ap(values["ap"], prefix)
    tp = _parse_seconds("Tp", values["Tp"], prefix)
    t0 = _parse_seconds("t0", values["t0"], prefix) if "t0" in values else 0.0
    if not ap > 0.0:
        raise InputError(f"{prefix}ap = {values['ap']}: must be > 0")
    if ap > MAX_ACCELERATION_G * G:
        raise InputError(f"{prefix}ap = {values['ap']}: allowed up to {MAX_ACCELERATION_G:g} g "
                         f"({MAX_ACCELERATION_G * G:g} m/s^2)")
    if not tp > 0.0:
        raise InputError(f"{prefix}Tp = {values['Tp']}: must be > 0 s")
    if not MIN_PULSE_PERIOD <= tp <= MAX_PULSE_PERIOD:
        raise InputError(f"{prefix}Tp = {values['Tp']}: allowed {MIN_PULSE_PERIOD:g} to {MAX_PULSE_PERIOD:g} s")
    if t0 < 0.0:
        raise InputError(f"{prefix}t0 = {values['t0']}: must be >= 0 s")
    try:
        motion = cls(ap, tp, t0)
    except InputError as exc:  # e.g. an overflow to inf in a huge number
        raise InputError(prefix + str(exc)) from None
    if isinstance(motion, Ricker):
        truncation = motion.truncation_at_zero()
        if truncation > TRUNCATION_TOLERANCE:
            t0_min = motion.min_t0(tp)
            t0_min_up = math.ceil(t0_min * 1000.0) / 1000.0
            raise InputError(
                f"{prefix}t0 = {t0:g} s is too small: the pulse is truncated at t = 0 "
                f"(|ag(0)| = {truncation:.3g} ap > {TRUNCATION_TOLERANCE:g} ap); use "
                f"t0 >= {t0_min_up:g} s ({t0_min / tp:.3f} Tp)"
            )
    return motion

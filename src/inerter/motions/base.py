"""What every ground motion is (`GroundMotion`), and what the pulses, records and specs share.

Units are SI throughout: time in s, ground acceleration ``ag`` in m/s^2, jerk ``d ag/dt`` in
m/s^3. The pulses are those of Makris & Kampas (2016): the symmetric Ricker wavelet (eq 29,
second derivative of a Gaussian), the antisymmetric Ricker wavelet (eq 30, third derivative of
a Gaussian) and a one-cycle sine pulse. Recorded motions are read from PEER NGA ``.AT2`` files
or from two-column CSV files and interpolated linearly between samples.

Every motion is a `GroundMotion`:

- ``acceleration(t)``, ``jerk(t)``: vectorised, ``t`` array_like [s] -> ndarray of the same
  shape ([m/s^2], [m/s^3]);
- ``start_time``, ``end_time`` [s]: outside this window ``|ag|`` is negligible (< 1e-9 ap for
  the Rickers) or exactly zero (sine pulse, records);
- ``peak`` [m/s^2]: max ``|ag|``;
- ``max_step`` [s]: the largest ODE step that resolves the motion;
- ``breakpoints`` [s]: times where ``ag`` or its derivative is discontinuous;
- ``label``: a short human-readable description.

`parse_motion` turns a command-line spec such as ``ricker:ap=0.5g,Tp=0.5,t0=1.5`` or a record
path into a `GroundMotion`; bad input raises `~inerter.errors.InputError` with a one-line
message starting with ``motion '<spec>': `` or ``record <filename>: ``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike


__all__ = ['GroundMotion', 'MAX_ACCELERATION_G', 'NUMBER', 'as_float', 'short_text']


def as_float(value: object) -> object:
    """Turns numpy scalars into Python numbers so that the `errors` checks accept them."""
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True, eq=False)
class GroundMotion(ABC):
    """A horizontal ground acceleration history ag(t).

    Subclasses implement the abstract methods; all arrays are float64.
    """

    @abstractmethod
    def acceleration(self, t: ArrayLike) -> np.ndarray:
        """Ground acceleration.

        Parameters
        ----------
        t : array_like, any shape
            Time [s].

        Returns
        -------
        ndarray, same shape as `t`
            Ground acceleration ag [m/s^2]; zero before the motion starts and after a record
            ends.
        """

    @abstractmethod
    def jerk(self, t: ArrayLike) -> np.ndarray:
        """d ag/dt [m/s^3] at times `t` [s] (any shape; the result has it): analytic,
        piecewise constant for records, the value on the right at a discontinuity."""

    @property
    @abstractmethod
    def start_time(self) -> float:
        """Time [s] before which |ag| is negligible (or zero)."""

    @property
    @abstractmethod
    def end_time(self) -> float:
        """Time [s] after which |ag| is negligible (or zero)."""

    @property
    @abstractmethod
    def peak(self) -> float:
        """Peak ground acceleration max |ag| [m/s^2]."""

    @property
    @abstractmethod
    def max_step(self) -> float:
        """Largest ODE time step [s] that resolves the motion."""

    @property
    @abstractmethod
    def breakpoints(self) -> np.ndarray:
        """Times [s], shape (k,), sorted, where ag or d ag/dt is discontinuous (k may be 0)."""

    @property
    @abstractmethod
    def label(self) -> str:
        """Short human-readable description, e.g. for plot legends."""

    @property
    def duration(self) -> float:
        """Length of the window ``end_time - start_time`` [s]."""
        return self.end_time - self.start_time

    def __str__(self) -> str:
        return self.label


NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def short_text(text: str, *, limit: int = 60) -> str:
    """`text` on one line, cut to `limit` characters, for error messages."""
    text = text.strip().replace("\r", " ").replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


# The largest ground acceleration a record or pulse may have, in g: the strongest recorded
# are about 4 g, shaking tables reach 10 g; beyond this is a typing error (or a unit slip),
# which the engines would turn into overflows and a wrong "lower the timestep".
MAX_ACCELERATION_G = 100.0

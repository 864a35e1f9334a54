"""One result type for every engine: time histories of a storey with its device."""

from __future__ import annotations

import dataclasses
import enum
import json
import os
import pathlib
import tempfile
from collections.abc import Mapping

import numpy as np

__all__ = ["Engine", "Response", "write_atomically"]


class Engine(enum.Enum):
    """What computed a response."""

    REDUCED = "reduced"  # the paper's reduced equations
    MUJOCO = "mujoco"  # the multibody model


@dataclasses.dataclass(frozen=True, eq=False)
class Response:
    """Time histories, all arrays of shape (n,) at the times `t`.

    Attributes:
        t: time [s].
        u: displacement of the storey relative to the ground [m].
        v: u', relative velocity [m/s].
        a: u'', relative acceleration [m/s^2].
        ag: ground acceleration [m/s^2].
        frame_force: F1, the force the device (inerter chain or damper) transfers to its
            support, positive when it resists positive u'' (eq 24, 33, 44) [N].
        model: which equations produced it, e.g. "eq 15".
        engine: the engine that computed it.
        hardware: name of the hardware description.
        motion: label of the ground motion.
        damper_force: Fd of a damper model [N], else None.
        engaged: for a ratcheted pair, True where a chain is engaged (eps = 1), else None.
        switches: number of engagement changes (and force restarts) located as events.
        extra: further named channels of shape (n,) (unit in the name, e.g. "F1_rate [N/s]").
    """

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    ag: np.ndarray
    frame_force: np.ndarray
    model: str
    engine: Engine
    hardware: str
    motion: str
    damper_force: np.ndarray | None = None
    engaged: np.ndarray | None = None
    switches: int = 0
    extra: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t)
        for name in ("u", "v", "a", "ag", "frame_force", "damper_force", "engaged"):
            value = getattr(self, name)
            if value is not None and np.shape(value) != (n,):
                raise ValueError(f"Response.{name}: shape {np.shape(value)}, expected ({n},)")

    @property
    def total_acc(self) -> np.ndarray:
        """Absolute acceleration u'' + ag [m/s^2], (n,)."""
        return self.a + self.ag

    def peaks(self) -> dict[str, float]:
        """Peak absolute values over the samples, in SI units."""
        out = {
            "peak_u": float(np.max(np.abs(self.u))),
            "peak_v": float(np.max(np.abs(self.v))),
            "peak_total_acc": float(np.max(np.abs(self.total_acc))),
            "peak_frame_force": float(np.max(np.abs(self.frame_force))),
        }
        if self.damper_force is not None:
            out["peak_damper_force"] = float(np.max(np.abs(self.damper_force)))
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns by header (SI units)."""
        cols = {
            "t": self.t,
            "u": self.u,
            "v": self.v,
            "a": self.a,
            "ag": self.ag,
            "total_acc": self.total_acc,
            "frame_force": self.frame_force,
        }
        if self.damper_force is not None:
            cols["damper_force"] = self.damper_force
        if self.engaged is not None:
            cols["engaged"] = self.engaged.astype(float)
        for name, value in self.extra.items():
            cols[name.split(" [")[0]] = value
        return cols

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Writes the columns as CSV (header row; units in the comment line above it)."""
        cols = self.columns()
        units = {"t": "s", "u": "m", "v": "m/s", "a": "m/s^2", "ag": "m/s^2", "total_acc": "m/s^2",
                 "frame_force": "N", "damper_force": "N", "engaged": "-"}
        for name in self.extra:
            if " [" in name:
                units[name.split(" [")[0]] = name.split(" [")[1].rstrip("]")
        head = (
            f"# inerter {self.engine.value} engine, {self.model}; hardware {self.hardware}; "
            f"motion {self.motion}\n# units: " + ", ".join(f"{k} [{units.get(k, '?')}]" for k in cols) + "\n"
        )
        table = np.column_stack(list(cols.values()))
        with write_atomically(path) as handle:
            handle.write(head + ",".join(cols) + "\n")
            np.savetxt(handle, table, delimiter=",", fmt="%.10g")

    def to_json(self) -> str:
        """The peaks as JSON."""
        return json.dumps(self.peaks())


class write_atomically:  # noqa: N801 (used as a context manager, like open)
    """Opens a temporary file beside `path`; renames it to `path` only on success.

    So a failure half-way leaves no partial output.
    """

    def __init__(self, path: str | os.PathLike[str], mode: str = "w") -> None:
        self.path = pathlib.Path(path)
        self.mode = mode

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, self.tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp")
        self.handle = os.fdopen(fd, self.mode)
        return self.handle

    def __exit__(self, kind, value, traceback) -> None:
        self.handle.close()
        if kind is None:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(self.tmp, 0o666 & ~umask)  # as open() would have made it
            os.replace(self.tmp, self.path)
        else:
            os.unlink(self.tmp)

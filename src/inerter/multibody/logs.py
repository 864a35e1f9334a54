"""MuJoCo's warnings, caught into a list instead of its log file in the working folder."""

from __future__ import annotations

import contextlib
import pathlib
from collections.abc import Iterator

from inerter.errors import one_line

__all__ = ["MAX_WARNINGS", "MUJOCO_LOG", "capture_warnings", "warning_note"]

MUJOCO_LOG = "MUJOCO_LOG.TXT"
"""Where MuJoCo's default handler logs, in the working folder."""

MAX_WARNINGS = 1000
"""The most warnings `capture_warnings` keeps from MuJoCo's handler (a diverging run warns
at every step)."""


@contextlib.contextmanager
def capture_warnings(messages: list[str]) -> Iterator[list[str]]:
    """Collects MuJoCo's warnings into `messages`, each on one line, instead of its log file
    and the console; yields `messages`.

    MuJoCo's default handler appends each warning to MUJOCO_LOG.TXT in the working folder
    and prints it. Here its file logging is switched off (`mujoco.MjLogConfig`) and a warning
    handler (`mujoco.set_mju_user_warning`, which the default handler calls instead of
    printing) keeps the text (at most MAX_WARNINGS of them). Both are restored on the way
    out. Worker processes (spawned, so without these settings) may still write the log: a
    log that was not there before is read into `messages` (the text after each line's
    time stamp) and removed.
    """
    import mujoco

    log = pathlib.Path(MUJOCO_LOG)
    existed = log.exists()
    config = mujoco.MjLogConfig.get()
    quiet = mujoco.MjLogConfig.get()
    quiet.logto_file = False
    quiet.set()
    previous = mujoco.get_mju_user_warning()

    def on_warning(text: str) -> None:
        if len(messages) < MAX_WARNINGS:
            messages.append(one_line(text))

    mujoco.set_mju_user_warning(on_warning)
    try:
        yield messages
    finally:
        mujoco.set_mju_user_warning(previous)
        config.set()
        if not existed and log.is_file():
            with contextlib.suppress(OSError):
                lines = log.read_text(errors="replace").splitlines()
                log.unlink()
                messages.extend(one_line(line.partition(": ")[2]) for line in lines if ": " in line)


def warning_note(messages: list[str]) -> str:
    """The warnings in a few words for the end of a message: "; MuJoCo warned: FIRST (and N
    more)", or "" for none."""
    if not messages:
        return ""
    more = f" (and {len(messages) - 1} more)" if len(messages) > 1 else ""
    return f"; MuJoCo warned: {messages[0]}{more}"

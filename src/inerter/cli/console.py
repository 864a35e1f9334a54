"""The console entry of `inerter` (pyproject's `[project.scripts]`): it imports the command
line itself, so that a Ctrl-C during those imports (numpy, scipy, MuJoCo: about a second)
is one line and status 130 like a Ctrl-C later, not a traceback."""

import sys

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """`inerter.cli.main.main`, imported here."""
    try:
        from inerter.cli.main import main as run
    except KeyboardInterrupt:
        print("inerter: interrupted", file=sys.stderr)
        return 130
    return run(argv)

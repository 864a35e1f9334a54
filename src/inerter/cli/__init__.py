"""The command line, `inerter` (`inerter.cli.main`): it parses (`inerter.cli.parser`), calls
the library and prints. `main` here is the console entry: it imports the command line
itself, so that a Ctrl-C during those imports (numpy, scipy, MuJoCo: about a second) is one
line and status 130 like a Ctrl-C later, not a traceback."""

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

"""`python -m inerter.cli`: the `inerter` command."""

import sys

from inerter.cli.main import main

if __name__ == "__main__":
    sys.exit(main())

"""The command line, `inerter` (`inerter.cli.main`): it parses (`inerter.cli.parser`), calls
the library and prints; `inerter.cli.console` is its console entry."""

__all__: list[str] = []  # the modules are the interface

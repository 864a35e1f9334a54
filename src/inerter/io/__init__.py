"""File input and output the project shares: atomic writes, bounded reads, the CSV
convention (`inerter.io.tables`), the checks of an output path (`inerter.io.paths`)."""

__all__: list[str] = []  # the modules are the interface

"""File input and output the project shares: atomic writes, bounded reads, the CSV
convention (`inerter.io.tables`)."""

__all__: list[str] = []  # the modules are the interface

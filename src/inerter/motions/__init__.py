"""Ground motions: the pulses, the records and their readers, the motion specs
(`inerter.motions.records`)."""

__all__: list[str] = []  # the modules are the interface

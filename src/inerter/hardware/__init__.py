"""The hardware: its description, the TOML file, the design rules and where the parts sit.

- `inerter.hardware.description`: storey, frame, gear stages, chains and the system, each
  validated, with what follows from them (sigma, lambda, tau_f, T0);
- `inerter.hardware.design`: hardware from the paper's nondimensional parameters;
- `inerter.hardware.gearing`: tooth stresses (Lewis, Hertz) and the allowable loads;
- `inerter.hardware.layout`: where every body sits at rest.
"""

__all__: list[str] = []  # the modules are the interface

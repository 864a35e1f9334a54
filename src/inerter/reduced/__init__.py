"""The reduced engine: the paper's equations solved exactly.

- `inerter.reduced.kernels`: the compiled discrete-time kernels (first-order-hold maps,
  linear and switched);
- `inerter.reduced.models`: the paper's models, their state spaces, the exact and DOP853
  paths and the frequency domain.
"""

__all__: list[str] = []  # the modules are the interface

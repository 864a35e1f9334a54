"""The reduced engine: the paper's equations (Makris & Kampas 2016), solved exactly.

In the order data flows:

- `inerter.reduced.maps`: linear systems and their exact discrete-time maps (first-order hold, modes);
- `inerter.reduced.equations`: which model describes a hardware, and its state space;
- `inerter.reduced.kernels`: the compiled loops that apply them to one run (numba);
- `inerter.reduced.batch_kernels`: the compiled loops of many cases at once;
- `inerter.reduced.exact`: one run by those kernels (the default path);
- `inerter.reduced.dop853`: one run by scipy's DOP853 (the independent check);
- `inerter.reduced.simulate`: `simulate_reduced`, either path;
- `inerter.reduced.batch`: the peaks of many runs at once (spectra, sweeps);
- `inerter.reduced.frequency`: the frequency domain (eqs 49-51).
"""

__all__: list[str] = []  # the modules are the interface

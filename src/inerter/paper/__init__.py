"""The paper's experiments (Makris & Kampas 2016), on both engines.

- `inerter.paper.figures`: Figs. 4, 5, 6 (and its multibody twin) and 8, each as PNG and CSV;
- `inerter.paper.findings`: the paper's claims checked on those spectra;
- `inerter.paper.experiments`: the Fig. 8 departure of real masses and the braking approach.

`inerter paper` runs them all into one folder.
"""

__all__: list[str] = []  # the modules are the interface: figures, findings, experiments, reproduce

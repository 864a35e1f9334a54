"""What is computed from the engines' responses.

- `inerter.analysis.events`: jumps of sampled histories, paired across two engines;
- `inerter.analysis.crosscheck`: the two engines side by side;
- `inerter.analysis.loads`: tooth, shaft, clutch and frame loads and stresses;
- `inerter.analysis.tooth_contact`: whether the tooth outlines stay in contact;
- `inerter.analysis.spectra`: pulse and record spectra, RotD;
- `inerter.analysis.plots`: their figures;
- `inerter.analysis.pulsefit`: wavelet fits to records;
- `inerter.analysis.sweep`: studies of records x designs x periods on Dask.
"""

__all__: list[str] = []  # the modules are the interface

"""Ground motions, in the order data flows:

- `inerter.motions.base`: what every motion is (`GroundMotion`);
- `inerter.motions.pulses`: the paper's analytic pulses (Ricker, antisymmetric Ricker, sine);
- `inerter.motions.records`: recorded motions and their readers (AT2, CSV, bundled, folders);
- `inerter.motions.specs`: motion specs (`parse_motion`).
"""

__all__: list[str] = []  # the modules are the interface

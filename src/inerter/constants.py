"""Physical constants, each defined once."""

__all__ = ["G"]

G: float = 9.80665  # standard acceleration of gravity [m/s^2] (3rd CGPM, 1901): "0.5g" in a motion, weights

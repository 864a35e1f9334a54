"""Tooth stresses of spur gears: Lewis root bending and Hertz surface contact.

The bare textbook formulas, without the AGMA/ISO rating factors (dynamic, load
distribution, size...): in `inerter` the dynamic tooth load comes from the multibody
model itself (with compliant meshes it includes the mesh's own vibration), so the
stresses here are those of the computed load. SI units: N, m, Pa.

Lewis (in SI form, as in Shigley's Mechanical Engineering Design, ch. 14):
    sigma_b = W_t / (b m Y)
with W_t the tangential tooth load at the pitch circle [N], b the face width [m], m the
module [m] and Y the Lewis form factor of the tooth count, tabulated for 20 deg full-depth
teeth (Shigley, Table 14-2).

Hertz (Shigley ch. 14, without the velocity factor K_v):
    sigma_C = C_p sqrt( W_t / (b cos phi) (1/r_1 + 1/r_2) ),   r_i = d_i sin(phi) / 2,
    C_p = sqrt( 1 / (pi ((1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2)) ),
the contact of two cylinders of the involutes' radii of curvature at the pitch point; a
rack has 1/r_2 = 0.
"""

from __future__ import annotations

import math

import numpy as np

from inerter.errors import InputError

__all__ = ["LEWIS_PRESSURE_ANGLE_DEG", "contact_stress", "bending_stress", "elastic_coefficient", "lewis_form_factor"]

# Lewis form factor Y, 20 deg normal pressure angle, full-depth teeth (Shigley Table 14-2):
# (teeth, Y); the rack is z = inf.
_LEWIS_TABLE = (
    (12, 0.245), (13, 0.261), (14, 0.277), (15, 0.290), (16, 0.296), (17, 0.303), (18, 0.309),
    (19, 0.314), (20, 0.322), (21, 0.328), (22, 0.331), (24, 0.337), (26, 0.346), (28, 0.353),
    (30, 0.359), (34, 0.371), (38, 0.384), (43, 0.397), (50, 0.409), (60, 0.422), (75, 0.435),
    (100, 0.447), (150, 0.460), (300, 0.472), (400, 0.480), (math.inf, 0.485),
)
LEWIS_PRESSURE_ANGLE_DEG = 20.0
RACK = math.inf


def lewis_form_factor(teeth: float, *, pressure_angle_deg: float = LEWIS_PRESSURE_ANGLE_DEG) -> float:
    """Y [-] for `teeth` (whole, >= 12; `math.inf` for a rack), 20 deg full depth.

    Tabulated counts give the table's value; between them Y is interpolated linearly in
    1/z, which ends at the rack (1/z = 0).
    """
    if abs(pressure_angle_deg - LEWIS_PRESSURE_ANGLE_DEG) > 1e-9:
        raise InputError(
            f"pressure_angle_deg = {pressure_angle_deg:g}: the Lewis form factors are tabulated for "
            f"{LEWIS_PRESSURE_ANGLE_DEG:g} deg full-depth teeth only"
        )
    if not (teeth == RACK or (math.isfinite(teeth) and teeth >= _LEWIS_TABLE[0][0])):
        raise InputError(f"teeth = {teeth!r}: the Lewis table starts at {_LEWIS_TABLE[0][0]} teeth")
    inverse = np.array([1.0 / z for z, _ in _LEWIS_TABLE])[::-1]  # increasing, rack first
    values = np.array([y for _, y in _LEWIS_TABLE])[::-1]
    return float(np.interp(1.0 / teeth, inverse, values))


def bending_stress(tangential_force, face_width: float, module: float, form_factor: float):
    """Lewis root bending stress |W_t| / (b m Y) [Pa], elementwise in `tangential_force` [N]."""
    return np.abs(tangential_force) / (face_width * module * form_factor)


def elastic_coefficient(youngs_modulus_1: float, poisson_1: float, *,
                        youngs_modulus_2: float | None = None, poisson_2: float | None = None) -> float:
    """C_p [sqrt(Pa)] of two materials; one material when the second is omitted."""
    e2 = youngs_modulus_1 if youngs_modulus_2 is None else youngs_modulus_2
    nu2 = poisson_1 if poisson_2 is None else poisson_2
    return math.sqrt(1.0 / (math.pi * ((1.0 - poisson_1**2) / youngs_modulus_1 + (1.0 - nu2**2) / e2)))


def contact_stress(tangential_force, face_width: float, pinion_pitch_radius: float, gear_pitch_radius: float,
                   pressure_angle_deg: float, coefficient: float):
    """Hertz contact stress at the pitch point [Pa] (no K_v), elementwise in
    `tangential_force` [N]; `gear_pitch_radius` = `math.inf` for a rack."""
    phi = math.radians(pressure_angle_deg)
    curvature = 1.0 / (pinion_pitch_radius * math.sin(phi)) + 1.0 / (gear_pitch_radius * math.sin(phi))
    return coefficient * np.sqrt(np.abs(tangential_force) / (face_width * math.cos(phi)) * curvature)

"""Lewis and Hertz tooth stresses against worked examples whose printed numbers are cited."""

import math

import pytest

from inerter.errors import InputError
from inerter.hardware.gearing import RACK, bending_stress, contact_stress, elastic_coefficient, lewis_form_factor

PSI = 6894.757293168  # Pa
INCH = 0.0254  # m
LBF = 4.4482216152605  # N


def test_lewis_form_factor_equals_shigley_table_14_2_at_tabulated_counts():
    # Shigley's Mechanical Engineering Design, Table 14-2 (20 deg, full depth).
    for teeth, y in ((12, 0.245), (16, 0.296), (20, 0.322), (43, 0.397), (100, 0.447), (400, 0.480), (RACK, 0.485)):
        assert lewis_form_factor(teeth) == pytest.approx(y, abs=1e-12)


def test_lewis_form_factor_rises_monotonically_between_table_entries():
    values = [lewis_form_factor(z) for z in range(12, 1000)]
    assert all(b >= a for a, b in zip(values, values[1:]))
    assert 0.409 < lewis_form_factor(55) < 0.422  # between the 50 and 60 entries


def test_lewis_form_factor_refuses_other_pressure_angles_and_too_few_teeth():
    with pytest.raises(InputError, match="pressure_angle_deg = 25"):
        lewis_form_factor(20, pressure_angle_deg=25.0)
    with pytest.raises(InputError, match="teeth = 10"):
        lewis_form_factor(10)


def test_lewis_stress_reproduces_worked_si_example_shigley_problem_14_4():
    # Shigley 10th ed., Problem 14-4, worked solution (GradeSaver): 16 teeth, m = 8 mm,
    # F = 90 mm, Y = 0.296, W = 5968 N, K_v = 1.165 -> "Bending Stress = 32.6 MPa".
    y = lewis_form_factor(16)
    sigma = bending_stress(1.165 * 5968.0, 0.090, 0.008, y)
    assert round(sigma / 1e6, 1) == 32.6


def test_elastic_coefficient_reproduces_shigley_example_14_3_steel_on_cast_iron():
    # Shigley Example 14-3: E_P = 30 Mpsi, nu_P = 0.292, E_G = 14.5 Mpsi, nu_G = 0.211
    # give C_p = 1817 sqrt(psi).
    cp = elastic_coefficient(30e6 * PSI, 0.292, youngs_modulus_2=14.5e6 * PSI, poisson_2=0.211)
    assert round(cp / math.sqrt(PSI)) == 1817


def test_contact_stress_reproduces_shigley_example_14_3():
    # Shigley Example 14-3: the 16-tooth, P = 8 /in pinion (d_P = 2 in) on a 50-tooth
    # gear (d_G = 6.25 in), F = 1.5 in, phi = 20 deg, K_v = 1.52, "the tangential load of
    # 382 lbf", C_p = 1817, r1 = 0.342 in, r2 = 1.069 in: sigma_C = 72 400 psi as printed.
    # (Its substitution line shows 380 lbf, which gives 72 260 psi; the printed result is
    # that of 382 lbf.) With the example's rounded C_p and radii, to its three figures:
    phi = math.radians(20.0)
    sigma = contact_stress(1.52 * 382.0 * LBF, 1.5 * INCH, 0.342 / math.sin(phi) * INCH,
                           1.069 / math.sin(phi) * INCH, 20.0, 1817.0 * math.sqrt(PSI))
    assert abs(sigma / PSI - 72400.0) / 72400.0 < 1e-3
    # and from the example's own data, unrounded, within the same 0.1 %:
    cp = elastic_coefficient(30e6 * PSI, 0.292, youngs_modulus_2=14.5e6 * PSI, poisson_2=0.211)
    exact = contact_stress(1.52 * 382.0 * LBF, 1.5 * INCH, 1.0 * INCH, 3.125 * INCH, 20.0, cp)
    assert abs(exact / PSI - 72400.0) / 72400.0 < 1e-3
    assert round(1.0 * math.sin(phi), 3) == 0.342 and round(3.125 * math.sin(phi), 3) == 1.069


def test_contact_stress_on_a_rack_is_that_of_an_infinite_gear():
    cp = elastic_coefficient(207e9, 0.3)
    rack = contact_stress(1e5, 0.1, 0.2, RACK, 20.0, cp)
    huge = contact_stress(1e5, 0.1, 0.2, 1e9, 20.0, cp)
    assert rack == pytest.approx(huge, rel=1e-8)
    assert rack < contact_stress(1e5, 0.1, 0.2, 0.4, 20.0, cp)

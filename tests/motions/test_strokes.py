"""Test-rig strokes: from rest, consistent derivatives, specs refused in one line."""

import numpy as np
import pytest

from inerter.errors import InputError
from inerter.motions.strokes import SineStroke, SweptStroke, parse_stroke


@pytest.mark.parametrize("stroke", [SineStroke(0.02, 1.5, cycles=3, ramp_cycles=2),
                                    SweptStroke(0.01, 0.5, cycles=4, end_frequency=3.0)])
def test_a_stroke_starts_at_rest_and_its_velocity_and_acceleration_are_its_derivatives(stroke):
    x, v, a = stroke.motion(0.0)
    assert (x, v, a) == (0.0, 0.0, 0.0)
    t = np.linspace(0.01, stroke.duration - 0.01, 2001)
    h = 1e-5
    x1, v1, a1 = stroke.motion(t)
    xp, vp, _ = stroke.motion(t + h)
    xm, vm, _ = stroke.motion(t - h)
    assert np.max(np.abs((xp - xm) / (2 * h) - v1)) < 1e-7 * np.max(np.abs(v1))
    assert np.max(np.abs((vp - vm) / (2 * h) - a1)) < 1e-6 * np.max(np.abs(a1))


def test_a_sine_stroke_after_its_ramp_is_x_sin_wt():
    stroke = parse_stroke("sine:X=20mm,f=2,cycles=3")
    t = np.linspace(stroke.ramp_time, stroke.duration, 101)
    assert np.allclose(stroke.displacement(t), 0.02 * np.sin(4 * np.pi * t), rtol=0, atol=1e-15)
    assert stroke.steady_cycles() == pytest.approx([0.5, 1.0, 1.5, 2.0])


@pytest.mark.parametrize("spec, words", [
    ("sine:X=20mm", "missing f"),
    ("sine:X=20mm,f=-1", "f = -1: must be > 0"),
    ("sine:X=20mm,f=5000", "f = 5000 Hz: allowed 0.001 to 1000 Hz"),
    ("sine:X=20cm,f=1", "X = '20cm': expected a number (in m, or with 'mm')"),
    ("sine:X=0.1,f=1,cycles=2.5", "cycles = 2.5: allowed a whole number"),
    ("swept:X=0.1,f0=1", "missing f1"),
    ("square:X=1,f=1", "unknown kind 'square'"),
    ("sine:X=1,f=1,phase=2", "unknown key 'phase'"),
])
def test_a_bad_stroke_is_refused_in_one_line_naming_the_key(spec, words):
    with pytest.raises(InputError) as error:
        parse_stroke(spec)
    assert words in str(error.value) and str(error.value).startswith(f"stroke '{spec}'")

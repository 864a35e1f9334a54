"""Property-based tests (hypothesis) over random valid hardware and motions.

Each property is a fact of the physics or of the file formats, checked on examples that
hypothesis draws (and shrinks on failure); the example counts keep the whole file to
well under a minute.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inerter.hardware.design import design
from inerter.errors import InputError
from inerter.hardware.files import parse_hardware, to_toml
from inerter.motions.records import load_at2, load_csv
from inerter.motions.pulses import RickerPulse
from inerter.multibody.engine import measured_sigma, simulate_mujoco
from inerter.reduced.simulate import simulate_reduced

# derandomize: the same examples on every run, so CI is reproducible (hypothesis still shrinks a failure)
FAST = settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])

periods = st.floats(0.3, 3.0)
# Below sigma ~ 0.2 the design rules size a one-stage flywheel thinner than a micrometre,
# which the hardware file refuses (hypothesis found it).
sigmas = st.floats(0.2, 2.0)
designs = st.builds(lambda T, sigma, stages, pair: design(T, sigma, stages=stages, pair=pair),
                    periods, sigmas, st.integers(1, 3), st.booleans())
chains = st.builds(lambda T, sigma, stages: design(T, sigma, stages=stages), periods, sigmas, st.integers(1, 3))


@FAST
@given(chains)  # one chain, meshes rigid: one free motion (a pair's clutches free the others)
def test_sigma_of_eq_20_is_the_sigma_measured_in_the_compiled_model(hardware):
    assert measured_sigma(hardware) == pytest.approx(hardware.sigma, rel=1e-9)


@FAST
@given(designs)
def test_a_hardware_file_written_by_to_toml_reads_back_equal(hardware):
    assert parse_hardware(to_toml(hardware)) == hardware


@FAST
@given(designs, st.floats(0.5, 4.0))
def test_scaling_every_length_of_a_chain_with_its_masses_kept_leaves_sigma_unchanged(hardware, scale):
    # M_R = sum I_j (theta_j' / u')^2 with I_j ~ m r^2 and theta_j' / u' ~ 1 / r (eqs 1, 10, 20)
    def scaled(stage):
        return dataclasses.replace(
            stage, pinion_radius=scale * stage.pinion_radius, gear_radius=scale * stage.gear_radius,
            module=scale * stage.module, face_width=scale * stage.face_width, flywheel_mass=stage.wheel_mass,
            flywheel_thickness=None, density=None, shaft_inertia=scale**2 * stage.shaft_inertia)
    chains = tuple(dataclasses.replace(c, stages=tuple(scaled(s) for s in c.stages)) for c in hardware.chains)
    assert dataclasses.replace(hardware, chains=chains).sigma == pytest.approx(hardware.sigma, rel=1e-12)


@FAST
@given(periods, st.just(0.0) | sigmas, st.floats(0.2, 1.0))
def test_the_undamped_single_inerter_conserves_energy_after_the_pulse_in_both_engines(T, sigma, tp_ratio):
    hardware = design(T, sigma)
    Tp = tp_ratio * T
    motion = RickerPulse(3.0, Tp, 1.5 * Tp)
    m, k = hardware.storey.mass, hardware.storey.stiffness
    over = 4.0 * Tp  # the pulse is over: 2.5 Tp after its centre it is below 1e-25 of its peak
    # The exact engine to floating point; MuJoCo's RK4 at the default step, whose rigid meshes
    # are soft constraints (time constant two steps) that take and give back energy: up to
    # 1.8e-5 of it over 2 T0 measured on a grid of T0 0.3-3 s, sigma 0-2, Tp/T0 0.2-1.
    for r, tolerance in ((simulate_reduced(hardware, motion, duration=over + 2 * T), 1e-9),
                         (simulate_mujoco(hardware, motion, duration=over + 2 * T), 5e-5)):
        after = r.t > over
        energy = 0.5 * (m + hardware.rotational_mass) * r.v[after] ** 2 + 0.5 * k * r.u[after] ** 2  # eq 15
        assert np.ptp(energy) <= tolerance * np.max(energy)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.binary(max_size=400))
def test_every_reader_given_arbitrary_bytes_returns_a_record_or_raises_input_error(tmp_path_factory, data):
    folder = tmp_path_factory.mktemp("bytes")
    for name, reader in (("x.AT2", load_at2), ("x.csv", load_csv)):
        path = folder / name
        path.write_bytes(data)
        try:
            record = reader(path)
        except InputError:
            continue
        assert record.npts >= 2 and np.all(np.isfinite(record.samples)) and record.time_step > 0


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.text(max_size=300))
def test_the_hardware_reader_given_arbitrary_text_returns_hardware_or_raises_input_error(text):
    try:
        hardware = parse_hardware(text)
    except InputError:
        return
    assert hardware.storey.mass > 0

"""Tests of inerter.hardware.design: from (T0, sigma, lambda/T0, tau_f/T0) to plausible hardware.

sigma is recomputed here from the stages' geometry (eq 20 with pinions: M_R = sum_j I_j
(theta_j'/u')^2, uniform disks I = m r^2 / 2, steel 7850 kg/m^3), and the sizing rules of
design.py's docstring are checked against textbook gear design (Lewis: sigma_b = F / (b m Y)).
"""

from __future__ import annotations

import functools
import itertools
import math

import pytest

from inerter.cli.main import main
from inerter.hardware.design import ISO_MODULES, design
from inerter.errors import InputError
from inerter.hardware.description import ClutchKind, Configuration, FrameKind, Sense
from inerter.hardware.files import load_hardware, parse_hardware, to_toml

REL = 1e-9
STEEL = 7850.0  # kg/m^3
G = 9.80665  # m/s^2, standard gravity
DESIGN_ACCELERATION = 0.5 * G  # design()'s default
STOREY_MASS = 1.0e5  # design()'s default
LEWIS_Y_20_TEETH = 0.322  # Lewis form factor, 20 teeth, 20 deg full depth (Shigley, Table 14-2)
ALLOWABLE_STRESS = 200e6  # Pa
ALLOWABLE_CONTACT = 2.22 * 300 + 200  # MPa: AGMA grade 1, 300 HB (Shigley, Fig. 14-5)
E_STEEL, NU_STEEL = 207e9, 0.292
# ISO 54, series I modules [m] up to 50 mm (the grid below needs no larger one).
ISO_54_SERIES_1 = tuple(
    m / 1000.0 for m in (1, 1.25, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 32, 40, 50)
)

PERIODS = (0.5, 1.0, 2.5)
SIGMAS = (0.1, 0.5, 1.0, 2.0)
STAGES = (1, 2, 3)
FRAMES = [(None, None)] + list(itertools.product((0.01, 0.02, 0.04), (None, 0.001, 0.01)))
PAIRS = (False, True)


@functools.cache
def designed(period, sigma, stages, lambda_ratio=None, tau_ratio=None, pair=False):
    return design(period, sigma, stages=stages, lambda_ratio=lambda_ratio, tau_ratio=tau_ratio, pair=pair)


def hand_rotational_mass(chain) -> float:
    """M_R of a chain from its geometry alone, eq 20 with pinions."""
    total = 0.0
    speed = 1.0 / chain.stages[0].pinion_radius  # theta_1' / u'
    for j, stage in enumerate(chain.stages):
        if stage.flywheel_mass is not None:
            wheel_mass = stage.flywheel_mass
        else:
            assert stage.density == STEEL
            wheel_mass = STEEL * math.pi * stage.gear_radius**2 * stage.flywheel_thickness
        inertia = wheel_mass * stage.gear_radius**2 / 2 + stage.pinion_mass * stage.pinion_radius**2 / 2
        inertia += stage.shaft_inertia
        total += inertia * speed**2
        if j + 1 < len(chain.stages):
            speed *= stage.gear_radius / chain.stages[j + 1].pinion_radius  # theta_{j+1}'
    return total


def teeth(radius: float, module: float) -> float:
    return 2.0 * radius / module


def ratios(chain) -> list[float]:
    """z_gear / z_pinion of every mesh after a stage, and of the flywheel over its pinion."""
    stages = chain.stages
    out = [stages[j].gear_radius / stages[j + 1].pinion_radius for j in range(len(stages) - 1)]
    return out + [stages[-1].gear_radius / stages[-1].pinion_radius]


GRID = list(itertools.product(PERIODS, SIGMAS, STAGES, PAIRS))
GRID_IDS = [f"T{t}-sigma{s}-stages{n}-{'pair' if p else 'single'}" for t, s, n, p in GRID]
CHAIN_GRID = list(itertools.product(SIGMAS, STAGES))
CHAIN_IDS = [f"sigma{s}-stages{n}" for s, n in CHAIN_GRID]


# ----------------------------------------------------------- the requested parameters


@pytest.mark.parametrize("period, sigma, stages, pair", GRID, ids=GRID_IDS)
def test_design_realises_requested_sigma_lambda_and_tau(period, sigma, stages, pair):
    for lambda_ratio, tau_ratio in FRAMES:
        hardware = designed(period, sigma, stages, lambda_ratio, tau_ratio, pair)
        where = f"lambda_ratio={lambda_ratio}, tau_ratio={tau_ratio}"
        assert hardware.T0 == pytest.approx(period, rel=REL), where
        assert hardware.sigma == pytest.approx(sigma, rel=REL), where
        for chain in hardware.chains:
            assert hand_rotational_mass(chain) / hardware.storey.mass == pytest.approx(sigma, rel=REL), where
        if lambda_ratio is None:
            assert hardware.frame.kind is FrameKind.RIGID, where
            assert hardware.lambda_ == 0.0 and hardware.tau_f == 0.0, where
        else:
            assert hardware.frame.kind is FrameKind.FLEXIBLE, where
            kf, cf = hardware.frame.stiffness, hardware.frame.damping
            lam = math.sqrt(sigma * hardware.storey.mass / kf)  # eq 39 with the requested M_R
            assert lam / period == pytest.approx(lambda_ratio, rel=REL), where
            assert hardware.lambda_ / hardware.T0 == pytest.approx(lambda_ratio, rel=REL), where
            if tau_ratio is None:
                assert cf == 0.0 and hardware.tau_f == 0.0, where
            else:
                assert (cf / kf) / period == pytest.approx(tau_ratio, rel=REL), where
                assert hardware.tau_f / hardware.T0 == pytest.approx(tau_ratio, rel=REL), where


@pytest.mark.parametrize("period, sigma, stages, pair", GRID, ids=GRID_IDS)
def test_design_builds_one_plain_chain_or_a_ratcheted_pair(period, sigma, stages, pair):
    hardware = designed(period, sigma, stages, None, None, pair)
    assert all(len(c.stages) == stages for c in hardware.chains)
    if pair:
        assert hardware.configuration is Configuration.PAIR
        assert [c.clutch for c in hardware.chains] == [ClutchKind.ONE_WAY] * 2
        assert {c.sense for c in hardware.chains} == {Sense.POSITIVE, Sense.NEGATIVE}
        assert hardware.chains[0].stages == hardware.chains[1].stages
    else:
        assert hardware.configuration is Configuration.SINGLE
        assert len(hardware.chains) == 1


def test_design_with_sigma_zero_is_the_bare_oscillator():
    hardware = design(1.0, 0.0)
    assert hardware.configuration is Configuration.BARE
    assert hardware.sigma == 0.0
    assert hardware.T0 == pytest.approx(1.0, rel=REL)


def test_design_uses_the_given_mass_and_damping_ratio():
    hardware = design(2.0, 0.5, mass=3.0e4, zeta=0.05)
    assert hardware.storey.mass == 3.0e4
    assert hardware.storey.damping_ratio == 0.05
    assert hardware.storey.stiffness == pytest.approx(3.0e4 * (2.0 * math.pi / 2.0) ** 2, rel=REL)
    assert hardware.sigma == pytest.approx(0.5, rel=REL)


# ----------------------------------------------------------------- plausibility rules


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_every_pinion_has_whole_teeth_and_at_least_17(sigma, stages):
    for period in PERIODS:
        for stage in designed(period, sigma, stages).chains[0].stages:
            z = teeth(stage.pinion_radius, stage.module)
            assert z == pytest.approx(round(z), abs=1e-9)
            assert round(z) >= 17


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_every_intermediate_gear_has_whole_teeth_at_the_module_of_the_pinion_it_drives(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    for j in range(stages - 1):
        z = teeth(chain.stages[j].gear_radius, chain.stages[j + 1].module)
        assert z == pytest.approx(round(z), abs=1e-9)
        assert round(z) >= 17


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_every_gear_ratio_is_the_same_and_within_2_to_8(sigma, stages):
    for period in PERIODS:
        values = ratios(designed(period, sigma, stages).chains[0])
        assert all(2.0 <= r <= 8.0 for r in values), values
        assert values == pytest.approx([values[0]] * stages, rel=1e-12)


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_every_module_is_an_iso_module_and_face_width_is_ten_modules(sigma, stages):
    for stage in designed(1.0, sigma, stages).chains[0].stages:
        assert stage.module in ISO_MODULES
        assert any(stage.module == pytest.approx(m, rel=1e-12) for m in ISO_54_SERIES_1), stage.module
        assert stage.face_width == pytest.approx(10.0 * stage.module, rel=1e-12)
        assert stage.pressure_angle_deg == 20.0


def lewis_stress(force: float, stage) -> float:
    return force / (stage.face_width * stage.module * LEWIS_Y_20_TEETH)


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_lewis_stress_at_the_rack_under_the_design_force_is_at_most_200_mpa(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    rack_force = sigma * STOREY_MASS * DESIGN_ACCELERATION  # M_R a
    assert lewis_stress(rack_force, chain.stages[0]) <= ALLOWABLE_STRESS


def mesh_forces(chain, rack_force: float) -> list[float]:
    """Rule 2's force at each mesh: M_R a over that mesh's pitch-line speed per u'."""
    forces, speed = [], 1.0
    for j, stage in enumerate(chain.stages):
        forces.append(rack_force / speed)
        speed *= stage.gear_radius / stage.pinion_radius
    return forces


def hertz_stress(force: float, stage, gear_radius: float) -> float:
    """Contact stress at the pitch point [MPa], steel on steel, written out here."""
    cp = math.sqrt(E_STEEL / (2.0 * math.pi * (1.0 - NU_STEEL**2)))
    phi = math.radians(20.0)
    curvature = 1.0 / (stage.pinion_radius * math.sin(phi)) + 1.0 / (gear_radius * math.sin(phi))
    return cp * math.sqrt(force / (stage.face_width * math.cos(phi)) * curvature) / 1e6


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_lewis_stress_of_each_later_mesh_under_its_share_of_the_force_is_at_most_200_mpa(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    rack_force = sigma * STOREY_MASS * DESIGN_ACCELERATION
    for j, (stage, force) in enumerate(zip(chain.stages, mesh_forces(chain, rack_force))):
        assert lewis_stress(force, stage) <= ALLOWABLE_STRESS, j


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_contact_stress_of_each_mesh_under_its_force_is_at_most_866_mpa(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    rack_force = sigma * STOREY_MASS * DESIGN_ACCELERATION
    for j, (stage, force) in enumerate(zip(chain.stages, mesh_forces(chain, rack_force))):
        gear_radius = math.inf if j == 0 else chain.stages[j - 1].gear_radius
        assert hertz_stress(force, stage, gear_radius) <= ALLOWABLE_CONTACT, j


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_each_module_is_the_smallest_iso_module_that_carries_its_force(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    rack_force = sigma * STOREY_MASS * DESIGN_ACCELERATION
    speed = 1.0
    teeth = round(2.0 * chain.stages[0].gear_radius / chain.stages[1].module) if stages > 1 else None
    for j, stage in enumerate(chain.stages):
        smaller = [m for m in ISO_54_SERIES_1 if m < stage.module * (1 - 1e-12)]
        if smaller:
            # The next smaller module, with face width 10 m, would be overstressed: in bending
            # or in contact, under the force it would carry (its gear, and so the pitch-line
            # speed, shrinks with it).
            m = smaller[-1]
            if j == 0:
                force, gear_radius = rack_force, math.inf
            else:
                previous = chain.stages[j - 1]
                gear_radius = m * teeth / 2.0
                before = speed / (previous.gear_radius / previous.pinion_radius)  # up to stage j-1
                force = rack_force / (before * gear_radius / previous.pinion_radius)
            trial = type(stage)(pinion_radius=m * 10.0, gear_radius=stage.gear_radius + 1.0, module=m,
                                face_width=10.0 * m, flywheel_mass=1.0)
            assert (lewis_stress(force, trial) > ALLOWABLE_STRESS
                    or hertz_stress(force, trial, gear_radius) > ALLOWABLE_CONTACT), j
        speed *= stage.gear_radius / stage.pinion_radius


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_pinions_and_intermediate_gears_are_steel_disks_as_thick_as_their_face_width(sigma, stages):
    chain = designed(1.0, sigma, stages).chains[0]
    for j, stage in enumerate(chain.stages):
        pinion_mass = STEEL * math.pi * stage.pinion_radius**2 * stage.face_width
        assert stage.pinion_mass == pytest.approx(pinion_mass, rel=1e-12)
        if j + 1 < stages:
            gear_mass = STEEL * math.pi * stage.gear_radius**2 * chain.stages[j + 1].face_width
            assert stage.flywheel_mass == pytest.approx(gear_mass, rel=1e-12)


@pytest.mark.parametrize("sigma, stages", CHAIN_GRID, ids=CHAIN_IDS)
def test_flywheel_is_a_steel_disk_of_thickness_between_2_and_50_percent_of_its_diameter(sigma, stages):
    for period in PERIODS:
        flywheel = designed(period, sigma, stages).chains[0].stages[-1]
        assert flywheel.flywheel_mass is None
        assert flywheel.density == STEEL
        assert 0.02 <= flywheel.flywheel_thickness / (2.0 * flywheel.gear_radius) <= 0.5


# ------------------------------------------------------------------ the written file


@pytest.mark.parametrize(
    "extra, lambda_ratio, tau_ratio, pair",
    [([], None, None, False), (["--lambda-ratio", "0.02", "--tau-ratio", "0.001", "--pair"], 0.02, 0.001, True)],
    ids=["rigid-single", "flexible-pair"],
)
def test_toml_written_by_inerter_design_reads_back_with_the_same_parameters(
    tmp_path, capsys, extra, lambda_ratio, tau_ratio, pair
):
    path = tmp_path / "sys.toml"
    status = main(["design", "--period", "2.5", "--sigma", "0.7", "--stages", "3", *extra, "-o", str(path)])
    capsys.readouterr()
    assert status == 0
    hardware = load_hardware(path)
    assert hardware.sigma == pytest.approx(0.7, rel=REL)
    assert hardware.T0 == pytest.approx(2.5, rel=REL)
    if lambda_ratio is not None:
        assert hardware.lambda_ / hardware.T0 == pytest.approx(lambda_ratio, rel=REL)
        assert hardware.tau_f / hardware.T0 == pytest.approx(tau_ratio, rel=REL)
    assert hardware.configuration is (Configuration.PAIR if pair else Configuration.SINGLE)
    expected = design(2.5, 0.7, stages=3, lambda_ratio=lambda_ratio, tau_ratio=tau_ratio, pair=pair)
    assert hardware == expected


def test_a_designed_name_either_is_refused_or_reads_back():
    try:
        hardware = design(1.0, 0.5, name="my storey")
    except InputError as error:
        assert "name" in str(error)
        return
    assert parse_hardware(to_toml(hardware)) == hardware


# ---------------------------------------------------------------------- bad parameters


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(period=1.0, sigma=-0.5), r"sigma = -0\.5\b"),
        (dict(period=1.0, sigma=math.nan), r"sigma = nan"),
        (dict(period=0.0, sigma=0.5), r"period = 0\b"),
        (dict(period=-1.0, sigma=0.5), r"period = -1\b"),
        (dict(period=1.0, sigma=0.5, stages=0), r"stages = 0\b"),
        (dict(period=1.0, sigma=0.5, stages=5), r"stages = 5\b"),
        (dict(period=1.0, sigma=0.5, stages=2.0), r"stages = 2\.0\b"),
        (dict(period=1.0, sigma=0.5, tau_ratio=0.01), r"tau_ratio = 0\.01\b.*lambda_ratio"),
        (dict(period=1.0, sigma=0.5, lambda_ratio=0.0), r"lambda_ratio = 0\b"),
        (dict(period=1.0, sigma=0.5, lambda_ratio=0.02, tau_ratio=-0.01), r"tau_ratio = -0\.01\b"),
        (dict(period=1.0, sigma=0.0, lambda_ratio=0.02), r"lambda_ratio.*sigma"),
        (dict(period=1.0, sigma=0.0, pair=True), r"pair.*sigma"),
        (dict(period=1.0, sigma=0.5, mass=-1.0), r"mass = -1\b"),
        (dict(period=1.0, sigma=0.5, design_acceleration=0.0), r"design_acceleration = 0\b"),
    ],
    ids=[
        "negative sigma", "nan sigma", "zero period", "negative period", "zero stages", "five stages",
        "float stages", "tau without lambda", "zero lambda", "negative tau", "lambda without chain",
        "pair without chain", "negative mass", "zero design acceleration",
    ],
)
def test_bad_design_parameter_raises_one_line_input_error_naming_it(kwargs, pattern):
    with pytest.raises(InputError, match=pattern) as error:
        design(**kwargs)
    assert "\n" not in str(error.value)


def test_a_lambda_ratio_too_small_for_any_frame_is_refused_naming_it():
    # lambda/T0 = 1e-6 asks kf = M_R / lambda^2 = 1e17 N/m: the message names what the user gave
    with pytest.raises(InputError, match=r"^lambda_ratio = 1e-06: gives a frame stiffness kf .* allowed `lambda_ratio` >= "
                                         r"3.16e-06 here \(or a rigid frame: no `lambda_ratio`\)$") as error:
        design(1.0, 1.0, lambda_ratio=1e-6, tau_ratio=0.01)
    assert error.value.option == "lambda_ratio"
    assert design(1.0, 1.0, lambda_ratio=4e-6, tau_ratio=0.01).lambda_ == pytest.approx(4e-6)


def test_the_minimum_backlash_is_iso_tr_10064_2s_formula_at_the_pitch_circle():
    import math as _math

    from inerter.hardware.design import minimum_backlash

    # module 4 mm, centre distance 200 mm: (2/3)(0.06 + 0.1 + 0.12) = 0.18667 mm normal
    assert minimum_backlash(4e-3, 0.2) == pytest.approx(0.28 * 2 / 3 * 1e-3 / _math.cos(_math.radians(20)), rel=1e-12)


def test_design_offers_typical_imperfections_with_their_sources_and_applies_none():
    from inerter.hardware.design import design as _design, typical_imperfections

    hardware = _design(1.0, 1.0)
    lines = typical_imperfections(hardware)
    assert hardware.is_ideal
    assert any("ISO/TR 10064-2" in line for line in lines) and any("mesh_friction = 0.05" in line for line in lines)
    assert sum("backlash >=" in line for line in lines) == len(hardware.chains[0].stages)

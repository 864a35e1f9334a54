"""Tests of inerter.hardware.description: the TOML hardware file, its validation and derived quantities.

Expected values are computed here by hand from the paper's definitions (Makris & Kampas
2016): M_R = sum_j I_j (theta_j' / u')^2 with theta_1' = u' / rho_1 and
theta_{j+1}' = theta_j' R_j / rho_{j+1} (eq 20, generalised to pinions and shafts), a
uniform disk having I = m r^2 / 2; sigma = M_R / m, lambda = sqrt(M_R / kf) (eq 39),
N = kf / k and T0 = 2 pi sqrt(m / k). That the reduced models' sigma, lambda and tau_f are
those of the frame's kf, cf and the chain's M_R is checked against the mechanics of eqs
31-35 in tests/reduced/test_simulate.py (the two-DOF formulation, in time and in frequency).
"""

from __future__ import annotations

import math
import re

import pytest

from inerter.errors import InputError
from inerter.hardware.description import ClutchKind, Configuration, FrameKind, Sense
from inerter.hardware.files import load_hardware, parse_hardware, to_toml

REL = 1e-12

# The numbers of the valid two-stage file below, used for the hand computations.
M = 1.0e5  # storey mass [kg]
T = 1.0  # storey period [s]
ZETA = 0.02
KF = 1.0e9  # frame stiffness [N/m]
CF = 1.0e6  # frame damping [N s/m]
RHO1, R1, MW1, MP1, J1 = 0.32, 0.8, 2525.0, 150.0, 2.0  # stage 1: pinion, gear, masses, shaft
RHO2, R2, MW2, MP2, J2 = 0.16, 0.6, 1000.0, 40.0, 0.5  # stage 2: pinion, flywheel, ...

VALID = """\
name = "two-stage"

[storey]
mass = 100000.0
period = 1.0
damping_ratio = 0.02

[frame]
kind = "flexible"
stiffness = 1.0e9
damping = 1.0e6
mass = 0.0

[[chain]]
name = "front"
clutch = "none"
generator = "none"

[[chain.stage]]
pinion_radius = 0.32
gear_radius = 0.8
flywheel_mass = 2525.0
pinion_mass = 150.0
shaft_inertia = 2.0
module = 0.032
face_width = 0.32
pressure_angle_deg = 20.0

[[chain.stage]]
pinion_radius = 0.16
gear_radius = 0.6
flywheel_mass = 1000.0
pinion_mass = 40.0
shaft_inertia = 0.5
module = 0.016
face_width = 0.16
"""

FLEXIBLE_FRAME = """\
[frame]
kind = "flexible"
stiffness = 1.0e9
damping = 1.0e6
mass = 0.0
"""

CHAIN_HEAD = """\
[[chain]]
name = "front"
clutch = "none"
generator = "none"
"""


def variant(old: str, new: str, text: str = VALID) -> str:
    """`text` with the one occurrence of `old` replaced by `new`."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def chain_block(name: str, clutch: str, sense: str | None) -> str:
    """The valid file's chain, renamed and with another clutch (and sense)."""
    head = f'[[chain]]\nname = "{name}"\nclutch = "{clutch}"\n'
    if sense is not None:
        head += f'sense = "{sense}"\n'
    return head + 'generator = "none"\n' + VALID.split(CHAIN_HEAD)[1]


def hand_rotational_mass() -> float:
    """M_R of the valid file's chain, from eq 20 with pinions and shafts."""
    inertia1 = MW1 * R1**2 / 2 + MP1 * RHO1**2 / 2 + J1
    inertia2 = MW2 * R2**2 / 2 + MP2 * RHO2**2 / 2 + J2
    speed1 = 1.0 / RHO1  # theta_1' / u'
    speed2 = speed1 * R1 / RHO2  # theta_2' / u'
    return inertia1 * speed1**2 + inertia2 * speed2**2


def hand_stiffness() -> float:
    return M * (2.0 * math.pi / T) ** 2


def assert_one_line_error(error: pytest.ExceptionInfo) -> None:
    message = str(error.value)
    assert "\n" not in message and "\r" not in message, message


# ------------------------------------------------------------------------ valid files


def test_valid_two_stage_file_parses_into_its_storey_frame_and_chain():
    hardware = parse_hardware(VALID)
    assert hardware.name == "two-stage"
    assert hardware.storey.mass == M
    assert hardware.storey.damping_ratio == ZETA
    assert hardware.frame.kind is FrameKind.FLEXIBLE
    assert hardware.frame.stiffness == KF
    assert hardware.frame.damping == CF
    assert len(hardware.chains) == 1
    chain = hardware.chains[0]
    assert chain.name == "front"
    assert chain.clutch is ClutchKind.NONE
    assert [s.pinion_radius for s in chain.stages] == [RHO1, RHO2]
    assert [s.gear_radius for s in chain.stages] == [R1, R2]
    assert hardware.configuration is Configuration.SINGLE


def test_scaling_the_mesh_stiffness_changes_every_mesh_and_nothing_else():
    hardware = parse_hardware(VALID)
    stiffer = hardware.with_mesh_stiffness_scaled(16.0)
    old, new = hardware.chains[0].stages, stiffer.chains[0].stages
    assert [s.mesh_stiffness for s in new] == [16.0 * s.mesh_stiffness for s in old]
    assert stiffer.with_mesh_stiffness_scaled(1.0 / 16.0) == hardware
    assert stiffer.rotational_mass == hardware.rotational_mass and stiffer.storey == hardware.storey
    with pytest.raises(InputError, match=r"factor = 0\.0: the mesh stiffness scale must be a finite number > 0"):
        hardware.with_mesh_stiffness_scaled(0.0)


def test_rotational_mass_equals_eq20_with_pinion_and_shaft_inertias():
    hardware = parse_hardware(VALID)
    assert hardware.rotational_mass == pytest.approx(hand_rotational_mass(), rel=REL)
    assert hardware.chains[0].rotational_mass == pytest.approx(hand_rotational_mass(), rel=REL)


def test_sigma_is_rotational_mass_over_storey_mass():
    assert parse_hardware(VALID).sigma == pytest.approx(hand_rotational_mass() / M, rel=REL)


def test_shaft_speed_ratios_follow_eqs_1_and_10():
    ratios = parse_hardware(VALID).chains[0].shaft_speed_ratios
    assert ratios[0] == pytest.approx(1.0 / RHO1, rel=REL)
    assert ratios[1] == pytest.approx(R1 / (RHO1 * RHO2), rel=REL)


def test_lambda_is_sqrt_of_rotational_mass_over_frame_stiffness():
    assert parse_hardware(VALID).lambda_ == pytest.approx(math.sqrt(hand_rotational_mass() / KF), rel=REL)


def test_N_is_frame_stiffness_over_storey_stiffness():
    assert parse_hardware(VALID).N == pytest.approx(KF / hand_stiffness(), rel=REL)


def test_T0_is_two_pi_sqrt_mass_over_stiffness():
    hardware = parse_hardware(VALID)
    assert hardware.T0 == pytest.approx(2.0 * math.pi * math.sqrt(M / hardware.storey.stiffness), rel=REL)
    assert hardware.T0 == pytest.approx(T, rel=REL)


def test_storey_damping_is_two_zeta_omega0_mass():
    storey = parse_hardware(VALID).storey
    assert storey.damping == pytest.approx(2.0 * ZETA * (2.0 * math.pi / T) * M, rel=REL)


def test_period_and_the_equivalent_stiffness_give_the_same_storey():
    by_period = parse_hardware(VALID).storey
    by_stiffness = parse_hardware(variant("period = 1.0", f"stiffness = {hand_stiffness()!r}")).storey
    assert by_period.stiffness == pytest.approx(hand_stiffness(), rel=REL)
    assert by_stiffness.stiffness == pytest.approx(by_period.stiffness, rel=REL)
    assert by_stiffness.period == pytest.approx(by_period.period, rel=REL)
    assert by_stiffness.mass == by_period.mass
    assert by_stiffness.damping_ratio == by_period.damping_ratio


def test_flywheel_by_steel_thickness_equals_flywheel_by_its_mass():
    thickness = 0.05
    mass = 7850.0 * math.pi * R2**2 * thickness
    by_geometry = parse_hardware(
        variant("flywheel_mass = 1000.0", f'flywheel_thickness = {thickness!r}\nmaterial = "steel"')
    )
    by_mass = parse_hardware(variant("flywheel_mass = 1000.0", f"flywheel_mass = {mass!r}"))
    assert by_geometry.chains[0].stages[1].wheel_mass == pytest.approx(mass, rel=REL)
    assert by_geometry.rotational_mass == pytest.approx(by_mass.rotational_mass, rel=REL)
    assert by_geometry.sigma == pytest.approx(by_mass.sigma, rel=REL)


def test_flywheel_by_thickness_and_density_uses_that_density():
    thickness, density = 0.05, 2700.0
    hardware = parse_hardware(
        variant("flywheel_mass = 1000.0", f"flywheel_thickness = {thickness!r}\ndensity = {density!r}")
    )
    assert hardware.chains[0].stages[1].wheel_mass == pytest.approx(density * math.pi * R2**2 * thickness, rel=REL)


def test_a_rigid_frame_has_zero_lambda_and_tau_and_infinite_N():
    text = variant(FLEXIBLE_FRAME, '[frame]\nkind = "rigid"\n')
    hardware = parse_hardware(text)
    assert hardware.frame.kind is FrameKind.RIGID
    assert hardware.lambda_ == 0.0
    assert hardware.tau_f == 0.0
    assert hardware.N == math.inf
    assert hardware.sigma == pytest.approx(hand_rotational_mass() / M, rel=REL)


def test_a_file_without_frame_has_a_rigid_frame():
    text = variant(FLEXIBLE_FRAME, "")
    assert parse_hardware(text).frame.kind is FrameKind.RIGID


def test_a_file_without_chains_is_the_bare_oscillator():
    text = VALID.split(CHAIN_HEAD)[0]
    hardware = parse_hardware(text)
    assert hardware.configuration is Configuration.BARE
    assert hardware.sigma == 0.0


def test_two_chains_without_clutch_add_their_rotational_masses():
    text = VALID + "\n" + chain_block("back", "none", None)
    hardware = parse_hardware(text)
    assert hardware.configuration is Configuration.SINGLE
    assert hardware.rotational_mass == pytest.approx(2.0 * hand_rotational_mass(), rel=REL)


def test_to_toml_round_trips_to_an_equal_hardware():
    hardware = parse_hardware(VALID)
    text = to_toml(hardware, header="a header\n\nof two lines")
    assert parse_hardware(text) == hardware


def test_to_toml_round_trips_a_rigid_pair_with_flywheels_by_thickness():
    body = variant("flywheel_mass = 1000.0", 'flywheel_thickness = 0.05\nmaterial = "cast-iron"')
    body = body.split(CHAIN_HEAD)[1]
    text = VALID.split(FLEXIBLE_FRAME)[0] + '[frame]\nkind = "rigid"\n\n'
    text += '[[chain]]\nname = "front"\nclutch = "one-way"\nsense = "positive"\n' + body
    text += '\n[[chain]]\nname = "back"\nclutch = "one-way"\nsense = "negative"\n' + body
    hardware = parse_hardware(text)
    assert hardware.configuration is Configuration.PAIR
    again = parse_hardware(to_toml(hardware))
    assert again == hardware
    assert again.chains[0].stages[1].density == 7200.0


def test_load_hardware_reads_a_file_and_names_it_by_its_name_key(tmp_path):
    path = tmp_path / "device.toml"
    path.write_text(VALID, encoding="utf-8")
    hardware = load_hardware(path)
    assert hardware == parse_hardware(VALID)
    assert hardware.name == "two-stage"


def test_load_hardware_names_a_file_without_name_key_by_its_stem(tmp_path):
    path = tmp_path / "device_1.toml"
    path.write_text(variant('name = "two-stage"\n', ""), encoding="utf-8")
    assert load_hardware(path).name == "device_1"


def test_load_hardware_accepts_a_file_without_name_key_whose_stem_has_a_dot(tmp_path):
    path = tmp_path / "storey.v2.toml"
    path.write_text(variant('name = "two-stage"\n', ""), encoding="utf-8")
    assert load_hardware(path).sigma == pytest.approx(hand_rotational_mass() / M, rel=REL)


# ------------------------------------------------------------------ pair and others


def pair_text(first_sense: str = "positive", second_sense: str = "negative") -> str:
    return (
        VALID.split(CHAIN_HEAD)[0]
        + chain_block("front", "one-way", first_sense)
        + "\n"
        + chain_block("back", "one-way", second_sense)
    )


def test_two_one_way_chains_of_opposite_senses_are_a_pair():
    hardware = parse_hardware(pair_text())
    assert hardware.configuration is Configuration.PAIR
    assert [c.sense for c in hardware.chains] == [Sense.POSITIVE, Sense.NEGATIVE]


def test_a_pair_resists_with_one_chain_at_a_time():
    hardware = parse_hardware(pair_text())
    assert hardware.rotational_mass == pytest.approx(hand_rotational_mass(), rel=REL)
    assert hardware.sigma == pytest.approx(hand_rotational_mass() / M, rel=REL)
    assert hardware.lambda_ == pytest.approx(math.sqrt(hand_rotational_mass() / KF), rel=REL)


def test_two_one_way_chains_of_the_same_sense_are_no_pair():
    hardware = parse_hardware(pair_text("positive", "positive"))
    assert hardware.configuration is Configuration.OTHER
    with pytest.raises(InputError, match="no reduced model") as error:
        hardware.sigma
    assert_one_line_error(error)


def test_a_pair_of_unequal_chains_has_no_rotational_mass():
    text = pair_text()
    last = text.rindex("flywheel_mass = 1000.0")
    text = text[:last] + "flywheel_mass = 1200.0" + text[last + len("flywheel_mass = 1000.0"):]
    hardware = parse_hardware(text)
    assert hardware.configuration is Configuration.PAIR
    with pytest.raises(InputError, match="'front' and 'back'.*differ") as error:
        hardware.sigma
    assert_one_line_error(error)


def test_a_lone_one_way_chain_raises_input_error_when_sigma_is_asked():
    text = VALID.split(CHAIN_HEAD)[0] + chain_block("front", "one-way", "positive")
    hardware = parse_hardware(text)
    assert hardware.configuration is Configuration.OTHER
    with pytest.raises(InputError, match=r"'front' \(one-way\)") as error:
        hardware.sigma
    assert_one_line_error(error)


def test_summary_of_a_lone_one_way_chain_leaves_out_sigma():
    text = VALID.split(CHAIN_HEAD)[0] + chain_block("front", "one-way", "negative")
    summary = parse_hardware(text).summary()
    assert summary["configuration"] == "other"
    assert "sigma [-]" not in summary
    assert summary["chain 'front' M_R [kg]"] == pytest.approx(hand_rotational_mass(), rel=REL)


# ------------------------------------------------------------------------ bad input


def rigid_with(extra: str) -> str:
    """The valid file on a rigid frame with `extra` lines in its [frame]."""
    return variant(FLEXIBLE_FRAME, '[frame]\nkind = "rigid"\n' + extra)


BAD = [
    # (id, text, regex the message must match)
    ("negative storey mass", variant("mass = 100000.0", "mass = -5.0"), r"storey\.mass = -5\b"),
    ("zero storey mass", variant("mass = 100000.0", "mass = 0.0"), r"storey\.mass = 0\b"),
    ("string storey mass", variant("mass = 100000.0", 'mass = "heavy"'), r"storey\.mass = 'heavy'"),
    ("missing storey mass", variant("mass = 100000.0\n", ""), r"storey\.mass"),
    (
        "negative flywheel mass",
        variant("flywheel_mass = 1000.0", "flywheel_mass = -1000.0"),
        r"chain\[0\]\.stage\[1\]\.flywheel_mass = -1000\b",
    ),
    ("negative frame mass", variant("mass = 0.0", "mass = -3.0"), r"frame\.mass = -3\b"),
    ("zero pinion radius", variant("pinion_radius = 0.32", "pinion_radius = 0.0"), r"chain\[0\]\.stage\[0\]\.pinion_radius = 0\b"),
    ("negative gear radius", variant("gear_radius = 0.6", "gear_radius = -0.6"), r"chain\[0\]\.stage\[1\]\.gear_radius = -0\.6\b"),
    ("zero module", variant("module = 0.016", "module = 0.0"), r"chain\[0\]\.stage\[1\]\.module = 0\b"),
    ("zero period", variant("period = 1.0", "period = 0.0"), r"storey\.period = 0\b"),
    ("negative period", variant("period = 1.0", "period = -1.5"), r"storey\.period = -1\.5\b"),
    ("period and stiffness", variant("period = 1.0", "period = 1.0\nstiffness = 3.9e6"), r"stiffness.*period"),
    (
        "gear radius equal to its pinion",
        variant("gear_radius = 0.6", "gear_radius = 0.16"),
        r"chain\[0\]\.stage\[1\]\.gear_radius = 0\.16 m: must be larger than its pinion_radius = 0\.16",
    ),
    (
        "gear radius smaller than its pinion",
        variant("gear_radius = 0.6", "gear_radius = 0.1"),
        r"chain\[0\]\.stage\[1\]\.gear_radius = 0\.1 m",
    ),
    ("nan storey mass", variant("mass = 100000.0", "mass = nan"), r"storey\.mass = nan"),
    ("inf period", variant("period = 1.0", "period = inf"), r"storey\.period = inf"),
    ("nan damping ratio", variant("damping_ratio = 0.02", "damping_ratio = nan"), r"storey\.damping_ratio = nan"),
    ("inf frame stiffness", variant("stiffness = 1.0e9", "stiffness = inf"), r"frame\.stiffness = inf"),
    ("-inf frame damping", variant("damping = 1.0e6", "damping = -inf"), r"frame\.damping = -inf"),
    (
        "nan flywheel mass",
        variant("flywheel_mass = 2525.0", "flywheel_mass = nan"),
        r"chain\[0\]\.stage\[0\]\.flywheel_mass = nan",
    ),
    ("inf shaft inertia", variant("shaft_inertia = 0.5", "shaft_inertia = inf"), r"chain\[0\]\.stage\[1\]\.shaft_inertia = inf"),
    ("unknown top-level key", variant('name = "two-stage"', 'name = "two-stage"\ncolour = "red"'), r"top level: unknown key 'colour'"),
    ("unknown storey key", variant("damping_ratio = 0.02", "damping_ratio = 0.02\nheight = 3.0"), r"\[storey\]: unknown key 'height'"),
    ("unknown frame key", variant("damping = 1.0e6", "damping = 1.0e6\ncolour = 1"), r"\[frame\]: unknown key 'colour'"),
    ("unknown chain key", variant('generator = "none"', 'generator = "none"\nratio = 3'), r"chain\[0\]: unknown key 'ratio'"),
    ("unknown stage key", variant("gear_radius = 0.6", "gear_radius = 0.6\ncolour = 1"), r"chain\[0\]\.stage\[1\]: unknown key 'colour'"),
    (
        "unknown material",
        variant("flywheel_mass = 1000.0", 'flywheel_thickness = 0.1\nmaterial = "wood"'),
        r"chain\[0\]\.stage\[1\]\.material = 'wood'",
    ),
    (
        "material and density",
        variant("flywheel_mass = 1000.0", 'flywheel_thickness = 0.1\nmaterial = "steel"\ndensity = 7850.0'),
        r"chain\[0\]\.stage\[1\]: .*material.*density",
    ),
    (
        "thickness without material",
        variant("flywheel_mass = 1000.0", "flywheel_thickness = 0.1"),
        r"chain\[0\]\.stage\[1\]: .*flywheel_thickness",
    ),
    (
        "flywheel mass and thickness",
        variant("flywheel_mass = 1000.0", 'flywheel_mass = 1000.0\nflywheel_thickness = 0.1\nmaterial = "steel"'),
        r"chain\[0\]\.stage\[1\]: .*flywheel_mass.*flywheel_thickness.*not both",
    ),
    (
        "neither flywheel mass nor thickness",
        variant("flywheel_mass = 1000.0\n", ""),
        r"chain\[0\]\.stage\[1\]: .*flywheel_mass.*flywheel_thickness.*not neither",
    ),
    (
        "pinion radius of no whole tooth count",
        variant("pinion_radius = 0.32", "pinion_radius = 0.33"),
        r"chain\[0\]\.stage\[0\]\.pinion_radius = 0\.33 m: gives 20\.6\d* teeth at module 0\.032",
    ),
    (
        "gear radius of no whole tooth count at the next module",
        variant("gear_radius = 0.8", "gear_radius = 0.81"),
        r"chain\[0\]\.stage\[0\]\.gear_radius = 0\.81 m: gives 101\.2\d* teeth at module 0\.016",
    ),
    (
        "pinion of too few teeth",
        variant("pinion_radius = 0.16", "pinion_radius = 0.08"),
        r"chain\[0\]\.stage\[1\]\.pinion_radius = 0\.08 m: gives 10 teeth .*at least 12",
    ),
    ("rigid frame with stiffness", rigid_with("stiffness = 1.0e9\n"), r"frame\.stiffness = 1000000000\.0: a rigid frame"),
    ("rigid frame with damping", rigid_with("damping = 1.0e6\n"), r"frame\.damping = 1000000\.0: a rigid frame"),
    ("flexible frame without stiffness", variant("stiffness = 1.0e9\n", ""), r"frame\.stiffness: missing"),
    ("flexible frame of zero stiffness", variant("stiffness = 1.0e9", "stiffness = 0.0"), r"frame\.stiffness = 0\b"),
    ("one-way clutch without sense", variant('clutch = "none"', 'clutch = "one-way"'), r"chain\[0\]\.sense: a one-way clutch needs"),
    (
        "sense on a clutch of none",
        variant('clutch = "none"', 'clutch = "none"\nsense = "positive"'),
        r"chain\[0\]\.sense = 'positive': only a one-way clutch",
    ),
    ("bad frame kind", variant('kind = "flexible"', 'kind = "soft"'), r"frame\.kind = 'soft'"),
    ("bad clutch", variant('clutch = "none"', 'clutch = "two-way"'), r"chain\[0\]\.clutch = 'two-way'"),
    (
        "bad sense",
        variant('clutch = "none"', 'clutch = "one-way"\nsense = "sideways"'),
        r"chain\[0\]\.sense = 'sideways'",
    ),
    ("bad generator", variant('generator = "none"', 'generator = "sometimes"'), r"chain\[0\]\.generator = 'sometimes'"),
    (
        "pressure angle out of range",
        variant("pressure_angle_deg = 20.0", "pressure_angle_deg = 45.0"),
        r"chain\[0\]\.stage\[0\]\.pressure_angle_deg = 45\b",
    ),
    ("bad name", variant('name = "two-stage"', 'name = "two stage"'), r"name = 'two stage'"),
    ("invalid TOML", variant("mass = 100000.0", "mass = 100 000"), r"not valid TOML"),
    ("duplicate chain names", VALID + "\n" + chain_block("front", "none", None), r"chain\.name: .*'front', 'front'"),
]


@pytest.mark.parametrize("text, pattern", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_hardware_raises_one_line_input_error_naming_field_and_value(text, pattern):
    with pytest.raises(InputError, match=pattern) as error:
        parse_hardware(text, source="device.toml")
    assert str(error.value).startswith("device.toml: ")
    assert_one_line_error(error)


def test_bad_hardware_file_message_names_the_file_and_the_field(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(variant("mass = 100000.0", "mass = -5.0"), encoding="utf-8")
    with pytest.raises(InputError, match=re.escape(f"{path}: storey.mass = -5")) as error:
        load_hardware(path)
    assert_one_line_error(error)


def test_missing_hardware_file_raises_one_line_input_error_naming_it(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(InputError, match=re.escape(str(path)) + ": cannot read") as error:
        load_hardware(path)
    assert_one_line_error(error)


def test_directly_built_rigid_frame_with_stiffness_is_refused():
    from inerter.hardware.description import Frame

    with pytest.raises(InputError, match="rigid") as error:
        Frame(FrameKind.RIGID, stiffness=1.0e9)
    assert_one_line_error(error)


def test_material_given_as_an_array_raises_input_error():
    text = variant("flywheel_mass = 1000.0", 'flywheel_thickness = 0.1\nmaterial = ["steel"]')
    with pytest.raises(InputError, match=r"chain\[0\]\.stage\[1\]\.material"):
        parse_hardware(text)


def test_integer_too_large_for_a_float_raises_input_error():
    text = variant("mass = 100000.0", "mass = 1" + "0" * 400)
    with pytest.raises(InputError, match=r"storey\.mass"):
        parse_hardware(text)


# ----------------------------------------------------------------------- ratchets

def _pair_text(extra: str) -> str:
    from inerter.hardware.design import design
    from inerter.hardware.files import to_toml

    text = to_toml(design(1.0, 1.0, pair=True))
    return text.replace('sense = "positive"\n', 'sense = "positive"\n' + extra, 1)


def test_ratchet_teeth_round_trip_through_toml():
    from inerter.hardware.files import parse_hardware, to_toml

    hardware = parse_hardware(_pair_text("ratchet_teeth = 36\n"))
    assert hardware.chains[0].ratchet_teeth == 36 and hardware.chains[1].ratchet_teeth is None
    assert parse_hardware(to_toml(hardware)) == hardware


@pytest.mark.parametrize("value", ["1", "0", "2.5", "true", '"many"'])
def test_ratchet_teeth_must_be_a_whole_number_of_at_least_two(value):
    from inerter.hardware.files import parse_hardware

    with pytest.raises(InputError, match=r"chain\[0\]\.ratchet_teeth = .*allowed a whole number >= 2"):
        parse_hardware(_pair_text(f"ratchet_teeth = {value}\n"))


def test_ratchet_teeth_need_a_one_way_clutch():
    from inerter.hardware.design import design
    from inerter.hardware.files import parse_hardware, to_toml

    text = to_toml(design(1.0, 1.0)).replace('clutch = "none"\n', 'clutch = "none"\nratchet_teeth = 24\n')
    with pytest.raises(InputError, match="only a one-way clutch has teeth"):
        parse_hardware(text)

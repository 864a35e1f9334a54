"""Gear-contact and support loads against independent mechanics."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from conftest import MODELS
from inerter.cli.main import main
from inerter.hardware.design import design
from inerter.errors import InputError, NumericalError
from inerter.io.tables import read_table
from inerter.hardware.description import ClutchKind, GearMaterial, Hardware
from inerter.hardware.files import load_hardware
from inerter.analysis.loads import compute_loads, simulate_loads
from inerter.multibody.mjcf import ClutchModel, GearMesh, Idealisation, choose_settings, mesh_modes
from inerter.motions.pulses import RickerPulse, SinePulse
from inerter.multibody.engine import Multibody
from inerter.reduced.simulate import simulate_reduced

G = 9.80665
RICKER = RickerPulse(3.0, 0.5, 0.8)
FIG4 = SinePulse(0.5 * G, 0.5)


def _run(hardware, motion=RICKER, *, duration=2.5, gear_mesh=GearMesh.RIGID, idealisation=Idealisation.HARDWARE,
         settings=None):
    settings = settings or choose_settings(hardware, max_step=motion.max_step, gear_mesh=gear_mesh)
    body = Multibody.build(hardware, settings, idealisation, gear_mesh=gear_mesh)
    response = body.simulate(motion, duration=duration)
    return body, compute_loads(body, response)


def _stage_balance(hardware: Hardware, loads) -> float:
    """Largest |I alpha - (torque in - torque out - generator)| per stage, over the peak
    input torque of that stage, every stage of every chain (forward senses)."""
    extra = loads.response
    worst = 0.0
    meshes = {m.name: m for m in loads.meshes}
    for chain in hardware.chains:
        one_way = chain.clutch is ClutchKind.ONE_WAY
        for j, stage in enumerate(chain.stages):
            s = 1.0 if j % 2 == 0 else -1.0
            alpha = s * extra[f"{chain.name}_alpha{j + 1}"]
            omega = s * extra[f"{chain.name}_omega{j + 1}"]
            w_in = meshes[f"{chain.name}_mesh{j + 1}"].tangential
            out = meshes[f"{chain.name}_mesh{j + 2}"].tangential * stage.gear_radius if j + 1 < len(chain.stages) else 0.0
            key = f"{chain.name}_generator_on"
            on = extra[key] if key in extra else np.zeros_like(alpha)
            braking = stage.generator_damping * omega * on
            inertia = stage.shaft_total_inertia
            torque_in = w_in * stage.pinion_radius
            if j == 0 and one_way:
                # the pinion on its own hinge, and the clutch between it and gearwheel 1
                sense = 1.0 if chain.sense.value == "positive" else -1.0
                clutch = sense * extra[f"{chain.name}_clutch_torque"]
                pinion_alpha = extra[f"{chain.name}_pinion_alpha"]
                residual = stage.pinion_inertia * pinion_alpha - (torque_in - clutch)
                worst = max(worst, np.max(np.abs(residual)) / np.max(np.abs(torque_in)))
                inertia -= stage.pinion_inertia
                torque_in = clutch
            residual = inertia * alpha - (torque_in - out - braking)
            worst = max(worst, np.max(np.abs(residual)) / np.max(np.abs(torque_in)))
    return worst


@pytest.mark.parametrize("gear_mesh", list(GearMesh), ids=lambda g: g.value)
@pytest.mark.parametrize("model", ["fig4-single", "fig4-pair-idle", "fig8-single-lambda0p02"])
def test_each_stage_inertia_times_angular_acceleration_equals_its_torque_difference(model, gear_mesh):
    hardware = load_hardware(MODELS / model / f"{model}.toml")
    _, loads = _run(hardware, FIG4 if "pair" in model else RICKER, gear_mesh=gear_mesh)
    assert _stage_balance(hardware, loads) < 1e-6


def test_rigid_chain_rack_force_is_sigma_m_times_relative_acceleration_eq24():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    _, loads = _run(hardware, idealisation=Idealisation.PAPER)
    rack = loads.meshes[0].tangential
    eq24 = hardware.sigma * hardware.storey.mass * loads.response.a
    assert np.max(np.abs(rack - eq24)) / np.max(np.abs(rack)) < 2e-6


def test_rigid_chain_rack_force_approaches_eq24_as_the_timestep_halves():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    settings = choose_settings(hardware)
    errors = []
    for s in (settings, settings.halved()):
        _, loads = _run(hardware, idealisation=Idealisation.PAPER, settings=s)
        r = loads.response
        rack = loads.meshes[0].tangential[1:]  # t = 0 is at MuJoCo's solver floor
        errors.append(np.max(np.abs(rack - hardware.rotational_mass * r.a[1:])) / np.max(np.abs(rack)))
    assert errors[1] < 0.6 * errors[0]


def test_rigid_chain_rack_force_equals_the_reduced_models_frame_force():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    _, loads = _run(hardware, idealisation=Idealisation.PAPER)
    reduced = simulate_reduced(hardware, RICKER, duration=2.5, dt=float(loads.response.t[1]))
    rack = loads.meshes[0].tangential
    n = min(len(rack), len(reduced.t))
    assert np.max(np.abs(rack[:n] - reduced.frame_force[:n])) / np.max(np.abs(reduced.frame_force)) < 1e-5


@pytest.mark.parametrize("gear_mesh", list(GearMesh), ids=lambda g: g.value)
def test_flexible_frame_force_from_the_bearings_equals_kf_uf_plus_cf_uf_rate(gear_mesh):
    hardware = load_hardware(MODELS / "fig8-single-lambda0p02" / "fig8-single-lambda0p02.toml")
    body, loads = _run(hardware, gear_mesh=gear_mesh)
    extra = loads.response
    spring = hardware.frame.stiffness * extra["uf"] + hardware.frame.damping * extra["uf_rate"]
    frame_mass = float(body.model.body("frame").mass[0])
    frame_acc = loads.response.ag + extra["uf_acc"]
    # the frame's own equation: m_f a_f = (what the bearings put on it) - (kf uf + cf uf')
    assert np.max(np.abs(loads.frame_load - frame_mass * frame_acc - spring)) / np.max(np.abs(spring)) < 1e-6
    assert np.array_equal(loads.support_force, extra["support_force"])


def test_massless_shafts_carry_the_normal_tooth_force_in_their_bearings():
    # The last shaft has one mesh: with negligible translational mass its bearings hold
    # exactly that mesh's force, tangential and radial, i.e. the normal force W_t / cos phi.
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    _, loads = _run(hardware, idealisation=Idealisation.PAPER)
    last, mesh = loads.shafts[-1], loads.meshes[-1]
    reaction = np.hypot(last.reaction_x, last.reaction_z)
    peak = np.max(mesh.normal)
    assert np.max(np.abs(reaction - mesh.normal)) / peak < 1e-5
    assert np.max(mesh.radial) == pytest.approx(np.max(np.abs(mesh.tangential)) * math.tan(math.radians(20.0)))


def test_rigid_frame_carries_the_rack_force_less_the_inertia_force_of_the_shafts():
    # The shafts' bearings push the frame with the rack force, less what it takes to
    # shake the shafts' real masses with the ground.
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    body, loads = _run(hardware)
    shafts_mass = sum(s.pinion_mass + s.wheel_mass for s in hardware.chains[0].stages)
    expected = loads.meshes[0].tangential - shafts_mass * loads.response.ag
    assert np.max(np.abs(loads.frame_load - expected)) / np.max(np.abs(expected)) < 1e-6


def test_first_shaft_torque_of_a_pair_is_the_torque_its_clutch_transmits():
    hardware = load_hardware(MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml")
    _, loads = _run(hardware, FIG4)
    clutch = {c.name: c.torque for c in loads.clutches}
    assert np.all(clutch["front_clutch"] >= 0.0) and np.all(clutch["back_clutch"] >= 0.0)
    front = next(s for s in loads.shafts if s.name == "front_shaft1")
    np.testing.assert_array_equal(front.torque, clutch["front_clutch"])
    # a one-way chain loads one flank only; a chain without clutch both
    assert not any(m.reversing for m in loads.meshes)
    _, single = _run(load_hardware(MODELS / "fig4-single" / "fig4-single.toml"))
    assert all(m.reversing for m in single.meshes)


def test_compliant_meshes_approach_rigid_ones_as_the_mesh_stiffness_grows():
    base = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    _, rigid = _run(base)
    differences = []
    for factor in (1.0, 16.0):
        _, compliant = _run(base.with_mesh_stiffness_scaled(factor), gear_mesh=GearMesh.COMPLIANT)
        w0 = rigid.meshes[-1].tangential
        w = np.interp(rigid.response.t, compliant.response.t, compliant.meshes[-1].tangential)  # finer grid
        differences.append(np.max(np.abs(w - w0)) / np.max(np.abs(w0)))
    assert differences[0] > 1e-4  # compliance is there
    assert differences[1] < 0.5 * differences[0]


def test_mesh_stiffness_is_c_gamma_times_face_width_and_vibrates_at_hundreds_of_hertz():
    hardware = load_hardware(MODELS / "fig4-single" / "fig4-single.toml")
    modes = {m.name: m for m in mesh_modes(hardware)}
    assert modes["chain_mesh1"].stiffness == pytest.approx(2.0e10 * hardware.chains[0].stages[0].face_width)
    assert 1e-3 < modes["chain_mesh1"].period < 1e-2  # hundreds of Hz, far above T0 = 1 s


def test_compliant_meshes_refused_on_a_massless_flexible_frame():
    hardware = load_hardware(MODELS / "fig8-single-lambda0p02" / "fig8-single-lambda0p02.toml")
    with pytest.raises(InputError, match="idealisation 'hardware'"):
        simulate_loads(hardware, RICKER, gear_mesh=GearMesh.COMPLIANT, idealisation=Idealisation.PAPER)


def test_safety_factors_are_allowables_over_peak_stresses():
    hardware = dataclasses.replace(load_hardware(MODELS / "fig4-single" / "fig4-single.toml"),
                                   gear_material=GearMaterial(allowable_bending_stress=200e6,
                                                              allowable_contact_stress=866e6))
    _, loads = _run(hardware)
    peaks = loads.peaks()["meshes"]["chain_mesh2"]
    worst = max(peaks["driver_bending [Pa]"], peaks["driven_bending [Pa]"])
    assert peaks["bending_safety [-]"] == pytest.approx(200e6 / worst)
    assert peaks["contact_safety [-]"] == pytest.approx(866e6 / peaks["contact [Pa]"])
    # the 20-tooth pinion (Y = 0.322) is weaker than its gear
    assert peaks["driven_bending [Pa]"] > peaks["driver_bending [Pa]"]


def test_loads_command_prints_a_table_and_writes_json_and_csv(tmp_path, capsys):
    out, csv = tmp_path / "loads.json", tmp_path / "h.csv"
    code = main(["loads", str(MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml"), "--motion", "sine:ap=0.5g,Tp=0.5", "--duration", "2",
                 "-o", str(out), "--csv", str(csv)])
    assert code == 0
    text = capsys.readouterr().out
    assert "front_mesh1" in text and "back_clutch" in text and "frame load" in text
    peaks = json.loads(out.read_text())
    assert set(peaks["meshes"]) == {"front_mesh1", "front_mesh2", "back_mesh1", "back_mesh2"}
    table = read_table(csv)  # the project's CSV convention: units in the line above the names
    assert list(table.columns)[0] == "t" and table.units["t"] == "s"
    assert table.units["front_mesh1_tangential"] == "N" and table.units["front_shaft1_torque"] == "N m"


def test_loads_command_refuses_a_pressure_angle_without_lewis_factors(tmp_path, capsys):
    text = (MODELS / "fig4-single" / "fig4-single.toml").read_text().replace("pressure_angle_deg = 20.0", "pressure_angle_deg = 25.0")
    path = tmp_path / "p25.toml"
    path.write_text(text)
    out = tmp_path / "loads.json"
    code = main(["loads", str(path), "--motion", "sine:ap=0.5g,Tp=0.5", "--duration", "1", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "pressure_angle_deg = 25" in err and err.count("\n") == 1
    assert not out.exists()
    assert main(["loads", str(path), "--motion", "sine:ap=0.5g,Tp=0.5", "--duration", "1", "--no-stresses"]) == 0


def test_loads_of_hardware_without_chains_is_an_error():
    hardware = design(1.0, 0.0)
    with pytest.raises(InputError, match="no chain"):
        simulate_loads(hardware, RICKER)


def test_tooth_force_at_each_mesh_is_the_downstream_rotational_mass_times_u_acc_over_its_pitch_speed():
    # Power balance of a rigid chain: W_j (rho_j theta_j') = (sum_{k>=j} I_k theta_k'^2 / u'^2) u'' u'.
    hardware = design(1.0, 1.0, stages=3, name="three-stages")
    _, loads = _run(hardware, idealisation=Idealisation.PAPER)
    chain = hardware.chains[0]
    speeds = chain.shaft_speed_ratios
    inertia = np.array([s.shaft_total_inertia for s in chain.stages])
    for j, (stage, mesh) in enumerate(zip(chain.stages, loads.meshes)):
        downstream = float(np.sum(inertia[j:] * speeds[j:] ** 2))
        expected = downstream * loads.response.a / (stage.pinion_radius * speeds[j])
        assert np.max(np.abs(mesh.tangential - expected)) / np.max(np.abs(expected)) < 1e-5, mesh.name


def test_designed_meshes_carry_at_most_m_r_times_the_racks_acceleration_on_the_frame_over_pitch_speed():
    # design() sizes mesh j for M_R a / v_j. On a flexible frame the chain follows the rack
    # relative to the frame, u - uf, so the bound holds with a = u'' - uf'' (not u'': the
    # frame's vibration adds to it), real masses included.
    hardware = design(1.0, 1.0, stages=3, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, name="study")
    _, loads = _run(hardware, RickerPulse(0.5 * G, 0.5, 1.0), duration=3.0)
    chain = hardware.chains[0]
    relative = loads.response.a - loads.response["uf_acc"]
    for stage, speed, mesh in zip(chain.stages, chain.shaft_speed_ratios, loads.meshes):
        bound = hardware.rotational_mass * np.max(np.abs(relative)) / (stage.pinion_radius * speed)
        assert np.max(np.abs(mesh.tangential)) <= bound * (1 + 1e-6), mesh.name
    assert np.max(np.abs(loads.meshes[0].tangential)) > hardware.rotational_mass * np.max(np.abs(loads.response.a))


def test_loads_command_sets_rigid_beside_compliant_meshes(tmp_path, capsys):
    out = tmp_path / "both.json"
    plot = tmp_path / "teeth.png"
    code = main(["loads", str(MODELS / "fig4-single" / "fig4-single.toml"), "--motion", "ricker:ap=0.3g,Tp=0.5,t0=1", "--duration", "2",
                 "--meshes", "both", "-o", str(out), "--plot", str(plot)])
    assert code == 0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    assert "| chain_mesh1 |" in text and "compliant / rigid" in text
    peaks = json.loads(out.read_text())
    rigid, compliant = (peaks[k]["meshes"]["chain_mesh2"]["tangential [N]"] for k in ("rigid", "compliant"))
    assert compliant == pytest.approx(rigid, rel=0.05) and compliant != rigid
    assert "rigid meshes" in peaks["rigid"]["model"] and "compliant meshes" in peaks["compliant"]["model"]


def test_loads_command_refuses_csv_for_both_kinds_of_mesh(tmp_path, capsys):
    csv = tmp_path / "h.csv"
    code = main(["loads", str(MODELS / "fig4-single" / "fig4-single.toml"), "--motion", "sine:ap=0.5g,Tp=0.5", "--meshes", "both",
                 "--csv", str(csv)])
    assert code == 2 and "--csv" in capsys.readouterr().err and not csv.exists()


def test_compliant_meshes_with_a_coarse_timestep_are_an_error_with_advice(capsys):
    code = main(["loads", str(MODELS / "fig4-single" / "fig4-single.toml"), "--motion", "sine:ap=0.5g,Tp=0.5", "--meshes", "compliant",
                 "--timestep", "0.0005"])
    err = capsys.readouterr().err
    assert code == 1 and "fastest mesh vibration" in err and "lower the timestep" in err


def test_flexible_frame_rack_force_is_m_r_times_the_racks_acceleration_on_the_frame_eq35():
    # F1 = M_R (u'' - uf''). What is left is the mesh constraint's impedance d: MuJoCo caps
    # it at 0.9999, and the residual scales with 1 - d (not with the step).
    hardware = load_hardware(MODELS / "fig8-single-lambda0p02" / "fig8-single-lambda0p02.toml")
    settings = choose_settings(hardware)
    errors = []
    for d in (settings.solimp[0], 0.999):
        solimp = (d, d) + tuple(settings.solimp[2:])
        _, loads = _run(hardware, idealisation=Idealisation.PAPER, settings=dataclasses.replace(settings, solimp=solimp))
        r = loads.response
        rack = loads.meshes[0].tangential
        eq35 = hardware.rotational_mass * (r.a - r["uf_acc"])
        errors.append(np.max(np.abs(rack - eq35)) / np.max(np.abs(rack)))
    assert errors[0] < 1e-4
    assert errors[1] == pytest.approx(10.0 * errors[0], rel=0.05)


@pytest.mark.slow  # over 5 s on a quiet 2-core machine (measured with --durations)
def test_an_idle_generator_switching_on_rings_the_compliant_meshes_and_the_ringing_converges_in_the_step():
    # The braked three-stage pair of the README's study at T0/Tp = 1: a generator's torque
    # step rings the last mesh of the back chain to 1.5 times its rigid peak.
    hardware = design(1.0, 1.0, stages=3, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01, pair=True,
                      generator="idle", name="study-pair")
    motion = RickerPulse(0.5 * G, 1.0, 2.0)
    _, rigid = _run(hardware, motion, duration=2.5)
    settings = choose_settings(hardware, max_step=motion.max_step, gear_mesh=GearMesh.COMPLIANT)
    peaks = []
    for s in (settings, settings.halved()):
        _, compliant = _run(hardware, motion, duration=2.5, gear_mesh=GearMesh.COMPLIANT, settings=s)
        peaks.append(max(np.max(np.abs(m.tangential)) for m in compliant.meshes if m.name == "back_mesh3"))
    rigid_peak = max(np.max(np.abs(m.tangential)) for m in rigid.meshes if m.name == "back_mesh3")
    assert peaks[0] > 1.3 * rigid_peak
    assert abs(peaks[1] - peaks[0]) < 0.02 * peaks[1]


PAIR = MODELS / "fig4-pair-idle" / "fig4-pair-idle.toml"


def test_refined_loads_settle_below_the_tolerance_and_report_each_peaks_change_from_the_coarser_run():
    hardware = load_hardware(PAIR)
    loads = simulate_loads(hardware, RICKER, duration=1.5, tolerance=0.01)
    assert len(loads.timesteps) >= 2 and max(loads.errors.values()) < 0.01
    assert set(loads.errors) == set(loads.peak_values())
    # the errors are the change from single runs at the last two steps, on the same samples
    settings = choose_settings(hardware, max_step=RICKER.max_step)
    dt = float(loads.response.t[1] - loads.response.t[0])
    single = [simulate_loads(hardware, RICKER, duration=1.5, dt=dt, tolerance=None,
                             settings=dataclasses.replace(settings, timestep=h, solref=(2.0 * h, 1.0)))
              for h in loads.timesteps[-2:]]
    assert single[1].peak_values() == loads.peak_values()
    for key, error in loads.errors.items():
        coarse, fine = single[0].peak_values()[key], single[1].peak_values()[key]
        assert error == pytest.approx(abs(fine - coarse) / abs(fine), rel=1e-12, abs=1e-15), key


@pytest.mark.parametrize("clutch", list(ClutchModel), ids=lambda c: c.value)
def test_the_reported_error_of_a_refined_peak_bounds_its_distance_from_a_run_at_a_quarter_of_the_step(clutch):
    # The viscous clutches' slip makes the peaks first order in h: p(h) = p + c h, so the
    # change from 2h to h (the error reported) is the error of p(h), and a run at h/4 lies
    # within it (3/4 of it for an exactly first-order peak). With the locks every change is
    # below 1e-3, but what is left is the timing of the switches (engagements decided at
    # step ends: O(h), its coefficient depending on where the event falls in a step), so
    # the change need not bound the distance (front chain: 7.9e-4 reported, 2.0e-3 from
    # h/4, measured); every peak is still within the tolerance of the run at h/4.
    hardware = load_hardware(PAIR)
    settings = choose_settings(hardware, max_step=RICKER.max_step, clutch=clutch)
    loads = simulate_loads(hardware, RICKER, duration=1.5, tolerance=0.01, settings=settings)
    h = loads.timesteps[-1]
    finer = simulate_loads(hardware, RICKER, duration=1.5, dt=float(loads.response.t[1] - loads.response.t[0]),
                           tolerance=None, settings=dataclasses.replace(settings, timestep=h / 4, solref=(h / 2, 1.0)))
    if clutch is ClutchModel.LOCK:
        assert max(loads.errors.values()) < 1e-3
        for key, value in loads.peak_values().items():
            assert abs(value - finer.peak_values()[key]) < 0.01 * abs(finer.peak_values()[key]), key
        return
    checked = 0
    for key, error in loads.errors.items():
        if error > 1e-3:  # the peaks that moved measurably
            checked += 1
            distance = abs(loads.peak_values()[key] - finer.peak_values()[key]) / finer.peak_values()[key]
            assert distance <= 1.05 * error, key
    assert checked >= 4


def test_loads_whose_peaks_do_not_settle_are_an_error_naming_the_peak():
    with pytest.raises(NumericalError, match=r"the peak \S+ (tangential|torque|bearing).* still changes by .*halvings"
                                             r" \(`max_halvings=3`, each doubling the cost\), or a larger `tolerance`$") as error:
        simulate_loads(load_hardware(PAIR), RICKER, duration=1.0, tolerance=1e-9, max_halvings=1)
    assert "--" not in str(error.value)  # the library's advice names its keyword arguments, never a flag


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.1, math.nan, math.inf])
def test_loads_refuse_a_tolerance_outside_zero_to_one(bad):
    with pytest.raises(InputError, match="tolerance"):
        simulate_loads(load_hardware(PAIR), RICKER, duration=1.0, tolerance=bad)


def test_loads_command_reports_the_discretisation_error_of_every_peak(tmp_path, capsys):
    out = tmp_path / "loads.json"
    code = main(["loads", str(PAIR), "--motion", "ricker:ap=3,Tp=0.5,t0=0.8", "--duration", "1.5", "-o", str(out)])
    assert code == 0
    captured = capsys.readouterr()
    assert "err %" in captured.out and "discretisation: runs at h = " in captured.out
    assert "largest change of a peak" in captured.err  # one line per run of the refinement
    document = json.loads(out.read_text())["discretisation"]
    assert len(document["timesteps [s]"]) >= 2 and max(document["errors [-]"].values()) < 0.01


def test_load_histories_read_back_to_the_bit_with_units_and_descriptions(tmp_path):
    from inerter.analysis.loads import read_load_channels

    _, loads = _run(load_hardware(MODELS / "fig4-single" / "fig4-single.toml"), duration=1.0)
    loads.to_csv(tmp_path / "loads.csv")
    back = read_load_channels(tmp_path / "loads.csv")
    assert [c.name for c in back] == [c.name for c in loads.channels] and back[0].name == "t"
    for mine, read in zip(loads.channels, back):
        assert (read.unit, read.description) == (mine.unit, mine.description) and read.description
        assert read.values.tobytes() == np.asarray(mine.values, dtype=float).tobytes(), mine.name
    assert {c.unit for c in back} == {"s", "N", "N m", "Pa"}


def test_a_mesh_with_backlash_has_its_impacts_as_a_row_of_their_own_which_governs_its_tooth_load():
    import dataclasses as _dc

    from inerter.analysis.loads import impact_force, simulate_loads
    from inerter.hardware.files import load_hardware as _load
    from inerter.motions.pulses import RickerPulse as _Ricker

    tangential = np.array([0.0, 0.0, 5.0, 9.0, 7.0, 3.0, 0.0, -4.0, -8.0, -6.0])
    contact = np.array([0, 0, 1, 1, 1, 1, 0, -1, -1, -1])
    assert list(impact_force(tangential, contact)) == [0, 0, 5, 9, 0, 0, 0, -4, -8, 0]  # closure to first crest
    hardware = _load("models/fig4-single/fig4-single.toml")
    chain = hardware.chains[0]
    hardware = _dc.replace(hardware, chains=(_dc.replace(chain, stages=(_dc.replace(chain.stages[0], backlash=5e-4),
                                                                         chain.stages[1])),))
    loads = simulate_loads(hardware, _Ricker(0.3 * G, 0.5, 1.0), duration=1.5, tolerance=None)
    peaks = loads.peaks()["meshes"]
    assert "chain_mesh1_impact" in peaks and "chain_mesh2_impact" not in peaks
    ideal = simulate_loads(_load("models/fig4-single/fig4-single.toml"), _Ricker(0.3 * G, 0.5, 1.0), duration=1.5,
                           tolerance=None).peaks()["meshes"]["chain_mesh1"]["tangential [N]"]
    impact = peaks["chain_mesh1_impact"]["tangential [N]"]
    assert impact == peaks["chain_mesh1"]["tangential [N]"] > 2 * ideal  # the impact governs, far above the ideal

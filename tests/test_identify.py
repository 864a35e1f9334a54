"""Tests of inerter.identify: the rig model against the independent piecewise solution and
the closed forms, and the fit's estimates and intervals on multibody rig runs."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import with_stages

from inerter.cli.main import main
from inerter.errors import InputError
from inerter.hardware.files import load_hardware
from inerter.identify import PARAMETERS, RigModel, RigRun, identify, rig_model_force
from inerter.motions.strokes import SineStroke, SweptStroke
from inerter.rig import piecewise_rig_force, rig_test

SINGLE = "models/fig4-single/fig4-single.toml"
GAP = 1e-3  # the rack mesh's play [m]
# the first shaft's bearing drag [N m]: 500 kN at the rack, 1e-3 of the larger run's RMS force,
# where 1 % noise on the force leaves it a standard error of 2 %
DRAG = 160_000.0
NAMES = [p[0] for p in PARAMETERS]


def _hardware(**first_stage):
    return with_stages(load_hardware(SINGLE), dict(backlash=GAP, **first_stage))


def _sweep(model: RigModel, X: float) -> SweptStroke:
    """A stroke through the series resonance: 0.3 to 1.5 times it, 10 cycles."""
    f = model.series_frequency
    return SweptStroke(X, 0.3 * f, cycles=10, end_frequency=1.5 * f)


def _samples(model: RigModel) -> float:
    return 1.0 / (20.0 * model.series_frequency)  # the rig's sampling: 20 per period of the series resonance


def _model_runs(model: RigModel) -> list[RigRun]:
    """`model`'s own noiseless runs through `_sweep` at X / gap = 5 and 15."""
    runs = []
    for X in (5 * GAP, 15 * GAP):
        stroke = _sweep(model, X)
        t = np.arange(int(stroke.duration / _samples(model))) * _samples(model)
        x = stroke.motion(t)[0]
        runs.append(RigRun(t, x, rig_model_force(model, RigRun(t, x, np.zeros_like(t)))))
    return runs


# where the fits start: every parameter 20-100 % off
GUESS_FACTORS = np.array([1.2, 0.8, 1.5, 0.7, 2.0])


def test_the_rig_model_from_hardware_is_the_chains_rotational_mass_play_and_reflected_drag():
    hardware = _hardware(bearing_drag=DRAG)
    model = RigModel.from_hardware(hardware)
    chain = hardware.chains[0]
    assert model.inertance == pytest.approx(chain.rotational_mass, rel=1e-12)
    assert model.backlash == GAP
    assert model.friction == pytest.approx(chain.reflected_drag, rel=1e-12)
    assert model.stiffness > 0.0 and 0.0 < model.damping_ratio < 1.0


def test_the_rig_models_force_with_play_is_the_independent_piecewise_solution():
    hardware = _hardware()
    model = RigModel.from_hardware(hardware)
    stroke = SineStroke(5 * GAP, 0.5 * model.series_frequency, cycles=4)
    t = np.arange(int(stroke.duration / _samples(model))) * _samples(model)
    x = stroke.motion(t)[0]
    reference = piecewise_rig_force(hardware, stroke, t)
    force = rig_model_force(model, RigRun(t, x, reference))
    # the spline through the samples is the only approximation: 40 samples per resonance period
    assert np.max(np.abs(force - reference)) < 2e-3 * np.max(np.abs(reference))


def test_a_stiff_contact_without_play_or_friction_gives_the_inertance_times_the_strokes_acceleration():
    # series resonance 1.6 kHz, damping ratio 0.5: at 2 Hz the contact's compliance shifts F by
    # (2 / 1600)^2 = 1.6e-6, and the spline's x'' departs from the stroke's by about 3e-5
    model = RigModel(1000.0, 1e11, 1e7, 0.0, 0.0)
    stroke = SineStroke(0.01, 2.0, cycles=3)
    t = np.arange(2001) * stroke.duration / 2000
    x, _, a = stroke.motion(t)
    force = rig_model_force(model, RigRun(t, x, model.inertance * a))
    assert np.max(np.abs(force - model.inertance * a)) < 1e-4 * np.max(np.abs(model.inertance * a))


def test_the_fit_returns_the_model_that_made_a_noiseless_force():
    truth = RigModel.from_hardware(_hardware(bearing_drag=DRAG))
    result = identify(_model_runs(truth), RigModel(*(truth.vector() * GUESS_FACTORS)))
    # to the fit's stopping tolerance (1e-8 in the scaled parameters), where the friction's
    # residuals are flattest: measured 2e-6
    assert np.max(np.abs(result.estimate.vector() / truth.vector() - 1.0)) < 1e-5
    assert all(result.identified(name) for name in NAMES)


@pytest.fixture(scope="module")
def multibody_runs():
    """Two multibody rig runs of Fig. 4's chain with 1 mm of play in its rack mesh and
    bearing drag, through the series resonance, at X / gap = 5 and 15."""
    hardware = _hardware(bearing_drag=DRAG)
    truth = RigModel.from_hardware(hardware)
    step = 1.0 / (800.0 * truth.series_frequency)  # MuJoCo's: 800 per period of the series resonance
    runs = [RigRun.from_test(rig_test(hardware, _sweep(truth, X), engine="mujoco", dt=_samples(truth), timestep=step))
            for X in (5 * GAP, 15 * GAP)]
    return truth, runs


def test_the_rig_model_follows_the_multibody_rig_to_4e_4_of_the_peak_force(multibody_runs):
    # the cubic spline through 20 samples per period is most of it (9e-7 at 40 and MuJoCo's
    # 4000 steps per period of the stroke)
    truth, runs = multibody_runs
    for run in runs:
        assert np.max(np.abs(rig_model_force(truth, run) - run.force)) < 4e-4 * np.max(np.abs(run.force))


@pytest.mark.slow
def test_on_multibody_rig_runs_with_1_percent_noise_the_95_percent_intervals_hold_the_truth_90_times_in_100(
        multibody_runs):
    truth, runs = multibody_runs
    clean = identify(runs, RigModel(*(truth.vector() * GUESS_FACTORS)))  # the noisy fits start where this ends
    rng = np.random.default_rng(20261221)
    inside = np.zeros(len(NAMES), dtype=int)
    errors = []
    for seed in range(100):
        noisy = [dataclasses.replace(r, force=r.force + rng.normal(0.0, 0.01 * np.sqrt(np.mean(r.force**2)),
                                                                  r.force.shape)) for r in runs]
        result = identify(noisy, clean.estimate, windows=(), jobs=1)  # one thread: the suite runs beside it
        for i, name in enumerate(NAMES):
            low, high = result.interval(name)
            inside[i] += low <= truth.vector()[i] <= high
        errors.append(np.abs(result.estimate.vector() / truth.vector() - 1.0))
    median = np.median(errors, axis=0)
    print(dict(zip(NAMES, inside)), dict(zip(NAMES, median)))
    assert np.all(inside >= 90), dict(zip(NAMES, inside))
    assert np.all(median < 0.02), dict(zip(NAMES, median))


def test_a_run_that_does_not_start_at_rest_is_refused_naming_it():
    t = np.arange(100) * 1e-3
    with pytest.raises(InputError, match="must start at rest"):
        RigRun(t, np.sin(10 * t), np.sin(10 * t), label="bench.csv")


def test_a_run_with_uneven_samples_is_refused():
    t = np.cumsum(np.r_[0.0, np.full(50, 1e-3), np.full(49, 2e-3)])
    with pytest.raises(InputError, match="uniform"):
        RigRun(t, np.sin(t) ** 2, np.sin(t) ** 2)


def test_an_unknown_fixed_parameter_is_refused_naming_the_allowed():
    truth = RigModel(1000.0, 1e8, 1e3, 1e-3, 1.0)
    t = np.arange(100) * 1e-3
    run = RigRun(t, np.sin(t) ** 2, np.sin(t) ** 2)
    with pytest.raises(InputError, match="allowed inertance, stiffness"):
        identify(run, truth, fixed=("mass",))


def test_a_bad_model_value_is_refused_naming_the_field():
    with pytest.raises(InputError, match=r"backlash \(g\) = -0.001 m"):
        RigModel(1000.0, 1e8, 1e3, -1e-3, 1.0)


def test_identify_command_reads_rig_csvs_and_prints_each_estimate_with_its_interval(tmp_path, capsys):
    hardware = tmp_path / "hw.toml"
    from inerter.hardware.files import to_toml

    hw = _hardware(bearing_drag=DRAG)
    hardware.write_text(to_toml(hw))
    truth = RigModel.from_hardware(hw)
    paths = []
    from inerter.io.tables import write_table

    for X, run in zip((5, 15), _model_runs(truth)):
        path = tmp_path / f"rig-{X}mm.csv"
        write_table(path, {"t": run.t, "x": run.x, "force": run.force}, {"t": "s", "x": "m", "force": "N"})
        paths.append(str(path))
    assert main(["identify", *paths, "--hardware", str(hardware), "-o", str(tmp_path / "fit.csv")]) == 0
    out = capsys.readouterr().out
    for name in NAMES:
        assert name in out
    assert "95 % interval" in out and (tmp_path / "fit.csv").is_file()
    with pytest.raises(SystemExit) as refused:
        main(["identify", paths[0], "--hardware", str(hardware), "--fix", "mass"])
    assert refused.value.code == 2

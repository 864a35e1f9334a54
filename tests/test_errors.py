"""Tests of inerter.errors: the checks that name the field, the value and what is allowed."""

from __future__ import annotations

import math

import pytest

from inerter.errors import InputError, check_finite, check_nonnegative, check_positive


@pytest.mark.parametrize("value, pattern", [
    ("3", "storey.mass = '3': expected a number"), (True, "expected a number"),
    (math.nan, "storey.mass = nan"), (math.inf, "storey.mass = inf"),
])
def test_check_finite_names_the_field_and_the_value(value, pattern):
    with pytest.raises(InputError, match=pattern):
        check_finite("storey.mass", value)


def test_positive_and_nonnegative_draw_the_line_at_zero():
    assert check_nonnegative("zeta", 0) == 0.0 and isinstance(check_positive("m", 2), float)
    with pytest.raises(InputError, match="m = 0"):
        check_positive("m", 0)
    with pytest.raises(InputError, match="zeta = -0.1"):
        check_nonnegative("zeta", -0.1)


def test_an_input_error_is_a_value_error_that_can_name_its_option():
    error = InputError("dt: too long", option="dt")
    assert isinstance(error, ValueError) and error.option == "dt" and str(error) == "dt: too long"


# ------------------------------------------------ library messages speak the library's terms

def _record(name: str, npts: int):
    import numpy as np

    from inerter.motions.records import Record

    return Record(name, 0.01, 0.1 * np.sin(np.linspace(0.0, 20.0, npts)))


def _sweep_study(tmp_path, **fields):
    study = tmp_path / "study.toml"
    fields = {"records": '["ricker:ap=0.5g,Tp=0.5,t0=1.5"]', "periods": "[0.5, 1.0]", "designs": '["bare"]', **fields}
    study.write_text("".join(f"{k} = {v}\n" for k, v in fields.items()))
    return study


def _library_calls():
    """(id, a call of a public function with a bad value, the exact message, the option)."""
    import numpy as np

    from inerter.analysis.loads import simulate_loads
    from inerter.analysis.spectra import parse_design, parse_periods, response_spectrum, rotd_spectrum
    from inerter.hardware.design import design
    from inerter.motions.specs import parse_motion
    from inerter.multibody.mjcf import GearMesh, timestep_rules
    from inerter.response import Engine

    ricker = parse_motion("ricker:ap=0.5g,Tp=0.5,t0=1.5")
    bare, pair = parse_design("bare"), parse_design("pair:sigma=1")
    h1, h2, short = _record("h1", 200), _record("h2", 200), _record("h3", 100)
    many = ",".join(["1"] * 10_001)
    return [
        ("design kind", lambda: parse_design("tmd:mu=1"),
         "design 'tmd:mu=1': unknown kind 'tmd'; allowed: bare, inerter, pair, damper, flexible, flexible-pair, "
         "maxwell", "design"),
        ("design key", lambda: parse_design("pair:x=1"),
         "design 'pair:x=1': unknown key 'x' for 'pair'; allowed: sigma", "design"),
        ("design number", lambda: parse_design("inerter:sigma=abc"),
         "design 'inerter:sigma=abc': sigma = 'abc': expected a number", "design"),
        ("design negative", lambda: parse_design("inerter:sigma=-1"),
         "design 'inerter:sigma=-1': sigma = -1: must be > 0", "design"),
        ("design missing", lambda: parse_design("flexible:sigma=1"),
         "design 'flexible:sigma=1': missing lambda (e.g. flexible:sigma=1,lambda=1,tau=1)", "design"),
        ("design zeta", lambda: parse_design("bare", zeta=-1.0), "zeta = -1: must be >= 0", "zeta"),
        ("periods form", lambda: parse_periods("0:1"),
         "periods '0:1': expected 'a:b:n' (n log-spaced periods) or 'T1,T2,...' in s", "periods"),
        ("periods n", lambda: parse_periods("1:2:0"), "periods '1:2:0': n = '0': expected a whole number >= 1",
         "periods"),
        ("periods n large", lambda: parse_periods("0.1:10:100000"),
         "periods '0.1:10:100000': n = 100000: allowed 1 to 10000 periods", "periods"),
        ("periods order", lambda: parse_periods("-1:2:5"), "periods '-1:2:5': expected 0 < a <= b", "periods"),
        ("periods negative", lambda: parse_periods("1,-2"), "periods '1,-2': period -2 s: periods must be > 0",
         "periods"),
        ("periods many", lambda: parse_periods(many), "periods: 10001 periods given: allowed 1 to 10000", "periods"),
        ("periods range", lambda: parse_periods("1e-300,1"),
         "periods '1e-300,1': period 1e-300 s: allowed 0.001 to 1000 s (the storey periods a hardware file may "
         "have)", "periods"),
        ("spectrum periods", lambda: response_spectrum(ricker, np.ones((1, 1)), designs=bare),
         "periods: expected a 1-D array of periods > 0 s", "periods"),
        ("spectrum no design", lambda: response_spectrum(ricker, [1.0]),
         "designs: none given; give at least one design family (e.g. parse_design('bare')) or `hardware`",
         "designs"),
        ("spectrum peaks", lambda: response_spectrum(ricker, [1.0], designs=bare, peaks="between"),
         "peaks 'between': allowed 'samples' (PEER's convention) or 'continuous'", "peaks"),
        ("spectrum mujoco damper",
         lambda: response_spectrum(ricker, [1.0], designs=parse_design("damper:zeta_d=0.1"), engine=Engine.MUJOCO),
         "designs 'damper:zeta_d=0.1': the multibody model has no viscous damper; use `engine='reduced'` for the "
         "comparison dampers", "designs"),
        ("spectrum mujoco continuous",
         lambda: response_spectrum(ricker, [1.0], designs=bare, engine=Engine.MUJOCO, peaks="continuous"),
         "peaks 'continuous': the multibody engine gives peaks at the record's samples", "peaks"),
        ("rotd percentile", lambda: rotd_spectrum(h1, h2, [1.0], designs=bare, percentile=120.0),
         "percentile 120: allowed 0 to 100 (50: RotD50, 100: RotD100)", "percentile"),
        ("rotd pair", lambda: rotd_spectrum(h1, short, [1.0], designs=bare),
         "h2 'h3': needs the step and length of `h1` 'h1' (0.01 s, 200 samples), has 0.01 s, 100", "h2"),
        ("rotd switching", lambda: rotd_spectrum(h1, h2, [1.0], designs=pair),
         "designs 'pair:sigma=1': switches (a ratcheted pair), so its response to a rotated motion is not the "
         "rotation of its responses; RotD is for linear designs", "designs"),
        ("loads tolerance", lambda: simulate_loads(design(1.0, 1.0), ricker, tolerance=2.0),
         "tolerance = 2.0: must be a fraction of the peak between 0 and 1 (e.g. 0.01)", "tolerance"),
        ("loads halvings", lambda: simulate_loads(design(1.0, 1.0), ricker, max_halvings=0),
         "max_halvings = 0: must be an integer from 1 to 12 (each halving doubles the cost of the run before)",
         "max_halvings"),
        ("design mass", lambda: design(1.0, 1.0, mass=1e300), "mass = 1e+300 kg: allowed > 0 and up to 1e+09 kg",
         "mass"),
        ("design module", lambda: design(1.0, 1.0, mass=1e9, design_acceleration=100.0),
         "design: the rack force 1e+11 N needs a module above the largest of 100 mm; split the storey mass over "
         "several devices (smaller `mass`) or lower `design_acceleration`", None),
        ("design tau", lambda: design(1.0, 1.0, tau_ratio=0.1),
         "tau_ratio = 0.1: needs `lambda_ratio` (a flexible frame)", "tau_ratio"),
        ("design pair", lambda: design(1.0, 0.0, pair=True), "pair: needs `sigma` > 0", "pair"),
        ("timestep rule", lambda: timestep_rules(design(1.0, 1.0), gear_mesh=GearMesh.COMPLIANT)[-1].longer,
         "rigid meshes (`gear_mesh='rigid'`)", None),
    ]


LIBRARY_CALLS = _library_calls()


@pytest.mark.parametrize("call, message, option", [c[1:] for c in LIBRARY_CALLS], ids=[c[0] for c in LIBRARY_CALLS])
def test_a_library_message_names_the_keyword_and_the_value_and_no_flag(call, message, option):
    """Every message that named a command-line flag now speaks of the keyword argument: it
    starts with the keyword, which is its `option`, and its advice names keywords in
    backticks; the command line and the study reader translate them."""
    try:
        result = call()
    except InputError as error:
        text = str(error)
        assert error.option == option
        if option is not None:
            assert text.startswith(option)
    else:  # advice returned rather than raised (a timestep rule's)
        text = result
    assert text == message
    assert "--" not in text


def test_a_study_names_the_field_of_a_library_message(tmp_path):
    from inerter.analysis.sweep import load_study, run_sweep

    cases = {
        "periods": ('"0:1:3"', "periods '0:1:3': expected 0 < a <= b"),
        "designs": ('["bare", "pair:x=1"]', "designs[1] 'pair:x=1': unknown key 'x' for 'pair'; allowed: sigma"),
    }
    for field, (value, message) in cases.items():
        study = _sweep_study(tmp_path, **{field: value})
        with pytest.raises(InputError) as error:
            load_study(study)
        assert str(error.value) == f"study {study}: {message}"
    study = load_study(_sweep_study(tmp_path))
    for options, message, option in [
        (dict(workers=0), "workers 0: expected a whole number >= 1", "workers"),
        (dict(workers=2, scheduler="tcp://127.0.0.1:9"),
         "workers 2: only for the local cluster; with `scheduler` the cluster's own workers are used", "workers"),
    ]:
        with pytest.raises(InputError) as error:
            run_sweep(study, tmp_path / "out", progress=False, **options)
        assert (str(error.value), error.value.option) == (message, option)
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError) as error:
        run_sweep(study, tmp_path / "file", progress=False)
    assert str(error.value) == (f"output {tmp_path / 'file'}: is not a directory (a sweep writes a directory of "
                                "Parquet parts)") and error.value.option == "output"

"""Tests of inerter.response: named channels with units, and a CSV that reads back to the bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inerter.constants import G
from inerter.hardware.design import design
from inerter.engines import simulate
from inerter.errors import InputError
from inerter.response import Channel, Response, read_response

RICKER = "ricker:ap=0.5g,Tp=0.5,t0=1.5"


def assert_same_response(a: Response, b: Response) -> None:
    """Every channel, name, unit and description equal, every number to the bit."""
    assert [c.name for c in a.channels] == [c.name for c in b.channels]
    for x, y in zip(a.channels, b.channels):
        assert (x.unit, x.description) == (y.unit, y.description), x.name
        assert x.values.dtype == y.values.dtype and np.array_equal(x.values, y.values), x.name
        assert x.values.tobytes() == y.values.tobytes(), x.name
    for field in ("model", "engine", "motion", "switches", "hardware"):
        assert getattr(a, field) == getattr(b, field), field
    assert (a.engaged is None) == (b.engaged is None)
    if a.engaged is not None:
        assert a.engaged.dtype == bool and np.array_equal(a.engaged, b.engaged)


@pytest.mark.parametrize("kind", ["single", "pair", "flexible"])
def test_reduced_response_round_trips_through_csv_to_the_bit(kind, tmp_path):
    hardware = design(1.0, 1.0, pair=kind == "pair", lambda_ratio=0.02 if kind == "flexible" else None,
                      tau_ratio=0.01 if kind == "flexible" else None)
    r = simulate(hardware, RICKER)
    r.to_csv(tmp_path / "r.csv")
    assert_same_response(r, read_response(tmp_path / "r.csv"))


def test_multibody_response_round_trips_with_every_shaft_channel(tmp_path):
    hardware = design(1.0, 1.0, pair=True)
    r = simulate(hardware, RICKER, engine="mujoco", duration=1.0)
    assert "front_clutch_torque" in r and r.channel("front_clutch_torque").unit == "N m"
    r.to_csv(tmp_path / "m.csv")
    back = read_response(tmp_path / "m.csv")
    assert_same_response(r, back)
    assert back.hardware.chains[0].name == "front"  # the hardware travels with it


def test_channels_carry_units_and_descriptions_and_index_by_name():
    r = simulate(design(1.0, 1.0, lambda_ratio=0.02, tau_ratio=0.01), RICKER, dt=1e-3)
    units = {c.name: c.unit for c in r.channels}
    assert units["u"] == "m" and units["frame_force"] == "N" and units["F1_rate"] == "N/s"
    assert all(c.description for c in r.channels)
    assert r["u"] is r.u
    # "total_acc" is the absolute acceleration: the rate of u' + ug', ug' = ap s exp(-pi^2 s^2 / Tp^2)
    # (s = t - t0) the ground velocity of the Ricker pulse, by a five-point stencil (h^4 error)
    s = r.t - 1.5
    absolute = r.v + 0.5 * G * s * np.exp(-((np.pi * s / 0.5) ** 2))
    k = np.arange(2, len(r.t) - 2)
    rate = (absolute[k - 2] - 8 * absolute[k - 1] + 8 * absolute[k + 1] - absolute[k + 2]) / (12 * 1e-3)
    assert np.max(np.abs(rate - r["total_acc"][k])) < 1e-7 * np.max(np.abs(r["total_acc"]))  # measured 2.4e-9
    with pytest.raises(KeyError, match="has the channels t, u, v"):
        r["uf_acc"]


def test_a_channel_of_the_wrong_length_or_named_twice_is_refused():
    r = simulate(design(1.0, 1.0), RICKER)
    with pytest.raises(ValueError, match="shape"):
        dataclasses.replace(r, extra=(Channel("x", "m", "x", np.zeros(3)),))
    with pytest.raises(ValueError, match="named twice"):
        dataclasses.replace(r, extra=(Channel("u", "m", "again", r.u),))


def test_a_csv_that_is_not_a_response_is_refused_in_one_line(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("t,u\n0,1\n")
    with pytest.raises(InputError, match="not a table written by inerter"):
        read_response(path)

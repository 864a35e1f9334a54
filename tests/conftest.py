"""Shared paths, fixtures and helpers of the test suite.

`pytest` runs every test, slow ones included; `pytest -m "not slow"` leaves out those that
take more than about 20 s each (the whole `inerter paper`, long DOP853 checks).
"""

from __future__ import annotations

import pathlib

import mujoco
import pytest

from inerter.geometry import attach_meshes
from inerter.mjcf import build_spec, choose_settings
from inerter.motions import load_at2

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
MODELS = ROOT / "models"
ELCENTRO_PATH = DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2"


@pytest.fixture(scope="session")
def elcentro():
    """The 1940 El Centro record, 180 component (5372 samples at 0.01 s) [m/s^2]."""
    return load_at2(ELCENTRO_PATH)


def meshed_models(hardware):
    """The compiled model of `hardware` with primitive visuals, and with the part meshes."""
    settings = choose_settings(hardware)
    spec = build_spec(hardware, settings)
    attach_meshes(spec, hardware)
    return build_spec(hardware, settings).compile(), spec.compile()


def world_vertices(model, data, name):
    """The world positions (n, 3) [m] of the vertices of mesh geom `name`."""
    geom = model.geom(name)
    mesh = int(geom.dataid[0])
    vert = model.mesh_vert[model.mesh_vertadr[mesh]:model.mesh_vertadr[mesh] + model.mesh_vertnum[mesh]]
    return data.geom_xpos[geom.id] + vert @ data.geom_xmat[geom.id].reshape(3, 3).T


def rest(model):
    """MuJoCo's kinematics of `model` at its reference configuration (every joint at 0)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data

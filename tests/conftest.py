"""Shared paths, fixtures and helpers of the test suite.

`pytest` runs every test, slow ones included; `pytest -m "not slow"` leaves out those that
take more than about 5 s each on a quiet 2-core machine (the whole `inerter paper`, long DOP853 checks).
"""

from __future__ import annotations

import dataclasses
import pathlib

import mujoco
import numpy as np
import pytest

from inerter.constants import G
from inerter.hardware.design import design
from inerter.multibody.part_meshes import attach_meshes
from inerter.multibody.mjcf import build_spec, choose_settings
from inerter.motions.records import load_at2
from inerter.motions.pulses import AntisymmetricRickerPulse, RickerPulse, SinePulse

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
MODELS = ROOT / "models"
ELCENTRO_PATH = DATA / "RSN6_IMPVALL.I_I-ELC180-hor1.AT2"

# (hardware, motion) of the paper's set-ups and beyond: Fig. 4 (one-sine), Fig. 6 (rigid,
# Ricker), Fig. 8 (flexible, Ricker), antisymmetric Rickers and a record.
CASES = {
    "fig4-sine-T1-sigma1": (design(1.0, 1.0), SinePulse(0.5 * G, 0.5)),
    "fig6-ricker-T1-sigma0.5": (design(1.0, 0.5), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig6-ricker-T2-sigma1": (design(2.0, 1.0), RickerPulse(0.5 * G, 1.0, 2.0)),
    "fig6-anti-T0.5-sigma1": (design(0.5, 1.0, zeta=0.02), AntisymmetricRickerPulse(0.3 * G, 0.25, 0.75)),
    "fig8-ricker-lambda0.01": (design(1.0, 1.0, zeta=0.02, lambda_ratio=0.01, tau_ratio=0.01), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig8-ricker-lambda0.02-sigma0.5": (design(1.0, 0.5, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01), RickerPulse(0.5 * G, 0.5, 1.5)),
    "fig8-anti-lambda0.04-T2": (design(2.0, 1.0, zeta=0.02, lambda_ratio=0.04, tau_ratio=0.01), AntisymmetricRickerPulse(0.4 * G, 1.0, 3.0)),
    "record-pacoima-T1-sigma1": (design(1.0, 1.0, zeta=0.02), load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2")),
    "record-pacoima-lambda0.02": (design(1.0, 1.0, zeta=0.02, lambda_ratio=0.02, tau_ratio=0.01),
                                  load_at2(DATA / "RSN77_SFERN_PUL164-hor1.AT2")),
}


@pytest.fixture(scope="session")
def elcentro():
    """The 1940 El Centro record, 180 component (5372 samples at 0.01 s) [m/s^2]."""
    return load_at2(ELCENTRO_PATH)


# The paper's spectra on a coarse grid of T0/Tp [-] (the paper plots 0-6).
PAPER_RATIOS = np.linspace(0.25, 6.0, 24)


@pytest.fixture(scope="session")
def fig6(tmp_path_factory):
    """(folder, spectra) of `inerter.paper.figures.fig6` with the paper's set-up on PAPER_RATIOS."""
    from inerter.paper import figures

    out = tmp_path_factory.mktemp("fig6")
    return out, figures.fig6(out, PAPER_RATIOS, jobs=2)


@pytest.fixture(scope="session")
def fig8(tmp_path_factory):
    """(folder, spectra) of `inerter.paper.figures.fig8`, single chains only, on PAPER_RATIOS."""
    from inerter.paper import figures

    out = tmp_path_factory.mktemp("fig8")
    return out, figures.fig8(out, PAPER_RATIOS, jobs=2, pair=False)


# The model folders whose meshes the geometry and meshing tests check: a rigid frame, one-way
# clutches (pinion 1 on its own hinge), a flexible frame (the rack moves by u - uf).
MESHED_MODELS = ["fig4-single", "fig4-pair", "fig8-single-lambda0p02"]
# MuJoCo stores mesh vertices as float32: 2^-24 of coordinates below 1 m, with room for the
# transforms composed in double [m].
FLOAT32_M = 1e-7


def with_stages(hardware, *changes, storey=None):
    """`hardware` with its first chain's stages changed field by field (one dict per stage,
    from the first), and its storey replaced where one is given."""
    chain = hardware.chains[0]
    stages = tuple(dataclasses.replace(s, **c) for s, c in zip(chain.stages, changes)) + chain.stages[len(changes):]
    hardware = dataclasses.replace(hardware, chains=(dataclasses.replace(chain, stages=stages),) + hardware.chains[1:])
    return hardware if storey is None else dataclasses.replace(hardware, storey=storey)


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


# The longest tests (half a minute or more on a loaded 2-core machine, measured with
# --durations) start first, in this order: those that compile the kernels in their own
# process before those whose subprocesses would otherwise each compile them again.
LONGEST = ("test_every_slow_table_regenerates_to_the_text_on_its_page",
           "test_an_interrupted_paper_run_is_marked_incomplete_and_a_rerun_redoes_only_what_is_missing",
           "test_paper_command_runs_as_written", "test_client_memory_stays_flat_from_200_to_1000_cases")


def pytest_collection_modifyitems(config, items):
    """The longest tests first, then the other slow ones, then the rest (a stable sort: each
    group keeps its order), so that on several workers (`pytest -n auto --maxschedchunk 1`,
    each worker taking the next test when it is free) none of the long ones starts last."""
    items.sort(key=lambda item: (LONGEST.index(item.originalname) if item.originalname in LONGEST else len(LONGEST),
                                 item.get_closest_marker("slow") is None))

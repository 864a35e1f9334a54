"""Meta-tests of the public API: what a notebook user relies on in every module."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import inerter

MODULES = [importlib.import_module(m.name) for m in pkgutil.walk_packages(inerter.__path__, "inerter.")]
# The command line is a thin layer over the library, not part of its API.
LIBRARY = [m for m in MODULES if m.__name__ != "inerter.cli"]


def _public(module):
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name)
        if getattr(obj, "__module__", None) == module.__name__:
            yield name, obj


FUNCTIONS = [(f"{m.__name__}.{n}", o) for m in LIBRARY for n, o in _public(m) if inspect.isfunction(o)]
CLASSES = [(f"{m.__name__}.{n}", o) for m in LIBRARY for n, o in _public(m) if inspect.isclass(o)]


def test_every_module_declares_its_public_names():
    assert [m.__name__ for m in LIBRARY if not hasattr(m, "__all__")] == []


@pytest.mark.parametrize("name, function", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_public_function_has_a_docstring_and_keyword_only_options(name, function):
    assert (function.__doc__ or "").strip(), f"{name} has no docstring"
    positional_options = [p.name for p in inspect.signature(function).parameters.values()
                          if p.default is not p.empty and p.kind is p.POSITIONAL_OR_KEYWORD]
    assert positional_options == [], f"{name}: options {positional_options} must be keyword-only (after *)"


@pytest.mark.parametrize("name, function", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_a_function_returning_numbers_states_their_unit(name, function):
    returns = str(inspect.signature(function).return_annotation)
    if "ndarray" in returns or returns in ("float", "<class 'float'>"):
        assert "[" in function.__doc__, f"{name} returns {returns}: its docstring gives no unit in [brackets]"


@pytest.mark.parametrize("name, cls", CLASSES, ids=[n for n, _ in CLASSES])
def test_public_dataclasses_are_frozen_and_documented(name, cls):
    assert (cls.__doc__ or "").strip(), f"{name} has no docstring"
    if dataclasses.is_dataclass(cls):
        assert cls.__dataclass_params__.frozen, f"{name} is a mutable dataclass"


def test_the_package_exports_what_a_notebook_needs():
    for name in ("design", "load_hardware", "parse_motion", "RickerPulse", "AntisymmetricRickerPulse", "SinePulse",
                 "simulate", "simulate_loads", "pulse_spectrum", "response_spectrum", "rotd_spectrum", "record",
                 "read_response", "load_model", "fit_pulse"):
        assert callable(getattr(inerter, name)), name


def test_importing_the_package_does_not_switch_the_matplotlib_backend():
    import subprocess
    import sys

    code = ("import matplotlib; before = matplotlib.get_backend(); import inerter, inerter.paper.figures, inerter.plots, "
            "inerter.pulsefit; assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())")
    subprocess.run([sys.executable, "-c", code], check=True, env={"MPLBACKEND": "svg", "PATH": ""})

"""Meta-tests of the public API: what a notebook user relies on in every module."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil

import pytest

import inerter

MODULES = [importlib.import_module(m.name) for m in pkgutil.walk_packages(inerter.__path__, "inerter.")]
# The command line (inerter.cli) is a thin layer over the library, not part of its API.
LIBRARY = [m for m in MODULES if not m.__name__.startswith("inerter.cli")]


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


@pytest.mark.parametrize("name, function", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_a_function_taking_numbers_states_their_unit(name, function):
    numbers = [p.name for p in inspect.signature(function).parameters.values()
               if str(p.annotation).replace(" ", "") in ("float", "float|None", "<class 'float'>")]
    if numbers:
        assert "[" in function.__doc__, f"{name} takes {numbers}: its docstring gives no unit in [brackets]"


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

    code = ("import matplotlib; before = matplotlib.get_backend(); import inerter, inerter.paper.figures, inerter.analysis.plots, "
            "inerter.analysis.pulsefit; assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())")
    subprocess.run([sys.executable, "-c", code], check=True, env={"MPLBACKEND": "svg", "PATH": ""})


# The data flow, one module after another, a subpackage before its modules: a description,
# its engines, the analyses of their results, the paper's experiments and the command line.
# Each module imports only modules before it (the package root, which exports from all,
# comes last); the harness (tools/, outside the package) may import any.
DATA_FLOW = [
    "errors", "constants", "io", "io.tables", "io.toml_files", "io.paths",  # the shared ground: errors, units, files
    "hardware", "hardware.description", "hardware.files", "hardware.gearing", "hardware.design", "hardware.layout",
    "hardware.meshes",
    "motions", "motions.base", "motions.pulses", "motions.records", "motions.specs", "motions.strokes",  # the inputs
    "sampling", "response",  # how long and how finely a run is sampled; the one result type
    "reduced", "reduced.maps", "reduced.equations", "reduced.kernels", "reduced.batch_kernels", "reduced.exact",
    "reduced.dop853",
    "reduced.simulate", "reduced.batch", "reduced.frequency", "reduced.imperfect_kernel", "reduced.imperfect",  # the reduced engine
    "multibody", "multibody.logs", "multibody.mjcf", "multibody.switching", "multibody.locks", "multibody.engine", "multibody.model_folders",
    "multibody.part_meshes", "multibody.recording",  # the multibody engine
    "engines", "rig", "identify",  # one entry point to both; the test rig in both; the rig model fitted to its runs
    "analysis", "analysis.events", "analysis.crosscheck", "analysis.loads", "analysis.spectra", "analysis.plots",
    "analysis.pulsefit",
    "analysis.tooth_contact", "analysis.cluster", "analysis.sweep",  # the analyses of their results
    "paper", "paper.figures", "paper.findings", "paper.experiments", "paper.reproduce",  # the paper
    "paper.tolerance",  # its findings on a real gear train
    "cli", "cli.parser", "cli.main", "cli.console", "cli.__main__",  # the command line, its console entry
]


def _imports(path) -> set[str]:
    import ast

    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = [node.module] if isinstance(node, ast.ImportFrom) and node.module else (
            [a.name for a in node.names] if isinstance(node, ast.Import) else [])
        found |= {n.removeprefix("inerter.") for n in names if n.startswith("inerter.")}
        if any(n == "inerter" for n in names):
            found.add("<the package root>")
    return found


def test_every_module_imports_only_modules_before_it_in_the_data_flow():
    import pathlib

    src = pathlib.Path(inerter.__file__).parent
    modules = {".".join(p.relative_to(src).with_suffix("").parts).removesuffix(".__init__"): p
               for p in src.rglob("*.py") if p.name != "__init__.py" or p.parent != src}
    assert sorted(modules) == sorted(DATA_FLOW), "every module has its place in DATA_FLOW"
    upstream = [f"{name} imports {other}" for name, path in modules.items() for other in sorted(_imports(path))
                if other != name and (other not in DATA_FLOW or DATA_FLOW.index(other) > DATA_FLOW.index(name))]
    assert upstream == []


def test_no_module_imports_a_private_name_of_another():
    import ast
    import pathlib

    src = pathlib.Path(inerter.__file__).parent
    private = [f"{path.relative_to(src)}: from {node.module} import {alias.name}"
               for path in sorted(src.rglob("*.py")) for node in ast.walk(ast.parse(path.read_text()))
               if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("inerter")
               for alias in node.names if alias.name.startswith("_")]
    assert private == []

"""The house: imports run one way, modules stay small, the top level stays a small face."""

from __future__ import annotations

import ast
import graphlib
import importlib
from pathlib import Path

import pytest

import excite

SRC = Path(excite.__file__).resolve().parent
MODULES = sorted(p.stem for p in SRC.glob("*.py") if p.stem != "__init__")
MAX_LINES = 500
MAX_PUBLIC = 35


def package_imports(module: str) -> set[str]:
    """The excite modules that ``module`` imports, anywhere in its body."""
    tree = ast.parse((SRC / f"{module}.py").read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            name = node.module or ""
            if node.level == 1:
                out |= {name.split(".")[0]} if name else {a.name for a in node.names}
            elif node.level == 0 and name.startswith("excite."):
                out.add(name.split(".")[1])
    return out & set(MODULES)


GRAPH = {module: package_imports(module) for module in MODULES}


def test_no_import_circle():
    order = list(graphlib.TopologicalSorter(GRAPH).static_order())  # CycleError otherwise
    assert set(order) == set(MODULES)


@pytest.mark.parametrize(
    ("module", "never"),
    [
        ("regressor", {"base", "observation"}),  # the circle of excite 0.1
        ("errors", set(MODULES)),
        ("quintic", {"robot", "trajectory", "interpolation", "excitation"}),  # no Robot
        ("_poly", set(MODULES) - {"_tolerances"}),
        ("interpolation", {"excitation", "problem", "design"}),  # section 5 alone
        ("trajectory", {"problem", "interpolation", "design", "simulation"}),
        ("excitation", {"quintic", "trajectory", "interpolation", "design"}),
        ("simulation", {"studies", "identification", "excitation", "problem"}),
        ("identification", {"studies", "benchmarks", "simulation", "design"}),
    ],
)
def test_imports_flow_along_the_pipeline(module, never):
    assert not GRAPH[module] & never, f"{module} imports {sorted(GRAPH[module] & never)}"


def test_only_viz_imports_meshcat_and_plots_matplotlib():
    for module in MODULES:
        text = (SRC / f"{module}.py").read_text()
        if module != "viz":
            assert "import meshcat" not in text, module
        if module != "plots":
            assert "import matplotlib" not in text, module


@pytest.mark.parametrize("module", MODULES)
def test_modules_are_small(module):
    lines = len((SRC / f"{module}.py").read_text().splitlines())
    assert lines <= MAX_LINES, f"{module}.py has {lines} lines"


def test_small_public_face():
    assert len(excite.__all__) <= MAX_PUBLIC
    for name in excite.__all__:
        assert getattr(excite, name) is not None
    verbs = {"load_robot", "base_parameters", "optimize_excitation", "interpolate",
             "exciting_trajectory", "simulate", "identify", "write_urdf"}  # fmt: skip
    assert verbs <= set(excite.__all__)
    assert not set(excite.__all__) & set(excite._MOVED)


@pytest.mark.parametrize("name", sorted(excite._MOVED))
def test_moved_names_still_resolve_with_their_new_path(name):
    module = f"excite.{excite._MOVED[name]}"
    hint = "ident.predict" if name == "validate" else rf"from {module} import {name}"
    with pytest.warns(DeprecationWarning, match=rf"excite\.{name} has left the top level.*{hint}"):
        value = getattr(excite, name)
    assert value is getattr(importlib.import_module(module), name)


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'frobnicate'"):
        excite.frobnicate  # noqa: B018

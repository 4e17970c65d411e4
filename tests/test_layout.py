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


def closure(module: str) -> set[str]:
    """Every excite module that importing ``module`` imports, directly or not."""
    seen: set[str] = set()
    stack = [module]
    while stack:
        for name in GRAPH[stack.pop()] - seen:
            seen.add(name)
            stack.append(name)
    return seen


@pytest.mark.parametrize(
    ("module", "never"),
    [
        ("interpolation", {"excitation", "problem", "criteria", "observation", "design"}),
        ("trajectory", {"excitation", "problem", "base", "regressor"}),
        ("quintic", {"robot", "limits"}),
        ("record", set(MODULES) - {"errors"}),
        ("base", {"observation", "problem", "excitation"}),
    ],
)
def test_nothing_is_reached_against_the_pipeline(module, never):
    assert not closure(module) & never, f"{module} reaches {sorted(closure(module) & never)}"


def test_small_public_face():
    assert len(excite.__all__) <= MAX_PUBLIC
    homes = {}
    for name in excite.__all__:
        value = getattr(excite, name)
        if name != "__version__":
            homes[name] = value.__module__
            assert getattr(importlib.import_module(value.__module__), name) is value
    assert all(home.startswith("excite.") for home in homes.values())
    verbs = {"load_robot", "base_parameters", "optimize_excitation", "interpolate",
             "exciting_trajectory", "simulate", "identify", "write_urdf"}  # fmt: skip
    assert verbs <= set(excite.__all__)
    assert not set(excite.__all__) & set(excite._MOVED)


@pytest.mark.parametrize("name", sorted(set(excite._MOVED) - {"validate"}))
def test_top_level_names_that_moved_still_resolve(name):
    module = f"excite.{excite._MOVED[name]}"
    match = rf"excite\.{name} has moved: use {module}\.{name} \(from {module} import {name}\)"
    with pytest.warns(DeprecationWarning, match=match):
        value = getattr(excite, name)
    assert value is getattr(importlib.import_module(module), name)


#: Names excite 0.1's modules had that live elsewhere now: (module, name, new home).
MODULE_MOVES = [
    ("benchmarks", "PAPER_TABLE_2", "paper:TABLE_2"),
    ("benchmarks", "PAPER_COND", "paper:COND"),
    ("benchmarks", "PAPER_DX", "paper:DX"),
    ("cli", "robot_of", "trajectory:Trajectory.load_robot"),
    ("excitation", "CRITERIA", "criteria:CRITERIA"),
    ("excitation", "inert_joints", "problem:inert_joints"),
    ("excitation", "random_points", "studies:random_points"),
    ("identification", "pseudo_inertias", "physical:pseudo_inertias"),
    ("identification", "write_urdf", "physical:write_urdf"),
    ("interpolation", "LimitCheck", "trajectory:LimitCheck"),
    ("interpolation", "PeakTorques", "trajectory:PeakTorques"),
    ("interpolation", "exciting_trajectory", "design:exciting_trajectory"),
    ("interpolation", "segment_durations", "quintic:segment_durations"),
    ("regressor", "observation_matrix", "observation:observation_matrix"),
    ("robot", "DEFAULT_TIME_TO_FULL_SPEED", "limits:DEFAULT_TIME_TO_FULL_SPEED"),
    ("robot", "yourdfpy_urdf", "_urdf:yourdfpy_urdf"),
    ("simulation", "NoiseCase", "studies:NoiseCase"),
    ("simulation", "NoiseStudy", "studies:NoiseStudy"),
    ("simulation", "noise_study", "studies:noise_study"),
]


@pytest.mark.parametrize(("module", "name", "home"), MODULE_MOVES)
def test_module_names_that_moved_still_resolve(module, name, home):
    target, _, attribute = home.partition(":")
    with pytest.warns(DeprecationWarning, match=rf"excite\.{module}\.{name} has moved: use "
                      rf"excite\.{target}\.{attribute}"):  # fmt: skip
        value = getattr(importlib.import_module(f"excite.{module}"), name)
    expected = importlib.import_module(f"excite.{target}")
    for part in attribute.split("."):
        expected = getattr(expected, part)
    assert value is expected


def test_validate_warns_once_with_its_replacement(paper_robot, paper_base, paper_trajectory):
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    ident = excite.identify(paper_robot, paper_base, log, paper_trajectory)
    with pytest.warns(
        DeprecationWarning, match=r"ident\.predict\(meas, windows\)\.residual"
    ) as seen:
        value = excite.validate(ident, log, paper_trajectory)
    assert len(seen) == 1
    assert value == ident.predict(log, paper_trajectory).residual


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no attribute 'frobnicate'"):
        excite.frobnicate  # noqa: B018
    with pytest.raises(AttributeError, match="no attribute 'frobnicate'"):
        excite.interpolation.frobnicate  # noqa: B018


def test_readme_layout_table_is_the_import_graph():
    """README.md's "Layout" table names every module and exactly what it imports."""
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    listed = {}
    for line in rows:
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        module = cells[0].strip("`")
        listed[module] = {name.strip() for name in cells[2].split(",") if name.strip()}
    assert set(listed) == set(MODULES)
    trivial = {"errors", "_checks", "_tolerances", "_moved"}
    for module in MODULES:
        assert listed[module] == GRAPH[module] - trivial, module

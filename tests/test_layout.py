"""The house: folders along the pipeline, imports one way, small modules, a small face."""

from __future__ import annotations

import ast
import graphlib
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import excite
from excite._moved import MOVED_MODULES

SRC = Path(excite.__file__).resolve().parent
#: Every module as its dotted path below excite ("model.robot", "cli"), packages' own
#: __init__ files as the package ("model").
MODULES = sorted(
    ".".join(p.relative_to(SRC).with_suffix("").parts).removesuffix(".__init__")
    for p in SRC.rglob("*.py")
    if p.relative_to(SRC).parts != ("__init__.py",)
)
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/__init__.py"))
TOP = sorted(p.stem for p in SRC.glob("*.py") if p.stem != "__init__")
MAX_LINES = 500
# 35, the words of the surroundings (issue 18: Box, Sphere, Cylinder, ...) and of the
# arm's drives and checks (issue 20: Transmission, cross_validate)
MAX_PUBLIC = 43
MAX_TOP = 10
MAX_IN_PACKAGE = 12


def _file(module: str) -> Path:
    path = SRC / (module.replace(".", "/") + ".py")
    return path if path.is_file() else SRC / module.replace(".", "/") / "__init__.py"


def _resolve(module: str, level: int, name: str) -> str:
    """The dotted target (below excite) of ``from <level dots><name> import ...``."""
    here = module.split(".")
    is_package = _file(module).name == "__init__.py"
    base = here if is_package else here[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join([*base, *([name] if name else [])])


def module_imports(module: str) -> set[str]:
    """The excite modules that ``module`` imports, anywhere in its body."""
    tree = ast.parse(_file(module).read_text())
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                target = _resolve(module, node.level, node.module or "")
            elif (node.module or "").startswith("excite."):
                target = node.module.removeprefix("excite.")  # type: ignore[union-attr]
            else:
                continue
            submodules = {f"{target}.{a.name}" for a in node.names} & set(MODULES)
            out |= submodules or ({target} & set(MODULES))
    return out - {module}


GRAPH = {module: module_imports(module) for module in MODULES}


def package(module: str) -> str:
    """The subpackage a module lives in, or "" at the top."""
    return module.split(".")[0] if module.split(".")[0] in PACKAGES else ""


PACKAGE_GRAPH = {
    name: {package(t) for m in MODULES if package(m) == name for t in GRAPH[m]} - {name, ""}
    for name in PACKAGES
}


def test_no_import_circle():
    order = list(graphlib.TopologicalSorter(GRAPH).static_order())  # CycleError otherwise
    assert set(order) == set(MODULES)


def test_no_circle_between_subpackages():
    order = list(graphlib.TopologicalSorter(PACKAGE_GRAPH).static_order())
    assert set(order) == set(PACKAGES)


def test_the_robot_model_imports_no_other_stage():
    assert PACKAGE_GRAPH["model"] == set()
    assert PACKAGE_GRAPH["collision"] == {"model"}
    # ros: the bag and goal formats, by joint names only, under the stages that use them
    assert PACKAGE_GRAPH["ros"] == set()
    assert PACKAGE_GRAPH["motion"] == {"model", "collision", "ros"}


def test_folders_stay_small():
    assert len(TOP) <= MAX_TOP, TOP
    for name in PACKAGES:
        inside = [m for m in MODULES if package(m) == name and m != name]
        assert len(inside) <= MAX_IN_PACKAGE, (name, inside)


@pytest.mark.parametrize("name", PACKAGES)
def test_each_subpackage_says_what_it_owns(name):
    module = importlib.import_module(f"excite.{name}")
    assert module.__doc__ and len(module.__doc__.split()) > 15
    assert module.__all__ and all(hasattr(module, item) for item in module.__all__)


@pytest.mark.parametrize(
    ("module", "never"),
    [
        ("model.regressor", {"model.base", "model.observation"}),  # the circle of excite 0.1
        ("errors", set(MODULES)),
        ("motion.quintic", {"model.robot", "motion.trajectory", "experiment.interpolation"}),
        ("motion._poly", set(MODULES) - {"_tolerances"}),
        (
            "experiment.interpolation",
            {"experiment.excitation", "experiment.problem", "experiment.design"},
        ),
        (
            "motion.trajectory",
            {
                "experiment.problem",
                "experiment.interpolation",
                "experiment.design",
                "identification.simulation",
            },
        ),
        (
            "experiment.excitation",
            {
                "motion.quintic",
                "motion.trajectory",
                "experiment.interpolation",
                "experiment.design",
            },
        ),
        (
            "identification.simulation",
            {
                "benchmarks.studies",
                "identification.identification",
                "experiment.excitation",
                "experiment.problem",
            },
        ),
        (
            "identification.identification",
            {
                "benchmarks.studies",
                "benchmarks.run",
                "identification.simulation",
                "experiment.design",
            },
        ),
    ],
)
def test_imports_flow_along_the_pipeline(module, never):
    assert not GRAPH[module] & never, f"{module} imports {sorted(GRAPH[module] & never)}"


def test_only_viz_imports_meshcat_and_plots_matplotlib():
    for module in MODULES:
        text = _file(module).read_text()
        if module != "view.viz":
            assert "import meshcat" not in text, module
        if module != "view.plots":
            assert "import matplotlib" not in text, module


@pytest.mark.parametrize("module", MODULES)
def test_modules_are_small(module):
    lines = len(_file(module).read_text().splitlines())
    assert lines <= MAX_LINES, f"{module} has {lines} lines"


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
        (
            "experiment.interpolation",
            {
                "experiment.excitation",
                "experiment.problem",
                "model.criteria",
                "model.observation",
                "experiment.design",
            },
        ),
        (
            "motion.trajectory",
            {"experiment.excitation", "experiment.problem", "model.base", "model.regressor"},
        ),
        ("motion.quintic", {"model.robot", "model.limits"}),
        ("motion.record", set(MODULES) - {"errors"}),
        ("model.base", {"model.observation", "experiment.problem", "experiment.excitation"}),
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


@pytest.mark.parametrize(("old", "new"), sorted(MOVED_MODULES.items()))
def test_module_paths_of_0_2_still_import_with_the_new_path(old, new, monkeypatch):
    """One import hook maps each 0.2 module path to its module in the subpackages."""
    monkeypatch.delitem(sys.modules, old, raising=False)
    with pytest.warns(DeprecationWarning, match=rf"^{re.escape(old)} has moved: use "
                      rf"{re.escape(new)} \(import {re.escape(new)}\)$"):  # fmt: skip
        module = importlib.import_module(old)
    assert module is importlib.import_module(new)
    assert old.removeprefix("excite.") not in TOP  # no shim file at the top


def test_benchmarks_run_as_a_module_without_a_warning():
    out = subprocess.run([sys.executable, "-W", "error", "-m", "excite.benchmarks", "--help"],
                         capture_output=True, text=True, check=False)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "usage: python -m excite.benchmarks" in out.stdout


#: Names excite 0.1's modules had that live elsewhere now: (module, name, new home).
MODULE_MOVES = [
    ("benchmarks", "PAPER_TABLE_2", "model.paper:TABLE_2"),
    ("benchmarks", "PAPER_COND", "model.paper:COND"),
    ("benchmarks", "PAPER_DX", "model.paper:DX"),
    ("cli", "robot_of", "motion.trajectory:Trajectory.load_robot"),
    ("experiment.excitation", "CRITERIA", "model.criteria:CRITERIA"),
    ("experiment.excitation", "inert_joints", "experiment.problem:inert_joints"),
    ("experiment.excitation", "random_points", "benchmarks.studies:random_points"),
    ("identification", "pseudo_inertias", "model.physical:pseudo_inertias"),
    ("identification", "write_urdf", "model.physical:write_urdf"),
    ("experiment.interpolation", "LimitCheck", "motion.trajectory:LimitCheck"),
    ("experiment.interpolation", "PeakTorques", "motion.trajectory:PeakTorques"),
    ("experiment.interpolation", "exciting_trajectory", "experiment.design:exciting_trajectory"),
    ("experiment.interpolation", "segment_durations", "motion.quintic:segment_durations"),
    ("model.regressor", "observation_matrix", "model.observation:observation_matrix"),
    ("model.robot", "DEFAULT_TIME_TO_FULL_SPEED", "model.limits:DEFAULT_TIME_TO_FULL_SPEED"),
    ("model.robot", "yourdfpy_urdf", "model._urdf:yourdfpy_urdf"),
    ("identification.simulation", "NoiseCase", "benchmarks.studies:NoiseCase"),
    ("identification.simulation", "NoiseStudy", "benchmarks.studies:NoiseStudy"),
    ("identification.simulation", "noise_study", "benchmarks.studies:noise_study"),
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
    ident = excite.identify(paper_robot, paper_base, log, paper_trajectory, model="energy")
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
        excite.experiment.interpolation.frobnicate  # noqa: B018


def test_readme_layout_tree_is_the_folders_and_their_imports():
    """README.md's "Layout" tree names every top-level module and subpackage, and for
    each subpackage exactly the other subpackages it imports."""
    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    tree = section.split("```\n", 2)[1]
    listed: dict[str, set[str] | None] = {}
    for line in tree.splitlines()[1:]:
        entry = re.match(r"^  (\S+)\s", line)
        if entry is None:
            continue
        name = entry.group(1)
        imports = re.search(r"\(imports ([a-z, ]+|no other stage)\)$", line)
        if name.endswith("/"):
            assert imports is not None, f"README.md's tree: {name} does not say what it imports"
            words = imports.group(1)
            listed[name[:-1]] = set() if words == "no other stage" else set(words.split(", "))
        else:
            listed[name.removesuffix(".py")] = None
    assert set(listed) == set(PACKAGES) | set(TOP) | {"__init__"}
    for name in PACKAGES:
        assert listed[name] == PACKAGE_GRAPH[name], name

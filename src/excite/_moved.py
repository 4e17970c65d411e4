"""Forwarding of names and modules that moved, with a DeprecationWarning (private).

A module that lost names (in 0.2) defines ``__getattr__ = forward(__name__, {...})``:
reading a moved name imports its new home on demand (so no import circle), warns with
the new import path, and returns the object itself. The modules that moved into the
subpackages after 0.2 (``excite.robot`` is ``excite.model.robot``, ...) are served by one
import hook, :class:`OldPaths` (installed by ``excite/__init__.py``): importing an old
path warns with the new one and gives the new module itself.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

__all__ = ["MOVED_MODULES", "OldPaths", "forward", "install"]

#: Module paths of 0.2 and where the modules are now.
MOVED_MODULES = {
    "excite._logcsv": "excite.identification._logcsv",
    "excite._lstsq": "excite.identification.fits",
    "excite._measured": "excite.benchmarks._measured",
    "excite._poly": "excite.motion._poly",
    "excite._realdata": "excite.benchmarks._realdata",
    "excite._sampling": "excite.model._sampling",
    "excite._urdf": "excite.model._urdf",
    "excite._urdfcheck": "excite.model._urdfcheck",
    "excite.base": "excite.model.base",
    "excite.criteria": "excite.model.criteria",
    "excite.design": "excite.experiment.design",
    "excite.dynamic": "excite.identification.dynamic",
    "excite.energy": "excite.identification.energy",
    "excite.estimates": "excite.identification.estimates",
    "excite.excitation": "excite.experiment.excitation",
    "excite.feasibility": "excite.experiment.feasibility",
    "excite.gains": "excite.identification.gains",
    "excite.interpolation": "excite.experiment.interpolation",
    "excite.limits": "excite.model.limits",
    "excite.measurements": "excite.identification.measurements",
    "excite.observation": "excite.model.observation",
    "excite.paper": "excite.model.paper",
    "excite.physical": "excite.model.physical",
    "excite.plots": "excite.view.plots",
    "excite.precision": "excite.experiment.precision",
    "excite.problem": "excite.experiment.problem",
    "excite.quintic": "excite.motion.quintic",
    "excite.record": "excite.motion.record",
    "excite.regressor": "excite.model.regressor",
    "excite.robot": "excite.model.robot",
    "excite.simulation": "excite.identification.simulation",
    "excite.studies": "excite.benchmarks.studies",
    "excite.terms": "excite.identification.terms",
    "excite.trajectory": "excite.motion.trajectory",
    "excite.viz": "excite.view.viz",
}


def forward(module: str, moved: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``moved``: ``{old name: "new.module:attribute"}``
    (``attribute`` may be dotted, e.g. ``Trajectory.load_robot``)."""

    def __getattr__(name: str) -> Any:
        if name not in moved:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        target, _, attribute = moved[name].partition(":")
        warnings.warn(
            f"{module}.{name} has moved: use {target}.{attribute} "
            f"(from {target} import {attribute.split('.')[0]})",
            DeprecationWarning,
            stacklevel=2,
        )
        value: Any = importlib.import_module(target)
        for part in attribute.split("."):
            value = getattr(value, part)
        return value

    return __getattr__


class OldPaths(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """The import hook for :data:`MOVED_MODULES`: ``import excite.robot`` warns (a
    DeprecationWarning naming the new path) and binds the new module itself, so that
    both names are one module object."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: types.ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname not in MOVED_MODULES:
            return None
        return importlib.machinery.ModuleSpec(fullname, self)

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        new = MOVED_MODULES[spec.name]
        warnings.warn(
            f"{spec.name} has moved: use {new} (import {new})", DeprecationWarning, stacklevel=2
        )
        return importlib.import_module(new)

    def exec_module(self, module: types.ModuleType) -> None:
        """The module is the new one, already executed."""


def install() -> None:
    """Put the hook on ``sys.meta_path`` once."""
    if not any(isinstance(finder, OldPaths) for finder in sys.meta_path):
        sys.meta_path.append(OldPaths())

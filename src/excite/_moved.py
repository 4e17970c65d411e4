"""Forwarding of names that moved in excite 0.2, with a DeprecationWarning (private).

A module that lost names defines ``__getattr__ = forward(__name__, {...})``: reading a
moved name imports its new home on demand (so no import circle), warns with the new
import path, and returns the object itself.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["forward"]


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

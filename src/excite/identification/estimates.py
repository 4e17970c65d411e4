"""Writing an identification down: the estimate's JSON, and the armature TOML table.

An identified rotor inertia has no URDF field: :func:`write_metadata` records it as the
``[armature]`` table of the robot's metadata (``NAME.toml`` beside the URDF, which
:func:`~excite.model.robot.load_robot` reads), and :func:`to_json` keeps every estimate with
its σ, the joint terms and what they regrouped with.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from ..errors import OptionError

__all__ = ["FORMAT", "to_json", "write_metadata"]

#: The format tag of the estimate's JSON.
FORMAT = "excite.identification/1"


def to_json(ident: Any, path: str | os.PathLike[str]) -> Path:
    """Write an :class:`~excite.identification.Identification`: robot, model, names,
    estimates and σ, Cond, residual, joint terms, regrouped terms, armature by joint,
    and the physically consistent standard parameters when fitted."""
    robot = ident.robot
    document = {
        "format": FORMAT,
        "robot": {"name": robot.name, "source": robot.source, "joints": list(robot.joint_names)},
        "model": ident.model,
        "names": list(ident.names),
        "estimate": [float(v) for v in ident.estimate],
        "std": [float(v) for v in ident.std],
        "cond": float(ident.cond),
        "residual": float(ident.residual),
        "terms": [[term, robot.joint_names[joint]] for term, joint in ident.terms],
        "regrouped": ident.regrouped,
        "armature": armature(ident),
        "standard": None if ident.standard is None else [float(v) for v in ident.standard],
    }
    return _write(Path(path), json.dumps(document, indent=2) + "\n")


def armature(ident: Any) -> dict[str, float]:
    """``{joint: Ia}`` of the rotor inertias identified on their own."""
    robot = ident.robot
    return {
        robot.joint_names[joint]: float(ident.estimate[ident.names.index(f"IA{joint + 1}")])
        for term, joint in ident.terms
        if term == "armature"
    }


def write_metadata(ident: Any, path: str | os.PathLike[str]) -> Path:
    """Add the identified rotor inertias as the ``[armature]`` table of a robot's
    metadata TOML (created if missing; a file that has one already is refused, not
    overwritten). Regrouped armatures (inside a base parameter) are listed in a comment:
    they cannot be told apart from the link inertia they regroup with."""
    path = Path(path)
    values = armature(ident)
    if not values:
        raise OptionError("write_metadata: no armature was identified (identify(..., "
                          "armature=True))", argument="path")  # fmt: skip
    existing = ""
    if path.exists():
        try:
            existing = path.read_text()
            parsed = tomllib.loads(existing)
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise OptionError(f"{path}: cannot read it as TOML: {exc}", argument="path") from None
        if "armature" in parsed:
            raise OptionError(f"{path}: has an [armature] table already; edit it by hand",
                              argument="path")  # fmt: skip
    lines = [
        f"# rotor inertias (kg m^2) identified by excite ({ident.model} model), read by "
        "excite.load_robot"
    ]
    for name, into in ident.regrouped.items():
        if name.startswith("IA"):
            lines.append(f"# {name} is inside {', '.join(into)} (regrouped), not listed")
    lines.append("[armature]")
    lines += [f"{joint} = {value!r}" for joint, value in values.items()]
    separator = "\n" if existing and not existing.endswith("\n") else ""
    return _write(path, existing + separator + ("\n" if existing else "") + "\n".join(lines) + "\n")


def _write(path: Path, text: str) -> Path:
    try:
        path.write_text(text)
    except OSError as exc:
        raise OptionError(f"{path}: cannot write: {exc}", argument="path") from None
    return path

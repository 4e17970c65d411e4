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
import warnings
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

import numpy as np

from ..errors import ExciteWarning, OptionError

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
        "terms": [[term, _axis(ident, axis)] for term, axis in ident.terms],
        "transmission": None if ident.transmission is None else ident.transmission.to_dict(),
        "coulomb_velocity": None if ident.coulomb is None else [float(v) for v in ident.coulomb],
        "regrouped": ident.regrouped,
        "armature": armature(ident),
        "standard": None if ident.standard is None else [float(v) for v in ident.standard],
    }
    return _write(Path(path), json.dumps(document, indent=2) + "\n")


def _axis(ident: Any, axis: int) -> str:
    """A term's axis: its joint's name, or ``motor m`` (1-based) with a transmission."""
    return f"motor {axis + 1}" if ident.transmission is not None else ident.robot.joint_names[axis]


def armature(ident: Any) -> dict[str, float]:
    """``{joint: Ia}`` of the rotor inertias identified on their own, as the joints feel
    them. With a transmission, the motors' Ia_m reach the joints as Rᵀ diag(Ia) R: its
    diagonal is the joints' armature (Pinocchio's ``model.armature`` is a vector), and
    its off-diagonal terms, where a motor is coupled, are announced as left out."""
    robot = ident.robot
    found = {axis: float(ident.estimate[ident.names.index(name)])
             for (term, axis), name in zip(ident.terms, ident.names[ident.base.count :],
                                           strict=True)
             if term == "armature"}  # fmt: skip
    if ident.transmission is None:
        return {robot.joint_names[joint]: value for joint, value in found.items()}
    motors = np.zeros(robot.n)
    motors[list(found)] = list(found.values())
    reflected = ident.transmission.reflected_inertia(motors)
    names = robot.joint_names
    pairs = zip(*np.triu_indices(robot.n, 1), strict=True)
    off = [f"[{names[i]}, {names[j]}] = {reflected[i, j]:.4g}"
           for i, j in pairs if reflected[i, j] != 0.0]  # fmt: skip
    if off:
        warnings.warn(
            f"{robot.name}: the coupled motors' rotor inertias reach the joints with "
            f"off-diagonal terms {', '.join(off)} (kg m²), which a joint armature cannot "
            "hold: only the diagonal is recorded",
            ExciteWarning,
            stacklevel=3,
        )
    joints = sorted({j for m in found for j in np.flatnonzero(ident.transmission.matrix[m])})
    return {robot.joint_names[j]: float(reflected[j, j]) for j in joints}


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

"""The robot's collision geometry: the URDF's ``<collision>`` elements and the pairs that
may meet.

:func:`load_geometry` reads the geometry into a Pinocchio ``GeometryModel`` (coal shapes
and meshes, through the same package folders as the visual meshes); :func:`self_pairs`
gives it the pairs of the robot's own bodies a design must keep apart. Left out, each
with its reason (:attr:`Robot.left_out_pairs <excite.model.robot.Robot>`):

* two geometries on one rigid body (the same Pinocchio joint after locking): their
  distance never changes;
* two links joined by one URDF joint ("adjacent"): their meshes touch at the joint by
  design;
* the pairs an SRDF disables (``<disable_collisions link1= link2=/>``);
* pairs already in contact (distance below :data:`CONTACT`) at the rest pose
  (:func:`~excite.model.limits.rest_position`, where every design starts and ends),
  announced by an ExciteWarning that names them.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import CollisionError, ExciteWarning, OptionError

__all__ = ["CONTACT", "body_name", "load_geometry", "read_srdf", "self_pairs"]

#: Two bodies closer than this (m) at the rest pose are in contact there.
CONTACT = 1e-3


def load_geometry(
    model: pin.Model, path: Path, dirs: Sequence[str], description: Any
) -> pin.GeometryModel | None:
    """The URDF's collision geometry (no pairs yet), or None: silently when the URDF
    has no ``<collision>`` element, with a warning naming ``package_dirs`` when its
    meshes cannot be loaded."""
    if not any(link.collisions for link in description.links):
        return None
    try:
        return pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.COLLISION, package_dirs=list(dirs)
        )
    except Exception as exc:  # missing meshes: a design without collision constraints
        warnings.warn(
            f"{path}: collision meshes could not be loaded ({exc}); the robot loads without "
            "collision geometry and is designed without collision constraints (give the "
            "folders that hold the package:// meshes: load_robot(..., package_dirs=[...]) or "
            "excite --package-dir DIR)",
            ExciteWarning,
            stacklevel=4,
        )
        return None


def body_name(model: pin.Model, geometry: pin.GeometryObject) -> str:
    """The URDF link a geometry belongs to."""
    return str(model.frames[geometry.parentFrame].name)


def read_srdf(path: str | Path, links: Sequence[str], strict: bool = True) -> list[tuple[str, str]]:
    """The link pairs an SRDF disables; with ``strict`` False, pairs naming a link the
    robot lacks are skipped (example-robot-data's talos_arm finds the SRDF of the whole
    Talos).

    Raises
    ------
    CollisionError
        The file cannot be read or parsed, or (``strict``) names a link the robot lacks.
    """
    path = Path(path)
    try:
        root = ElementTree.parse(path).getroot()
    except (OSError, ElementTree.ParseError) as exc:
        raise CollisionError(f"{path}: cannot read the SRDF: {exc}") from None
    known = set(links)
    pairs = []
    for element in root.iter("disable_collisions"):
        pair = (element.get("link1", ""), element.get("link2", ""))
        if not strict and not set(pair) <= known:
            continue
        for name in pair:
            if name not in known:
                raise CollisionError(
                    f"{path}: <disable_collisions> names link {name!r}, which the robot "
                    f"lacks (its links: {', '.join(sorted(known))})",
                    pair=pair,
                )
        pairs.append(pair)
    return pairs


def self_pairs(
    model: pin.Model,
    geometry: pin.GeometryModel,
    description: Any,
    rest: np.ndarray,
    srdf: str | Path | None,
    strict: bool = True,
) -> tuple[pin.GeometryModel, dict[tuple[str, str], str]]:
    """A copy of ``geometry`` with the pairs of the robot's bodies that may meet, and
    ``{(link, link): reason}`` of the pairs left out (see the module's docstring).

    ``rest`` is the Pinocchio configuration of the rest pose; ``strict``: whether the
    SRDF was given (then a link the robot lacks is an error) or found."""
    geometry = geometry.copy()
    geometry.removeAllCollisionPairs()
    links = [str(link.name) for link in description.links]
    joined = {frozenset((j.parent, j.child)) for j in description.joints}
    disabled = set()
    if srdf is not None:
        if not Path(srdf).is_file():
            raise OptionError(f"srdf: {srdf}: no such file", argument="srdf")
        disabled = {frozenset(p) for p in read_srdf(srdf, links, strict)}
    left_out: dict[tuple[str, str], str] = {}
    objects = geometry.geometryObjects
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            a, b = objects[i], objects[j]
            names = (body_name(model, a), body_name(model, b))
            if a.parentJoint == b.parentJoint:
                if names[0] != names[1]:
                    left_out[names] = "one rigid body"
                continue
            if frozenset(names) in joined:
                left_out[names] = "adjacent"
            elif frozenset(names) in disabled:
                left_out[names] = "disabled by the SRDF"
            else:
                geometry.addCollisionPair(pin.CollisionPair(i, j))
    data, geometry_data = model.createData(), geometry.createData()
    pin.computeDistances(model, data, geometry, geometry_data, rest)
    touching = [
        k for k, result in enumerate(geometry_data.distanceResults) if result.min_distance < CONTACT
    ]
    if touching:
        pairs = [geometry.collisionPairs[k] for k in touching]
        found = sorted(
            {
                (body_name(model, objects[p.first]), body_name(model, objects[p.second]))
                for p in pairs
            }
        )
        for k in sorted(touching, reverse=True):
            geometry.removeCollisionPair(geometry.collisionPairs[k])
        for names in found:
            left_out[names] = "in contact at the rest pose"
        warnings.warn(
            f"{len(found)} {'pair' if len(found) == 1 else 'pairs'} of bodies in contact at "
            "the rest pose, left out of the collision checks: "
            f"{', '.join(f'{a}-{b}' for a, b in found)}",
            ExciteWarning,
            stacklevel=4,
        )
    return geometry, left_out


def find_srdf(loader: Any, model_path: str) -> Path | None:
    """The SRDF an example-robot-data robot ships, if any."""
    name = getattr(loader, "srdf_filename", "")
    if not name:
        return None
    path = Path(model_path, loader.path, getattr(loader, "srdf_subpath", "srdf"), name)
    return path.resolve() if path.is_file() else None


def as_mapping(pairs: Mapping[tuple[str, str], str]) -> dict[str, str]:
    """``{"a-b": reason}``, for JSON and summaries."""
    return {f"{a}-{b}": reason for (a, b), reason in pairs.items()}

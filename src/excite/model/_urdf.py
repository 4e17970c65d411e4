"""URDF text in and out, with yourdfpy and Pinocchio (private).

Reading: the XML is checked (with line numbers) and parsed with yourdfpy first, so that
what Pinocchio's parser (urdfdom) would refuse, or build wrong, is refused here with a
message naming the element; the model and its geometry come from Pinocchio, reduced by
locked joints (``pinocchio.buildReducedModel``). Writing: a copy with new inertials.
"""

from __future__ import annotations

import io
import logging
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ExciteWarning, LimitError, OptionError, RobotError
from ._urdfcheck import check_structure
from .collision import find_srdf
from .limits import LIMIT_FIELDS, UNLIMITED

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "armature_table",
    "check_inertials",
    "check_joints",
    "given_dirs",
    "locks",
    "parse",
    "read",
    "read_metadata",
    "reduce",
    "resolve",
    "urdf_limits",
    "visual_model",
    "write_inertials",
]

# Pinocchio joint models that carry one degree of freedom.
REVOLUTE = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
PRISMATIC = {"JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"}
CONTINUOUS = {
    "JointModelRUBX",
    "JointModelRUBY",
    "JointModelRUBZ",
    "JointModelRevoluteUnboundedUnaligned",
}


def read(path: Path) -> str:
    """The URDF's text, or a RobotError naming the file."""
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotError(f"{path}: cannot read the URDF: {exc}", path=str(path)) from None


def yourdfpy_urdf(xml: str) -> Any:  # yourdfpy.URDF
    """The URDF text parsed by yourdfpy, without meshes or scene graph, and quietly:
    yourdfpy logs (and retries) on recoverable input, which load_robot reports itself."""
    import yourdfpy

    quiet = logging.getLogger("yourdfpy")
    level = quiet.level
    quiet.setLevel(logging.CRITICAL)
    try:
        return yourdfpy.URDF.load(
            io.BytesIO(xml.encode("utf-8")),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    finally:
        quiet.setLevel(level)


def parse(path: Path, xml: str) -> Any:  # yourdfpy.Robot
    """The URDF checked by :func:`check_structure` and parsed by yourdfpy (no meshes, no
    scene graph)."""
    check_structure(path, xml)
    try:
        urdf = yourdfpy_urdf(xml)
    except Exception as exc:  # yourdfpy's URDFError, KeyError, ValueError, ...
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RobotError(f"{path}: malformed URDF: {first}", path=str(path)) from None
    return urdf.robot


def check_inertials(description: Any, path: Path) -> None:
    """Refuse a negative mass or an inertia that is not positive semidefinite (massless
    frames such as ``tool0`` stay allowed); announce inertias that break the triangle
    inequality (no rigid body has them)."""
    bent = []
    for link in description.links:
        inertial = link.inertial
        if inertial is None:
            continue
        mass = float(inertial.mass or 0.0)
        if not np.isfinite(mass) or mass < 0:
            raise RobotError(f"{path}: link {link.name!r} has mass {mass:g}; a mass must be >= 0",
                             path=str(path))  # fmt: skip
        inertia = np.asarray(inertial.inertia, dtype=float)
        moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        scale = max(float(np.abs(moments).max()), 1e-300)
        if moments[0] < -1e-9 * scale:
            raise RobotError(f"{path}: link {link.name!r} has an inertia with eigenvalue "
                             f"{moments[0]:.4g} kg m²; an inertia must be positive semidefinite",
                             path=str(path))  # fmt: skip
        if mass > 0 and moments[2] > (moments[0] + moments[1]) * (1 + 1e-6) + 1e-12 * scale:
            bent.append(link.name)
    if bent:
        warnings.warn(f"{path}: the inertias of links {bent} break the triangle inequality (a "
                      "principal moment larger than the sum of the other two): no rigid body has "
                      "them", ExciteWarning, stacklevel=3)  # fmt: skip


def build_model(path: Path, xml: str) -> pin.Model:
    """Pinocchio's model of the URDF, or a RobotError naming the file."""
    try:
        return pin.buildModelFromXML(xml)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError/IndexError
        raise RobotError(f"{path}: Pinocchio cannot build a model: {exc}", path=str(path)) from None


def visual_model(model: pin.Model, path: Path, dirs: Sequence[str]) -> pin.GeometryModel | None:
    """The visual geometry, or None (announced) when its meshes cannot be loaded."""
    try:
        return pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.VISUAL, package_dirs=list(dirs)
        )
    except Exception as exc:  # missing meshes: identification works without them
        warnings.warn(
            f"{path}: visual meshes could not be loaded ({exc}); the robot loads "
            "without a visual model and cannot be replayed (give the folders that hold "
            "the package:// meshes: load_robot(..., package_dirs=[...]), excite "
            "--package-dir DIR, or ROS_PACKAGE_PATH)",
            ExciteWarning,
            stacklevel=3,
        )
        return None


def locks(
    model: pin.Model,
    description: Any,
    locked: Sequence[str] | Mapping[str, float],
    path: Path,
) -> dict[str, float]:
    """``{joint: position}`` of the joints to lock: a name alone is locked at 0, or at
    the middle of its range when 0 is outside it."""
    if isinstance(locked, str) or not isinstance(locked, (Sequence, Mapping)):
        hint = f" (write [{locked!r}])" if isinstance(locked, str) else ""
        raise OptionError("locked_joints: expected a sequence of joint names or a {name: "
                          f"position}} mapping, got {locked!r}{hint}",
                          argument="locked_joints")  # fmt: skip
    items: dict[str, object] = dict(locked) if isinstance(locked, Mapping) else {}
    if not isinstance(locked, Mapping):
        for name in locked:
            if not isinstance(name, str):
                raise OptionError(
                    f"locked_joints: expected joint names, got {name!r}", argument="locked_joints"
                )
            items[name] = None
    joints = {j.name: j for j in description.joints}
    out: dict[str, float] = {}
    for name, value in items.items():
        if not model.existJointName(name):
            movable = list(model.names[1:])
            raise RobotError(
                f"locked_joints: {path} has no movable joint {name!r}; its joints are {movable}",
                path=str(path),
                joint=name,
            )
        joint = joints.get(name)
        limit = joint.limit if joint is not None and joint.type != "continuous" else None
        lo = limit.lower if limit is not None and limit.lower is not None else -np.inf
        hi = limit.upper if limit is not None and limit.upper is not None else np.inf
        if value is None:
            out[name] = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise OptionError(f"locked_joints[{name!r}]: expected a position (a number), got "
                              f"{value!r}", argument="locked_joints")  # fmt: skip
        position = float(value)
        if not lo <= position <= hi:  # NaN included
            raise LimitError(f"locked_joints[{name!r}]: {position:g} is outside the joint's "
                             f"range [{lo:g}, {hi:g}]", joint=name, value=position,
                             bound=hi if position > hi else lo)  # fmt: skip
        out[name] = position
    return out


def reduce(
    model: pin.Model, geometries: Sequence[pin.GeometryModel | None], locked: Mapping[str, float]
) -> tuple[pin.Model, list[pin.GeometryModel | None]]:
    """The model and its geometry models (visual, collision; None where absent) with the
    locked joints fixed at their positions."""
    if not locked:
        return model, list(geometries)
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked.items():
        joint_id = model.getJointId(name)
        joint = model.joints[joint_id]
        if joint.nq == 1:
            q_ref[joint.idx_q] = value
        elif joint.nq == 2 and joint.nv == 1:
            q_ref[joint.idx_q : joint.idx_q + 2] = (np.cos(value), np.sin(value))
        ids.append(joint_id)
    present = [g for g in geometries if g is not None]
    if not present:
        return pin.buildReducedModel(model, ids, q_ref), list(geometries)
    reduced, built = pin.buildReducedModel(model, present, ids, q_ref)
    out = iter(built)
    return reduced, [None if g is None else next(out) for g in geometries]


def check_joints(model: pin.Model, description: Any, path: Path) -> None:
    """Refuse floating bases, multi-DOF joints and mimic joints, naming the joint."""
    kinds = {j.name: j for j in description.joints}
    for joint in description.joints:
        if joint.type in ("floating", "planar") and model.existJointName(joint.name):
            raise RobotError(f"{path}: joint {joint.name!r} is {joint.type}; excite handles "
                             "fixed-base robots with revolute, prismatic and continuous joints "
                             "only", path=str(path), joint=joint.name)  # fmt: skip
    for i in range(1, model.njoints):
        name = model.names[i]
        short = model.joints[i].shortname()
        if short not in REVOLUTE | PRISMATIC | CONTINUOUS:
            raise RobotError(f"{path}: joint {name!r} ({short}) is not supported; excite "
                             "handles revolute, prismatic and continuous joints only",
                             path=str(path), joint=name)  # fmt: skip
        urdf_joint = kinds.get(name)
        if urdf_joint is not None and urdf_joint.mimic is not None:
            raise RobotError(f"{path}: joint {name!r} mimics {urdf_joint.mimic.joint!r}; mimic "
                             f"joints are not supported: lock it with locked_joints=[{name!r}]",
                             path=str(path), joint=name)  # fmt: skip
    if model.nv == 0:
        raise RobotError(f"{path}: the robot has no movable joint", path=str(path))


def urdf_limits(
    model: pin.Model, description: Any
) -> tuple[dict[str, np.ndarray], list[tuple[int, str, str]]]:
    """Limits read from the URDF, NaN marking "not given" (filled or refused by
    :func:`~excite.model.limits.merge_limits`), and the non-positive placeholders read as
    inf: (DOF index, limit field, description)."""
    joints = {j.name: j for j in description.joints}
    n = model.nv
    out = {key: np.full(n, np.nan) for key in LIMIT_FIELDS}
    placeholders: list[tuple[int, str, str]] = []
    for k, name in enumerate(model.names[1:]):
        joint = joints[name]
        limit = joint.limit
        if joint.type == "continuous":
            out["q_min"][k], out["q_max"][k] = -np.pi, np.pi
        elif limit is not None:
            if limit.lower is not None:
                out["q_min"][k] = limit.lower
            if limit.upper is not None:
                out["q_max"][k] = limit.upper
        for key, attribute in (("qd_max", "velocity"), ("tau_max", "effort")):
            value = None if limit is None else getattr(limit, attribute)
            if value is None or not np.isfinite(value) or value >= UNLIMITED:
                out[key][k] = np.inf
            elif value <= 0:  # a placeholder some exporters write: no limit known
                out[key][k] = np.inf
                placeholders.append((k, key, f"{name}: {attribute}={value}"))
            else:
                out[key][k] = value
    return out, placeholders


def write_inertials(
    xml: str,
    path: Path,
    bodies: Mapping[str, tuple[float, np.ndarray, np.ndarray]],
    welded: set[str],
    *,
    urdf_path: Path,
    package_dirs: Sequence[str],
    absolute_meshes: bool,
) -> Path:
    """Write a copy of the URDF whose joints' child links carry new inertials.

    Parameters
    ----------
    xml
        The URDF text.
    path
        Where to write the copy.
    bodies
        ``{joint name: (mass, centre of mass, inertia about it)}`` in the child link's
        frame: that link gets this ``<inertial>``.
    welded
        Names of the fixed and locked joints: links welded to an identified body, whose
        inertia Pinocchio had merged into it, get an ``<inertial>`` of mass 0 (their mass
        is in the body's; none at all would be announced as a link left massless).
    urdf_path, package_dirs
        Where the URDF and its ``package://`` folders are, to rewrite mesh references.
    absolute_meshes
        Rewrite mesh references (``package://`` or relative) as absolute paths, so that
        the copy loads from any folder.
    """
    import yourdfpy

    try:
        urdf = yourdfpy_urdf(xml)
    except Exception as exc:  # it parsed at load time; be explicit anyway
        raise RobotError(
            f"{urdf_path}: cannot re-read the URDF: {exc}", path=str(urdf_path)
        ) from None
    joints = {j.name: j for j in urdf.robot.joints}
    links = {link.name: link for link in urdf.robot.links}
    children: dict[str, list[str]] = {}
    for joint in urdf.robot.joints:
        if joint.name in welded or joint.type == "fixed":
            children.setdefault(joint.parent, []).append(joint.child)
    for name, (mass, com, inertia) in bodies.items():
        child = joints[name].child
        origin = np.eye(4)
        origin[:3, 3] = com
        links[child].inertial = yourdfpy.Inertial(origin=origin, mass=float(mass), inertia=inertia)
        stack = list(children.get(child, []))
        while stack:
            link = stack.pop()
            links[link].inertial = yourdfpy.Inertial(mass=0.0, inertia=np.zeros((3, 3)))
            stack.extend(children.get(link, []))
    if absolute_meshes:
        _absolute_meshes(urdf, urdf_path, package_dirs)
    try:
        urdf.write_xml_file(path)
    except OSError as exc:
        raise OptionError(f"{path}: cannot write the URDF: {exc}", argument="path") from None
    return path


def _absolute_meshes(urdf: Any, urdf_path: Path, package_dirs: Sequence[str]) -> None:
    """Rewrite mesh references (package:// or relative) as absolute paths."""
    for link in urdf.robot.links:
        for item in (*link.visuals, *link.collisions):
            mesh = item.geometry.mesh if item.geometry is not None else None
            if mesh is None or not mesh.filename:
                continue
            name = mesh.filename
            if name.startswith("package://"):
                relative = name[len("package://") :]
                for folder in package_dirs:
                    candidate = Path(folder, relative)
                    if candidate.is_file():
                        mesh.filename = str(candidate.resolve())
                        break
            elif not name.startswith(("/", "file://")):
                candidate = urdf_path.parent / name
                if candidate.is_file():
                    mesh.filename = str(candidate.resolve())


def armature_table(table: object, joints: Sequence[str], path: Path | None) -> dict[str, float]:
    """The ``[armature]`` table of a robot's metadata TOML: ``joint = Ia`` (>= 0,
    finite) for joints of the robot."""
    if not isinstance(table, Mapping):
        raise RobotError(f"{path}: [armature] must be a table of joint = value", path=str(path))
    out = {}
    for joint, value in table.items():
        if joint not in joints:
            raise RobotError(f"{path}: [armature] names {joint!r}, not a joint of the robot "
                             f"{list(joints)}", path=str(path), joint=str(joint))  # fmt: skip
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not (np.isfinite(value) and value >= 0)
        ):
            raise RobotError(f"{path}: [armature] {joint} = {value!r}: expected a rotor "
                             "inertia >= 0", path=str(path), joint=str(joint))  # fmt: skip
        out[str(joint)] = float(value)
    return out


def given_dirs(given: Sequence[str | os.PathLike[str]]) -> tuple[str, ...]:
    if isinstance(given, (str, os.PathLike)):
        raise OptionError(
            f"package_dirs: expected a sequence of folders, got {given!r} (write [{given!r}])",
            argument="package_dirs",
        )
    out: list[str] = []
    for folder in given:
        path = Path(folder).expanduser()
        if not path.is_dir():
            raise OptionError(f"package_dirs: {path} is not a folder", argument="package_dirs")
        out.append(str(path.resolve()))
    return tuple(dict.fromkeys(out))


def resolve(
    source: str | os.PathLike[str], robots: Path
) -> tuple[Path, str, Path | None, tuple[str, ...], str, Path | None]:
    """(URDF path, name, metadata path, package dirs, source to load it again, the SRDF
    an example-robot-data robot ships); ``robots`` the folder of the shipped robots."""
    if not isinstance(source, (str, os.PathLike)):
        raise OptionError(
            f"source: expected a URDF path or a robot name, got {type(source).__name__}",
            argument="source",
        )
    text = os.fspath(source)
    path = Path(text).expanduser()
    if isinstance(source, os.PathLike) or text.lower().endswith(".urdf") or path.is_file():
        if not path.is_file():
            raise RobotError(f"{path}: no such URDF file", path=str(path))
        path = path.resolve()
        metadata = path.with_suffix(".toml")
        dirs = (str(path.parent), str(path.parent.parent), str(path.parent.parent.parent))
        return path, path.stem, metadata if metadata.is_file() else None, dirs, str(path), None

    shipped = robots / f"{text}.urdf"
    if shipped.is_file():
        metadata = shipped.with_suffix(".toml")
        return (
            shipped,
            text,
            metadata if metadata.is_file() else None,
            (str(shipped.parent),),
            text,
            None,
        )

    try:
        from example_robot_data import robots_loader
    except ImportError:  # pragma: no cover - the package is a dependency
        robots_loader = None
    if robots_loader is not None and text in robots_loader.ROBOTS:
        loader = robots_loader.ROBOTS[text]
        if not loader.urdf_filename:
            raise RobotError(
                f"example-robot-data robot {text!r} is described by SDF only; excite reads URDF"
            )
        if loader.free_flyer:
            raise RobotError(
                f"example-robot-data robot {text!r} has a floating base; excite handles "
                "fixed-base robots only (load a fixed-base URDF by path instead)"
            )
        relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
        model_path = loader.model_path or robots_loader.getModelPath(relative)
        path = Path(model_path, relative).resolve()
        root = str(Path(model_path, "..", "..").resolve())
        return path, text, None, (root,), text, find_srdf(loader, model_path)

    names = ", ".join(sorted(p.stem for p in robots.glob("*.urdf"))) or "none"
    raise RobotError(
        f"unknown robot {text!r}: not a URDF file, not a robot shipped in {robots} "
        f"({names}), nor an example-robot-data robot (e.g. 'ur5', 'panda')"
    )


def read_metadata(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise RobotError(f"{path}: cannot read the metadata: {exc}", path=str(path)) from None

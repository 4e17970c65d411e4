"""URDF text in and out, with yourdfpy and Pinocchio (private).

Reading: the XML is checked (with line numbers) and parsed with yourdfpy first, so that
what Pinocchio's parser (urdfdom) would refuse, or build wrong, is refused here with a
message naming the element; the model and its geometry come from Pinocchio, reduced by
locked joints (``pinocchio.buildReducedModel``). Writing: a copy with new inertials.
"""

from __future__ import annotations

import io
import logging
import warnings
import xml.etree.ElementTree as ElementTree
import xml.parsers.expat as expat
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import pinocchio as pin

from ._tolerances import AXIS_SQUARE
from .errors import ExciteWarning, LimitError, OptionError, RobotError
from .limits import LIMIT_FIELDS, UNLIMITED

__all__ = [
    "armature_table",
    "check_inertials",
    "check_joints",
    "locks",
    "parse",
    "read",
    "reduce",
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


#: What URDF requires (urdfdom fails, or yourdfpy guesses, without it), by element path
#: below ``<robot>``: attributes and ``<child>`` elements.
REQUIRED = {"link": ("name",), "joint": ("name", "type", "<parent>", "<child>"),
            "joint/parent": ("link",), "joint/child": ("link",), "joint/mimic": ("joint",),
            "link/inertial": ("<mass>", "<inertia>"), "link/inertial/mass": ("value",),
            "link/inertial/inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}  # fmt: skip
#: Numeric attributes below ``<link>`` and ``<joint>``, by tag: how many numbers.
NUMBERS = {"origin": {"xyz": 3, "rpy": 3}, "axis": {"xyz": 3}, "mass": {"value": 1},
           "inertia": dict.fromkeys(REQUIRED["link/inertial/inertia"], 1),
           "limit": dict.fromkeys(("lower", "upper", "effort", "velocity"), 1),
           "mimic": {"multiplier": 1, "offset": 1},
           "dynamics": {"damping": 1, "friction": 1}}  # fmt: skip
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def _finite(text: str, count: int) -> bool:
    """Whether ``text`` is ``count`` finite numbers as urdfdom reads them (a single one
    without spaces; no nan or inf)."""
    words = text.split()
    try:
        values = np.array(words, dtype=float)
    except ValueError:
        return False
    return len(words) == count and (count > 1 or words == [text]) and np.isfinite(values).all()


def check_structure(path: Path, xml: str) -> None:
    """Refuse XML that is not a URDF, naming the file, the line, the element and what it
    lacks: :data:`REQUIRED`, :data:`NUMBERS`, a joint type, unique link names, links
    that exist, one root link; a revolute or prismatic joint's ``<limit lower= upper=
    effort= velocity=>`` (any ``<limit>`` needs the last two); a zero axis of a moving
    joint, from which Pinocchio builds a wrong joint (it normalises any other axis, as
    URDF intends). Announce moving links with geometry and no ``<inertial>``."""
    builder, parser, lines = ElementTree.TreeBuilder(), expat.ParserCreate(), {}

    def start(tag: str, attributes: dict[str, str]) -> None:
        lines[id(builder.start(tag, attributes))] = parser.CurrentLineNumber

    parser.StartElementHandler, parser.EndElementHandler = start, builder.end
    try:
        parser.Parse(xml, True)
    except expat.ExpatError as exc:
        raise RobotError(f"{path}: malformed URDF: {exc}", path=str(path)) from None

    def fail(element: ElementTree.Element, text: str, joint: str | None = None) -> NoReturn:
        raise RobotError(f"{path}: line {lines[id(element)]}: {text}", path=str(path), joint=joint)

    def check(element: ElementTree.Element, key: str, owner: str, joint: str | None) -> None:
        for need in REQUIRED.get(key, ()):
            if element.get(need) is None and element.find(need.strip("<>")) is None:
                wants = ", ".join(n if n[0] == "<" else repr(n) for n in REQUIRED[key])
                thing = need if need[0] == "<" else f"{need!r} attribute"
                fail(element, f"malformed URDF: {owner} has no {thing}; a URDF <{element.tag}> "
                     f"has {wants}", joint)  # fmt: skip
        for attribute, count in NUMBERS.get(element.tag, {}).items() if "/" in key else ():
            if (text := element.get(attribute)) is not None and not _finite(text, count):
                what = "a finite number" if count == 1 else f"{count} finite numbers"
                fail(element, f"malformed URDF: {owner}: {attribute}={text!r} is not {what}", joint)
        for sub in element:
            check(sub, f"{key}/{sub.tag}", f"the <{sub.tag}> of {owner}", joint)

    if (root := builder.close()).tag != "robot" or root.get("name") is None:
        problem = "has no 'name' attribute" if root.tag == "robot" else "is not <robot>"
        fail(root, f"not a URDF: the root element <{root.tag}> {problem}; a URDF's root is "
             "<robot name=>")  # fmt: skip
    for element in (elements := [e for e in root if e.tag in ("link", "joint")]):
        name = element.get("name")
        owner = f"<{element.tag}>" if name is None else f"{element.tag} {name!r}"
        check(element, element.tag, owner, name if element.tag == "joint" else None)
    links: dict[str, ElementTree.Element] = {}
    for link in (e for e in elements if e.tag == "link"):
        if links.setdefault(str(link.get("name")), link) is not link:
            fail(link, f"malformed URDF: a second <link name={link.get('name')!r}>")
    if not links:
        fail(root, "malformed URDF: no <link>")
    parent: dict[str, tuple[str, str]] = {}  # child link: (parent link, joint type)
    for joint in (e for e in elements if e.tag == "joint"):
        name, kind, limit = joint.get("name"), str(joint.get("type")), joint.find("limit")
        if kind not in JOINT_TYPES:
            fail(joint, f"malformed URDF: joint {name!r} has type {kind!r}; URDF's joint types "
                 f"are {list(JOINT_TYPES)}", name)  # fmt: skip
        ends = [str(joint.find(role).get("link")) for role in ("parent", "child")]  # type: ignore[union-attr]
        for role, end in zip(("parent", "child"), ends, strict=True):
            if end not in links:
                fail(joint, f"malformed URDF: joint {name!r} has {role} link {end!r}, not a "
                     "<link> of the robot", name)  # fmt: skip
        parent[ends[1]] = (ends[0], kind)
        bounded = kind in ("revolute", "prismatic")
        if limit is None and bounded:
            fail(joint, f"joint {name!r} is {kind} but has no <limit>; URDF requires <limit "
                 "lower= upper= effort= velocity=> for it", name)  # fmt: skip
        needed = ["lower", "upper"] * bounded + ["effort", "velocity"]
        if limit is not None and (missing := [a for a in needed if limit.get(a) is None]):
            fail(limit, f"joint {name!r}: <limit> lacks {missing}; URDF requires {needed} for "
                 f"a {kind} joint", name)  # fmt: skip
        axis = joint.find("axis")
        xyz = "1 0 0" if axis is None else axis.get("xyz", "1 0 0")  # URDF's default
        square = sum(v * v for v in map(float, xyz.split()))  # inf when it overflows
        if (bounded or kind == "continuous") and not AXIS_SQUARE <= square < np.inf:
            fail(joint, f"joint {name!r} ({kind}) has axis xyz={xyz!r}, which Pinocchio cannot "
                 f"normalise (squared norm {square:g}); give the axis's direction, e.g. "
                 "xyz='0 0 1'", name)  # fmt: skip
    if len(roots := [name for name in links if name not in parent]) != 1:
        fail(root, f"malformed URDF: links {roots} have no parent joint; a URDF is a tree with "
             "one root link")  # fmt: skip
    bare = []  # links with geometry, no inertial, and a joint that moves them
    for name, link in links.items():
        up, moves = name, False
        for _ in parent:  # one step per joint at most
            if up not in parent:
                break
            up, kind = parent[up]
            moves |= kind != "fixed"
        if moves and link.find("inertial") is None and {"visual", "collision"} & {
                e.tag for e in link}:  # fmt: skip
            bare.append(name)
    if bare:
        warnings.warn(f"{path}: links {bare} have <visual> or <collision> geometry but no "
                      "<inertial>, so the model takes them as massless; give each link that has "
                      "mass its <inertial>", ExciteWarning, stacklevel=4)  # fmt: skip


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
    model: pin.Model, visual: pin.GeometryModel | None, locked: Mapping[str, float]
) -> tuple[pin.Model, pin.GeometryModel | None]:
    """The model (and visual model) with the locked joints fixed at their positions."""
    if not locked:
        return model, visual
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
    if visual is None:
        return pin.buildReducedModel(model, ids, q_ref), None
    reduced, geoms = pin.buildReducedModel(model, [visual], ids, q_ref)
    return reduced, geoms[0]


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
    :func:`~excite.limits.merge_limits`), and the non-positive placeholders read as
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

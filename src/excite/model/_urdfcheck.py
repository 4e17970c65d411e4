"""The structure a URDF must have, checked before Pinocchio reads it (private): the
elements and attributes URDF requires, numbers that are numbers, a tree of links, joint
axes Pinocchio can normalise; links left massless announced. Each refusal names the
file, the line and what is missing."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ElementTree
import xml.parsers.expat as expat
from pathlib import Path
from typing import NoReturn

import numpy as np

from .._tolerances import AXIS_SQUARE
from ..errors import ExciteWarning, RobotError

__all__ = ["JOINT_TYPES", "NUMBERS", "REQUIRED", "check_structure"]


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
    lacks: :data:`REQUIRED`, :data:`NUMBERS`, a joint type, unique link and joint names,
    links that exist, one parent joint per link and one root link (a tree); a revolute
    or prismatic joint's ``<limit lower= upper= effort= velocity=>`` (any ``<limit>``
    needs the last two); a zero axis of a moving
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
    parent: dict[str, tuple[str, str, str]] = {}  # child link: (parent link, type, joint)
    joints: dict[str, ElementTree.Element] = {}
    for joint in (e for e in elements if e.tag == "joint"):
        name, kind, limit = joint.get("name"), str(joint.get("type")), joint.find("limit")
        if kind not in JOINT_TYPES:
            fail(joint, f"malformed URDF: joint {name!r} has type {kind!r}; URDF's joint types "
                 f"are {list(JOINT_TYPES)}", name)  # fmt: skip
        if (first := joints.setdefault(str(name), joint)) is not joint:
            fail(joint, f"malformed URDF: a second <joint name={name!r}> (the first is on line "
                 f"{lines[id(first)]})", name)  # fmt: skip
        ends = [str(joint.find(role).get("link")) for role in ("parent", "child")]  # type: ignore[union-attr]
        for role, end in zip(("parent", "child"), ends, strict=True):
            if end not in links:
                fail(joint, f"malformed URDF: joint {name!r} has {role} link {end!r}, not a "
                     "<link> of the robot", name)  # fmt: skip
        if ends[1] in parent:
            fail(joint, f"malformed URDF: link {ends[1]!r} is the child of joint {name!r} and "
                 f"of joint {parent[ends[1]][2]!r}; in a URDF's tree each link has one parent "
                 "joint", name)  # fmt: skip
        parent[ends[1]] = (ends[0], kind, str(name))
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
    if not (roots := [name for name in links if name not in parent]):
        fail(root, "malformed URDF: every link has a parent joint, so the joints form a loop; "
             "a URDF is a tree with one root link")  # fmt: skip
    if len(roots) > 1:
        fail(root, f"malformed URDF: links {roots} have no parent joint; a URDF is a tree with "
             "one root link")  # fmt: skip
    bare = []  # links with geometry, no inertial, and a joint that moves them
    for name, link in links.items():
        up, moves = name, False
        for _ in parent:  # one step per joint at most
            if up not in parent:
                break
            up, kind, _ = parent[up]
            moves |= kind != "fixed"
        if moves and link.find("inertial") is None and {"visual", "collision"} & {
                e.tag for e in link}:  # fmt: skip
            bare.append(name)
    if bare:
        warnings.warn(f"{path}: links {bare} have <visual> or <collision> geometry but no "
                      "<inertial>, so the model takes them as massless; give each link that has "
                      "mass its <inertial>", ExciteWarning, stacklevel=4)  # fmt: skip

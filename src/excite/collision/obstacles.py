"""What stands around the robot: the floor, boxes, spheres and cylinders, and the clearance.

Everything is in the robot's base frame (the URDF's root link), in metres. An
:class:`Environment` is what a design keeps away from and what a trajectory file carries:
the floor's height (``None``: no floor), the obstacles, and the clearance, the smallest
distance allowed between any two bodies that may meet.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import OptionError

__all__ = [
    "CLEARANCE",
    "FLOOR",
    "Box",
    "Cylinder",
    "Environment",
    "Obstacle",
    "Sphere",
    "environment",
    "parse_obstacle",
]

#: The default clearance (m): 2 cm between any two bodies that may meet, the floor and the
#: obstacles included. A margin for the collision meshes' own error (they are drawn a few
#: millimetres outside the parts) and for tracking errors of a real controller.
CLEARANCE = 0.02
#: The default floor: the plane the base stands on, z = 0 in the base frame.
FLOOR = 0.0


def _vector(value: Any, size: int, name: str) -> tuple[float, ...]:
    """``value`` as ``size`` finite floats, or an OptionError naming ``name``."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise OptionError(f"{name}: expected {size} numbers, got {value!r}",
                          argument="obstacles") from None  # fmt: skip
    if array.shape != (size,):
        raise OptionError(f"{name}: expected {size} numbers, got shape {array.shape}",
                          argument="obstacles")  # fmt: skip
    if not np.all(np.isfinite(array)):
        raise OptionError(f"{name}: expected finite numbers, got {array.tolist()}",
                          argument="obstacles")  # fmt: skip
    return tuple(float(v) for v in array)


def _length(value: Any, name: str) -> float:
    (number,) = _vector([value] if np.ndim(value) == 0 else value, 1, name)
    if number <= 0:
        raise OptionError(f"{name}: expected a positive length (m), got {number:g}",
                          argument="obstacles")  # fmt: skip
    return number


def _rotation(rpy: tuple[float, float, float]) -> np.ndarray:
    return np.asarray(pin.rpy.rpyToMatrix(*rpy))


@dataclass(frozen=True)
class Box:
    """A box: its centre, its full edge lengths along its own axes, and their
    orientation (roll, pitch, yaw about the base frame's x, y, z, as in URDF)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "box"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, f"{self.name}: center"))
        size = _vector(self.size, 3, f"{self.name}: size")
        if min(size) <= 0:
            raise OptionError(f"{self.name}: size: expected positive edge lengths (m), got "
                              f"{list(size)}", argument="obstacles")  # fmt: skip
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "rpy", _vector(self.rpy, 3, f"{self.name}: rpy"))

    def placement(self) -> pin.SE3:
        """The box's frame in the base frame."""
        return pin.SE3(_rotation(self.rpy), np.array(self.center))

    def shape(self) -> Any:
        """The coal shape (centred on its frame)."""
        import coal

        return coal.Box(*self.size)

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "box", "name": self.name, "center": list(self.center),
                "size": list(self.size), "rpy": list(self.rpy)}  # fmt: skip


@dataclass(frozen=True)
class Sphere:
    """A sphere: its centre and radius."""

    center: tuple[float, float, float]
    radius: float
    name: str = "sphere"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, f"{self.name}: center"))
        object.__setattr__(self, "radius", _length(self.radius, f"{self.name}: radius"))

    def placement(self) -> pin.SE3:
        return pin.SE3(np.eye(3), np.array(self.center))

    def shape(self) -> Any:
        import coal

        return coal.Sphere(self.radius)

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "sphere", "name": self.name, "center": list(self.center),
                "radius": self.radius}  # fmt: skip


@dataclass(frozen=True)
class Cylinder:
    """A cylinder: its centre, radius and length along its own z axis, oriented by
    ``rpy`` (a post, a column: ``rpy=(0, 0, 0)`` stands it upright)."""

    center: tuple[float, float, float]
    radius: float
    length: float
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "cylinder"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, f"{self.name}: center"))
        object.__setattr__(self, "radius", _length(self.radius, f"{self.name}: radius"))
        object.__setattr__(self, "length", _length(self.length, f"{self.name}: length"))
        object.__setattr__(self, "rpy", _vector(self.rpy, 3, f"{self.name}: rpy"))

    def placement(self) -> pin.SE3:
        return pin.SE3(_rotation(self.rpy), np.array(self.center))

    def shape(self) -> Any:
        import coal

        return coal.Cylinder(self.radius, self.length)

    def as_dict(self) -> dict[str, Any]:
        return {"kind": "cylinder", "name": self.name, "center": list(self.center),
                "radius": self.radius, "length": self.length, "rpy": list(self.rpy)}  # fmt: skip


Obstacle = Box | Sphere | Cylinder
_KINDS: dict[str, type] = {"box": Box, "sphere": Sphere, "cylinder": Cylinder}


@dataclass(frozen=True)
class Environment:
    """The floor, the obstacles and the clearance a trajectory keeps from them.

    Attributes
    ----------
    floor
        The height (m) of the plane the base stands on, in the base frame, or None (no
        floor). The bodies of the base and of the first moving link may touch it.
    obstacles
        Boxes, spheres and cylinders, in the base frame, named uniquely.
    clearance
        The smallest distance (m) allowed between the robot's bodies, and between them
        and the floor and the obstacles.
    """

    floor: float | None = FLOOR
    obstacles: tuple[Obstacle, ...] = ()
    clearance: float = CLEARANCE

    def __bool__(self) -> bool:
        """Whether anything stands around the robot (the floor or an obstacle)."""
        return self.floor is not None or bool(self.obstacles)

    def as_dict(self) -> dict[str, Any]:
        return {"floor": self.floor, "clearance": self.clearance,
                "obstacles": [o.as_dict() for o in self.obstacles]}  # fmt: skip

    @classmethod
    def from_dict(cls, document: Mapping[str, Any]) -> Environment:
        """The inverse of :meth:`as_dict` (OptionError on a bad document)."""
        items = []
        for item in document.get("obstacles", ()):
            try:
                fields = dict(item)
                kind = fields.pop("kind", None)
                if kind not in _KINDS:
                    raise OptionError(f"obstacle: unknown kind {kind!r}; accepted: "
                                      f"{list(_KINDS)}", argument="obstacles")  # fmt: skip
                items.append(_KINDS[kind](**fields))
            except (TypeError, ValueError) as exc:
                raise OptionError(f"obstacle {item!r}: {exc}", argument="obstacles") from None
        return environment(items, document.get("floor"), document.get("clearance", CLEARANCE))

    def describe(self) -> str:
        """One line: the floor, the obstacles and the clearance."""
        floor = "no floor" if self.floor is None else f"floor at z = {self.floor:g} m"
        things = ", ".join(o.name for o in self.obstacles) or "no obstacle"
        return f"{floor}, {things}, clearance {self.clearance:g} m"


def environment(
    obstacles: Iterable[Obstacle] | None = None,
    floor: float | None = FLOOR,
    clearance: float = CLEARANCE,
) -> Environment:
    """Check and gather a design's surroundings; obstacles left with their kind's default
    name are numbered (``box 1``, ``box 2``, ...).

    Raises
    ------
    OptionError
        An obstacle that is not a Box, Sphere or Cylinder, two with the same name, a
        floor or a clearance that is not a finite number, or a clearance <= 0.
    """
    if floor is not None:
        if (
            isinstance(floor, bool)
            or not isinstance(floor, (int, float))
            or not math.isfinite(floor)
        ):
            raise OptionError(f"floor: expected a height in metres or None, got {floor!r}",
                              argument="floor")  # fmt: skip
        floor = float(floor)
    if (isinstance(clearance, bool) or not isinstance(clearance, (int, float))
            or not math.isfinite(clearance) or clearance <= 0):  # fmt: skip
        raise OptionError(f"clearance: expected a positive distance in metres, got {clearance!r}",
                          argument="clearance")  # fmt: skip
    if isinstance(obstacles, (Box, Sphere, Cylinder)):
        obstacles = [obstacles]
    items = list(obstacles or ())
    counts: dict[str, int] = {}
    named = []
    for item in items:
        if not isinstance(item, (Box, Sphere, Cylinder)):
            raise OptionError(f"obstacles: expected excite.Box, Sphere or Cylinder, got {item!r}",
                              argument="obstacles")  # fmt: skip
        kind = type(item).__name__.lower()
        if item.name == kind:
            counts[kind] = counts.get(kind, 0) + 1
            item = dataclasses.replace(item, name=f"{kind} {counts[kind]}")
        named.append(item)
    names = [o.name for o in named]
    if len(set(names)) != len(names):
        raise OptionError(f"obstacles: names must differ, got {names}", argument="obstacles")
    return Environment(floor=floor, obstacles=tuple(named), clearance=float(clearance))


def parse_obstacle(text: str) -> Obstacle:
    """An obstacle from the command line's words: ``box:cx,cy,cz,sx,sy,sz``,
    ``sphere:cx,cy,cz,r`` or ``cylinder:cx,cy,cz,r,length`` (metres, base frame)."""
    kind, _, numbers = text.partition(":")
    try:
        values = [float(v) for v in numbers.split(",")]
    except ValueError:
        values = []
    expected = {"box": 6, "sphere": 4, "cylinder": 5}
    if kind not in expected or len(values) != expected[kind]:
        raise OptionError(f"--obstacle {text!r}: expected box:cx,cy,cz,sx,sy,sz, "
                          "sphere:cx,cy,cz,r or cylinder:cx,cy,cz,r,length (metres)",
                          argument="obstacle")  # fmt: skip
    if kind == "box":
        return Box(center=values[:3], size=values[3:])  # type: ignore[arg-type]
    if kind == "sphere":
        return Sphere(center=values[:3], radius=values[3])  # type: ignore[arg-type]
    return Cylinder(center=values[:3], radius=values[3], length=values[4])  # type: ignore[arg-type]

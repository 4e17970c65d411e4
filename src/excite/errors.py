"""The error hierarchy of excite.

Every error that the toolkit raises on purpose is an :class:`ExciteError`. Its
subclasses say what kind of input was at fault; the message names the file, joint,
argument or row and what would have been accepted, and the fields below carry the
same facts for a caller that needs them (``None`` where they do not apply):

* :class:`RobotError`: the robot cannot be loaded or used (URDF file, robot name,
  joints, inertials). Fields ``path``, ``joint``.
* :class:`LimitError`: a limit is missing or invalid, or a point or a trajectory is
  outside the limits. Fields ``joint`` (its name), ``segment`` (0-based, rest segments
  counted), ``value`` (the offending value) and ``bound`` (the limit it breaks).
* :class:`DataError`: measurements or logs are malformed. Fields ``row`` and
  ``column``: for a CSV file, ``row`` is the file's line number (1 = the first line)
  and the message says "line"; for an array, ``row`` is the 0-based sample index and
  the message says "sample"; for identification windows (``column="windows"``),
  ``row`` is the 0-based window or bound index, as the message says; ``column`` is
  the column's name.
* :class:`OptionError`: an argument has a wrong value, type or shape. Field
  ``argument``.
* :class:`CollisionError`: a pose or a motion comes closer than the clearance to the
  robot itself, the floor or an obstacle, or an obstacle or an SRDF is malformed.
  Fields ``pair`` (the two bodies, or a body and an obstacle) and ``time`` (seconds).
"""

from __future__ import annotations

__all__ = [
    "CollisionError",
    "ConditionWarning",
    "DataError",
    "ExciteError",
    "ExciteWarning",
    "LimitError",
    "OptionError",
    "RobotError",
]


class ExciteError(Exception):
    """Base class of every error that excite raises on purpose."""


class RobotError(ExciteError):
    """A robot cannot be loaded or used: URDF file, robot name, joints, inertials."""

    def __init__(self, message: str, *, path: str | None = None, joint: str | None = None):
        super().__init__(message)
        self.path = path
        self.joint = joint


class LimitError(ExciteError):
    """A limit is missing or invalid, or a point or trajectory is outside the limits."""

    def __init__(
        self,
        message: str,
        *,
        joint: str | None = None,
        segment: int | None = None,
        value: float | None = None,
        bound: float | None = None,
    ):
        super().__init__(message)
        self.joint = joint
        self.segment = segment
        self.value = value
        self.bound = bound


class DataError(ExciteError):
    """Measurements or logs are malformed (times, widths, non-finite values)."""

    def __init__(self, message: str, *, row: int | None = None, column: str | None = None):
        super().__init__(message)
        self.row = row
        self.column = column


class OptionError(ExciteError):
    """An argument has a wrong value, type or shape (rows, methods, criteria, arrays)."""

    def __init__(self, message: str, *, argument: str | None = None):
        super().__init__(message)
        self.argument = argument


class CollisionError(ExciteError):
    """A pose or a motion comes closer than the clearance to the robot itself, the floor
    or an obstacle, or an obstacle or an SRDF is malformed (the pair is named)."""

    def __init__(
        self,
        message: str,
        *,
        pair: tuple[str, str] | None = None,
        time: float | None = None,
    ):
        super().__init__(message)
        self.pair = pair
        self.time = time


class ExciteWarning(UserWarning):
    """A documented default stood in for missing data (e.g. acceleration limits)."""


class ConditionWarning(ExciteWarning):
    """An observation matrix is poorly conditioned: some parameters are weakly
    excited (the warning names them)."""

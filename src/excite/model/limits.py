"""Joint limits and the rules that merge them from their three sources.

A robot's limits come, field by field and joint by joint, from the first source that
gives them (:func:`merge_limits`):

1. the keywords of :func:`~excite.model.robot.load_robot` (``q_min``, ``q_max``, ``qd_max``,
   ``qdd_max``, ``tau_max``: a scalar, one value per DOF, or a ``{joint: value}``
   mapping);
2. the metadata beside a shipped URDF (``robots/NAME.toml``, table ``[limits]``);
3. the URDF's ``<limit>`` elements.

What none of them gives is decided by documented rules, each announced where it
stands in for missing data:

* position: a revolute or prismatic joint without ``lower``/``upper`` is a
  :class:`~excite.errors.LimitError`; continuous joints get ``[-pi, pi]``;
* velocity and effort: a missing ``<limit>``, or a value of at least ``UNLIMITED``
  (1e300; some URDFs write 1.79e308) or inf, means "no limit" (``inf``); a zero or
  negative URDF value (a placeholder some exporters write) is read the same way and
  announced with an :class:`~excite.errors.ExciteWarning`. A step that needs a finite
  limit calls :meth:`Limits.require_finite`, which names the joint and the keyword;
* acceleration: URDF has none. The default ``qdd_max = qd_max / 0.2 s`` (full speed
  in ``DEFAULT_TIME_TO_FULL_SPEED``) is used and announced with an ExciteWarning;
* implausible values, finite velocity limits above ``PLAUSIBLE_SPEED`` (100 rad/s) or
  acceleration limits above ``PLAUSIBLE_ACCELERATION`` (1000 rad/s²), are announced
  with an ExciteWarning naming the joints, the values and their source (URDF,
  metadata, keywords, or :meth:`~excite.model.robot.Robot.with_limits` where it raises a
  limit): a design moves the joints that fast (:func:`announce_implausible`).

An invalid value from any source (NaN, zero or negative, an empty or inverted range)
is a :class:`~excite.errors.LimitError` naming the joint.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import per_joint
from ..errors import ExciteError, ExciteWarning, LimitError, OptionError, RobotError

__all__ = [
    "DEFAULT_TIME_TO_FULL_SPEED",
    "LIMIT_FIELDS",
    "PLAUSIBLE_ACCELERATION",
    "PLAUSIBLE_SPEED",
    "UNLIMITED",
    "Limits",
    "announce_implausible",
    "given_limits",
    "merge_limits",
    "rest_position",
]

#: The limit fields, in this order everywhere (JSON, keywords, metadata).
LIMIT_FIELDS = ("q_min", "q_max", "qd_max", "qdd_max", "tau_max")

#: Default rule for missing acceleration limits: full speed is reached in this time.
DEFAULT_TIME_TO_FULL_SPEED = 0.2  # s, i.e. qdd_max = 5 * qd_max

#: Velocity and effort limits at or above this value mean "no limit".
UNLIMITED = 1e300

#: Velocity limits above this (rad/s, or m/s for a prismatic joint) are implausible:
#: arms' joints turn at a few rad/s (UR5: 3.15, Panda: 2.2-2.6; a joint output at
#: 100 rad/s spins at 955 rpm) and linear axes move at some m/s. Announced, not refused.
PLAUSIBLE_SPEED = 100.0

#: Acceleration limits above this (rad/s², or m/s²) are implausible: 100 rad/s reached
#: in 0.1 s. A Panda's joints are limited to 7.5-20 rad/s² (libfranka), industrial
#: arms' to some hundreds at most; 1000 m/s² is 100 g, beyond linear axes' tens of g.
PLAUSIBLE_ACCELERATION = 1000.0


@dataclass(frozen=True, eq=False)
class Limits:
    """Joint limits, one value per degree of freedom, in SI units (rad or m).

    Attributes
    ----------
    joint_names
        The joints the values belong to, in DOF order.
    q_min, q_max
        Position limits (q_I and q_F of eq. 20); always finite, ``q_min < q_max``.
    qd_max
        Velocity limits (q̇_M of eq. 20); positive, ``inf`` where none is known.
    qdd_max
        Acceleration limits (eq. 29); positive, ``inf`` where none is known.
    tau_max
        Torque or force limits; positive, ``inf`` where none is known.

    Infinite limits are accepted here; a step that needs a finite one calls
    :meth:`require_finite`. Invalid values raise :class:`LimitError` with ``joint``,
    ``value`` and (for a range) ``bound`` set.
    """

    joint_names: tuple[str, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    tau_max: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        for name in LIMIT_FIELDS:
            try:
                value = np.array(getattr(self, name), dtype=float)
            except (TypeError, ValueError):
                raise OptionError(f"{name}: expected {n} numbers", argument=name) from None
            if value.shape != (n,):
                raise OptionError(
                    f"{name}: expected {n} values, got shape {value.shape}", argument=name
                )
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        for j, joint in enumerate(self.joint_names):
            lo, hi = float(self.q_min[j]), float(self.q_max[j])
            if not (np.isfinite(lo) and np.isfinite(hi)):
                raise LimitError(
                    f"joint {joint!r}: position limits must be finite, got [{lo}, {hi}]; "
                    "pass q_min= and q_max=",
                    joint=joint,
                    value=lo if not np.isfinite(lo) else hi,
                )
            if not lo < hi:
                kind = "zero" if lo == hi else "inverted"
                raise LimitError(
                    f"joint {joint!r}: {kind} position range [{lo}, {hi}]; "
                    "q_min must be below q_max (pass q_min= and q_max=)",
                    joint=joint,
                    value=lo,
                    bound=hi,
                )
            for name in ("qd_max", "qdd_max", "tau_max"):
                rate = float(getattr(self, name)[j])
                if np.isnan(rate) or rate <= 0:
                    raise LimitError(
                        f"joint {joint!r}: {name} must be positive (inf for none), "
                        f"got {rate}; pass {name}=",
                        joint=joint,
                        value=rate,
                    )

    @property
    def n(self) -> int:
        """Number of degrees of freedom."""
        return len(self.joint_names)

    @property
    def q_range(self) -> np.ndarray:
        """``q_max - q_min`` (|q_F - q_I| of the paper)."""
        return self.q_max - self.q_min

    @property
    def middle(self) -> np.ndarray:
        """The middle of each position range."""
        return 0.5 * (self.q_min + self.q_max)

    def require_finite(self, *names: str) -> None:
        """Raise :class:`LimitError` unless the named limits are finite on every joint.

        Parameters
        ----------
        names
            Limit fields, e.g. ``"qd_max", "qdd_max"``.
        """
        for name in names:
            values = getattr(self, name)
            for joint, value in zip(self.joint_names, values, strict=True):
                if not np.isfinite(value):
                    raise LimitError(
                        f"joint {joint!r} has no finite {name} (none in the URDF, or inf "
                        f"given); pass {name}= to load_robot or Robot.with_limits",
                        joint=joint,
                        value=float(value),
                    )

    def replace(self, **values: ArrayLike | Mapping[str, float] | None) -> Limits:
        """A copy with some fields replaced (scalars, sequences or joint mappings)."""
        current = {name: np.array(getattr(self, name)) for name in LIMIT_FIELDS}
        for name, value in values.items():
            if name not in LIMIT_FIELDS:
                raise OptionError(
                    f"unknown limit {name!r}; accepted: {list(LIMIT_FIELDS)}", argument=name
                )
            if value is None:
                continue
            new = per_joint(value, self.n, name, self.joint_names)
            given = ~np.isnan(new)
            current[name][given] = new[given]
        return Limits(self.joint_names, **current)

    def scaled(self, scale: float) -> Limits:
        """Limits shrunk uniformly: each position range about its middle, and
        ``qd_max``, ``qdd_max``, ``tau_max`` multiplied, all by ``scale`` in (0, 1]."""
        if isinstance(scale, bool) or not (isinstance(scale, (int, float)) and 0 < scale <= 1):
            raise OptionError(
                f"scale: expected a number in (0, 1], got {scale!r}", argument="scale"
            )
        half = 0.5 * scale * self.q_range
        return Limits(
            self.joint_names,
            q_min=self.middle - half,
            q_max=self.middle + half,
            qd_max=self.qd_max * scale,
            qdd_max=self.qdd_max * scale,
            tau_max=self.tau_max * scale,
        )

    def as_dict(self) -> dict[str, list[float]]:
        """The limits as plain lists (for JSON; ``inf`` stays a float)."""
        return {name: getattr(self, name).tolist() for name in LIMIT_FIELDS}


def rest_position(limits: Limits) -> np.ndarray:
    """The default rest point of section 6.2: q = 0, or the middle of the range where 0
    is outside the limits."""
    inside = (limits.q_min <= 0) & (limits.q_max >= 0)
    return np.where(inside, 0.0, limits.middle)


def merge_limits(
    joint_names: Sequence[str],
    urdf: Mapping[str, np.ndarray],
    placeholders: Sequence[tuple[int, str, str]],
    *,
    metadata: Mapping[str, Any],
    metadata_path: str | None,
    keywords: Mapping[str, Any],
    label: str,
) -> Limits:
    """The robot's limits from keywords, metadata and URDF, in that order of precedence.

    Parameters
    ----------
    joint_names
        The joints, DOF order.
    urdf
        ``{field: (n,) values}`` read from the URDF, NaN where it gives none.
    placeholders
        ``(DOF index, field, description)`` of the non-positive URDF values read as
        ``inf``; announced unless a keyword or the metadata replaces them.
    metadata
        The ``[limits]`` table of ``NAME.toml`` (may be empty).
    metadata_path
        Where the metadata came from (for messages).
    keywords
        The limit keywords of ``load_robot`` (``None`` = not given).
    label
        The robot's name or URDF path (for messages).
    """
    n = len(joint_names)
    limits = {key: np.array(urdf[key], dtype=float) for key in LIMIT_FIELDS}
    given = {key: np.zeros(n, dtype=bool) for key in LIMIT_FIELDS}
    unknown = set(metadata) - set(LIMIT_FIELDS) - {"source", "joints"}
    if unknown:
        raise RobotError(
            f"{metadata_path}: unknown entries {sorted(unknown)} in [limits]", path=metadata_path
        )
    listed = metadata.get("joints")
    if listed is not None and tuple(listed) != tuple(joint_names):
        if not set(joint_names) <= set(listed):
            raise RobotError(
                f"{metadata_path}: [limits] joints {listed} differ from the URDF's "
                f"{list(joint_names)}",
                path=metadata_path,
            )
        metadata = _without_locked(metadata, list(listed), joint_names)
    tables: list[tuple[Mapping[str, Any], str, type[ExciteError], str | None]] = [
        (metadata, f"{metadata_path}: ", RobotError, f"{metadata_path} [limits]"),
        (keywords, "", OptionError, None),  # None: "qd_max= given to load_robot", ...
    ]
    source = {key: np.full(n, "the URDF", dtype=object) for key in LIMIT_FIELDS}
    for table, prefix, error, where in tables:
        for key in LIMIT_FIELDS:
            value = table.get(key)
            if value is None:
                continue
            new = per_joint(value, n, f"{prefix}{key}", joint_names, error=error)
            known = ~np.isnan(new)
            limits[key] = np.where(known, new, limits[key])
            given[key] |= known
            source[key][known] = where or f"{key}= given to load_robot"
    still = [text for k, key, text in placeholders if not given[key][k]]
    if still:
        warnings.warn(
            f"{label}: non-positive URDF limits read as 'no limit' (inf): {still}; "
            "steps that need finite limits will ask for them (pass qd_max= or tau_max=)",
            ExciteWarning,
            stacklevel=3,
        )
    missing_qdd = np.isnan(limits["qdd_max"])
    if missing_qdd.any():
        limits["qdd_max"][missing_qdd] = limits["qd_max"][missing_qdd] / DEFAULT_TIME_TO_FULL_SPEED
        source["qdd_max"][missing_qdd] = None  # qd_max's announcement covers it
        joints = [j for j, m in zip(joint_names, missing_qdd, strict=True) if m]
        warnings.warn(
            f"{label}: no acceleration limits for joints {joints}; using the default rule "
            f"qdd_max = qd_max / {DEFAULT_TIME_TO_FULL_SPEED} s (full speed in "
            f"{DEFAULT_TIME_TO_FULL_SPEED} s). Pass qdd_max= to load_robot to set them.",
            ExciteWarning,
            stacklevel=3,
        )
    for key in ("q_min", "q_max"):
        missing = np.isnan(limits[key])
        if missing.any():
            joint = joint_names[int(np.argmax(missing))]
            raise LimitError(
                f"{label}: joint {joint!r} has no position limits (<limit lower= "
                "upper=>); pass q_min= and q_max= to load_robot",
                joint=joint,
            )
    out = Limits(tuple(joint_names), **limits)
    announce_implausible(out, source, label, stacklevel=4)
    return out


def announce_implausible(
    limits: Limits,
    sources: Mapping[str, Sequence[str | None] | np.ndarray],
    label: str,
    *,
    stacklevel: int = 3,
) -> None:
    """Announce (:class:`~excite.errors.ExciteWarning`) finite velocity limits above
    :data:`PLAUSIBLE_SPEED` and acceleration limits above :data:`PLAUSIBLE_ACCELERATION`,
    one warning per source, naming the joints and the values.

    Parameters
    ----------
    limits
        The limits in use.
    sources
        ``{"qd_max": ..., "qdd_max": ...}``: per joint, where its value comes from (e.g.
        ``"the URDF"``, ``"qd_max= given to load_robot"``), or None not to announce it.
    label
        The robot's name or URDF path.
    stacklevel
        Of :func:`warnings.warn`, for the warning to point at the caller's line.
    """
    checks = (("qd_max", PLAUSIBLE_SPEED, "velocity", "rad/s or m/s"),
              ("qdd_max", PLAUSIBLE_ACCELERATION, "acceleration", "rad/s² or m/s²"))  # fmt: skip
    for key, bound, what, unit in checks:
        values, where = getattr(limits, key), list(sources.get(key, [None] * limits.n))
        high = [(joint, float(value), origin)
                for joint, value, origin in zip(limits.joint_names, values, where, strict=True)
                if origin is not None and bound < value < np.inf]  # fmt: skip
        for origin in dict.fromkeys(origin for _, _, origin in high):
            shown = ", ".join(f"{joint!r}: {value:g}" for joint, value, o in high if o == origin)
            warnings.warn(
                f"{label}: implausible {what} limits (above {bound:g} {unit}) from {origin}: "
                f"{{{shown}}}; probably placeholders or a slip of units: the design will move "
                f"the joints that fast (pass {key}= to load_robot or Robot.with_limits)",
                ExciteWarning,
                stacklevel=stacklevel,
            )


def given_limits(
    keywords: Mapping[str, Any], joint_names: Sequence[str]
) -> dict[str, dict[str, float]]:
    """The limit keywords given to ``load_robot``, as ``{field: {joint: value}}`` (the
    joints a mapping leaves out are not listed)."""
    out = {}
    for key in LIMIT_FIELDS:
        if keywords.get(key) is not None:
            given = per_joint(keywords[key], len(joint_names), key, joint_names)
            known = ~np.isnan(given)
            out[key] = {j: float(v) for j, v, k in zip(joint_names, given, known, strict=True) if k}
    return out


def _without_locked(
    metadata: Mapping[str, Any], listed: list[str], joint_names: Sequence[str]
) -> dict[str, Any]:
    """The metadata's per-joint lists, given for every joint ``listed``, as mappings of
    the joints still in the model (the others are locked)."""
    out: dict[str, Any] = {}
    for key, value in metadata.items():
        if key in LIMIT_FIELDS and isinstance(value, list):
            if len(value) != len(listed):
                raise RobotError(f"[limits] {key}: {len(value)} values for joints {listed}")
            value = {j: v for j, v in zip(listed, value, strict=True) if j in joint_names}
        out[key] = value
    return out

"""Robots: a URDF loaded into Pinocchio, with its joint limits and metadata.

The first stage of the pipeline. :func:`load_robot` accepts a URDF path, the name of
a robot shipped in ``robots/`` (the paper's ``gautier_khalil_3r`` first) or the name
of an example-robot-data robot, and returns a frozen :class:`Robot`. The URDF is read
by :mod:`excite.model._urdf`, the limits are merged by :func:`excite.model.limits.merge_limits`.

Conventions fixed here and used by every later stage:

* the public API speaks one coordinate per degree of freedom (an angle for a
  continuous joint, whose Pinocchio configuration is ``(cos, sin)``);
  :meth:`Robot.configuration` converts;
* the 10 standard inertial parameters of link j are, in the paper's order (section 2),
  ``XXj XYj XZj YYj YZj ZZj MXj MYj MZj Mj``: the inertia about the origin of frame j
  (the frame of joint j, i.e. the URDF child link's frame), the first moments and the
  mass, with j = 1..n counted along Pinocchio's joint order.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._checks import as_points, as_states
from .._moved import forward
from . import _urdf
from .collision import load_geometry, self_pairs
from .limits import Limits, announce_implausible, given_limits, merge_limits, rest_position

__all__ = [
    "PARAMETER_KINDS",
    "Robot",
    "load_robot",
    "robots_dir",
    "shipped_robots",
]

#: Names of the 10 standard parameters of a link, in the paper's order (section 2).
PARAMETER_KINDS = ("XX", "XY", "XZ", "YY", "YZ", "ZZ", "MX", "MY", "MZ", "M")

#: paper[k] = pinocchio[PIN_TO_PAPER[k]], where Pinocchio's order (that of
#: ``Inertia.toDynamicParameters`` and of the energy regressors) is
#: [m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz].
PIN_TO_PAPER = np.array([4, 5, 7, 6, 8, 9, 1, 2, 3, 0])

#: A limit keyword of load_robot: a scalar, one value per DOF, or {joint: value}.
LimitValue = ArrayLike | Mapping[str, float] | None


def robots_dir() -> Path:
    """The folder of the robots shipped with excite.

    In an installed wheel the folder ``robots/`` of the repository is packaged as
    ``excite/robots``; in a source checkout (editable install) it is read in place.
    """
    packaged = Path(__file__).resolve().parents[1] / "robots"
    if packaged.is_dir():
        return packaged
    return Path(__file__).resolve().parents[3] / "robots"


def shipped_robots() -> tuple[str, ...]:
    """Names of the robots shipped in :func:`robots_dir`, sorted."""
    folder = robots_dir()
    if not folder.is_dir():
        return ()
    return tuple(sorted(p.stem for p in folder.glob("*.urdf")))


@dataclass(frozen=True, eq=False)
class Robot:
    """A fixed-base robot: Pinocchio model, limits, and what a replay needs.

    Build it with :func:`load_robot`. A Robot is never mutated: :meth:`with_limits`
    returns a new one. Do not write into ``model``; derived quantities are read from it.

    Attributes
    ----------
    name
        Short name (robots/ name, example-robot-data name, or the URDF's stem).
    source
        What loads the robot again from any folder: the name of a shipped or an
        example-robot-data robot, or the URDF's absolute path.
    urdf_path
        The URDF file.
    urdf
        The URDF's XML text (the source a replay rebuilds the model from).
    package_dirs
        Folders searched for ``package://`` mesh files: those given to ``load_robot``
        (``given_package_dirs``) first, then those found beside the URDF.
    model
        The Pinocchio model (reduced when joints are locked).
    visual_model
        The Pinocchio visual geometry model (reduced likewise), or None when the
        meshes could not be loaded (a warning says why).
    collision_model
        The URDF's collision geometry (reduced likewise) with the pairs of the robot's
        own bodies that may meet (:mod:`excite.model.collision`), or None when the URDF
        has none (the paper robot) or its meshes could not be loaded (announced).
    left_out_pairs
        ``{(link, link): reason}`` of the pairs of bodies never checked against each
        other: on one rigid body, adjacent, disabled by the SRDF, in contact at rest.
    srdf
        The SRDF whose disabled pairs are left out (given, or shipped by
        example-robot-data), or None.
    srdf_given
        Whether ``load_robot`` was given ``srdf`` (only then is it a load argument: a
        found one is found again).
    limits
        The joint limits in use.
    locked_joints
        ``{joint name: position}`` of the joints removed from the model.
    reference_values
        ``{base parameter name: value}`` from the literature, where shipped (the paper
        robot: Table 6); empty otherwise.
    reference_source
        Where ``reference_values`` come from.
    limit_overrides
        The limit keywords ``load_robot`` was given, as ``{field: {joint: value}}``.
    given_package_dirs
        The mesh folders ``load_robot`` was given (absolute).
    armature
        ``{joint: Ia}`` rotor inertias (kg m², table ``[armature]`` of ``NAME.toml``, e.g.
        written by :meth:`~excite.identification.Identification.write_metadata`): the
        URDF has no field for them; :meth:`inverse_dynamics` adds Ia q̈.
    """

    name: str
    source: str
    urdf_path: Path
    urdf: str
    package_dirs: tuple[str, ...]
    model: pin.Model
    visual_model: pin.GeometryModel | None
    limits: Limits
    locked_joints: Mapping[str, float] = field(default_factory=dict)
    reference_values: Mapping[str, float] = field(default_factory=dict)
    reference_source: str = ""
    limit_overrides: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    given_package_dirs: tuple[str, ...] = ()
    armature: Mapping[str, float] = field(default_factory=dict)
    collision_model: pin.GeometryModel | None = field(default=None, repr=False)
    left_out_pairs: Mapping[tuple[str, str], str] = field(default_factory=dict, repr=False)
    srdf: Path | None = None
    srdf_given: bool = False
    _idx_q: np.ndarray = field(init=False, repr=False)
    _continuous: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        idx_q = np.array([self.model.joints[i].idx_q for i in range(1, self.model.njoints)])
        continuous = np.array(
            [
                self.model.joints[i].shortname() in _urdf.CONTINUOUS
                for i in range(1, self.model.njoints)
            ],
            dtype=bool,
        )
        idx_q.setflags(write=False)
        continuous.setflags(write=False)
        object.__setattr__(self, "_idx_q", idx_q)
        object.__setattr__(self, "_continuous", continuous)

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, n={self.n}, joints={list(self.joint_names)})"

    # -- structure ---------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of degrees of freedom (Pinocchio's nv)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in DOF order."""
        return tuple(self.model.names[1:])

    @property
    def joint_types(self) -> tuple[str, ...]:
        """``"revolute"``, ``"prismatic"`` or ``"continuous"`` per DOF."""
        out = []
        for i in range(1, self.model.njoints):
            short = self.model.joints[i].shortname()
            if short in _urdf.CONTINUOUS:
                out.append("continuous")
            elif short in _urdf.PRISMATIC:
                out.append("prismatic")
            else:
                out.append("revolute")
        return tuple(out)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The 10n standard parameter names, ``XX1 XY1 ... M1 XX2 ... Mn``."""
        return tuple(f"{kind}{j}" for j in range(1, self.n + 1) for kind in PARAMETER_KINDS)

    @property
    def standard_parameters(self) -> np.ndarray:
        """The 10n standard parameters from the URDF inertials, paper order.

        Inertia about the origin of frame j (the joint frame) expressed in frame j,
        first moments ``m c`` in frame j, and mass, as in section 2.
        """
        blocks = [
            np.asarray(self.model.inertias[i].toDynamicParameters())[PIN_TO_PAPER]
            for i in range(1, self.model.njoints)
        ]
        return np.concatenate(blocks)

    # -- coordinates -------------------------------------------------------------
    def configuration(self, q: ArrayLike) -> np.ndarray:
        """Pinocchio configurations (nq,) or (N, nq) from one angle per DOF.

        A continuous joint's angle θ becomes ``(cos θ, sin θ)``; the others are copied.
        """
        points, single = as_points(q, self.n, "q", columns=self.joint_names)
        out = np.empty((points.shape[0], self.model.nq))
        plain = ~self._continuous
        out[:, self._idx_q[plain]] = points[:, plain]
        angles = points[:, self._continuous]
        out[:, self._idx_q[self._continuous]] = np.cos(angles)
        out[:, self._idx_q[self._continuous] + 1] = np.sin(angles)
        return out[0] if single else out

    def coordinates(self, configuration: ArrayLike) -> np.ndarray:
        """The inverse of :meth:`configuration`: one angle per DOF from (N, nq)."""
        points, single = as_points(configuration, self.model.nq, "configuration")
        out = np.empty((points.shape[0], self.n))
        plain = ~self._continuous
        out[:, plain] = points[:, self._idx_q[plain]]
        idx = self._idx_q[self._continuous]
        out[:, self._continuous] = np.arctan2(points[:, idx + 1], points[:, idx])
        return out[0] if single else out

    # -- dynamics ----------------------------------------------------------------
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> np.ndarray:
        """Joint torques τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (+ Ia q̈ with ``armature``) by
        Pinocchio's RNEA, (N, n) for N states (one coordinate per DOF), with this
        robot's URDF inertials."""
        (qs, vs, accs), _ = as_states(self.n, self.joint_names, q=q, qd=qd, qdd=qdd)
        data = self.model.createData()
        configurations = self.configuration(qs)
        tau = np.empty_like(vs)
        for i in range(qs.shape[0]):
            tau[i] = pin.rnea(self.model, data, configurations[i], vs[i], accs[i])
        if self.armature:
            tau = tau + self.rotor_inertias * accs
        return tau

    @property
    def rotor_inertias(self) -> np.ndarray:
        """(n,) the ``armature`` of each joint, 0 where none is recorded."""
        return np.array([self.armature.get(name, 0.0) for name in self.joint_names])

    # -- limits ------------------------------------------------------------------
    def with_limits(self, *, scale: float | None = None, **overrides: LimitValue) -> Robot:
        """A new Robot with changed limits; this one is left as it is.

        Parameters
        ----------
        scale
            Shrink every limit uniformly after the overrides (:meth:`Limits.scaled`):
            position ranges about their middle, velocity, acceleration and torque
            limits multiplied.
        overrides
            ``q_min``, ``q_max``, ``qd_max``, ``qdd_max``, ``tau_max``: a scalar, one
            value per DOF, or a ``{joint: value}`` mapping. A velocity or acceleration
            limit raised (or given for none, inf) to an implausible value is announced
            (:func:`~excite.model.limits.announce_implausible`).
        """
        limits = self.limits.replace(**overrides)
        if scale is not None:
            limits = limits.scaled(scale)
        raised = {key: [f"{key}= given to Robot.with_limits" if new > old or new < old == np.inf
                        else None for new, old in zip(getattr(limits, key), getattr(self.limits,
                        key), strict=True)] for key in ("qd_max", "qdd_max")}  # fmt: skip
        announce_implausible(limits, raised, self.name)
        return dataclasses.replace(self, limits=limits)

    def summary(self) -> str:
        """What was loaded, in a few lines: the robot, its joints, the locked ones, and
        the continuous joints that the rule of :mod:`excite.model.limits` limits to [-π, π]."""
        joints = list(zip(self.joint_names, self.joint_types, strict=True))
        out = [f"{self.name}: {self.n} joints: " + ", ".join(f"{j} ({t})" for j, t in joints)
               + f"; URDF {self.urdf_path}"]  # fmt: skip
        if self.locked_joints:
            out.append(f"locked joints (rad or m): {dict(self.locked_joints)}")
        lo, hi = self.limits.q_min, self.limits.q_max
        turn = [j for k, (j, t) in enumerate(joints)
                if t == "continuous" and (lo[k], hi[k]) == (-np.pi, np.pi)]  # fmt: skip
        if turn:
            out.append(f"continuous joints {turn} are limited to [-π, π], one turn about 0 "
                       "(pass q_min= and q_max= for another range)")  # fmt: skip
        return "\n".join(out)

    def load_arguments(self) -> dict[str, Any]:
        """The arguments :func:`load_robot` was given, resolved (the source to a name or
        an absolute path, relative folders to absolute ones), as plain JSON-able values:
        they give this robot again from any folder (limits as loaded, before
        ``with_limits``). The folders found beside the URDF are not recorded: they are
        found again on the machine that loads it."""
        return {
            "source": self.source,
            "locked_joints": dict(self.locked_joints),
            "package_dirs": list(self.given_package_dirs),
            **({"srdf": str(self.srdf)} if self.srdf_given else {}),
            **{key: dict(value) for key, value in self.limit_overrides.items()},
        }


# ---------------------------------------------------------------------------------
# Loading
# ---------------------------------------------------------------------------------


def load_robot(
    source: str | os.PathLike[str],
    *,
    locked_joints: Sequence[str] | Mapping[str, float] = (),
    package_dirs: Sequence[str | os.PathLike[str]] = (),
    q_min: LimitValue = None,
    q_max: LimitValue = None,
    qd_max: LimitValue = None,
    qdd_max: LimitValue = None,
    tau_max: LimitValue = None,
    srdf: str | os.PathLike[str] | None = None,
) -> Robot:
    """Load a fixed-base robot from a URDF, a shipped robot name, or example-robot-data.

    Parameters
    ----------
    source
        A URDF path; or the name of a robot in :func:`robots_dir` (e.g.
        ``"gautier_khalil_3r"``, the paper's robot of Table 1); or the name of an
        example-robot-data robot (e.g. ``"ur5"``, ``"panda"``), which needs the package
        ``example-robot-data-loaders``. A path is anything that ends in ``.urdf`` or
        names an existing file.
    locked_joints
        Joints removed from the model with ``pinocchio.buildReducedModel``: a sequence
        of names, locked at 0 (or at the middle of their range when 0 is outside it),
        or a ``{name: position}`` mapping.
    package_dirs
        Folders searched first for ``package://`` meshes (then the URDF's own folder
        and its two parents, or the registry's folder).
    q_min, q_max, qd_max, qdd_max, tau_max
        Limit overrides: a scalar, one value per DOF, or a ``{joint: value}`` mapping.
        They take precedence over the metadata file beside a shipped URDF
        (``NAME.toml``, table ``[limits]``), which takes precedence over the URDF; see
        :mod:`excite.model.limits` for the rules where none gives a limit. A continuous joint
        has no position limits in URDF: it is limited to [-π, π] (one turn about 0,
        as :meth:`Robot.summary` says) unless ``q_min``/``q_max`` say otherwise.
        Implausible velocity or acceleration limits, from any source, are announced.
    srdf
        An SRDF whose ``<disable_collisions>`` pairs are never checked (default: the one
        an example-robot-data robot ships, e.g. panda's, kinova's; none otherwise).

    Returns
    -------
    Robot

    Raises
    ------
    RobotError
        Missing file, unknown name, malformed URDF, floating base, mimic joints,
        joints with more than one DOF.
    CollisionError
        An SRDF that cannot be read or names a link the robot lacks.
    LimitError
        Missing or invalid limits (the joint is named).
    OptionError
        A limit keyword of the wrong length or type.
    """
    urdf_path, name, metadata_path, found_dirs, label, found_srdf = _urdf.resolve(
        source, robots_dir()
    )
    given_dirs = _urdf.given_dirs(package_dirs)
    dirs = tuple(dict.fromkeys([*given_dirs, *found_dirs]))
    xml = _urdf.read(urdf_path)
    description = _urdf.parse(urdf_path, xml)
    _urdf.check_inertials(description, urdf_path)
    metadata = _urdf.read_metadata(metadata_path) if metadata_path is not None else {}

    full_model = _urdf.build_model(urdf_path, xml)
    visual = _urdf.visual_model(full_model, urdf_path, dirs)
    collision = load_geometry(full_model, urdf_path, dirs, description)
    locks = _urdf.locks(full_model, description, locked_joints, urdf_path)
    model, (visual, collision) = _urdf.reduce(full_model, [visual, collision], locks)
    _urdf.check_joints(model, description, urdf_path)

    joint_names = tuple(model.names[1:])
    keywords = {"q_min": q_min, "q_max": q_max, "qd_max": qd_max, "qdd_max": qdd_max,
                "tau_max": tau_max}  # fmt: skip
    urdf_values, placeholders = _urdf.urdf_limits(model, description)
    limits = merge_limits(
        joint_names,
        urdf_values,
        placeholders,
        metadata=metadata.get("limits", {}),
        metadata_path=None if metadata_path is None else str(metadata_path),
        keywords=keywords,
        label=label,
    )
    overrides = given_limits(keywords, joint_names)
    armature = _urdf.armature_table(metadata.get("armature", {}), joint_names, metadata_path)
    reference = metadata.get("reference_values", {})
    reference_values = {str(k): float(v) for k, v in reference.get("values", {}).items()}
    srdf_path = found_srdf if srdf is None else Path(srdf).expanduser().resolve()
    robot = Robot(
        name=name,
        source=label,
        urdf_path=urdf_path,
        urdf=xml,
        package_dirs=dirs,
        model=model,
        visual_model=visual,
        limits=limits,
        locked_joints=dict(locks),
        reference_values=reference_values,
        reference_source=str(reference.get("source", "")),
        limit_overrides=overrides,
        given_package_dirs=given_dirs,
        armature=armature,
        srdf=srdf_path,
        srdf_given=srdf is not None,
    )
    if collision is None:
        return robot
    rest = robot.configuration(rest_position(limits))
    collision, left_out = self_pairs(model, collision, description, rest, srdf_path,
                                     strict=srdf is not None)  # fmt: skip
    return dataclasses.replace(robot, collision_model=collision, left_out_pairs=left_out)


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "DEFAULT_TIME_TO_FULL_SPEED": "excite.model.limits:DEFAULT_TIME_TO_FULL_SPEED",
        "yourdfpy_urdf": "excite.model._urdf:yourdfpy_urdf",
    },
)

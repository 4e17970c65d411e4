"""The Trajectory record: quintic segments through points, sampled, checked and saved.

A :class:`Trajectory` is what :func:`~excite.experiment.interpolation.interpolate` and
:func:`~excite.experiment.design.exciting_trajectory` return: the points (rest points included),
their times, the coefficients of eq. (28) per segment and joint, the limits it was
made within, everything :func:`~excite.model.robot.load_robot` was given for its robot, and
the record of the optimisation that chose its points. It samples itself
(:meth:`Trajectory.sample`), checks its limits exactly (:meth:`Trajectory.check_limits`)
and is written as CSV for a controller or as exact JSON (format
``excite.trajectory/2``; files of format ``excite.trajectory/1`` are read too).
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import positive
from .._tolerances import CLOCK_RTOL, LIMIT_RTOL
from ..collision.clearance import Clearance, check_path
from ..collision.obstacles import CLEARANCE, FLOOR, Environment, Obstacle, environment
from ..collision.scene import Scene, build_scene
from ..errors import DataError, OptionError, RobotError
from ..model.limits import Limits
from ..model.robot import Robot, load_robot
from .quintic import extrema
from .record import ExcitationRecord, as_record

__all__ = ["FORMAT", "LimitCheck", "PeakTorques", "Trajectory"]

#: The JSON format written by :meth:`Trajectory.to_json`.
FORMAT = "excite.trajectory/2"

#: The fewest samples per segment :meth:`Trajectory.to_csv` writes: a quintic sampled
#: 10 times, joined linearly, is off by at most h²/8 max|q̈| with h a tenth of its
#: duration (about 0.1 % of a time-optimal segment's stroke); fewer cannot resolve it.
MIN_SAMPLES_PER_SEGMENT = 10
_READABLE = ("excite.trajectory/1", FORMAT)
#: :meth:`Trajectory.clearance` checks first at the points and at this rate (Hz).
CHECK_RATE = 100.0


@dataclass(frozen=True, eq=False)
class LimitCheck:
    """Largest ratio of a trajectory to each limit, per joint (exact, from the extrema).

    ``q`` is the largest excursion from the middle of the range over half the range
    (1 at a limit), ``qd`` and ``qdd`` are max |q̇| / q̇_M and max |q̈| / q̈_M. Every
    ratio is at most 1 when the trajectory is within the limits.
    """

    joint_names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @property
    def ok(self) -> bool:
        """Whether every ratio is at most 1, to ``LIMIT_RTOL`` (excite._tolerances) of the
        limit, or of the range for positions (whose ratio is over half the range): the
        slack of interpolate's and exciting_trajectory's checks."""
        rates = max(self.qd.max(), self.qdd.max())
        return bool(self.q.max() <= 1 + 2 * LIMIT_RTOL and rates <= 1 + LIMIT_RTOL)

    def table(self) -> str:
        """A plain-text table of the ratios."""
        width = max(len(n) for n in self.joint_names)
        lines = [f"{'joint':<{width}}  {'q':>6} {'qd':>6} {'qdd':>6}"]
        for name, a, b, c in zip(self.joint_names, self.q, self.qd, self.qdd, strict=True):
            lines.append(f"{name:<{width}}  {a:>6.3f} {b:>6.3f} {c:>6.3f}")
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class PeakTorques:
    """Peak |τ| per joint along a trajectory (RNEA on a dense sampling), and its ratio
    to ``tau_max`` (0 where the limit is infinite)."""

    joint_names: tuple[str, ...]
    peak: np.ndarray
    ratio: np.ndarray
    times: np.ndarray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Quintic segments through points (eq. 24-28), one duration per segment.

    Attributes
    ----------
    q, qd
        (m+1, n) points the trajectory passes, with their velocities (rest points at
        both ends included); the acceleration is zero at each.
    times
        (m+1,) time of each point, from 0.
    coefficients
        (m, n, 6): segment i, joint j is Σ_k coefficients[i, j, k] u^k for the local time
        u = t - times[i] in [0, durations[i]] (eq. 24, 28).
    joint_names
        Joint names, DOF order.
    robot_source
        The ``source`` of the robot the trajectory was made for (see
        :attr:`robot_arguments`).
    limits
        The robot's limits the trajectory was made within.
    design_limits
        The limits the points were optimised within (the robot's own, or shrunk ones by
        a retry), or None.
    excitation
        The :class:`~excite.motion.record.ExcitationRecord` of the points the trajectory
        passes between its rest points (velocities possibly reversed, which leaves W unchanged, see
        :func:`~excite.experiment.interpolation.orient_velocities`), or None. An
        :class:`~excite.experiment.excitation.ExcitationResult` given here is kept as its
        :attr:`~excite.experiment.excitation.ExcitationResult.record`.
    robot_arguments
        Everything :func:`~excite.model.robot.load_robot` was given for the robot
        (:meth:`Robot.load_arguments`): :meth:`load_robot` loads it again, from any
        folder.
    environment
        The floor, obstacles and clearance the design kept clear of
        (:class:`~excite.collision.obstacles.Environment`), or None when it did not
        check collisions; :meth:`clearance` checks against it by default.
    """

    q: np.ndarray
    qd: np.ndarray
    times: np.ndarray
    coefficients: np.ndarray
    joint_names: tuple[str, ...]
    robot_source: str
    limits: Limits
    design_limits: Limits | None = None
    excitation: ExcitationRecord | None = field(default=None, repr=False)
    robot_arguments: Mapping[str, Any] = field(default_factory=dict, repr=False)
    environment: Environment | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "excitation", as_record(self.excitation))
        for name in ("q", "qd", "times", "coefficients"):
            value = np.array(getattr(self, name), dtype=float)
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __repr__(self) -> str:
        return (
            f"Trajectory({self.segments} segments, duration {self.duration:.3f} s, "
            f"robot {self.robot_source!r})"
        )

    @property
    def n(self) -> int:
        return self.q.shape[1]

    @property
    def segments(self) -> int:
        """m, the number of segments."""
        return self.coefficients.shape[0]

    @property
    def durations(self) -> np.ndarray:
        """(m,) u_f of each segment."""
        return np.diff(self.times)

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        return float(self.times[-1])

    def sample(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations at times t (scalar or array).

        Returns arrays of shape ``(n,)`` for a scalar t, ``(len(t), n)`` otherwise.
        Times outside [0, duration] raise :class:`OptionError`.
        """
        times = np.asarray(t, dtype=float)
        scalar = times.ndim == 0
        times = np.atleast_1d(times)
        if times.ndim != 1 or not np.isfinite(times).all():
            raise OptionError(f"t: expected finite times, got shape {np.shape(t)}", argument="t")
        slack = CLOCK_RTOL * max(1.0, self.duration)
        outside = (times < -slack) | (times > self.duration + slack)
        if outside.any():
            raise OptionError(
                f"t: {float(times[np.argmax(outside)])} is outside the trajectory "
                f"[0, {self.duration}]",
                argument="t",
            )
        index = np.clip(np.searchsorted(self.times, times, side="right") - 1, 0, self.segments - 1)
        u = (times - self.times[index])[:, None]
        c = self.coefficients[index]  # (N, n, 6)
        q = ((((c[..., 5] * u + c[..., 4]) * u + c[..., 3]) * u + c[..., 2]) * u + c[..., 1]) * u
        q += c[..., 0]
        qd = (((5 * c[..., 5] * u + 4 * c[..., 4]) * u + 3 * c[..., 3]) * u + 2 * c[..., 2]) * u
        qd += c[..., 1]
        qdd = ((20 * c[..., 5] * u + 12 * c[..., 4]) * u + 6 * c[..., 3]) * u + 2 * c[..., 2]
        if scalar:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def check_limits(self, limits: Limits | None = None) -> LimitCheck:
        """Largest ratio to each limit per joint (exact extrema, not sampling), against
        the trajectory's own limits or ``limits`` of the same joints."""
        limits = self.limits if limits is None else limits
        self._same_joints(limits.joint_names, "limits")
        durations = self.durations
        q_lo, q_hi = extrema(self.coefficients, durations, 0)
        v_lo, v_hi = extrema(self.coefficients, durations, 1)
        a_lo, a_hi = extrema(self.coefficients, durations, 2)
        middle, half = limits.middle, 0.5 * limits.q_range
        q_ratio = np.maximum(q_hi.max(axis=0) - middle, middle - q_lo.min(axis=0)) / half
        v_ratio = np.maximum(np.abs(v_lo), np.abs(v_hi)).max(axis=0) / limits.qd_max
        a_ratio = np.maximum(np.abs(a_lo), np.abs(a_hi)).max(axis=0) / limits.qdd_max
        return LimitCheck(self.joint_names, q_ratio, v_ratio, a_ratio)

    def peak_torques(self, robot: Robot, *, rate: float = 1000.0) -> PeakTorques:
        """Peak |τ| per joint by Pinocchio's RNEA (:meth:`Robot.inverse_dynamics`),
        sampled at ``rate`` Hz and at every point, compared with
        ``robot.limits.tau_max``."""
        self._same_joints(robot.joint_names, "robot")
        times = self._sample_times(rate)
        peak = np.abs(robot.inverse_dynamics(*self.sample(times))).max(axis=0)
        tau_max = robot.limits.tau_max
        ratio = np.where(np.isfinite(tau_max), peak / tau_max, 0.0)
        return PeakTorques(self.joint_names, peak, ratio, times)

    def _same_joints(self, joints: tuple[str, ...], argument: str) -> None:
        if tuple(joints) != self.joint_names:
            raise OptionError(
                f"{argument}: joints {list(joints)}, but the trajectory was made for "
                f"{list(self.joint_names)}",
                argument=argument,
            )

    def _sample_times(self, rate: float) -> np.ndarray:
        rate = positive(rate, "rate", "a positive number of samples per second")
        grid = np.arange(0.0, self.duration, 1.0 / rate)
        return np.union1d(grid, self.times)

    @property
    def lowest_rate(self) -> float:
        """The lowest rate (Hz) that resolves the motion: ``MIN_SAMPLES_PER_SEGMENT``
        samples over the shortest segment."""
        return MIN_SAMPLES_PER_SEGMENT / float(np.min(self.durations))

    def to_csv(self, path: str | os.PathLike[str], rate: float = 1000.0) -> Path:
        """Write t, q1.., qd1.., qdd1.. sampled at ``rate`` Hz (the last point included),
        for a robot controller; lines end with ``\\n``. Returns the path.

        Raises
        ------
        OptionError
            A ``rate`` below :attr:`lowest_rate`, which cannot resolve the motion.
        """
        rate = positive(rate, "rate", "a positive number of samples per second")
        if rate < self.lowest_rate:
            digits = 2 - int(np.floor(np.log10(self.lowest_rate)))  # 3 significant, up
            enough = np.ceil(self.lowest_rate * 10.0**digits) / 10.0**digits
            raise OptionError(
                f"rate: {rate:g} Hz cannot resolve the motion (its shortest segment lasts "
                f"{np.min(self.durations):.3g} s); give at least {enough:g} Hz "
                f"({MIN_SAMPLES_PER_SEGMENT} samples per segment)",
                argument="rate",
            )
        times = np.arange(0.0, self.duration, 1.0 / rate)
        if times[-1] < self.duration:
            times = np.append(times, self.duration)
        q, qd, qdd = self.sample(times)
        n = self.n
        header = ["t", *(f"q{j}" for j in range(1, n + 1)), *(f"qd{j}" for j in range(1, n + 1)),
                  *(f"qdd{j}" for j in range(1, n + 1))]  # fmt: skip
        path = Path(path)
        try:
            with path.open("w", newline="") as handle:
                writer = csv.writer(handle, lineterminator="\n")
                writer.writerow(header)
                for row in np.column_stack([times, q, qd, qdd]):
                    writer.writerow([repr(float(v)) for v in row])
        except OSError as exc:
            raise OptionError(f"{path}: cannot write the samples: {exc}", argument="path") from None
        return path

    def to_joint_trajectory(
        self, path: str | os.PathLike[str], *, joints: Sequence[str] | None = None
    ) -> Path:
        """Write the goal YAML of a ``control_msgs/action/FollowJointTrajectory`` for
        ros2_control's joint_trajectory_controller (:mod:`excite.ros.goal`: the command,
        and the limit on its length): ``{trajectory: {joint_names, points}}``, one point
        per segment end with q, q̇, q̈ and ``time_from_start`` {sec, nanosec}. The
        controller's quintic spline through them is this trajectory (to the nanosecond
        of the times).

        The first point is the first rest pose at ``time_from_start`` 0: bring the robot
        there first (the controller moves from where the robot is to a first point at
        t = 0 at once). ``joints``: the controller's joints, in its order (default: the
        trajectory's, the locked ones left out: a controller that drives a locked joint
        too, with ``allow_partial_joints_goal`` false, needs it named here); a joint the
        robot model locks is then held at its locked value; a name neither moving nor
        locked, or a moving joint left out, is an OptionError. Needs the extra
        ``excite[ros]`` (PyYAML).
        """
        from ..ros.goal import joint_trajectory_goal, write_goal

        locked = dict(self.robot_arguments.get("locked_joints") or {})
        names = list(self.joint_names if joints is None else joints)
        unknown = [name for name in names if name not in self.joint_names and name not in locked]
        left = [name for name in self.joint_names if name not in names]
        if unknown or left or len(set(names)) != len(names):
            problem = (f"{unknown[0]!r} is neither a joint of the trajectory nor locked" if unknown
                       else f"{left[0]!r} moves in the trajectory and is left out" if left
                       else "a joint is named twice")  # fmt: skip
            raise OptionError(f"joints: {problem} (the trajectory's joints "
                              f"{list(self.joint_names)}, locked {sorted(locked)})",
                              argument="joints")  # fmt: skip
        # the points themselves; q̈ at each segment's start, and 0 at the last, a rest point
        q, qd = self.q, self.qd
        qdd = np.vstack([2.0 * self.coefficients[:, :, 2], np.zeros((1, self.n))])
        columns = []
        for name in names:
            if name in self.joint_names:
                k = self.joint_names.index(name)
                columns.append((q[:, k], qd[:, k], qdd[:, k]))
            else:
                rest = np.full(self.times.size, float(locked[name]))
                columns.append((rest, 0.0 * rest, 0.0 * rest))
        arrays = [np.column_stack([c[i] for c in columns]) for i in range(3)]
        return write_goal(path, joint_trajectory_goal(names, self.times, *arrays))

    def to_json(self, path: str | os.PathLike[str] | None = None) -> str:
        """The trajectory as JSON (exact: floats are written in full); written to
        ``path`` when given. Format ``excite.trajectory/2``: the robot's load arguments
        and limits, the points, times and coefficients, and the excitation's record."""
        document = {
            "format": FORMAT,
            "robot": {
                **dict(self.robot_arguments),
                "source": self.robot_source,
                "joints": list(self.joint_names),
                "limits": self.limits.as_dict(),
            },
            "design_limits": None if self.design_limits is None else self.design_limits.as_dict(),
            "times": self.times.tolist(),
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "coefficients": self.coefficients.tolist(),
            "excitation": self.excitation.as_dict()
            if isinstance(self.excitation, ExcitationRecord)
            else None,
            "environment": None if self.environment is None else self.environment.as_dict(),
        }
        text = json.dumps(document, indent=1)
        if path is not None:
            target = Path(path)
            try:
                target.write_text(text)
            except OSError as exc:
                raise OptionError(
                    f"{target}: cannot write the trajectory: {exc}", argument="path"
                ) from None
        return text

    @classmethod
    def from_json(cls, source: str | os.PathLike[str]) -> Trajectory:
        """Read :meth:`to_json`'s output (format 2, or format 1 of excite 0.1) from a path
        or a JSON string."""
        text = str(source)
        if isinstance(source, os.PathLike) or not text.lstrip().startswith("{"):
            try:
                text = Path(source).read_text()
            except (OSError, UnicodeDecodeError) as exc:
                raise DataError(f"{source}: cannot read the trajectory: {exc}") from None
        try:
            document = json.loads(text)
            kind = document.get("format")
            if kind not in _READABLE:
                raise ValueError(f"format {kind!r}, expected one of {list(_READABLE)}")
            robot = dict(document["robot"])
            joints = tuple(robot.pop("joints"))
            limits = Limits(joints, **robot.pop("limits"))
            design = document.get("design_limits")
            record = document.get("excitation")
            kept = document.get("environment")
            excitation = (
                ExcitationRecord.from_dict(record)
                if record is not None and kind == FORMAT
                else None  # format 1 kept a summary only
            )
            return cls(
                q=np.array(document["q"], dtype=float),
                qd=np.array(document["qd"], dtype=float),
                times=np.array(document["times"], dtype=float),
                coefficients=np.array(document["coefficients"], dtype=float),
                joint_names=joints,
                robot_source=str(robot["source"]),
                limits=limits,
                design_limits=None if design is None else Limits(joints, **design),
                excitation=excitation,
                robot_arguments=robot,
                environment=None if kept is None else Environment.from_dict(kept),
            )
        except (ValueError, KeyError, TypeError, AttributeError, OptionError) as exc:
            raise DataError(f"not an excite trajectory: {type(exc).__name__}: {exc}") from None

    def clearance(
        self,
        robot: Robot,
        *,
        obstacles: Sequence[Obstacle] | None = None,
        floor: float | str | None = "kept",
        clearance: float | None = None,
    ) -> Clearance:
        """How close the trajectory comes to the robot itself, the floor and the
        obstacles, on the robot's collision meshes, checked densely with the bound of
        :mod:`excite.collision.clearance` (at every instant, not only at samples).

        Against the environment the design kept (:attr:`environment`) when none of
        ``obstacles``, ``floor``, ``clearance`` is given; else against those, each
        ``"kept"`` (``floor``) or None (``obstacles``, ``clearance``) standing for the
        kept environment's own, or for the defaults when there is none (the floor at
        z = 0, no obstacle, 2 cm). ``floor=None``: no floor.

        Raises
        ------
        RobotError
            The robot has no collision geometry.
        """
        self._same_joints(robot.joint_names, "robot")
        kept = self.environment
        if isinstance(floor, str) and floor != "kept":
            raise OptionError(f"floor: expected a height (m), None or 'kept', got {floor!r}",
                              argument="floor")  # fmt: skip
        if isinstance(floor, str):  # "kept"
            floor = kept.floor if kept is not None else FLOOR
        surroundings = environment(
            (kept.obstacles if kept is not None else ()) if obstacles is None else obstacles,
            floor,
            (kept.clearance if kept is not None else CLEARANCE) if clearance is None else clearance,
        )
        scene = build_scene(robot, surroundings, self.q[[0, -1]])
        if scene is None:
            raise RobotError(f"{robot.name}: no collision geometry to check against",
                             path=str(robot.urdf_path))  # fmt: skip
        return self.clearance_in(scene)

    def clearance_in(self, scene: Scene) -> Clearance:
        """:meth:`clearance` in a built scene (:func:`excite.collision.scene.build_scene`):
        checks at the points and every 1/CHECK_RATE s, refined as the bound needs."""
        grid = np.arange(0.0, self.duration, 1.0 / CHECK_RATE)
        times = np.unique(np.r_[grid, self.times])
        a_lo, a_hi = extrema(self.coefficients, self.durations, 2)  # its own |q̈| peaks
        peak = np.maximum(np.abs(a_lo), np.abs(a_hi)).max(axis=0)
        return check_path(scene, times, lambda t: self.sample(t)[0], peak)

    def load_robot(self) -> Robot:
        """The robot the trajectory was made for, loaded again with everything
        ``load_robot`` was given (locked joints, mesh folders) and with the
        trajectory's limits, which stand in for the limit keywords and defaults."""
        arguments = {
            key: value
            for key, value in self.robot_arguments.items()
            if key in ("locked_joints", "package_dirs")
        }
        # every limit is given, so no default rule stands in for one (and none warns)
        limits = self.limits
        robot = load_robot(
            self.robot_source,
            locked_joints=arguments.get("locked_joints", {}),
            package_dirs=arguments.get("package_dirs", ()),
            srdf=self.robot_arguments.get("srdf"),
            q_min=limits.q_min,
            q_max=limits.q_max,
            qd_max=limits.qd_max,
            qdd_max=limits.qdd_max,
            tau_max=limits.tau_max,
        )
        if robot.joint_names != self.joint_names:
            raise DataError(
                f"{self.robot_source}: the robot's joints {list(robot.joint_names)} differ "
                f"from the trajectory's {list(self.joint_names)}"
            )
        return robot

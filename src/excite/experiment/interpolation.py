"""Interpolation (section 5): join points with time-optimal quintics, rest points added.

:func:`interpolate` adds the rest points of section 6.2 at both ends (velocity 0, at
:func:`rest_position` unless given), checks the points against the limits, joins
consecutive points with the time-optimal quintic segments of :mod:`excite.motion.quintic`,
and refuses a trajectory whose positions leave the limits between points
(:class:`~excite.errors.LimitError` naming segment, joint, overshoot and bound).
:func:`orient_velocities` chooses the sign of each point's velocity, which the energy
model does not see, for the shortest trajectory within the position limits.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._checks import as_points, as_states
from .._moved import forward
from .._tolerances import LIMIT_RTOL
from ..errors import LimitError
from ..model.limits import Limits, rest_position
from ..model.robot import Robot
from ..motion.quintic import quintics
from ..motion.record import ExcitationLike, as_record
from ..motion.trajectory import Trajectory

__all__ = ["interpolate", "orient_velocities", "rest_position"]


def interpolate(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
    design_limits: Limits | None = None,
    excitation: ExcitationLike | None = None,
) -> Trajectory:
    """Join points with time-optimal quintic segments (section 5).

    Parameters
    ----------
    robot
        The robot; its ``qd_max`` and ``qdd_max`` must be finite.
    q, qd
        (k, n) points and their velocities, within the limits.
    start, end
        Rest positions added before the first and after the last point (velocity 0):
        by default :func:`rest_position` (q = 0, or the middle of the range where 0 is
        outside it), as in section 6.2.
    design_limits, excitation
        Recorded on the trajectory (see :class:`Trajectory`).

    Returns
    -------
    Trajectory

    Raises
    ------
    OptionError
        Arrays of the wrong shape or non-finite; consecutive equal points both at rest.
    LimitError
        A point outside the position limits or beyond ``qd_max`` (row and joint named);
        a segment whose positions overshoot a limit by more than ``LIMIT_RTOL`` of the
        range (``segment``, ``joint``, ``value`` = the extreme position and ``bound``
        set); missing finite limits.
    """
    points, velocities = with_rest_points(robot, q, qd, start, end)
    durations, coefficients, q_lo, q_hi = segments(robot, points, velocities)
    check_positions(robot.limits, q_lo, q_hi)
    return make_trajectory(
        robot, points, velocities, durations, coefficients, design_limits, excitation
    )


def segments(
    robot: Robot, points: np.ndarray, velocities: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The time-optimal quintics between consecutive points within the robot's velocity
    and acceleration limits: durations, coefficients and position extrema
    (:func:`excite.motion.quintic.quintics`)."""
    limits = robot.limits
    limits.require_finite("qd_max", "qdd_max")
    return quintics(
        points[:-1], points[1:], velocities[:-1], velocities[1:], limits.qd_max,
        limits.qdd_max, joint_names=robot.joint_names,
    )  # fmt: skip


def overshoot(limits: Limits, q_lo: np.ndarray, q_hi: np.ndarray) -> np.ndarray:
    """How far positions go beyond the limits (positive outside them), (m, n)."""
    return np.maximum(q_hi - limits.q_max, limits.q_min - q_lo)


def leaving(limits: Limits, q_lo: np.ndarray, q_hi: np.ndarray) -> np.ndarray:
    """(m,) whether each segment's positions go beyond the limits by more than
    ``LIMIT_RTOL`` of the range (the slack of every position check)."""
    return np.any(overshoot(limits, q_lo, q_hi) > LIMIT_RTOL * limits.q_range, axis=1)


def check_positions(limits: Limits, q_lo: np.ndarray, q_hi: np.ndarray) -> None:
    """Raise the LimitError of the worst overshoot beyond ``LIMIT_RTOL`` of the range."""
    over = overshoot(limits, q_lo, q_hi)
    slack = LIMIT_RTOL * limits.q_range
    if not np.any(over > slack):
        return
    segment, joint = (int(i) for i in np.unravel_index(np.argmax(over - slack), over.shape))
    above = bool(q_hi[segment, joint] > limits.q_max[joint])
    side = "q_max" if above else "q_min"
    name = limits.joint_names[joint]
    raise LimitError(
        f"segment {segment} (points {segment} to {segment + 1}, rest points included), "
        f"joint {name!r}: the position overshoots {side} by {over[segment, joint]:.6g}; "
        "optimise the points within smaller limits (exciting_trajectory does so)",
        joint=name,
        segment=segment,
        value=float(q_hi[segment, joint] if above else q_lo[segment, joint]),
        bound=float(limits.q_max[joint] if above else limits.q_min[joint]),
    )


def make_trajectory(
    robot: Robot,
    points: np.ndarray,
    velocities: np.ndarray,
    durations: np.ndarray,
    coefficients: np.ndarray,
    design_limits: Limits | None,
    excitation: ExcitationLike | None,
) -> Trajectory:
    """The Trajectory record of these segments, for this robot."""
    return Trajectory(
        q=points,
        qd=velocities,
        times=np.concatenate([[0.0], np.cumsum(durations)]),
        coefficients=coefficients,
        joint_names=robot.joint_names,
        robot_source=robot.source,
        limits=robot.limits,
        design_limits=design_limits,
        excitation=as_record(excitation),
        robot_arguments=robot.load_arguments(),
    )


def rest_points(
    robot: Robot, start: ArrayLike | None = None, end: ArrayLike | None = None
) -> np.ndarray:
    """The (2, n) rest positions a trajectory starts and ends at: ``start`` and ``end``,
    or :func:`~excite.model.limits.rest_position` (section 6.2)."""
    limits = robot.limits
    first = rest_position(limits) if start is None else as_points(start, robot.n, "start")[0][0]
    last = rest_position(limits) if end is None else as_points(end, robot.n, "end")[0][0]
    return np.vstack([first, last])


def with_rest_points(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The points and velocities, checked, with the rest points of section 6.2 added at
    both ends (``start``/``end`` or :func:`rest_position`, at zero velocity)."""
    limits = robot.limits
    names = robot.joint_names
    (points, velocities), _ = as_states(robot.n, names, q=q, qd=qd)
    first, last = rest_points(robot, start, end)
    points = np.vstack([first, points, last])
    velocities = np.vstack([np.zeros(robot.n), velocities, np.zeros(robot.n)])
    _check_points(points, velocities, limits, offset=-1)
    return points, velocities


def _check_points(q: np.ndarray, qd: np.ndarray, limits: Limits, *, offset: int) -> None:
    """Points within the limits to ``LIMIT_RTOL`` (row numbers of the caller's array)."""
    names = limits.joint_names
    slack = LIMIT_RTOL * limits.q_range
    outside = (q < limits.q_min - slack) | (q > limits.q_max + slack)
    fast = np.abs(qd) > limits.qd_max * (1 + LIMIT_RTOL)
    for bad, what in ((outside, "outside the position limits"), (fast, "beyond qd_max")):
        if bad.any():
            row, joint = (int(i) for i in np.argwhere(bad)[0])
            if row == 0:
                where = "the start rest point"
            elif row == q.shape[0] - 1:
                where = "the end rest point"
            else:
                where = f"row {row + offset}"
            if bad is outside:
                value = float(q[row, joint])
                bound = float(limits.q_max[joint] if value > limits.q_max[joint] else
                              limits.q_min[joint])  # fmt: skip
                ranges = f"[{limits.q_min[joint]:g}, {limits.q_max[joint]:g}]"
            else:
                value, bound = float(qd[row, joint]), float(limits.qd_max[joint])
                ranges = f"{bound:g}"
            raise LimitError(
                f"{where}, joint {names[joint]!r}: {value:g} is {what} {ranges}",
                joint=names[joint],
                value=value,
                bound=bound,
            )


def orient_velocities(
    robot: Robot,
    q: ArrayLike,
    qd: ArrayLike,
    *,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
) -> np.ndarray:
    """Reverse point velocities so that the trajectory is short and stays within limits.

    The kinetic energy is even in q̇, so h(q, -q̇) = h(q, q̇): reversing the whole
    velocity vector of any point changes neither W nor the identification. A quintic
    whose end velocities oppose its displacement needs a long duration (its mid-point
    velocity is about 1.875 A / u_f - 0.44 (q̇_a + q̇_b)) and then wanders far,
    overshooting the position limits. Over the 2^(k) choices of signs, this picks the
    one that minimises the total duration among those that stay within the position
    limits (or, failing that, the smallest overshoot), by dynamic programming along
    the points (each segment's duration and overshoot computed for its four sign
    pairs).

    Parameters
    ----------
    robot, q, qd, start, end
        As for :func:`interpolate`.

    Returns
    -------
    numpy.ndarray
        (k,) signs, +1 or -1: use ``signs[:, None] * qd``.
    """
    limits = robot.limits
    limits.require_finite("qd_max", "qdd_max")
    p, v = with_rest_points(robot, q, qd, start, end)
    m = p.shape[0] - 1
    pairs = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, 1.0], [-1.0, -1.0]])  # (sign a, sign b)
    qa = np.tile(p[:-1], (4, 1))
    qb = np.tile(p[1:], (4, 1))
    va = np.concatenate([sa * v[:-1] for sa in pairs[:, 0]])
    vb = np.concatenate([sb * v[1:] for sb in pairs[:, 1]])
    durations, _, lo, hi = quintics(
        qa, qb, va, vb, limits.qd_max, limits.qdd_max, joint_names=limits.joint_names
    )
    excess = np.maximum((overshoot(limits, lo, hi) / limits.q_range).max(axis=1), 0.0)
    # a trajectory within the limits always beats one outside; then the shortest
    cost = (durations + np.where(excess > LIMIT_RTOL, 1e9 * (1 + excess), 0.0)).reshape(4, m)
    # Viterbi over the signs of points 1..m-1 (the rest points keep +1)
    best = np.array([0.0, np.inf])  # point 0 (rest) has sign +1
    back = np.zeros((m, 2), dtype=int)
    for i in range(m):
        new = np.full(2, np.inf)
        for b_state, sb in enumerate((1.0, -1.0)):
            if i == m - 1 and sb < 0:
                continue  # the end rest point keeps +1
            for a_state, sa in enumerate((1.0, -1.0)):
                pair = int(np.flatnonzero((pairs[:, 0] == sa) & (pairs[:, 1] == sb))[0])
                total = best[a_state] + cost[pair, i]
                if total < new[b_state]:
                    new[b_state], back[i, b_state] = total, a_state
        best = new
    states = np.zeros(m + 1, dtype=int)
    for i in range(m - 1, -1, -1):
        states[i] = back[i, states[i + 1]]
    return np.where(states[1:-1] == 0, 1.0, -1.0)


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "LimitCheck": "excite.motion.trajectory:LimitCheck",
        "PeakTorques": "excite.motion.trajectory:PeakTorques",
        "exciting_trajectory": "excite.experiment.design:exciting_trajectory",
        "segment_durations": "excite.motion.quintic:segment_durations",
    },
)

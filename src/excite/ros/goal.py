"""A ``control_msgs/action/FollowJointTrajectory`` goal: the ``trajectory_msgs/
JointTrajectory`` that ros2_control's ``joint_trajectory_controller`` plays, as YAML.

The points are the trajectory's own (its segment ends with q, q̇ and q̈), not dense
samples: given positions, velocities and accelerations, the controller's spline between
two points is the quintic that matches them at both ends, the segment itself (eq. 24-28).
The goal is sent with::

    ros2 action send_goal /joint_trajectory_controller/follow_joint_trajectory \\
        control_msgs/action/FollowJointTrajectory "$(cat traj.yaml)"

(the controller's action name is the user's; a goal passed on the command line is one
argument, at most ``ARGUMENT_BYTES`` on Linux: a longer one is announced and must be sent
from a script, e.g. rclpy's ``ActionClient`` with the same dictionary).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ExciteWarning, OptionError

__all__ = ["ARGUMENT_BYTES", "joint_trajectory_goal", "write_goal"]

#: Linux's MAX_ARG_STRLEN: the longest single command-line argument (bytes).
ARGUMENT_BYTES = 131072


def _time(seconds: float) -> dict[str, int]:
    """builtin_interfaces/Duration {sec, nanosec} of ``seconds``, to the nanosecond."""
    sec, nanosec = divmod(round(seconds * 1e9), 10**9)
    return {"sec": int(sec), "nanosec": int(nanosec)}


def joint_trajectory_goal(
    joint_names: Sequence[str],
    times: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    accelerations: np.ndarray,
) -> dict[str, Any]:
    """The goal ``{"trajectory": {"joint_names": [...], "points": [...]}}``: one point per
    time, with its positions, velocities, accelerations and ``time_from_start``
    ``{sec, nanosec}`` (all (m+1, n) arrays in the order of ``joint_names``)."""
    points = [
        {
            "positions": [float(v) for v in q],
            "velocities": [float(v) for v in qd],
            "accelerations": [float(v) for v in qdd],
            "time_from_start": _time(float(t)),
        }
        for t, q, qd, qdd in zip(times, positions, velocities, accelerations, strict=True)
    ]
    return {"trajectory": {"joint_names": list(joint_names), "points": points}}


def write_goal(path: str | os.PathLike[str], goal: dict[str, Any]) -> Path:
    """Write the goal as YAML (PyYAML, of the extra ``excite[ros]``: the parser of the
    ``ros2`` command line); lists of numbers in flow style, floats to full precision."""
    try:
        import yaml
    except ImportError:
        raise OptionError(
            'writing a JointTrajectory goal needs PyYAML: pip install "excite[ros]" '
            "(or pip install pyyaml)",
            argument="path",
        ) from None
    text = yaml.safe_dump(goal, default_flow_style=None, sort_keys=False, width=100)
    path = Path(path)
    try:
        path.write_text(text)
    except OSError as exc:
        raise OptionError(f"{path}: cannot write the goal: {exc}", argument="path") from None
    if len(text.encode()) > ARGUMENT_BYTES:
        warnings.warn(f"{path}: the goal has {len(text.encode())} bytes, more than one "
                      f"command-line argument may hold ({ARGUMENT_BYTES}): send it from a "
                      "script rather than with ros2 action send_goal", ExciteWarning,
                      stacklevel=3)  # fmt: skip
    return path

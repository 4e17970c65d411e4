"""The torque (dynamic) model from a log: filtered states and regressor rows.

τ = Φ(q, q̇, q̈) β (+ friction), Φ Pinocchio's joint-torque regressor in the base
columns. A log gives q, q̇ and τ with noise; q̈ must be estimated. q, q̇ and τ go
through the same zero-phase Butterworth low-pass (order ``DYNAMIC_ORDER``, cutoff
min(``DYNAMIC_CUTOFF_HZ``, 0.4 Nyquist), ``scipy.signal.filtfilt``), q̈ is the
derivative of the filtered q̇ (:func:`~excite.measurements.estimate_velocity`), and
``DYNAMIC_EDGE`` seconds at each end, where the filter has no data on one side, are not
used. :func:`dynamic_observations` decimates the rows to about five samples per cutoff
period (neighbouring filtered samples carry the same information);
:func:`predicted_torques` predicts every sample.
"""

from __future__ import annotations

import numpy as np
import scipy.signal

from .base import BaseParameters
from .errors import DataError
from .measurements import Measurements, estimate_velocity
from .regressor import torque_regressor
from .robot import Robot

__all__ = ["dynamic_observations", "filtered_states", "predicted_torques", "torque_rows"]

#: Dynamic model: Butterworth low-pass (order, cutoff as a fraction of Nyquist, at most
#: DYNAMIC_CUTOFF_HZ) applied forward and backward to q, q̇ and τ, then decimation to
#: about 5 times the cutoff, and DYNAMIC_EDGE seconds dropped at both ends.
DYNAMIC_ORDER = 4
DYNAMIC_CUTOFF_HZ = 20.0
DYNAMIC_EDGE = 0.1


def check_width(robot: Robot, meas: Measurements) -> None:
    """A DataError unless the log has one column per degree of freedom of the robot."""
    if meas.n != robot.n:
        raise DataError(f"the log has {meas.n} joints, the robot {robot.n}", column="q")


def filter_parameters(rate: float) -> tuple[float, int]:
    """The cutoff (Hz) and the decimation step at this sample rate."""
    cutoff = min(DYNAMIC_CUTOFF_HZ, 0.4 * rate / 2)
    step = max(1, round(rate / (5 * cutoff)))
    return cutoff, step


def filtered_states(meas: Measurements) -> tuple[np.ndarray, ...]:
    """Filtered q, q̇, τ, the estimated q̈, and the mask of the samples away from the
    edges (all (N, n) but the (N,) mask)."""
    rate = meas.rate
    cutoff, _ = filter_parameters(rate)
    b, a = scipy.signal.butter(DYNAMIC_ORDER, cutoff / (rate / 2))
    try:
        q, qd, tau = (
            scipy.signal.filtfilt(b, a, x, axis=0) for x in (meas.q, meas.qd, meas.torques)
        )
    except ValueError:
        raise DataError(
            f"the log is too short for the dynamic model's filter ({meas.samples} samples)"
        ) from None
    qdd = estimate_velocity(meas.t, qd)
    inner = (meas.t >= meas.t[0] + DYNAMIC_EDGE) & (meas.t <= meas.t[-1] - DYNAMIC_EDGE)
    return q, qd, qdd, tau, inner


def torque_rows(
    robot: Robot,
    base: BaseParameters,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    *,
    friction: bool = False,
) -> np.ndarray:
    """Rows of the torque model at (N, n) states, sample-major ((N n, b [+ 2n]): row
    k n + j is joint j at sample k); with ``friction`` the columns q̇_j (FVj) and
    sign(q̇_j) (FSj)."""
    rows = torque_regressor(robot, q, qd, qdd)[:, list(base.indices)]
    if friction:
        n, count = robot.n, q.shape[0]
        extra = np.zeros((count * n, 2 * n))
        for j in range(n):
            extra[j::n, j] = qd[:, j]
            extra[j::n, n + j] = np.sign(qd[:, j])
        rows = np.hstack([rows, extra])
    return rows


def dynamic_observations(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    *,
    friction: bool = False,
) -> tuple[np.ndarray, np.ndarray]:
    """W and Y of the torque model τ = Φ(q, q̇, q̈) β from a log (module docstring).
    With ``friction``, the columns q̇_j (FVj) and sign(q̇_j) (FSj) are appended."""
    check_width(robot, meas)
    q, qd, qdd, tau, inner = filtered_states(meas)
    _, step = filter_parameters(meas.rate)
    keep = np.flatnonzero(inner)[::step]
    if keep.size * robot.n < base.count:
        raise DataError(f"the log holds {keep.size} usable samples: too few for the dynamic model")
    rows = torque_rows(robot, base, q[keep], qd[keep], qdd[keep], friction=friction)
    return rows, tau[keep].ravel()


def predicted_torques(
    robot: Robot, base: BaseParameters, meas: Measurements, estimate: np.ndarray, friction: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The (N, n) torques ``estimate`` predicts at every sample of the log (filtered
    states as above; NaN rows within the edges) and the filtered measured torques."""
    check_width(robot, meas)
    q, qd, qdd, tau, inner = filtered_states(meas)
    out = np.full((meas.samples, robot.n), np.nan)
    rows = torque_rows(robot, base, q[inner], qd[inner], qdd[inner], friction=friction)
    out[inner] = (rows @ estimate).reshape(-1, robot.n)
    return out, tau

"""The energy model from a log (eq. 1-10): windows, their integrals and states.

For each window [t_a, t_b] of the log,

    y = ∫ τᵀ q̇ dt = Δh(q, q̇) β   (+ Σ_j FV_j ∫ q̇_j² dt + FS_j ∫ q̇_j s(q̇_j) dt with friction)

with β the base parameters and FV, FS the viscous and Coulomb friction coefficients
(Gautier & Khalil 1988b).

Windows are times in the log's clock: an array, or a Trajectory whose point times are
used; ``shift`` aligns a real log (window times + shift). The integrals use Simpson's
rule on the samples inside each window, with the window's own bounds as end nodes.
The power at a bound comes from a cubic through the four nearest samples inside the
window (the jerk jumps at the segment joins, and the end nodes weigh only dt/2). The
state (q, q̇) at a bound, which W's rows take differences of, comes from a cubic
through the four samples around it, two on each side: the two windows that share the
bound share its error, which then cancels from their sum as in eq. (23a), and the
cubic interpolates rather than extrapolates. Measured on the paper robot's design
(1 kHz, 1e-4 rad position noise, velocities estimated, 20 draws): the median error of
β̂ falls from 0.084 to 0.041; the price is a bias of the jerk's jumps at the points,
4e-7 relative on a noise-free simulation (1e-9 before).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike

from .._tolerances import CLOCK_RTOL
from ..errors import DataError, OptionError
from ..model.base import BaseParameters
from ..model.observation import window_matrix
from ..model.robot import Robot
from ..motion.trajectory import Trajectory
from .dynamic import check_width
from .measurements import Measurements
from .terms import Column, TermAxes, as_columns, energy_integrands, energy_states, on_axes

__all__ = ["WindowsLike", "energy_observations", "window_times"]

#: Window bounds: times in the log's clock, the Trajectory that was run, or one window
#: length in seconds (consecutive windows of that length from the log's first sample).
WindowsLike = ArrayLike | Trajectory | float


def window_times(meas: Measurements, windows: WindowsLike, shift: float) -> np.ndarray:
    if isinstance(windows, (int, float, np.floating, np.integer)) and not isinstance(windows, bool):
        if shift:
            raise OptionError(
                "shift: windows of a given length are laid on the log's own clock; a shift "
                "applies to window times or a Trajectory",
                argument="shift",
            )
        length = float(windows)
        span = float(meas.t[-1] - meas.t[0])
        if not (np.isfinite(length) and 0 < length <= span / 2):
            raise OptionError(
                f"windows: a window length must be a positive number of seconds, at most half "
                f"the log's {span:.6g} s, got {windows!r}",
                argument="windows",
            )
        count = int(np.floor(span / length * (1 + CLOCK_RTOL)))
        return meas.t[0] + length * np.arange(count + 1)
    if isinstance(windows, Trajectory):
        times = np.array(windows.times, dtype=float)
    else:
        try:
            times = np.array(windows, dtype=float)
        except (TypeError, ValueError):
            raise OptionError(
                f"windows: expected window times or a Trajectory, got {type(windows).__name__}",
                argument="windows",
            ) from None
    if times.ndim != 1 or times.size < 2:
        raise DataError(
            f"windows: expected at least 2 increasing times, got shape {times.shape}",
            column="windows",
        )
    if not np.isfinite(times).all():
        raise DataError("windows: non-finite time", column="windows")
    times = times + float(shift)
    bad = np.flatnonzero(np.diff(times) <= 0)
    if bad.size:
        raise DataError(
            f"windows: times not increasing at window {int(bad[0])}",
            row=int(bad[0]),
            column="windows",
        )
    slack = CLOCK_RTOL * (meas.t[-1] - meas.t[0])
    outside = (times < meas.t[0] - slack) | (times > meas.t[-1] + slack)
    if outside.any():
        i = int(np.argmax(outside))
        raise DataError(
            f"windows: bound {i} at t = {times[i]:.6g} s is outside the log "
            f"[{meas.t[0]:.6g}, {meas.t[-1]:.6g}] (shift the windows with shift=)",
            row=i,
            column="windows",
        )
    return times


def _around(t: np.ndarray, bound: float) -> np.ndarray:
    """The 4 samples nearest ``bound``, two on each side where the log has them.

    The state at a bound shared by two windows is then the same for both, so its
    error cancels from their sum (as W's rows share points, eq. 23a), and the cubic
    interpolates rather than extrapolates: extrapolating from 4 samples on one side
    multiplies their noise by up to 8 (weights 4, -6, 4, -1).
    """
    first = int(np.clip(np.searchsorted(t, bound) - 2, 0, t.size - 4))
    return np.arange(first, first + 4)


def _at_bound(t: np.ndarray, values: np.ndarray, bound: float, nodes: np.ndarray) -> np.ndarray:
    """Cubic through the samples ``nodes`` (4 indices), evaluated at ``bound``."""
    x = t[nodes] - bound
    scale = np.abs(x).max()
    vander = np.vander(x / scale, 4, increasing=True)
    coefficients = np.linalg.solve(vander, values[nodes])
    return coefficients[0]


def _windows(meas: Measurements, times: np.ndarray) -> list[dict[str, Any]]:
    """For each window: node times, and indices of the samples inside."""
    t = meas.t
    dt = np.min(np.diff(t))
    out = []
    for i in range(times.size - 1):
        a, b = times[i], times[i + 1]
        inside = np.flatnonzero((t > a + CLOCK_RTOL * dt) & (t < b - CLOCK_RTOL * dt))
        if inside.size < 4:
            raise DataError(
                f"windows: window {i} [{a:.6g}, {b:.6g}] s holds {inside.size} samples; "
                "it needs at least 4 (sample faster or use longer windows)",
                row=i,
                column="windows",
            )
        out.append({"a": a, "b": b, "inside": inside})
    return out


def _integrate(meas: Measurements, window: dict[str, Any], values: np.ndarray) -> np.ndarray:
    """∫ over the window of sampled values (N, k), with interpolated end nodes."""
    t, inside = meas.t, window["inside"]
    # from the samples inside: the integrand may have a kink at a bound (the jerk of
    # the quintics jumps at the points), and the end nodes weigh only dt/2
    left = _at_bound(t, values, window["a"], inside[:4])
    right = _at_bound(t, values, window["b"], inside[-4:])
    x = np.concatenate([[window["a"]], t[inside], [window["b"]]])
    y = np.vstack([left, values[inside], right])
    return scipy.integrate.simpson(y, x=x, axis=0)


def energy_observations(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    windows: WindowsLike,
    *,
    friction: bool | Sequence[Column] = False,
    shift: float = 0.0,
    axes: TermAxes | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """W and Y of the energy model (eq. 9) from a log.

    Row i: y(i) = ∫ τᵀ q̇ over window i, and Δh between the states at its bounds
    (interpolated from the samples around them), then the term columns
    (:mod:`excite.identification.terms`; ``friction=True``: ∫ q̇_j² (FVj) and
    ∫ q̇_j s(q̇_j) (FSj, s the terms' Coulomb switch) on every joint; ``axes``: the terms'
    axes and Coulomb scales).

    Returns
    -------
    W, Y
        (m, b + k) and (m,) for the m windows.
    """
    check_width(robot, meas)
    if isinstance(windows, Trajectory) and (
        windows.joint_names != robot.joint_names or windows.robot_source != robot.source
    ):
        raise OptionError(
            f"windows: the trajectory was made for {windows.robot_source!r} with joints "
            f"{list(windows.joint_names)}, not for {robot.source!r} with joints "
            f"{list(robot.joint_names)}",
            argument="windows",
        )
    columns = as_columns(friction, robot.n)
    times = window_times(meas, windows, shift)
    spans = _windows(meas, times)
    power = np.sum(meas.torques * meas.qd, axis=1)[:, None]
    y = np.empty(len(spans))
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    extra = []
    state = np.hstack([meas.q, meas.qd])
    integrands = energy_integrands(columns, meas.qd, axes) if columns else None
    for i, span in enumerate(spans):
        y[i] = _integrate(meas, span, power)[0]
        starts.append(_at_bound(meas.t, state, span["a"], _around(meas.t, span["a"])))
        ends.append(_at_bound(meas.t, state, span["b"], _around(meas.t, span["b"])))
        if integrands is not None:
            extra.append(_integrate(meas, span, integrands))
    n = robot.n
    a, b = np.array(starts), np.array(ends)
    w = window_matrix(robot, base, (a[:, :n], a[:, n:]), (b[:, :n], b[:, n:]))
    if robot.armature:  # known rotor inertias: their kinetic energy is not fitted
        y = y - 0.5 * ((b[:, n:] ** 2 - a[:, n:] ** 2) @ robot.rotor_inertias)
    if columns:
        states = energy_states(
            columns, on_axes(b[:, :n], axes), on_axes(b[:, n:], axes)
        ) - energy_states(columns, on_axes(a[:, :n], axes), on_axes(a[:, n:], axes))
        w = np.hstack([w, np.array(extra) + states])
    return w, y

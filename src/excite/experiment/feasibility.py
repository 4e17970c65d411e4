"""How far a chain of time-optimal quintics leaves the position limits, and its gradient.

Section 5 joins the points of section 4 with quintic segments in the shortest time
the velocity and acceleration limits allow; between the points, positions may leave
their limits. :func:`overshoot_penalty` measures it as the sum over segments and
joints of the squared overshoot, relative to the joint's range,

    P = Σ max(0, (q_hi - q_max) / range)² + max(0, (q_min - q_lo) / range)²,

with q_lo, q_hi each segment's exact extrema (:func:`excite.motion.quintic.position_extrema`),
and returns its exact gradient with respect to the points and their velocities:

* at an extremum s* in [0, 1], q(s) = q_a + A P₅(s) + u_f (q̇_a a(s) + q̇_b b(s)) with
  P₅ = 10s³ - 15s⁴ + 6s⁵, a = s - 6s³ + 8s⁴ - 3s⁵, b = -4s³ + 7s⁴ - 3s⁵ (eq. 28 in
  s = u/u_f); ∂q/∂s = 0 there, so s* drops out (envelope theorem);
* u_f depends on the boundary conditions through the limit it meets
  (:func:`excite.motion.quintic.duration_gradient`, implicit differentiation).

P is zero exactly when every segment stays within the limits, so an optimisation that
drives it to zero yields a trajectory within the limits by construction. Its gradient
is that of one smooth piece and jumps where the extremum, or the limit that sets the
duration, switches joint or kind; P itself jumps where the shortest feasible duration
lies on a small feasible interval that vanishes (the feasible set of durations is a
union of intervals, see :mod:`excite.motion.quintic`), and the durations have a cusp where a
point's velocity reaches q̇_M.
"""

from __future__ import annotations

import numpy as np

from .._tolerances import LIMIT_RTOL
from ..errors import LimitError
from ..model.limits import Limits
from ..model.robot import Robot
from ..motion.quintic import coefficients, duration_gradient, position_extrema, segment_durations
from ..motion.trajectory import Trajectory

__all__ = [
    "PENALTY_BAND",
    "TORQUE_RATE",
    "TORQUE_ROUNDS",
    "add_through_durations",
    "duration_penalty",
    "overshoot_penalty",
    "torque_factor",
]


def overshoot_penalty(
    q: np.ndarray, qd: np.ndarray, limits: Limits, *, band: float = 0.0
) -> tuple[float, np.ndarray, np.ndarray]:
    """P for the chain of k points (k-1 segments) and ∂P/∂q, ∂P/∂q̇, (k, n) each.

    Parameters
    ----------
    q, qd
        (k, n) points and velocities (oriented as they will be interpolated).
    limits
        Finite velocity and acceleration limits set the durations; the position limits
        are those checked.
    band
        Check against the position limits moved inwards by this share of each range: a
        quadratic penalty's minimiser overshoots its bound a little (by about f'/(2μ)),
        so a band makes it land inside the limits themselves.
    """
    qa, qb, va, vb = q[:-1], q[1:], qd[:-1], qd[1:]
    durations = segment_durations(qa, qb, va, vb, limits.qd_max, limits.qdd_max)
    low, s_low, high, s_high = position_extrema(coefficients(qa, qb, va, vb, durations), durations)
    scale = limits.q_range
    above = np.maximum((high - limits.q_max) / scale + band, 0.0)
    below = np.maximum((limits.q_min - low) / scale + band, 0.0)
    value = float(np.sum(above**2) + np.sum(below**2))
    g_q = np.zeros_like(q)
    g_qd = np.zeros_like(qd)
    if value == 0.0:
        return value, g_q, g_qd
    t = durations[:, None]
    g_t = np.zeros(durations.shape)
    for weight, s in ((2 * above / scale, s_high), (-2 * below / scale, s_low)):
        s2 = s * s
        p5 = s2 * s * (10 + s * (-15 + 6 * s))
        a_s = s + s2 * s * (-6 + s * (8 - 3 * s))
        b_s = s2 * s * (-4 + s * (7 - 3 * s))
        g_q[:-1] += weight * (1 - p5)
        g_q[1:] += weight * p5
        g_qd[:-1] += weight * t * a_s
        g_qd[1:] += weight * t * b_s
        g_t += np.sum(weight * (va * a_s + vb * b_s), axis=1)
    add_through_durations(g_q, g_qd, g_t, q, qd, durations, limits)
    return value, g_q, g_qd


def add_through_durations(
    g_q: np.ndarray,
    g_qd: np.ndarray,
    g_u: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    durations: np.ndarray,
    limits: Limits,
) -> None:
    """Add to g_q, g_qd (k, n), in place, a gradient g_u (k-1,) in the chain's time-optimal
    durations brought to its points: g_u ∂u/∂(q, q̇)
    (:func:`excite.motion.quintic.duration_gradient`)."""
    qa, qb, va, vb = q[:-1], q[1:], qd[:-1], qd[1:]
    d_qa, d_qb, d_va, d_vb = duration_gradient(
        qa, qb, va, vb, durations, limits.qd_max, limits.qdd_max
    )
    g_q[:-1] += g_u[:, None] * d_qa
    g_q[1:] += g_u[:, None] * d_qb
    g_qd[:-1] += g_u[:, None] * d_va
    g_qd[1:] += g_u[:, None] * d_vb


def duration_penalty(
    q: np.ndarray, qd: np.ndarray, limits: Limits, max_duration: float
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """The squared excess of the chain's time-optimal duration over ``max_duration``,
    relative to it: D = max(0, (Σ u_f - T_max) / T_max)², with the total duration and
    ∂D/∂q, ∂D/∂q̇ (k, n) each, from :func:`excite.motion.quintic.duration_gradient`."""
    qa, qb, va, vb = q[:-1], q[1:], qd[:-1], qd[1:]
    durations = segment_durations(qa, qb, va, vb, limits.qd_max, limits.qdd_max)
    total = float(durations.sum())
    excess = max(0.0, (total - max_duration) / max_duration)
    g_q = np.zeros_like(q)
    g_qd = np.zeros_like(qd)
    if excess == 0.0:
        return 0.0, total, g_q, g_qd
    weight = 2 * excess / max_duration
    add_through_durations(g_q, g_qd, np.full(len(durations), weight), q, qd, durations, limits)
    return excess**2, total, g_q, g_qd


#: The overshoot penalty's rounds aim this share of the range inside the position limits
#: (a quadratic penalty's minimiser lands a little beyond its bound).
PENALTY_BAND = 0.01
#: Torques are checked along the path at this rate (Hz) and at every point, and the
#: path slowed again at most this many times (a peak may fall between the samples).
TORQUE_RATE = 1000.0
TORQUE_ROUNDS = 5


def torque_factor(robot: Robot, traj: Trajectory) -> float:
    """The time-scaling factor k >= 1 that brings the peak torques within the finite
    ``tau_max`` (sampled at ``TORQUE_RATE`` and at the points): along the same path run
    k times slower, τ = g + (τ₁ - g) / k², g the gravity torques (velocities scale as
    1/k, accelerations as 1/k², the path and its position extrema do not change).

    Raises
    ------
    LimitError
        Gravity alone exceeds a torque limit somewhere on the path (joint named).
    """
    tau_max = robot.limits.tau_max
    finite = np.isfinite(tau_max)
    if not finite.any():
        return 1.0
    peaks = traj.peak_torques(robot, rate=TORQUE_RATE)
    if np.all(peaks.ratio <= 1 + LIMIT_RTOL):
        return 1.0
    q, qd, qdd = traj.sample(peaks.times)
    tau = robot.inverse_dynamics(q, qd, qdd)[:, finite]
    gravity = robot.inverse_dynamics(q, np.zeros_like(qd), np.zeros_like(qdd))[:, finite]
    bound = tau_max[finite]
    if np.any(np.abs(gravity) > bound):
        sample, joint = (int(i) for i in np.argwhere(np.abs(gravity) > bound)[0])
        name = [n for n, f in zip(robot.joint_names, finite, strict=True) if f][joint]
        raise LimitError(
            f"joint {name!r}: gravity alone needs {abs(gravity[sample, joint]):.4g} N m "
            f"(or N) at t = {peaks.times[sample]:.3f} s, beyond tau_max = {bound[joint]:g}; "
            "no slower run of this path is within the torque limits",
            joint=name,
            value=float(abs(gravity[sample, joint])),
            bound=float(bound[joint]),
        )
    excess = tau - gravity
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(excess > 0, (bound - gravity) / excess, (bound + gravity) / -excess)
    share = np.where(excess == 0, np.inf, share)  # x = 1/k² that keeps each sample within
    x = float(np.min(share))
    return 1.0 if x >= 1 else 1.0 / np.sqrt(x) * (1 + LIMIT_RTOL)

"""The path with its durations held: its states at fixed shares, and the limits on it.

Between two points (q_a, q̇_a) and (q_b, q̇_b) the quintic of section 5 (eq. 28) with its
duration u_f held is linear in the points, in the share s = u / u_f of the segment:

    q(s)  = q_a + Δq P₅(s) + u_f (q̇_a a(s) + q̇_b b(s)),
    q̇(s)  = Δq P₅'(s) / u_f + q̇_a a'(s) + q̇_b b'(s),
    q̈(s)  = Δq P₅''(s) / u_f² + (q̇_a a''(s) + q̇_b b''(s)) / u_f,
    P₅ = 10s³ - 15s⁴ + 6s⁵,  a = s - 6s³ + 8s⁴ - 3s⁵,  b = -4s³ + 7s⁴ - 3s⁵

(s = 0 is the point itself, at rest in acceleration: zero q̈ at both ends, eq. 27).
:func:`held_states` samples it; :func:`to_points` brings a gradient in the sampled states
back to the points by the same linear map. Penalties on such a path are smooth in the
points, where the time-optimal durations are not (they jump and have cusps,
:mod:`excite.motion.quintic`).

:class:`PathLimits` is a penalty term of
:class:`~excite.experiment.problem.ExcitationProblem`: μ L with

    L = Σ_samples Σ_j  max(0, |q_j - m_j| / h_j - (1 - band))²
                     + max(0, |q̇_j| / q̇_M,j - (1 - band))² + max(0, |q̈_j| / q̈_M,j - (1 - band))²,

m_j and h_j the middle and half of joint j's range. It keeps a path whose durations are
held within the limits while the points move (the repair rounds of
:func:`~excite.experiment.safety.clear_path`); its exact extrema are checked afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.limits import Limits
from ..model.robot import Robot
from ..motion.quintic import coefficients as quintic_coefficients
from ..motion.quintic import extrema
from .interpolation import leaving, make_trajectory

__all__ = ["PathLimits", "held_chain", "held_states", "sampled_states", "states_at", "to_points"]


def _basis(s: np.ndarray) -> tuple[np.ndarray, ...]:
    """P₅, a, b (eq. 28) and their first two derivatives in s, each (len(s),)."""
    p5 = s**3 * (10 - 15 * s + 6 * s**2)
    p5_1 = 30 * s**2 * (1 - s) ** 2
    p5_2 = 60 * s * (1 - s) * (1 - 2 * s)
    a = s - 6 * s**3 + 8 * s**4 - 3 * s**5
    a_1 = 1 - 18 * s**2 + 32 * s**3 - 15 * s**4
    a_2 = -36 * s + 96 * s**2 - 60 * s**3
    b = -4 * s**3 + 7 * s**4 - 3 * s**5
    b_1 = -12 * s**2 + 28 * s**3 - 15 * s**4
    b_2 = -24 * s + 84 * s**2 - 60 * s**3
    return p5, p5_1, p5_2, a, a_1, a_2, b, b_1, b_2


@dataclass(frozen=True)
class HeldStates:
    """The states of a chain's path sampled at shares of every segment, in order.

    Attributes
    ----------
    q, qd, qdd
        (N, n) positions, velocities and accelerations.
    segment
        (N,) the segment each sample lies in.
    basis
        P₅, P₅', P₅'', a, a', a'', b, b', b'' at each sample's share, (N, 1) each.
    durations
        (N, 1) the duration of each sample's segment.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    segment: np.ndarray
    basis: tuple[np.ndarray, ...]
    durations: np.ndarray


def held_states(
    q: np.ndarray, qd: np.ndarray, durations: np.ndarray, shares: tuple[float, ...]
) -> HeldStates:
    """The path through the chain (k, n) of points and velocities, its (k-1,) durations
    held, at ``shares`` of every segment (the module's docstring)."""
    grid = np.array(shares, dtype=float)
    segment = np.repeat(np.arange(len(q) - 1), len(grid))
    return states_at(q, qd, durations, segment, np.tile(grid, len(q) - 1))


def sampled_states(
    q: np.ndarray, qd: np.ndarray, durations: np.ndarray, rate: float
) -> tuple[HeldStates, np.ndarray]:
    """The held path sampled at about ``rate`` Hz by the midpoint rule, and the time
    (N,) each sample stands for: segment f gets m_f = ⌈u_f · rate⌉ samples at shares
    (i + ½) / m_f, each standing for u_f / m_f, so that Σ g(sample) Δt → ∫ g dt as the
    rate rises."""
    u = np.asarray(durations, dtype=float)
    counts = np.maximum(np.ceil(u * rate).astype(int), 1)
    segment = np.repeat(np.arange(len(u)), counts)
    first = np.cumsum(counts) - counts
    share = (np.arange(segment.size) - first[segment] + 0.5) / counts[segment]
    return states_at(q, qd, u, segment, share), (u / counts)[segment]


def states_at(
    q: np.ndarray, qd: np.ndarray, durations: np.ndarray, segment: np.ndarray, share: np.ndarray
) -> HeldStates:
    """The held path at the given (N,) shares of the given (N,) segments."""
    basis = tuple(w[:, None] for w in _basis(share))
    p5, p5_1, p5_2, a, a_1, a_2, b, b_1, b_2 = basis
    u = np.asarray(durations, dtype=float)[segment][:, None]
    qa, qb, va, vb = q[segment], q[segment + 1], qd[segment], qd[segment + 1]
    step = qb - qa
    pos = qa + step * p5 + u * (va * a + vb * b)
    vel = step * p5_1 / u + va * a_1 + vb * b_1
    acc = step * p5_2 / u**2 + (va * a_2 + vb * b_2) / u
    return HeldStates(pos, vel, acc, segment, basis, u)


def to_points(
    states: HeldStates, g_q: np.ndarray, g_qd: np.ndarray, g_qdd: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """A gradient in the sampled states (N, n) each, brought back to the chain's k
    points: (∂/∂q, ∂/∂q̇), (k, n) each (the transpose of :func:`held_states`' map)."""
    p5, p5_1, p5_2, a, a_1, a_2, b, b_1, b_2 = states.basis
    u, segment = states.durations, states.segment
    d_qb = g_q * p5 + g_qd * p5_1 / u + g_qdd * p5_2 / u**2
    d_qa = g_q - d_qb
    d_va = g_q * a * u + g_qd * a_1 + g_qdd * a_2 / u
    d_vb = g_q * b * u + g_qd * b_1 + g_qdd * b_2 / u
    out_q, out_qd = np.zeros((k, g_q.shape[1])), np.zeros((k, g_q.shape[1]))
    np.add.at(out_q, segment, d_qa)
    np.add.at(out_q, segment + 1, d_qb)
    np.add.at(out_qd, segment, d_va)
    np.add.at(out_qd, segment + 1, d_vb)
    return out_q, out_qd


@dataclass(frozen=True, eq=False)
class PathLimits:
    """The limit penalty μ L on a path with its durations held (the module's docstring).

    Attributes
    ----------
    limits
        The limits kept (the robot's own).
    durations
        (k-1,) the durations u_f (s) held for the chain's k-1 segments, positive.
    weight
        μ.
    shares
        Shares s in (0, 1) of every segment where the limits are penalised (at the points
        themselves the positions are bounded, the velocities too, and q̈ = 0).
    band
        L starts at (1 - band) of each limit: a quadratic penalty's minimiser lands a
        little beyond where it starts.
    """

    limits: Limits
    durations: np.ndarray
    weight: float
    shares: tuple[float, ...]
    band: float

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """μ L for the chain (k, n) of points and velocities, with ∂/∂q and ∂/∂q̇
        (``limits``, of the penalty terms' signature, unused: ``self.limits`` are kept)."""
        states = held_states(q, qd, self.durations, self.shares)
        own = self.limits
        value, gradients = 0.0, []
        for x, bound in ((states.q - own.middle, 0.5 * own.q_range),
                         (states.qd, own.qd_max), (states.qdd, own.qdd_max)):  # fmt: skip
            excess = np.maximum(np.abs(x) / bound - (1.0 - self.band), 0.0)
            value += float(np.sum(excess**2))
            gradients.append(2.0 * excess * np.sign(x) / bound)
        if value == 0.0:
            return 0.0, np.zeros_like(q), np.zeros_like(qd)
        g_pos, g_vel, g_acc = gradients
        g_q, g_qd = to_points(states, g_pos, g_vel, g_acc, len(q))
        return self.weight * value, self.weight * g_q, self.weight * g_qd


def held_chain(
    robot: Robot, p: np.ndarray, v: np.ndarray, durations: np.ndarray
) -> tuple[np.ndarray, ...] | None:
    """The chain (points, velocities, durations, coefficients) of the points (k, n) and
    velocities with their ``durations`` held, run slower by the smallest factor k >= 1
    that brings its velocities and accelerations within the robot's limits (velocities
    / k, durations × k: the same poses); None when its positions leave the limits."""
    coefficients = quintic_coefficients(p[:-1], p[1:], v[:-1], v[1:], durations)
    q_lo, q_hi = extrema(coefficients, durations, 0)
    if leaving(robot.limits, q_lo, q_hi).any():
        return None
    path = make_trajectory(robot, p, v, durations, coefficients, None, None)
    ratios = path.check_limits(robot.limits)
    k = max(1.0, float(ratios.qd.max()), float(np.sqrt(ratios.qdd.max())))
    if k > 1.0:
        v, durations = v / k, durations * k
        coefficients = quintic_coefficients(p[:-1], p[1:], v[:-1], v[1:], durations)
    return p, v, durations, coefficients

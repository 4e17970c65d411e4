"""Torque limits inside the optimisation: the penalty on the torques along the path.

:class:`TorqueLimit` is a penalty term of
:class:`~excite.experiment.problem.ExcitationProblem` (as the collision penalty
:class:`~excite.experiment.avoidance.Avoidance` is): μ T with

    T = Σ_samples Σ_j max(0, |τ_j| / τ_M,j - (1 - band))²

over the joints with a finite ``tau_max``, τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (+ Ia q̈, the
rotor inertias) by Pinocchio's RNEA at fixed shares s of every segment of the chain of
quintics of section 5 (eq. 28), with their durations u_f held:

    q(s)  = q_a + Δq P₅(s) + u_f (q̇_a a(s) + q̇_b b(s)),
    q̇(s)  = Δq P₅'(s) / u_f + q̇_a a'(s) + q̇_b b'(s),
    q̈(s)  = Δq P₅''(s) / u_f² + (q̇_a a''(s) + q̇_b b''(s)) / u_f,

P₅, a, b those of :mod:`excite.experiment.avoidance` (s = 0 is the point itself, at rest
in acceleration: zero q̈ at both ends, eq. 27). The gradient is exact:
``computeRNEADerivatives`` gives ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M (+ Ia), and the chain rule
through the expressions above brings it to the points. The durations held, T is smooth in
the points; :func:`~excite.experiment.design.exciting_trajectory` re-times the path
after each round and checks it at ``TORQUE_RATE``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.limits import Limits
from ..model.robot import Robot

__all__ = ["TorqueLimit"]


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


@dataclass(frozen=True, eq=False)
class TorqueLimit:
    """The torque penalty μ T (see the module's docstring).

    Attributes
    ----------
    robot
        The robot whose ``tau_max`` is kept (its finite entries).
    durations
        (k-1,) the durations u_f (s) held for the chain's k-1 segments, positive (section
        5 refuses two equal points at rest in a row).
    weight
        μ.
    shares
        Shares s in [0, 1) of every segment where the torques are penalised (0: the
        segment's first point).
    band
        T starts at (1 - band) τ_M: a quadratic penalty's minimiser lands a little
        beyond where it starts.
    """

    robot: Robot
    durations: np.ndarray
    weight: float
    shares: tuple[float, ...]
    band: float

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """μ T for the chain (k, n) of points and velocities, with ∂/∂q and ∂/∂q̇
        (``limits``, of the penalty terms' signature, unused: the robot's own
        ``tau_max`` is kept)."""
        g_q, g_qd = np.zeros_like(q), np.zeros_like(qd)
        tau, states, segment, weights = self._samples(q, qd)
        bound = self.robot.limits.tau_max
        finite = np.isfinite(bound)
        ratio = np.zeros_like(tau)
        ratio[:, finite] = np.abs(tau[:, finite]) / bound[finite]
        excess = np.maximum(ratio - (1.0 - self.band), 0.0)
        value = float(np.sum(excess**2))
        if value == 0.0:
            return 0.0, g_q, g_qd
        # ∂T/∂τ, then through the RNEA derivatives at the samples that exceed
        g_tau = np.zeros_like(tau)
        g_tau[:, finite] = 2.0 * excess[:, finite] * np.sign(tau[:, finite]) / bound[finite]
        model, data = self.robot.model, self.robot.model.createData()
        pos, vel, acc = states
        configurations = self.robot.configuration(pos)
        g_pos, g_vel, g_acc = (np.zeros_like(pos) for _ in range(3))
        rotor = self.robot.rotor_inertias
        for i in np.flatnonzero(excess.any(axis=1)):
            d_q, d_v, d_a = pin.computeRNEADerivatives(
                model, data, configurations[i], vel[i], acc[i]
            )
            mass = np.triu(d_a) + np.triu(d_a, 1).T + np.diag(rotor)
            g_pos[i], g_vel[i], g_acc[i] = g_tau[i] @ d_q, g_tau[i] @ d_v, g_tau[i] @ mass
        p5, p5_1, p5_2, a, a_1, a_2, b, b_1, b_2 = weights
        u = np.asarray(self.durations, dtype=float)[segment][:, None]
        # q(s), q̇(s), q̈(s) of the module's docstring, differentiated in q_a, q_b, q̇_a, q̇_b
        d_qb = g_pos * p5[:, None] + g_vel * p5_1[:, None] / u + g_acc * p5_2[:, None] / u**2
        d_qa = g_pos - d_qb
        d_va = g_pos * a[:, None] * u + g_vel * a_1[:, None] + g_acc * a_2[:, None] / u
        d_vb = g_pos * b[:, None] * u + g_vel * b_1[:, None] + g_acc * b_2[:, None] / u
        np.add.at(g_q, segment, d_qa)
        np.add.at(g_q, segment + 1, d_qb)
        np.add.at(g_qd, segment, d_va)
        np.add.at(g_qd, segment + 1, d_vb)
        return self.weight * value, self.weight * g_q, self.weight * g_qd

    def samples(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
        """The torques (N, n) penalised for the chain (k, n), and the states (q, q̇, q̈)
        (N, n) each where they are evaluated: each segment at the shares, in order."""
        tau, states, _, _ = self._samples(q, qd)
        return (tau, *states)

    def _samples(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...], np.ndarray, tuple[np.ndarray, ...]]:
        grid = np.array(self.shares, dtype=float)
        segment = np.repeat(np.arange(len(q) - 1), len(grid))
        weights = _basis(np.tile(grid, len(q) - 1))
        p5, p5_1, p5_2, a, a_1, a_2, b, b_1, b_2 = (w[:, None] for w in weights)
        u = np.asarray(self.durations, dtype=float)[segment][:, None]
        qa, qb, va, vb = q[segment], q[segment + 1], qd[segment], qd[segment + 1]
        step = qb - qa
        pos = qa + step * p5 + u * (va * a + vb * b)
        vel = step * p5_1 / u + va * a_1 + vb * b_1
        acc = step * p5_2 / u**2 + (va * a_2 + vb * b_2) / u
        tau = self.robot.inverse_dynamics(pos, vel, acc)
        return tau, (pos, vel, acc), segment, weights

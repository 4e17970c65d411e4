"""Torque limits inside the optimisation: the penalty on the torques along the path.

:class:`TorqueLimit` is a penalty term of
:class:`~excite.experiment.problem.ExcitationProblem` (as the collision penalty
:class:`~excite.experiment.avoidance.Avoidance` is): μ T with

    T = Σ_samples Σ_j max(0, |τ_j| / τ_M,j - (1 - band))²

over the joints with a finite ``tau_max``, τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (+ Ia q̈, the
rotor inertias) by Pinocchio's RNEA at fixed shares s of every segment of the chain of
quintics of section 5 (eq. 28), with their durations u_f held (the states of
:func:`~excite.experiment.held.held_states`, linear in the points). The gradient is exact:
``computeRNEADerivatives`` gives ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M (+ Ia), and the chain rule
through the held quintics (:func:`~excite.experiment.held.to_points`) brings it to the
points. The durations held, T is smooth in
the points; :func:`~excite.experiment.design.exciting_trajectory` re-times the path
after each round and checks it at ``TORQUE_RATE``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.limits import Limits
from ..model.robot import Robot
from .held import HeldStates, held_states, to_points

__all__ = ["TorqueLimit"]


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
        tau, states = self._samples(q, qd)
        bound = self.robot.limits.tau_max
        finite = np.isfinite(bound)
        ratio = np.zeros_like(tau)
        ratio[:, finite] = np.abs(tau[:, finite]) / bound[finite]
        excess = np.maximum(ratio - (1.0 - self.band), 0.0)
        value = float(np.sum(excess**2))
        if value == 0.0:
            return 0.0, np.zeros_like(q), np.zeros_like(qd)
        # ∂T/∂τ, then through the RNEA derivatives at the samples that exceed
        g_tau = np.zeros_like(tau)
        g_tau[:, finite] = 2.0 * excess[:, finite] * np.sign(tau[:, finite]) / bound[finite]
        model, data = self.robot.model, self.robot.model.createData()
        pos, vel, acc = states.q, states.qd, states.qdd
        configurations = self.robot.configuration(pos)
        g_pos, g_vel, g_acc = (np.zeros_like(pos) for _ in range(3))
        rotor = self.robot.rotor_inertias
        for i in np.flatnonzero(excess.any(axis=1)):
            d_q, d_v, d_a = pin.computeRNEADerivatives(
                model, data, configurations[i], vel[i], acc[i]
            )
            mass = np.triu(d_a) + np.triu(d_a, 1).T + np.diag(rotor)
            g_pos[i], g_vel[i], g_acc[i] = g_tau[i] @ d_q, g_tau[i] @ d_v, g_tau[i] @ mass
        g_q, g_qd = to_points(states, g_pos, g_vel, g_acc, len(q))
        return self.weight * value, self.weight * g_q, self.weight * g_qd

    def samples(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
        """The torques (N, n) penalised for the chain (k, n), and the states (q, q̇, q̈)
        (N, n) each where they are evaluated: each segment at the shares, in order."""
        tau, states = self._samples(q, qd)
        return tau, states.q, states.qd, states.qdd

    def _samples(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, HeldStates]:
        states = held_states(q, qd, self.durations, self.shares)
        return self.robot.inverse_dynamics(states.q, states.qd, states.qdd), states

"""Regressors: the energy rows h(q, q̇) (eq. 4-6) and the torque model's rows.

The total energy is linear in the standard parameters, H = h(q, q̇) X (eq. 4); the
row h is the sum of Pinocchio's kinetic- and potential-energy regressors, reordered
to the paper's parameter order (see :mod:`excite.model.robot`). The identification model
uses differences Δh between two states (eq. 5, 7), which cancel the constant term of
the potential energy; :mod:`excite.model.observation` builds them into W.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._checks import as_states
from .._moved import forward
from .._tolerances import FD_STEP_Q
from .robot import PIN_TO_PAPER, Robot

__all__ = [
    "energy_regressor",
    "energy_regressor_jacobians",
    "torque_regressor",
]


def _paper_order(n: int) -> np.ndarray:
    """Column permutation from Pinocchio's regressor order to the paper's, for n links."""
    return (PIN_TO_PAPER[None, :] + 10 * np.arange(n)[:, None]).ravel()


def _energy_row(
    model: pin.Model, data: pin.Data, config: np.ndarray, velocity: np.ndarray
) -> np.ndarray:
    """h = kinetic + potential energy regressor rows, Pinocchio's order (eq. 4-6)."""
    row = pin.computeKineticEnergyRegressor(model, data, config, velocity)
    return row + pin.computePotentialEnergyRegressor(model, data, config)


def energy_regressor(robot: Robot, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """The energy regressor row h(q, q̇) of eq. (4)-(6), in the paper's order.

    ``h @ robot.standard_parameters`` equals the kinetic plus potential energy that
    Pinocchio computes for the same state (gravity ``robot.model.gravity``).

    Parameters
    ----------
    robot
        The robot.
    q, qd
        Positions and velocities, one coordinate per DOF (an angle for a continuous
        joint): shape ``(n,)`` for one state or ``(N, n)`` for N states.

    Returns
    -------
    numpy.ndarray
        ``(10n,)`` for one state, ``(N, 10n)`` for N states.

    Raises
    ------
    OptionError
        Arrays of the wrong shape, of different lengths, or with non-finite values.
    """
    (qs, vs), single = as_states(robot.n, robot.joint_names, q=q, qd=qd)
    configurations = robot.configuration(qs)
    model = robot.model
    data = model.createData()
    out = np.empty((qs.shape[0], 10 * robot.n))
    for i, (config, velocity) in enumerate(zip(configurations, vs, strict=True)):
        out[i] = _energy_row(model, data, config, velocity)
    out = out[:, _paper_order(robot.n)]
    return out[0] if single else out


def torque_regressor(robot: Robot, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> np.ndarray:
    """Rows of the dynamic (torque) model τ = Φ(q, q̇, q̈) X, in the paper's order.

    Returns ``(n, 10n)`` for one state or ``(N n, 10n)`` for N states stacked (the n
    joint rows of each state together), from ``pinocchio.computeJointTorqueRegressor``.
    """
    (qs, vs, accs), _ = as_states(robot.n, robot.joint_names, q=q, qd=qd, qdd=qdd)
    configurations = robot.configuration(qs)
    model = robot.model
    data = model.createData()
    n = robot.n
    out = np.empty((qs.shape[0] * n, 10 * n))
    for i in range(qs.shape[0]):
        out[i * n : (i + 1) * n] = pin.computeJointTorqueRegressor(
            model, data, configurations[i], vs[i], accs[i]
        )
    out = out[:, _paper_order(n)]
    return out


def energy_regressor_jacobians(
    robot: Robot,
    q: np.ndarray,
    qd: np.ndarray,
    *,
    free: Sequence[int] | None = None,
    step: float = FD_STEP_Q,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """h(q, q̇) and its derivatives in q and q̇, in the paper's order.

    The derivatives come from Pinocchio's torque regressor Φ(q, q̇, q̈), whose rows are
    those of the Lagrange equations of H = E + U:

    * ∂h/∂q̇ is the momentum regressor, Φ(q, 0, q̇) - Φ(q, 0, 0) (rows of M(q) q̇), exact;
    * ∂h_U/∂q is the gravity regressor Φ(q, 0, 0), exact;
    * ∂h_E/∂q comes from central differences of the kinetic-energy regressor alone,
      with ``step`` (truncation and rounding errors both ~1e-11 relative at 1e-5).

    Parameters
    ----------
    robot
        The robot.
    q, qd
        (N, n) positions and velocities (checked by the caller).
    free
        Joints along which to differentiate in q (default all); the other rows of
        ∂h/∂q are zero.
    step
        Central-difference step on positions (rad or m).

    Returns
    -------
    h, dh_dq, dh_dqd
        Shapes (N, 10n), (N, n, 10n), (N, n, 10n): ``dh_dq[k, j]`` is ∂h/∂q_j at point k.
    """
    model = robot.model
    data = model.createData()
    count, n = q.shape
    free = list(range(n)) if free is None else list(free)
    zero = np.zeros(n)
    configs = robot.configuration(q)
    moves = np.eye(n)[free] * step
    plus = robot.configuration((q[:, None, :] + moves[None]).reshape(-1, n))
    minus = robot.configuration((q[:, None, :] - moves[None]).reshape(-1, n))
    m = len(free)
    h = np.empty((count, 10 * n))
    gravity = np.empty((count, n, 10 * n))
    dh_dqd = np.empty((count, n, 10 * n))
    forward, backward = np.empty((count, m, 10 * n)), np.empty((count, m, 10 * n))
    kinetic = pin.computeKineticEnergyRegressor
    torque = pin.computeJointTorqueRegressor
    for k in range(count):  # each call returns the data's own matrix: copied at once
        config, velocity = configs[k], qd[k]
        h[k] = _energy_row(model, data, config, velocity)
        gravity[k] = torque(model, data, config, zero, zero)
        dh_dqd[k] = torque(model, data, config, zero, velocity)
        for i in range(m):
            forward[k, i] = kinetic(model, data, plus[k * m + i], velocity)
            backward[k, i] = kinetic(model, data, minus[k * m + i], velocity)
    dh_dqd -= gravity
    dh_dq = np.zeros((count, n, 10 * n))
    dh_dq[:, free] = (forward - backward) / (2.0 * step) + gravity[:, free]
    order = _paper_order(n)
    return h[:, order], dh_dq[:, :, order], dh_dqd[:, :, order]


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "observation_matrix": "excite.model.observation:observation_matrix",
    },
)

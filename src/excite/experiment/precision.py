"""A design criterion that sees the noise: the expected error of the energy model's fit.

The paper bounds the relative error of the least-squares estimate by the condition of
W times the relative errors of the data (eq. 12-13): Cond(W) alone is the factor, the
errors themselves depend on the design too. A design with the same Cond(W) but larger
energy differences ΔH (rows of W) has smaller relative errors under the same noise;
and the velocities of the points decide how much a velocity error moves h. This
module gives the first-order error of the estimate that
:func:`~excite.identification.identify` computes (ordinary least squares of the
energy model, β̂ = W⁺ Y) under the two noises of a real log:

.. math::

    e = δY - δW β, \\qquad \\mathrm{Cov}(\\hat β) = W^+ Σ W^{+T}, \\qquad
    ε = \\sqrt{\\mathrm{tr}(W^+ Σ W^{+T})} \\,/\\, \\lVert β \\rVert,

ε the RMS relative error ‖β̂ - β‖/‖β‖ to first order, β the robot's own (URDF) base
parameters, the prior any optimal design of a non-linear model needs. Σ = Cov(e) has
two terms:

* **Torque noise**, white, σ_τj on joint j, sampled at ``rate`` f_s: row i's
  Y_i = ∫ q̇ᵀ τ dt (summed over the samples) has variance Σ_j σ_τj² ∫ q̇_j² dt / f_s.
  The integral over a window from point a to point b is taken as
  T̄ (q̇_aj² + q̇_bj²) / 2, T̄ the ``window`` duration, fixed when the problem is built:
  the time-optimal durations of section 5 depend on the points, and solving them in
  every evaluation of the optimiser costs ten times the rest.
* **Position noise**, white, σ_qj, with the velocities estimated by excite's
  Savitzky-Golay differentiator
  (:func:`~excite.identification.measurements.estimate_velocity`), whose output noise
  is σ_q̇ = σ_q ‖c‖, c its coefficients at f_s. At a point,
  δh·β = pᵀ δq̇ + (∂H/∂q)ᵀ δq with p = M(q) q̇ the momentum; the δq term (gravity torque
  times σ_q, about 1 % of the first at the defaults) is left out. Windows that share a
  point share its error: Σ_q = D Λ Dᵀ, D the (r, r+1) difference matrix of eq. (23a),
  Λ_kk = Σ_j σ_q̇j² p_kj². The velocity error inside the torque integral telescopes
  (∫ δq̇ τ dt = [δq τ] - ∫ δq τ̇ dt) and is left out.

:func:`noise_model` sets the noise (defaults stated there); :func:`expected_error`
evaluates ε and its gradient in W and in the two variances; the problem of section 4
(criterion ``"noise"``) chains them to the points (:func:`momentum`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.signal
from numpy.typing import ArrayLike

from .._checks import positive
from ..errors import OptionError
from ..identification.measurements import SAVGOL_ORDER, SAVGOL_WINDOW
from ..model._sampling import random_states
from ..model.robot import Robot
from ..motion.quintic import segment_durations

__all__ = ["NoiseModel", "expected_error", "momentum", "noise_model"]

#: Default torque noise: this share of each joint's peak |τ| over random states.
TORQUE_SHARE = 0.02
#: Default position noise (rad or m) and log rate (Hz).
POSITION_NOISE, LOG_RATE = 1e-4, 1000.0
#: Random states and points the defaults are drawn from.
_DEFAULT_STATES = 200


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """The noise of a log, as the design criterion ``"noise"`` sees it.

    Attributes
    ----------
    torque
        (n,) standard deviation σ_τ of the torque (or force) noise of each joint.
    position
        (n,) standard deviation σ_q of the position noise (rad or m).
    rate
        The log's sample rate f_s (Hz).
    window
        T̄, the duration assumed for every window between points (s).
    """

    torque: np.ndarray
    position: np.ndarray
    rate: float
    window: float

    @property
    def velocity(self) -> np.ndarray:
        """σ_q̇ = σ_q ‖c‖, the noise of excite's velocity estimate at ``rate``."""
        length = max(5, round(SAVGOL_WINDOW * self.rate) | 1)
        c = scipy.signal.savgol_coeffs(length, SAVGOL_ORDER, deriv=1, delta=1.0 / self.rate)
        return self.position * float(np.linalg.norm(c))


def _positive(value: ArrayLike, n: int, argument: str) -> np.ndarray:
    """A positive finite value per joint (a scalar applies to all)."""
    try:
        array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise OptionError(
            f"{argument}: expected a positive number or {n} of them, got {value!r}",
            argument=argument,
        ) from None
    if not (np.isfinite(array).all() and np.all(array > 0)):
        raise OptionError(
            f"{argument}: expected positive finite standard deviations, got {value!r}",
            argument=argument,
        )
    return array


def noise_model(
    robot: Robot,
    *,
    torque: ArrayLike | None = None,
    position: ArrayLike = POSITION_NOISE,
    rate: float = LOG_RATE,
    window: float | None = None,
    seed: int = 0,
) -> NoiseModel:
    """The noise the criterion ``"noise"`` designs for.

    Parameters
    ----------
    robot
        The robot (its limits set the defaults).
    torque
        σ_τ per joint (N m or N), or one for all. Default: ``TORQUE_SHARE`` (2 %) of
        each joint's peak |τ| (RNEA) over 200 random states within the limits, q̈
        uniform within ±q̈_M.
    position
        σ_q per joint (rad or m), default 1e-4.
    rate
        The log's sample rate (Hz), default 1000.
    window
        T̄ (s). Default: the median time-optimal duration of the quintics of section 5
        between 200 random points within the limits.
    seed
        Seed of the random states of the defaults.

    Raises
    ------
    OptionError
        A noise level, rate or window not positive and finite.
    """
    n = robot.n
    position = _positive(position, n, "position")
    rate = positive(rate, "rate", "a positive sample rate (Hz)")
    limits = robot.limits
    rng = np.random.default_rng([seed, 7])
    q, qd = random_states(limits, _DEFAULT_STATES, rng)
    if torque is None:
        qdd_max = np.where(np.isfinite(limits.qdd_max), limits.qdd_max, 1.0)
        qdd = rng.uniform(-1.0, 1.0, size=q.shape) * qdd_max
        peak = np.abs(robot.inverse_dynamics(q, qd, qdd)).max(axis=0)
        torque = TORQUE_SHARE * np.where(peak > 0, peak, 1.0)
    torque = _positive(torque, n, "torque")
    if window is None:
        limits.require_finite("qd_max", "qdd_max")
        zero = np.zeros_like(qd[1:])
        durations = segment_durations(q[:-1], q[1:], zero, zero, limits.qd_max, limits.qdd_max)
        window = float(np.median(durations))
    window = positive(window, "window", "a positive duration (s)")
    return NoiseModel(torque=torque, position=position, rate=rate, window=window)


def momentum(robot: Robot, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
    """p = M(q) q̇ at each point, with ∂p/∂q and ∂p/∂q̇ = M(q).

    ∂p/∂q comes from Pinocchio's RNEA derivatives at zero velocity and acceleration q̇
    (τ = M(q) q̇ + g(q) there), minus the gravity's.

    Returns
    -------
    p, dp_dq, dp_dqd
        Shapes (N, n), (N, n, n), (N, n, n): ``dp_dq[k, i, j]`` is ∂p_i/∂q_j at point k.
    """
    model = robot.model
    data = model.createData()
    count, n = q.shape
    zero = np.zeros(n)
    p = np.empty((count, n))
    dp_dq = np.empty((count, n, n))
    mass = np.empty((count, n, n))
    for k, config in enumerate(robot.configuration(q)):
        dtau_dq, _, m = pin.computeRNEADerivatives(model, data, config, zero, qd[k])
        dtau_dq = np.array(dtau_dq)
        m = np.triu(m) + np.triu(m, 1).T  # Pinocchio fills the upper triangle
        dp_dq[k] = dtau_dq - pin.computeGeneralizedGravityDerivatives(model, data, config)
        mass[k] = m
        p[k] = m @ qd[k]
    return p, dp_dq, mass


def _row_space_differences(x: np.ndarray) -> np.ndarray:
    """Dᵀ x for the (r, r+1) difference matrix D (row i = point i+1 - point i)."""
    zero = np.zeros((1, *x.shape[1:]))
    return -np.diff(np.concatenate([zero, x, zero]), axis=0)


def expected_error(
    w: np.ndarray, beta: np.ndarray, row_variance: np.ndarray, point_variance: np.ndarray
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """ε = sqrt(tr(W⁺ Σ W⁺ᵀ)) / ‖β‖ with Σ = diag(row_variance) + D diag(point_variance) Dᵀ,
    and its gradient in W, in the row variances and in the point variances.

    The gradient in W (W of full column rank) follows from
    dW⁺ = -W⁺ dW W⁺ + (WᵀW)⁻¹ dWᵀ (I - W W⁺):
    ∂c/∂W = -2 W⁺ᵀ C + 2 (I - W W⁺) Σ W⁺ᵀ (WᵀW)⁻¹, with c = tr(C), C = W⁺ Σ W⁺ᵀ.

    Parameters
    ----------
    w
        (r, b) observation matrix.
    beta
        (b,) the base parameters' values.
    row_variance, point_variance
        (r,) and (r+1,) variances: of each row's own error, and of each point's
        (shared by the two rows it bounds).
    """
    u, sigma, vt = scipy.linalg.svd(w, full_matrices=False, check_finite=False)
    pinv_t = (u / sigma) @ vt  # W⁺ᵀ, (r, b)
    d_pinv = _row_space_differences(pinv_t)  # (W⁺ D)ᵀ, (r+1, b)
    sigma_pinv_t = row_variance[:, None] * pinv_t + np.diff(
        point_variance[:, None] * d_pinv, axis=0
    )  # Σ W⁺ᵀ
    covariance = pinv_t.T @ sigma_pinv_t
    c = float(np.trace(covariance))
    norm = float(np.linalg.norm(beta))
    value = np.sqrt(c) / norm
    scale = 1.0 / (2.0 * np.sqrt(c) * norm)  # dε/dc
    a_inv = (vt.T / sigma**2) @ vt
    residual = sigma_pinv_t - u @ (u.T @ sigma_pinv_t)  # (I - W W⁺) Σ W⁺ᵀ
    g_w = -2.0 * pinv_t @ covariance + 2.0 * residual @ a_inv
    g_rows = np.sum(pinv_t**2, axis=1)
    g_points = np.sum(d_pinv**2, axis=1)
    return float(value), scale * g_w, scale * g_rows, scale * g_points

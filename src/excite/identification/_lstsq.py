"""Least squares by SVD with the statistics of section 6.3 (private), and the weights
of weighted least squares.

Never the normal equations: the solution and σ_X come from the SVD of W.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import DataError
from ..model.base import BaseParameters
from ..model.criteria import _from_singular_values, rank_deficient
from ..model.robot import Robot
from .dynamic import TorqueFilter, torque_noise
from .energy import WindowsLike, energy_observations
from .measurements import Measurements


@dataclass(frozen=True)
class Solution:
    """x minimising ||y - W x||, with σ̂² = ||ρ||² / (r - b) and σ_X (section 6.3)."""

    x: np.ndarray
    std: np.ndarray
    sigma: float
    residual: float  # ||y - W x|| / ||y||
    cond: float


def solve(w: np.ndarray, y: np.ndarray, sigma: float | None = None) -> Solution:
    """Solve ``W x = y`` in least squares by SVD: x = V Σ⁻¹ Uᵀ y, and
    C_XX = σ² V Σ⁻² Vᵀ (Lawson & Hanson 1974), with σ the noise level when it is known
    (``sigma``), else σ̂ = ||ρ|| / sqrt(r - b) from the residual (NaN when r = b: the
    residual is then zero whatever the noise)."""
    rows, cols = w.shape
    if rows < cols:
        raise DataError(
            f"{rows} observations for {cols} parameters: need at least as many observations "
            "(more windows or samples)"
        )
    u, s, vt = scipy.linalg.svd(w, full_matrices=False, check_finite=False)
    if rank_deficient(s[0], s[-1], w.shape):
        raise DataError(
            "the observation matrix is rank-deficient (its smallest singular value is "
            f"{s[-1]:.3g} of the largest {s[0]:.3g}): the data do not excite every parameter"
        )
    x = vt.T @ ((u.T @ y) / s)
    rho = y - w @ x
    dof = rows - cols
    if sigma is None:
        sigma = float(np.linalg.norm(rho) / np.sqrt(dof)) if dof > 0 else float("nan")
    std = sigma * np.sqrt(np.sum((vt.T / s) ** 2, axis=1))
    norm_y = np.linalg.norm(y)
    residual = float(np.linalg.norm(rho) / norm_y) if norm_y > 0 else 0.0
    cond = _from_singular_values(s, "svd")
    return Solution(x=x, std=std, sigma=sigma, residual=residual, cond=cond)


def joint_weights(residual: np.ndarray, n: int, parameters: int) -> np.ndarray:
    """1/σ_j for each sample-major row, σ_j from joint j's residual (Gautier's WLS)."""
    rows = residual.size
    per_joint = residual.reshape(-1, n)
    dof = per_joint.shape[0] - parameters / n
    sigma = np.sqrt(np.sum(per_joint**2, axis=0) / max(dof, 1.0))
    sigma = np.where(sigma > 0, sigma, sigma[sigma > 0].min() if np.any(sigma > 0) else 1.0)
    return np.tile(1.0 / sigma, rows // n)


def window_weights(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    windows: WindowsLike,
    shift: float,
    filter: TorqueFilter | None,
) -> np.ndarray:
    """1/sqrt(var y_i) per window, var y_i = Δt Σ_j σ_j² ∫ q̇_j² dt (see identify)."""
    sigma = torque_noise(meas, filter)
    squares, _ = energy_observations(robot, base, meas, windows, shift=shift,
                                     friction=[("viscous", j) for j in range(robot.n)])  # fmt: skip
    variance = (squares[:, base.count :] @ sigma**2) / meas.rate
    floor = variance[variance > 0].min() if np.any(variance > 0) else 1.0
    return 1.0 / np.sqrt(np.maximum(variance, floor))

"""The fits of :func:`~excite.identification.identification.identify` (private).

* Least squares by SVD with the statistics of section 6.3 (:func:`solve`; never the
  normal equations: the solution and σ_X come from the SVD of W), and the row weights
  of weighted least squares (:func:`joint_weights`, :func:`window_weights`).
* The physically consistent fit (``physical=True``, :func:`consistent_estimate`): least
  squares over standard parameters whose every link's pseudo-inertia is positive
  semidefinite (Wensing, Kim & Slotine 2017), with the joint terms that must be >= 0
  kept so, solved by :func:`excite.model.physical.consistent_fit`; and, for the
  unconstrained fit, the announcement of such terms fitted below zero.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .._tolerances import CONSISTENT_GAP
from ..errors import DataError, ExciteWarning
from ..model.base import BaseParameters
from ..model.criteria import _from_singular_values, rank_deficient
from ..model.physical import consistent_fit
from ..model.robot import Robot
from .dynamic import TorqueFilter, torque_noise
from .energy import WindowsLike, energy_observations
from .measurements import Measurements
from .terms import NONNEGATIVE, PREFIX

__all__ = [
    "IMPLAUSIBLE_SIGMAS",
    "RIDGE",
    "Solution",
    "announce_negative_terms",
    "consistent_estimate",
    "joint_weights",
    "solve",
    "window_weights",
]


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


#: Weight of the ridge towards the URDF's parameters in the physical fit (relative
#: to the normalised residual): breaks the ties of the parameters W does not see.
RIDGE = 1e-8


def consistent_estimate(
    robot: Robot,
    base: BaseParameters,
    w: np.ndarray,
    y: np.ndarray,
    plain: np.ndarray,
    columns: Sequence[tuple[str, int]],
    regrouped: dict[str, dict[str, float]],
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The consistent fit (standard parameters, estimate) and whether ``plain`` was
    already consistent (its closest consistent base parameters lie within
    ``CONSISTENT_GAP`` of it).

    A regrouped term (an armature that moves h as ZZR1 does) is a variable of its own
    here, on the base columns it moves with (>= 0 for an armature): a rotor inertia
    added to ZZ1 may break the rigid body's triangle inequalities, which the rotor
    does not have to satisfy. The estimate regroups it again."""
    n, b = robot.n, base.count
    hidden = [np.array([c.get(name, 0.0) for name in base.names]) for c in regrouped.values()]
    hidden_bounded = [name.startswith(PREFIX["armature"]) for name in regrouped]
    bounded = np.array([term in NONNEGATIVE for term, _ in columns] + hidden_bounded, dtype=bool)
    extra = w[:, b:]
    if hidden:
        extra = np.hstack([extra, w[:, :b] @ np.array(hidden).T])
    prior = robot.standard_parameters
    k = base.matrix
    scale_y = max(float(np.linalg.norm(y)), 1e-300)
    scale_x = max(float(np.linalg.norm(prior)), 1e-300)
    # min ||(y - W K x - W_f f)/|y| ||² + 1e-8 ||(x - prior)/|prior| ||², f >= 0
    fit = consistent_fit(
        w[:, :b] @ k / scale_y,
        y / scale_y,
        n,
        extra=extra / scale_y if extra.shape[1] else None,
        nonnegative=bounded,
        prior=prior,
        ridge=RIDGE / scale_x**2,
    )
    estimate = k @ fit.standard
    own = fit.extra[: len(columns)]
    for c, value in zip(hidden, fit.extra[len(columns) :], strict=True):
        estimate = estimate + c * value  # regrouped again, as the base parameters are
    if columns:
        estimate = np.concatenate([estimate, own])
    scale_b = max(float(np.linalg.norm(plain[:b])), 1e-300)
    # rigid bodies plus the regrouped rotor inertias (>= 0), as in the fit above: a
    # rotor's inertia inside ZZ does not have to meet a body's triangle inequalities
    closest = consistent_fit(
        k / scale_b,
        plain[:b] / scale_b,
        n,
        extra=np.array(hidden).T / scale_b if hidden else None,
        nonnegative=np.array(hidden_bounded, dtype=bool) if hidden else None,
    )
    terms = plain[b:][bounded[: len(columns)]]  # >= 0 up to the same relative gap
    floor = -CONSISTENT_GAP * max(1.0, float(np.abs(plain[b:]).max(initial=0.0)))
    consistent = bool(np.sqrt(max(closest.objective, 0.0)) < CONSISTENT_GAP) and bool(
        np.all(terms >= floor)
    )
    return fit.standard, estimate, consistent


#: A friction or armature estimate this many σ below zero is announced.
IMPLAUSIBLE_SIGMAS = 3.0


def announce_negative_terms(
    names: Sequence[str], x: np.ndarray, std: np.ndarray, robot: str
) -> None:
    """Warn about friction and rotor-inertia estimates that are negative beyond
    ``IMPLAUSIBLE_SIGMAS`` σ (noise alone rarely puts them there)."""
    bad = [
        f"{name} = {value:.4g} (σ {sigma:.2g})"
        for name, value, sigma in zip(names, x, std, strict=True)
        if name[:2] in ("FV", "FS", "IA", "FB")
        and value < -IMPLAUSIBLE_SIGMAS * np.nan_to_num(sigma)
    ]
    if bad:
        warnings.warn(
            f"{robot}: {', '.join(bad)}: negative beyond {IMPLAUSIBLE_SIGMAS:g} σ, where "
            "friction and rotor inertia are >= 0; check the signs of the velocities and "
            "torques, the velocity estimate and filter, the friction model (offsets?), or "
            "constrain the fit with physical=True",
            ExciteWarning,
            stacklevel=3,
        )

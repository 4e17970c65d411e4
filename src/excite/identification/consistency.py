"""The physically consistent fit of :func:`~excite.identification.identification.identify`
(``physical=True``): least squares over standard parameters whose every link's
pseudo-inertia is positive semidefinite (Wensing, Kim & Slotine 2017), with the joint
terms that must be >= 0 kept so, solved by :func:`excite.model.physical.consistent_fit`;
and, for the unconstrained fit, the announcement of such terms fitted below zero.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from .._tolerances import CONSISTENT_GAP
from ..errors import ExciteWarning
from ..model.base import BaseParameters
from ..model.physical import consistent_fit
from ..model.robot import Robot
from .terms import NONNEGATIVE, PREFIX

__all__ = ["IMPLAUSIBLE_SIGMAS", "RIDGE", "announce_negative_terms", "consistent_estimate"]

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
    closest = consistent_fit(k / scale_b, plain[:b] / scale_b, n)
    consistent = bool(np.sqrt(max(closest.objective, 0.0)) < CONSISTENT_GAP) and bool(
        np.all(plain[b:][bounded[: len(columns)]] >= 0)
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
        if name[:2] in ("FV", "FS", "IA") and value < -IMPLAUSIBLE_SIGMAS * np.nan_to_num(sigma)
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

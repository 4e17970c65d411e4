"""Identification: least squares on the energy model (section 2, 6.3), and more.

The energy model (eq. 1-10): for each window [t_a, t_b] of the log,

    y = ∫ τᵀ q̇ dt = Δh(q, q̇) β   (+ Σ_j FV_j ∫ q̇_j² dt + FS_j ∫ |q̇_j| dt with friction)

with β the base parameters and FV, FS the viscous and Coulomb friction coefficients
(Gautier & Khalil 1988b). :func:`identify` stacks these rows into Y = W β and solves
by SVD (never the normal equations); σ_X comes from σ̂² (WᵀW)⁻¹ with σ̂ estimated from
the residual (section 6.3).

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

Beyond the paper: ``model="dynamic"`` identifies from the rows of the torque model
τ = Φ(q, q̇, q̈) β instead (after a zero-phase low-pass filter and decimation), and
``physical=True`` solves the least squares over standard parameters with every link's
pseudo-inertia positive semidefinite (Wensing, Kim & Slotine 2017), a semidefinite
program solved with cvxpy (:mod:`excite.physical`, whose
:func:`~excite.physical.write_urdf` writes such parameters back into a copy of the
URDF).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.integrate
import scipy.signal
from numpy.typing import ArrayLike

from ._lstsq import solve
from ._moved import forward
from ._tolerances import CLOCK_RTOL, CONSISTENT_GAP
from .base import BaseParameters
from .dynamic import check_width, dynamic_observations, predicted_torques
from .errors import DataError, OptionError
from .measurements import Measurements
from .observation import window_matrix
from .physical import consistent_fit
from .robot import Robot
from .trajectory import Trajectory

__all__ = [
    "MODELS",
    "Identification",
    "Prediction",
    "TorqueResiduals",
    "dynamic_observations",
    "energy_observations",
    "identify",
]

#: Window bounds: times in the log's clock, the Trajectory that was run, or one window
#: length in seconds (consecutive windows of that length from the log's first sample).
WindowsLike = ArrayLike | Trajectory | float

#: Weight of the ridge towards the URDF's parameters in the physical fit (relative
#: to the normalised residual): breaks the ties of the parameters W does not see.
_RIDGE = 1e-8

#: Identification models accepted by :func:`identify`.
MODELS = ("energy", "dynamic")


def _window_times(meas: Measurements, windows: WindowsLike, shift: float) -> np.ndarray:
    if isinstance(windows, (int, float, np.floating, np.integer)) and not isinstance(windows, bool):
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
    friction: bool = False,
    shift: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """W and Y of the energy model (eq. 9) from a log.

    Row i: y(i) = ∫ τᵀ q̇ over window i, and Δh between the states at its bounds
    (interpolated from the samples inside the window); with ``friction``, the columns
    ∫ q̇_j² (FVj) and ∫ |q̇_j| (FSj) are appended.

    Returns
    -------
    W, Y
        (m, b [+ 2n]) and (m,) for the m windows.
    """
    check_width(robot, meas)
    times = _window_times(meas, windows, shift)
    spans = _windows(meas, times)
    power = np.sum(meas.torques * meas.qd, axis=1)[:, None]
    y = np.empty(len(spans))
    starts: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    extra = []
    state = np.hstack([meas.q, meas.qd])
    friction_integrands = np.hstack([meas.qd**2, np.abs(meas.qd)]) if friction else None
    for i, span in enumerate(spans):
        y[i] = _integrate(meas, span, power)[0]
        starts.append(_at_bound(meas.t, state, span["a"], _around(meas.t, span["a"])))
        ends.append(_at_bound(meas.t, state, span["b"], _around(meas.t, span["b"])))
        if friction_integrands is not None:
            extra.append(_integrate(meas, span, friction_integrands))
    n = robot.n
    a, b = np.array(starts), np.array(ends)
    w = window_matrix(robot, base, (a[:, :n], a[:, n:]), (b[:, :n], b[:, n:]))
    if friction:
        w = np.hstack([w, np.array(extra)])
    return w, y


@dataclass(frozen=True, eq=False)
class Prediction:
    """Predicted and measured observations (energies per window, or torques)."""

    predicted: np.ndarray
    measured: np.ndarray

    @property
    def residual(self) -> float:
        """||measured - predicted|| / ||measured||."""
        return float(np.linalg.norm(self.measured - self.predicted) / np.linalg.norm(self.measured))


@dataclass(frozen=True, eq=False)
class TorqueResiduals:
    """Relative torque errors of an estimate on a log (:meth:`Identification.residuals`).

    Attributes
    ----------
    per_joint
        (n,) ‖τ_j - τ̂_j‖ / ‖τ_j‖.
    overall
        ‖τ - τ̂‖ / ‖τ‖ over all joints and samples together.
    samples
        Samples compared (those away from the filter's edges).
    filtered
        Whether τ is the filtered torque rather than the raw one.
    """

    per_joint: np.ndarray
    overall: float
    samples: int
    filtered: bool


@dataclass(frozen=True, eq=False)
class Identification:
    """Identified base parameters (and friction), with their checks.

    Attributes
    ----------
    estimate
        β̂ (b values), then FV1.. FVn, FS1.. FSn with friction.
    std
        σ_X of each estimate (section 6.3), from the unconstrained least squares, with
        σ̂ = ||ρ|| / sqrt(r - b) estimated from the residual; NaN when there are exactly
        as many observations as parameters.
    names
        Names of the estimates.
    cond
        2-norm condition of W.
    residual
        ||Y - W estimate|| / ||Y||.
    W, Y
        The observation matrix and vector.
    model
        ``"energy"`` or ``"dynamic"``.
    standard
        With ``physical=True``: the physically consistent standard parameters (10n),
        with ``estimate = K standard`` (and friction); else None.
    consistent
        With ``physical=True``: whether the unconstrained estimate was already
        physically consistent (some rigid bodies have these base parameters).
    unconstrained
        With ``physical=True``: the unconstrained estimate; else None.
    """

    estimate: np.ndarray
    std: np.ndarray
    names: tuple[str, ...]
    cond: float
    residual: float
    W: np.ndarray
    Y: np.ndarray
    model: str
    friction: bool
    robot: Robot = field(repr=False)
    base: BaseParameters = field(repr=False)
    standard: np.ndarray | None = None
    consistent: bool | None = None
    unconstrained: np.ndarray | None = None

    def predict(
        self, meas: Measurements, windows: WindowsLike | None = None, *, shift: float = 0.0
    ) -> Prediction:
        """Predict the observations of another log (validation on unused data)."""
        if self.model == "energy":
            if windows is None:
                raise OptionError(
                    "windows: the energy model needs the windows of the log", argument="windows"
                )
            w, y = energy_observations(
                self.robot, self.base, meas, windows, friction=self.friction, shift=shift
            )
        else:
            w, y = dynamic_observations(self.robot, self.base, meas, friction=self.friction)
        return Prediction(predicted=w @ self.estimate, measured=y)

    def torques(self, meas: Measurements) -> np.ndarray:
        """The (N, n) torques the estimate predicts at every sample of a log (any
        log, not only the one it was fitted on), whichever model identified it.

        States as the dynamic model filters them (:mod:`excite.dynamic`: q, q̇ low-passed,
        q̈ their derivative); the rows within the filter's edges are NaN.
        """
        return predicted_torques(self.robot, self.base, meas, self.estimate, self.friction)[0]

    def residuals(self, meas: Measurements, *, filtered: bool = False) -> TorqueResiduals:
        """‖τ - τ̂‖ / ‖τ‖ per joint and overall on a log, over the samples
        :meth:`torques` predicts, against its raw torques (default) or its torques
        filtered as the dynamic model filters them."""
        predicted, smooth = predicted_torques(
            self.robot, self.base, meas, self.estimate, self.friction
        )
        rows = ~np.isnan(predicted).any(axis=1)
        measured = (smooth if filtered else meas.torques)[rows]
        error = measured - predicted[rows]
        return TorqueResiduals(
            per_joint=np.linalg.norm(error, axis=0) / np.linalg.norm(measured, axis=0),
            overall=float(np.linalg.norm(error) / np.linalg.norm(measured)),
            samples=int(rows.sum()),
            filtered=filtered,
        )

    def table(self, reference: Sequence[float] | None = None) -> str:
        """Estimates with σ (and a reference column when given)."""
        lines = [f"{self.model} model: Cond(W) = {self.cond:.4g}, residual {self.residual:.3g}"]
        for i, name in enumerate(self.names):
            ref = "" if reference is None or i >= len(reference) else f"  ref {reference[i]:>10.4f}"
            lines.append(f"{name:<6} {self.estimate[i]:>10.4f} ± {self.std[i]:.4f}{ref}")
        return "\n".join(lines)


def identify(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    windows: WindowsLike | None = None,
    *,
    friction: bool = False,
    model: str = "energy",
    physical: bool = False,
    shift: float = 0.0,
) -> Identification:
    """Identify the base parameters (and friction) from a log.

    Parameters
    ----------
    robot, base
        The robot and its base parameters (which names and regroups the estimates).
    meas
        The log: :func:`~excite.simulation.simulate`'s output or
        :meth:`Measurements.from_csv` of a real robot's.
    windows
        Energy model: window bounds in the log's clock (an array, or the Trajectory
        that was run, whose point times are used), or a window length in seconds
        (consecutive windows from the log's first sample; a remainder shorter than
        one window at the end is not used). Unused by the dynamic model.
    friction
        Also identify viscous and Coulomb friction per joint (FVj, FSj).
    model
        ``"energy"`` (the paper's) or ``"dynamic"``.
    physical
        Constrain the estimate to physically consistent rigid bodies (needs cvxpy,
        ``pip install "excite[physical]"``): min ||Y - W K X|| over standard
        parameters X with every pseudo-inertia positive semidefinite (and friction
        coefficients >= 0), ties broken by a 1e-8 ridge towards the URDF's parameters.
    shift
        Added to the window times (aligns a real log's clock).
    """
    if model not in MODELS:
        raise OptionError(f"model: unknown {model!r}; accepted: {MODELS}", argument="model")
    if model == "energy":
        if windows is None:
            raise OptionError(
                "windows: the energy model needs the window times or a Trajectory",
                argument="windows",
            )
        w, y = energy_observations(robot, base, meas, windows, friction=friction, shift=shift)
    else:
        w, y = dynamic_observations(robot, base, meas, friction=friction)
    names = list(base.names)
    if friction:
        names += [f"FV{j}" for j in range(1, robot.n + 1)]
        names += [f"FS{j}" for j in range(1, robot.n + 1)]
    fit = solve(w, y)
    plain = Identification(
        estimate=fit.x, std=fit.std, names=tuple(names), cond=fit.cond, residual=fit.residual,
        W=w, Y=y, model=model, friction=friction, robot=robot, base=base,
    )  # fmt: skip
    if not physical:
        return plain
    standard, estimate, consistent = _physical(robot, base, w, y, fit.x, friction)
    residual = float(np.linalg.norm(y - w @ estimate) / np.linalg.norm(y))
    return dataclasses.replace(
        plain,
        estimate=estimate,
        residual=residual,
        standard=standard,
        consistent=consistent,
        unconstrained=fit.x,
    )


def _physical(
    robot: Robot,
    base: BaseParameters,
    w: np.ndarray,
    y: np.ndarray,
    plain: np.ndarray,
    friction: bool,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """The consistent fit (standard parameters, estimate) and whether ``plain`` was
    already consistent (its closest consistent base parameters lie within
    ``CONSISTENT_GAP`` of it)."""
    n, b = robot.n, base.count
    prior = robot.standard_parameters
    k = base.matrix
    scale_y = max(float(np.linalg.norm(y)), 1e-300)
    scale_x = max(float(np.linalg.norm(prior)), 1e-300)
    # min ||(y - W K x - W_f f)/|y| ||² + 1e-8 ||(x - prior)/|prior| ||², f >= 0
    fit = consistent_fit(
        w[:, :b] @ k / scale_y,
        y / scale_y,
        n,
        extra=w[:, b:] / scale_y if friction else None,
        prior=prior,
        ridge=_RIDGE / scale_x**2,
    )
    estimate = k @ fit.standard
    if friction:
        estimate = np.concatenate([estimate, fit.extra])
    scale_b = max(float(np.linalg.norm(plain[:b])), 1e-300)
    closest = consistent_fit(k / scale_b, plain[:b] / scale_b, n)
    consistent = bool(np.sqrt(max(closest.objective, 0.0)) < CONSISTENT_GAP) and (
        not friction or bool(np.all(plain[b:] >= 0))
    )
    return fit.standard, estimate, consistent


def validate(
    ident: Identification,
    meas: Measurements,
    windows: WindowsLike | None = None,
    *,
    shift: float = 0.0,
) -> float:
    """Deprecated: ``ident.predict(meas, windows, shift=shift).residual`` says the same."""
    warnings.warn(
        "excite.validate is deprecated; use ident.predict(meas, windows).residual",
        DeprecationWarning,
        stacklevel=2,
    )
    return ident.predict(meas, windows, shift=shift).residual


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "pseudo_inertias": "excite.physical:pseudo_inertias",
        "write_urdf": "excite.physical:write_urdf",
    },
)

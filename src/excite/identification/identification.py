"""Identification: least squares on the energy model (section 2, 6.3), and more.

The energy model (eq. 1-10): for each window [t_a, t_b] of the log,

    y = ∫ τᵀ q̇ dt = Δh(q, q̇) β   (+ Σ_j FV_j ∫ q̇_j² dt + FS_j ∫ q̇_j s(q̇_j) dt with friction)

with β the base parameters and FV, FS the viscous and Coulomb friction coefficients
(Gautier & Khalil 1988b). :func:`identify` stacks these rows into Y = W β and solves
by SVD (never the normal equations); σ_X comes from σ̂² (WᵀW)⁻¹ with σ̂ estimated from
the residual (section 6.3). The windows, their integrals and the states at their
bounds are :mod:`excite.identification.energy`'s.

Beyond the paper: ``model="dynamic"`` identifies from the rows of the torque model
τ = Φ(q, q̇, q̈) β instead (after a zero-phase low-pass filter and decimation), and
``physical=True`` (the dynamic model's default, with viscous, smooth Coulomb and offset
terms and rotor inertias) solves the least squares over standard parameters with every link's
pseudo-inertia positive semidefinite (Wensing, Kim & Slotine 2017), a semidefinite
program solved with cvxpy (:mod:`excite.model.physical`, whose
:func:`~excite.model.physical.write_urdf` writes such parameters back into a copy of the
URDF).
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._moved import forward
from ..errors import OptionError
from ..model.base import BaseParameters
from ..model.criteria import POOR_SCALED_CONDITION, poorly_conditioned
from ..model.robot import Robot
from . import estimates
from .dynamic import (
    TorqueFilter,
    check_width,
    correlation_factor,
    dynamic_observations,
    predicted_torques,
)
from .energy import WindowsLike, energy_observations
from .fits import (
    announce_negative_terms,
    consistent_estimate,
    joint_weights,
    solve,
    window_weights,
)
from .measurements import Measurements, check_moving
from .terms import TermAxes, as_terms, regrouping, term_axes, term_names
from .transmission import Transmission, matrix_of, warn_motor_side

__all__ = [
    "MODELS",
    "RIGID_FIT",
    "Identification",
    "Prediction",
    "TorqueResiduals",
    "dynamic_observations",
    "energy_observations",
    "identify",
]

#: identify's default joint terms (its docstring: chosen on the real logs).
DEFAULT_TERMS = ("viscous", "coulomb", "offset")
#: identify's keywords for excite 0.2's fit, the rigid bodies alone and unconstrained:
#: ``identify(robot, base, log, **RIGID_FIT)``, for logs known to be free of friction.
RIGID_FIT: dict[str, Any] = {"friction": False, "armature": False, "physical": False}
#: identify's default coulomb_share (terms.coulomb_scales: chosen on the real logs).
COULOMB_SHARE = 0.01

#: windows="auto": rows per unknown, and fewest samples per window.
AUTO_ROWS_PER_UNKNOWN = 4
AUTO_SAMPLES = 20

#: Identification models accepted by :func:`identify`.
MODELS = ("energy", "dynamic")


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
    rmse, overall_rmse
        (n,) sqrt(mean((τ_j - τ̂_j)²)) per joint, and over all joints and samples (N m).
    """

    per_joint: np.ndarray
    overall: float
    samples: int
    filtered: bool
    rmse: np.ndarray
    overall_rmse: float


@dataclass(frozen=True, eq=False)
class Identification:
    """Identified base parameters (and friction), with their checks.

    Attributes
    ----------
    estimate
        β̂ (b values), then the joint terms (``names``: FV1.., FS1.., FO1.., IA3, or
        FVm1.. on a transmission's motor axes).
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
        with ``estimate = K standard`` (and friction), plus the regrouped armatures'
        share when some regroup (``regrouped``: those rotor inertias are in the
        estimate, not in the rigid bodies of ``standard``); else None.
    consistent
        With ``physical=True``: whether the unconstrained estimate was already
        physically consistent (some rigid bodies have these base parameters).
    unconstrained
        With ``physical=True``: the unconstrained estimate; else None.
    filter
        The torque model's preprocessing given to :func:`identify` (None: the default).
    terms
        The (term, joint) columns after the base parameters (:mod:`excite.identification.terms`).
    regrouped
        Terms regrouped with the base parameters, ``{"IA1": {"ZZR1": 1.0}}``: the
        identified ZZR1 is then ZZR1 + IA1.
    transmission
        The transmission whose motor axes carry the terms (``identify(transmission=)``;
        terms then indexed by motor), or None: the joints' own.
    coulomb
        (n,) the velocity scales v_c of the smooth Coulomb friction F_s tanh(u / v_c) on
        each axis (``identify(coulomb_share=)``), fixed at the fit and used on any log
        predicted; None: sign(u). ``stribeck``: the Stribeck term's velocities v_s.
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
    filter: TorqueFilter | None = None
    terms: tuple[tuple[str, int], ...] = ()
    regrouped: dict[str, dict[str, float]] = field(default_factory=dict)
    transmission: Transmission | None = None
    coulomb: np.ndarray | None = None
    stribeck: np.ndarray | None = None

    @property
    def axes(self) -> TermAxes:
        """The axes the joint terms act on: the transmission's matrix (or None, the
        joints themselves) and the Coulomb and Stribeck scales the fit used."""
        matrix = None if self.transmission is None else self.transmission.matrix
        return TermAxes(matrix, self.coulomb, self.stribeck)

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
                self.robot,
                self.base,
                meas,
                windows,
                friction=list(self.terms),
                shift=shift,
                axes=self.axes,
            )
        else:
            w, y = dynamic_observations(
                self.robot,
                self.base,
                meas,
                friction=list(self.terms),
                filter=self.filter,
                axes=self.axes,
            )
        return Prediction(predicted=w @ self.estimate, measured=y)

    def torques(self, meas: Measurements) -> np.ndarray:
        """The (N, n) torques the estimate predicts at every sample of a log (any
        log, not only the one it was fitted on), whichever model identified it.

        States as the dynamic model filters them (:mod:`excite.identification.dynamic`:
        q, q̇ low-passed, q̈ their derivative); the rows within the filter's edges are NaN.
        """
        return predicted_torques(
            self.robot, self.base, meas, self.estimate, list(self.terms), self.filter, self.axes
        )[0]

    def residuals(self, meas: Measurements, *, filtered: bool = False) -> TorqueResiduals:
        """‖τ - τ̂‖ / ‖τ‖ per joint and overall on a log, over the samples
        :meth:`torques` predicts, against its raw torques (default) or its torques
        filtered as the dynamic model filters them."""
        predicted, smooth = predicted_torques(
            self.robot, self.base, meas, self.estimate, list(self.terms), self.filter, self.axes
        )
        rows = ~np.isnan(predicted).any(axis=1)
        measured = (smooth if filtered else meas.torques)[rows]
        error = measured - predicted[rows]
        return TorqueResiduals(
            per_joint=np.linalg.norm(error, axis=0) / np.linalg.norm(measured, axis=0),
            overall=float(np.linalg.norm(error) / np.linalg.norm(measured)),
            samples=int(rows.sum()),
            filtered=filtered,
            rmse=np.sqrt(np.mean(error**2, axis=0)),
            overall_rmse=float(np.sqrt(np.mean(error**2))),
        )

    def to_json(self, path: str | os.PathLike[str]) -> Path:
        """Write the estimates with their σ, terms and regroupings
        (:func:`excite.identification.estimates.to_json`)."""
        return estimates.to_json(self, path)

    def write_metadata(self, path: str | os.PathLike[str]) -> Path:
        """Record the identified rotor inertias as the ``[armature]`` table of a robot
        metadata TOML that :func:`~excite.model.robot.load_robot` reads
        (:func:`excite.identification.estimates.write_metadata`)."""
        return estimates.write_metadata(self, path)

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
    windows: WindowsLike | str | None = None,
    *,
    friction: bool | str | Sequence[str] | None = None,
    model: str | None = None,
    physical: bool | None = None,
    shift: float = 0.0,
    filter: TorqueFilter | None = None,
    armature: bool | None = None,
    weighted: bool = False,
    transmission: Transmission | None = None,
    coulomb_share: float = COULOMB_SHARE,
) -> Identification:
    """Identify the base parameters (and friction) from a log.

    The dynamic model's defaults (since excite 0.3) are the fit that predicted held-out
    torques best on the real logs (``python -m excite.benchmarks real``; Panda: fitted on
    60 %, the other 40 % predicted, both ways; TX40: RMSE on the last 40 %, with its
    transmission):

    =====================  ===============  =========
    terms                  Panda held out   TX40 N m
    =====================  ===============  =========
    none                   4.09 %, 4.04 %   11.52
    FV FS                  2.95 %, 2.93 %   2.23
    FV FS FO               2.84 %, 2.86 %   2.30
    FV FS FO IA            2.83 %, 2.85 %   2.09
    FV FS FO IA, physical  2.85 %, 2.85 %   2.09
    =====================  ===============  =========

    (weighted least squares never did better). On these splits of one motion the physical
    fit is a wash; it is the default for motions the fit has not seen: the halves of one
    period of the Panda's motion, each predicted from the other, 3.46 % and 3.09 % with
    FV FS FO, 3.04 % and 3.00 % with the defaults (0.2's: 4.96 %, 6.09 %); on a 7-DOF
    arm's two logs, the issue that set these defaults measured 9.02 % and 37.69 % with
    0.2's defaults, 3.06 % and 5.43 % with FV FS FO and ``physical=True``. The energy
    model keeps 0.2's defaults (no terms, unconstrained): its rows are the windows, as few
    as the points (r ≥ b), and ten more unknowns would outnumber them. ``RIGID_FIT``
    (``friction=False, armature=False, physical=False``) is 0.2's fit.

    Parameters
    ----------
    robot, base
        The robot and its base parameters (which names and regroups the estimates).
    meas
        The log: :func:`~excite.identification.simulation.simulate`'s output or
        :meth:`Measurements.from_csv` of a real robot's.
    windows
        Energy model: window bounds in the log's clock (an array, or the Trajectory
        that was run, whose point times are used), or a window length in seconds
        (consecutive windows from the log's first sample; a remainder shorter than
        one window at the end is not used), or ``"auto"``: windows of one length,
        ``AUTO_ROWS_PER_UNKNOWN`` (4) rows per unknown over the log but at least
        ``AUTO_SAMPLES`` (20) samples each (on the real Panda log, lengths from 0.02 to
        0.1 s give held-out errors within 1.5x of each other). Unused by the dynamic
        model.
    friction
        Joint terms identified with the base parameters (:mod:`excite.identification.terms`):
        ``True`` is viscous and Coulomb friction per joint (FVj, FSj), or name them:
        ``("viscous", "coulomb", "offset")`` (FOj, a constant torque per joint; the
        dynamic model's default), ``False`` (the energy model's default) none.
    armature
        Also identify the rotor inertia of each joint (IAj, torque Ia_j q̈_j). A term
        that moves the energy exactly as base parameters do (the armature of a first
        vertical axis, as ZZR1) is regrouped with them (``Identification.regrouped``).
        The dynamic model's default.
    weighted
        Weighted least squares (rows divided by their noise's σ; the estimates' σ then
        follow from the weighted fit). Dynamic model: each joint's σ_j from the
        residual of a first, ordinary fit, σ_j² = ‖ρ_j‖² / (N_j - p N_j / N) (Gautier's
        WLS). Energy model: window i's y_i = ∫ τᵀ q̇ dt is a weighted sum of the samples,
        Σ_k w_k τ_kᵀ q̇_k with quadrature weights w_k ≈ Δt, so white torque noise of σ_j
        on joint j gives var(y_i) = Σ_k w_k² Σ_j σ_j² q̇_kj² ≈ Δt Σ_j σ_j² ∫ q̇_j² dt;
        σ_j is estimated from the log, as the part of τ_j above the torque filter's
        cutoff (``τ_j`` minus its low-pass), scaled by sqrt(f_N / (f_N - f_c)) for the
        share of white noise below the cutoff.
    model
        ``"dynamic"`` (τ = Y(q, q̇, q̈) β on every sample; the default since excite 0.3)
        or ``"energy"`` (the paper's, on the windows): the dynamic model predicts the real
        Panda log's held-out torques 3.4-3.8 % off against the energy model's 18-25 %, and
        its parameter error is 7-563x smaller on simulated logs of designs at a 60 s
        budget, 65-454x on random points' (two CPUs; ``python -m excite.benchmarks dynamic``).
        ``windows`` without ``model`` is an OptionError (0.2 defaulted to the energy
        model: no silent change).
    physical
        Constrain the estimate to physically consistent rigid bodies (the dynamic
        model's default; not the energy model's): min ||Y - W K X|| over standard
        parameters X with every pseudo-inertia positive semidefinite (and viscous,
        Coulomb and armature terms >= 0; offsets free), ties broken by a 1e-8 ridge
        towards the URDF's parameters.
    shift
        Added to the window times (aligns a real log's clock).
    filter
        The dynamic model's preprocessing (:class:`~excite.identification.dynamic.TorqueFilter`:
        cutoff, order, decimation, edges; default: a 4th-order Butterworth, forward
        and backward, cut at ten times the motion's bandwidth, five rows per cutoff
        period, 0.1 s edges); also what :meth:`Identification.torques` uses on any
        model.
    transmission
        A :class:`~excite.identification.transmission.Transmission` (q_motor = R q): the
        friction, offset and armature terms then act on the **motor** axes, one set per
        motor (FVm1, FSm1, FOm1, IAm1, ...): a motor coupled to several joints (the
        TX40's motor 6) gets its own, where joint-axis terms could not express it. The
        log stays joint-side (:meth:`Measurements.to_joint_side` converts a motor-side
        one); the estimates are motor-side: Fv_m in N m s/rad of the motor, Ia_m in kg m²
        of the rotor (Rᵀ diag(Ia) R at the joints).
    coulomb_share
        Coulomb friction is F_s tanh(u / v_c), smooth through zero, with v_c this share
        of each axis's peak |velocity| on the log (kept in ``Identification.coulomb`` for
        the logs it predicts): a log at rest jitters about u = 0, where sign(u) would
        jump by 2 F_s (:func:`~excite.identification.terms.coulomb_scales` gives the
        figures that chose 1 %). 0 is sign(u), excite 0.2's model and ``simulate``'s.
    """
    if model is None and windows is not None:
        raise OptionError("windows: given without model; the default model is the dynamic "
                          "one (since excite 0.3), which uses every sample and no windows: "
                          "pass model='energy' to identify on the windows, or drop them",
                          argument="windows")  # fmt: skip
    if (model := "dynamic" if model is None else model) not in MODELS:
        raise OptionError(f"model: unknown {model!r}; accepted: {MODELS}", argument="model")
    if model == "energy" and windows is None:
        raise OptionError(
            "windows: the energy model needs the window times, a Trajectory, a window "
            "length in seconds or 'auto' (or model='dynamic')",
            argument="windows",
        )
    dynamic = model == "dynamic"  # the defaults above
    friction = (DEFAULT_TERMS if dynamic else False) if friction is None else friction
    physical = dynamic if physical is None else physical
    terms = as_terms(friction, dynamic if armature is None else armature)
    check_width(robot, meas)
    check_moving(meas)
    limits = robot.limits
    warn_motor_side(meas.q, limits.q_min, limits.q_max, robot.joint_names, robot.joint_types)
    axes = term_axes(meas.qd, matrix_of(transmission, robot.n, robot.name), terms,
                     coulomb_share)  # fmt: skip
    columns, regrouped = regrouping(robot, base, terms, axes=axes) if terms else ([], {})
    if isinstance(windows, str):
        if windows != "auto":
            raise OptionError(
                f"windows: expected times, a Trajectory, seconds or 'auto', got {windows!r}",
                argument="windows",
            )
        unknowns = base.count + len(columns)
        span = float(meas.t[-1] - meas.t[0])
        windows = max(AUTO_SAMPLES / meas.rate, span / (AUTO_ROWS_PER_UNKNOWN * unknowns))
    if windows is not None and model == "energy":
        w, y = energy_observations(robot, base, meas, windows, friction=columns, shift=shift,
                                   axes=axes)  # fmt: skip
    else:
        w, y = dynamic_observations(robot, base, meas, friction=columns, filter=filter, axes=axes)
    names = [*base.names, *term_names(columns, motor=transmission is not None)]
    fit = solve(w, y)
    scale = np.ones_like(y)
    if weighted:
        if model == "dynamic":
            scale = joint_weights(y - w @ fit.x, robot.n, w.shape[1])
        else:
            assert windows is not None
            scale = window_weights(robot, base, meas, windows, shift, filter)
        fit = solve(w * scale[:, None], y * scale)
    if model == "dynamic":  # neighbouring filtered rows share their noise
        fit = dataclasses.replace(fit, std=fit.std * correlation_factor(meas, filter))
    residual = float(np.linalg.norm(y - w @ fit.x) / np.linalg.norm(y))  # unweighted
    poorly_conditioned(w * scale[:, None], names, f"{robot.name}: the {model} model's fit",
                       scaled=True, threshold=POOR_SCALED_CONDITION, stacklevel=3,
                       hint="a richer trajectory, or fewer joint terms")  # fmt: skip
    if not physical:
        announce_negative_terms(names, fit.x, fit.std, robot.name)
    plain = Identification(
        estimate=fit.x, std=fit.std, names=tuple(names), cond=fit.cond, residual=residual,
        W=w, Y=y, model=model, friction=bool(columns), robot=robot, base=base, filter=filter,
        terms=tuple(columns), regrouped=regrouped, transmission=transmission,
        coulomb=axes.coulomb, stribeck=axes.stribeck,
    )  # fmt: skip
    if not physical:
        return plain
    standard, estimate, consistent = consistent_estimate(
        robot, base, w * scale[:, None], y * scale, fit.x, columns, regrouped
    )
    residual = float(np.linalg.norm(y - w @ estimate) / np.linalg.norm(y))
    return dataclasses.replace(
        plain,
        estimate=estimate,
        residual=residual,
        standard=standard,
        consistent=consistent,
        unconstrained=fit.x,
    )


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
        "pseudo_inertias": "excite.model.physical:pseudo_inertias",
        "write_urdf": "excite.model.physical:write_urdf",
    },
)

"""Condition and scaling measures of the observation matrix W (section 3, 4.1, Appendix).

* ``"svd"``: the 2-norm condition σ1/σb from the singular values (eq. 14, 16);
* ``"qr"``: the estimate |r11 / rbb| from a QR decomposition with column pivoting;
* ``"frobenius"``: the Frobenius condition of A = WᵀW, ‖A‖F ‖A⁻¹‖F (eq. 21-22),
  computed from the singular values of W (‖A‖F² = Σσ⁴, ‖A⁻¹‖F² = Σσ⁻⁴) rather than
  by forming A, which would square the condition;
* ``"1"``: the 1-norm condition ‖A‖1 ‖A⁻¹‖1 of a square matrix (the Appendix's
  Example 1).

A numerically rank-deficient W (smallest singular value, or |rbb|, below
max(r, b) · eps times the largest) has an infinite condition. :func:`scaling` is S of
eq. (19).

The cost of section 4, f = λ1 Cond(W) + λ2 S(W) (eq. 18), is :func:`cost`, and
:func:`cost_and_gradient` gives its derivative with respect to W for the gradient
method: the derivative of a condition comes from the SVD (dσ_i = u_iᵀ dW v_i), and the
scaling S, which is not smooth, is replaced by a smooth stand-in,
S_τ = exp(LSE_τ(log|W|) + LSE_τ(-log|W|)) with LSE_τ(a) = log(Σ exp(τ a)) / τ and
τ = ``SMOOTH_TAU`` = 10, an upper bound of S that tends to it as τ grows.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike
from scipy.special import logsumexp

from .._tolerances import RANK_EPS, SMOOTH_FLOOR
from ..errors import ConditionWarning, OptionError

__all__ = [
    "CONDITION_KINDS",
    "CRITERIA",
    "POOR_SCALED_CONDITION",
    "condition_number",
    "cost",
    "cost_and_gradient",
    "poorly_conditioned",
    "rank_deficient",
    "scaling",
    "smooth_scaling",
    "weak_parameters",
]

#: The accepted values of ``kind`` in :func:`condition_number`.
CONDITION_KINDS = ("svd", "qr", "frobenius", "1")
#: Condition measures accepted as the criterion of section 4 (eq. 18).
CRITERIA = ("frobenius", "svd", "qr")
#: Temperature of the smooth scaling stand-in S_τ.
SMOOTH_TAU = 10.0
#: Above this 2-norm condition, a design or an identification is announced as poorly
#: conditioned (:class:`~excite.errors.ConditionWarning`): the paper's optimum at
#: r = 30 is 11, its random sequences at r >= 50 about 400 (Table 2); at 50, a relative
#: error of 1 % in the data may cost 50 % in the weakest parameter (eq. 12).
POOR_CONDITION = 50.0
#: Above this condition of an identification's W with unit-norm columns, identify
#: warns (1 % of error in the data may then cost 10x in the weakest direction). Measured
#: below it: the paper robot's energy model with friction 81 (r = 30 design) and 222
#: (r = 20), with offsets and armature 109, its dynamic model 4; the real Panda's
#: dynamic fits 12-20 and its energy fit 187 (which is 5-7x worse held out: conditioning
#: is not the whole story there, information is).
POOR_SCALED_CONDITION = 1000.0


def _matrix(w: ArrayLike) -> np.ndarray:
    try:
        array = np.asarray(w, dtype=float)
    except (TypeError, ValueError):
        raise OptionError(
            f"W: expected a numeric matrix, got {type(w).__name__}", argument="W"
        ) from None
    if array.ndim != 2 or min(array.shape) == 0:
        raise OptionError(
            f"W: expected a non-empty 2-D matrix, got shape {array.shape}", argument="W"
        )
    if not np.isfinite(array).all():
        row, col = (int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise OptionError(f"W: non-finite value at row {row}, column {col}", argument="W")
    return array


def rank_deficient(largest: float, smallest: float, shape: tuple[int, ...]) -> bool:
    """Whether a matrix of this shape is numerically rank-deficient: its smallest
    singular value (or |rbb|) at most max(r, b) · eps times the largest (LAPACK's rule)."""
    return bool(smallest <= largest * RANK_EPS * max(shape))


def _from_singular_values(sigma: np.ndarray, kind: str) -> float:
    """The ``"svd"`` (eq. 16) or ``"frobenius"`` (eq. 21-22) condition from W's
    singular values: σ1/σb, or sqrt(Σσ⁴ Σσ⁻⁴)."""
    if kind == "svd":
        return float(sigma[0] / sigma[-1])
    return float(np.sqrt(np.sum(sigma**4) * np.sum(sigma**-4.0)))


def _derivative_in_singular_values(sigma: np.ndarray, kind: str) -> np.ndarray:
    """d Cond / d σ_i for :func:`_from_singular_values`."""
    if kind == "svd":
        out = np.zeros_like(sigma)
        out[0] = 1.0 / sigma[-1]
        out[-1] = -sigma[0] / sigma[-1] ** 2
        return out
    a, b = np.sum(sigma**4), np.sum(sigma**-4.0)
    return (4 * sigma**3 * b - 4 * sigma**-5.0 * a) / (2 * np.sqrt(a * b))


def condition_number(w: ArrayLike, kind: str = "svd") -> float:
    """Condition number of W (r × b, r ≥ b) in one of the paper's measures.

    Parameters
    ----------
    w
        The matrix.
    kind
        ``"svd"`` (default), ``"qr"``, ``"frobenius"`` or ``"1"`` (square only).

    Returns
    -------
    float
        The condition number, ``inf`` when W is rank-deficient.
    """
    if kind not in CONDITION_KINDS:
        raise OptionError(
            f"kind: unknown condition measure {kind!r}; accepted: {CONDITION_KINDS}",
            argument="kind",
        )
    a = _matrix(w)
    rows, cols = a.shape
    if kind == "1":
        if rows != cols:
            raise OptionError(
                f"kind='1' needs a square matrix, got shape {a.shape}", argument="kind"
            )
        lu, piv = scipy.linalg.lu_factor(a, check_finite=False)
        if np.any(np.diag(lu) == 0):
            return float("inf")
        inverse = scipy.linalg.lu_solve((lu, piv), np.eye(rows), check_finite=False)
        return float(np.linalg.norm(a, 1) * np.linalg.norm(inverse, 1))
    if rows < cols:
        raise OptionError(
            f"W: needs at least as many rows as columns, got shape {a.shape}", argument="W"
        )
    if kind == "qr":
        r = scipy.linalg.qr(a, mode="r", pivoting=True, check_finite=False)[0]
        diagonal = np.abs(np.diag(r))
        if rank_deficient(diagonal[0], diagonal[-1], a.shape):
            return float("inf")
        return float(diagonal[0] / diagonal[-1])
    sigma = scipy.linalg.svdvals(a, check_finite=False)
    if rank_deficient(sigma[0], sigma[-1], a.shape):
        return float("inf")
    return _from_singular_values(sigma, kind)


def scaling(w: ArrayLike) -> float:
    """The equilibration measure S = max|Wij| / min|Wij| of eq. (19).

    The paper requires min|Wij| ≠ 0; a W with an exactly zero element has S = inf.
    """
    a = np.abs(_matrix(w))
    smallest = a.min()
    return float("inf") if smallest == 0 else float(a.max() / smallest)


def smooth_scaling(w: np.ndarray) -> tuple[float, np.ndarray]:
    """S_τ (see the module docstring) and its gradient with respect to W."""
    floor = SMOOTH_FLOOR * np.abs(w).max()  # keeps log|W_ij| finite at an exact zero
    a = 0.5 * np.log(w**2 + floor**2)
    top, bottom = logsumexp(SMOOTH_TAU * a), logsumexp(-SMOOTH_TAU * a)
    value = np.exp((top + bottom) / SMOOTH_TAU)
    p = np.exp(SMOOTH_TAU * a - top)
    m = np.exp(-SMOOTH_TAU * a - bottom)
    grad = value * (p - m) * w / (w**2 + floor**2)
    return float(value), grad


def cost(
    w: np.ndarray, criterion: str, weights: tuple[float, float], *, smooth: bool = False
) -> float:
    """f = λ1 Cond(W) + λ2 S(W) (eq. 18); ``smooth`` uses S_τ for S."""
    l1, l2 = weights
    value = 0.0
    if l1:
        value += l1 * condition_number(w, criterion)
    if l2:
        value += l2 * (smooth_scaling(w)[0] if smooth else scaling(w))
    return value


def cost_and_gradient(
    w: np.ndarray, criterion: str, weights: tuple[float, float]
) -> tuple[float, np.ndarray]:
    """f of eq. (18) with the smooth S_τ, and its gradient with respect to W.

    ``criterion`` is ``"svd"`` or ``"frobenius"``: ``"qr"`` has no gradient (column
    pivoting is discrete).
    """
    if criterion not in ("svd", "frobenius"):
        raise OptionError(
            f"criterion={criterion!r} has no gradient (column pivoting is discrete); use "
            "method='powell', 'nelder-mead' or 'bfgs-fd', or criterion='frobenius'/'svd'",
            argument="criterion",
        )
    l1, l2 = weights
    value = 0.0
    grad = np.zeros_like(w)
    if l1:
        u, sigma, vt = scipy.linalg.svd(w, full_matrices=False, check_finite=False)
        value += l1 * _from_singular_values(sigma, criterion)
        grad += l1 * (u * _derivative_in_singular_values(sigma, criterion)) @ vt
    if l2:
        s_tau, g_s = smooth_scaling(w)
        value += l2 * s_tau
        grad += l2 * g_s
    return float(value), grad


def weak_parameters(w: ArrayLike, names: Sequence[str], count: int = 3) -> tuple[str, ...]:
    """The parameters that the right singular vector of W's smallest singular value
    loads most, largest |component| first: the direction the data determine worst."""
    a = _matrix(w)
    if len(names) != a.shape[1]:
        raise OptionError(
            f"names: {len(names)} names for the {a.shape[1]} columns of W", argument="names"
        )
    _, _, vt = scipy.linalg.svd(a, full_matrices=False, check_finite=False)
    weakest = np.abs(vt[-1])
    order = np.argsort(-weakest, kind="stable")[:count]
    return tuple(names[int(i)] for i in order)


def poorly_conditioned(
    w: ArrayLike,
    names: Sequence[str],
    what: str,
    *,
    stacklevel: int = 3,
    scaled: bool = False,
    threshold: float = POOR_CONDITION,
    hint: str = "more rows, other limits or another seed may help",
) -> float:
    """The 2-norm condition of W (:func:`condition_number`, the figure designs report),
    or with ``scaled`` of W with unit-norm columns (the figure that does not depend on
    the parameters' units, for identification matrices whose columns mix inertias,
    masses and friction); above ``threshold`` a ConditionWarning names the parameters
    the weakest direction loads."""
    a = _matrix(w)
    if scaled:
        norms = np.linalg.norm(a, axis=0)
        a = a / np.where(norms > 0, norms, 1.0)
    cond = condition_number(a)
    if cond > threshold:
        weak = ", ".join(weak_parameters(a, names))
        label = "Cond(W), columns scaled," if scaled else "Cond(W)"
        warnings.warn(
            f"{what}: {label} = {cond:.4g} is above {threshold:g}; the weakest direction "
            f"loads {weak} most ({hint})",
            ConditionWarning,
            stacklevel=stacklevel,
        )
    return cond

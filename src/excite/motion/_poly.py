"""Polynomials in ascending powers, and their real roots in [0, 1] (private).

Coefficients run along the last axis, lowest power first; every function broadcasts
over the leading axes, so that all joints of all segments are handled at once.
"""

from __future__ import annotations

import numpy as np

from .._tolerances import NEWTON_STEPS, REAL_ROOT_IMAG, ROOT_WINDOW, ZERO_COEFFICIENT

__all__ = ["add", "der", "evaluate", "mul", "quadratic_roots_in_unit", "unit_roots"]


def der(p: np.ndarray) -> np.ndarray:
    """Derivative of ascending-coefficient polynomials along the last axis."""
    return p[..., 1:] * np.arange(1, p.shape[-1])


def mul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Product of polynomials (broadcast over leading axes)."""
    p, q = np.broadcast_arrays(p[..., :, None], q[..., None, :])
    out = np.zeros((*p.shape[:-2], p.shape[-2] + q.shape[-1] - 1))
    for i in range(p.shape[-2]):
        out[..., i : i + q.shape[-1]] += p[..., i, :] * q[..., i, :]
    return out


def add(*polys: np.ndarray) -> np.ndarray:
    size = max(p.shape[-1] for p in polys)
    shape = np.broadcast_shapes(*(p.shape[:-1] for p in polys))
    out = np.zeros((*shape, size))
    for p in polys:
        out[..., : p.shape[-1]] += p
    return out


def evaluate(p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Horner evaluation of polynomials p (..., d+1) at s (broadcast)."""
    out = np.zeros(np.broadcast_shapes(p.shape[:-1], np.shape(s)))
    for k in range(p.shape[-1] - 1, -1, -1):
        out = out * s + p[..., k]
    return out


def unit_roots(p: np.ndarray) -> np.ndarray:
    """Real roots in [0, 1] of polynomials p (K, d+1); NaN pads (K, d).

    Batched companion-matrix eigenvalues (what numpy.roots computes), per effective
    degree, refined by Newton steps on the polynomial itself (the tolerances and the
    number of steps are explained in :mod:`excite._tolerances`).
    """
    k, size = p.shape
    degree = size - 1
    out = np.full((k, degree), np.nan)
    scale = np.abs(p).max(axis=1)
    live = scale > 0
    tiny = np.abs(p) <= ZERO_COEFFICIENT * scale[:, None]
    effective = np.where(live, size - 1 - np.argmax(~tiny[:, ::-1], axis=1), 0)
    for d in range(1, degree + 1):
        rows = np.flatnonzero(live & (effective == d))
        if rows.size == 0:
            continue
        coefficients = p[rows, : d + 1] / p[rows, d][:, None]
        companion = np.zeros((rows.size, d, d))
        companion[:, 0, :] = -coefficients[:, d - 1 :: -1]
        if d > 1:
            companion[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        roots = np.linalg.eigvals(companion)
        real = np.abs(roots.imag) <= REAL_ROOT_IMAG * np.maximum(1.0, np.abs(roots.real))
        s = np.where(real, roots.real, np.nan)
        s = np.where((s >= -ROOT_WINDOW) & (s <= 1 + ROOT_WINDOW), s, np.nan)
        derivative = der(p[rows, : d + 1])
        for _ in range(NEWTON_STEPS):
            value = evaluate(p[rows, : d + 1][:, None, :], s)
            slope = evaluate(derivative[:, None, :], s)
            step = np.divide(value, slope, out=np.zeros_like(value), where=slope != 0)
            s = s - np.where(np.isfinite(step), step, 0.0)
        out[rows, :d] = np.clip(s, 0.0, 1.0)
    return out


def quadratic_roots_in_unit(
    c0: np.ndarray, c1: np.ndarray, c2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The two roots of c0 + c1 s + c2 s² (closed form, numerically stable), clipped to
    [0, 1]; complex or undefined roots are returned as 0.

    Used to locate extrema over a segment, where an end point is a candidate anyway,
    so a clipped or replaced root changes nothing.
    """
    disc = c1 * c1 - 4 * c2 * c0
    real = disc >= 0
    q = -0.5 * (c1 + np.copysign(np.sqrt(np.where(real, disc, 0.0)), c1))
    with np.errstate(invalid="ignore", divide="ignore"):
        r1 = q / c2
        r2 = c0 / q  # also the root of the linear case c2 = 0
    r1 = np.where(real & np.isfinite(r1), np.clip(r1, 0.0, 1.0), 0.0)
    r2 = np.where(real & np.isfinite(r2), np.clip(r2, 0.0, 1.0), 0.0)
    return r1, r2

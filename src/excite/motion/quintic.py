"""One quintic segment in the shortest time the limits allow (section 5, eq. 24-28).

Between consecutive points (q_a, q̇_a) and (q_b, q̇_b), each joint follows the
fifth-order polynomial of eq. (24) with the boundary conditions of eq. (27), zero
acceleration at both ends; its coefficients are eq. (28) (:func:`coefficients`). The
duration u_f of a segment is the shortest at which no joint exceeds its velocity or
acceleration limit (section 5.2), so that some joint reaches one
(:func:`segment_durations`). Everything here works on arrays of segments and joints;
nothing knows a robot.

How u_f is found. With s = u / u_f in [0, 1] and w = 1 / u_f, the velocity and the
acceleration of a joint are

    q̇(s) = α(s) + A w β(s),        q̈(s) = w α'(s) + A w² β'(s),

where A = q_b - q_a, β(s) = 30 s² (1 - s)², and α(s) depends on q̇_a, q̇_b only. The
largest feasible w is a point where some joint's peak |q̇| or |q̈| equals its limit at
an interior stationary point; eliminating w between "q̇ = ±q̇_M" and "∂q̇/∂s = 0" (and
likewise for q̈) leaves polynomials in s of degree 5 and 7, whose roots in [0, 1] give
every candidate w. Tests between the candidates locate the last feasible interval of
w (the feasible set is a union of intervals), and a bisection on the exact peak ratio,
each peak evaluated from the roots of a quadratic, finds its right end: the result is
feasible by construction and time-optimal to ``DURATION_RTOL`` (1e-12). Two errors of
the paper are avoided this way: its velocity-extremum equation is misprinted (it is
3 a3 + 6 a4 u + 10 a5 u² = 0), and |q̈|max is not always decreasing in u_f (for
q_a = 0, q_b = 1, q̇_a = q̇_b = 1 with both limits 1, u_f is feasible on [1, 1.28]
and [4.5, ∞)), so a bisection that assumes monotonicity can miss the shortest u_f.

:func:`extrema` gives the exact extrema of a segment's position or derivatives (roots
of the next derivative), with which positions and limits are checked.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .._tolerances import BETA_FLOOR, BRACKET_RTOL, DURATION_RTOL, LOWEST_RATE, PEAK_SLACK
from ..errors import LimitError, OptionError
from ._poly import add, der, evaluate, mul, quadratic_roots_in_unit, unit_roots

__all__ = [
    "active_limits",
    "coefficients",
    "duration_gradient",
    "extrema",
    "position_extrema",
    "quintics",
    "segment_durations",
]

# Polynomials in s, ascending powers: α = q̇_a ALPHA_A + q̇_b ALPHA_B, β = BETA.
_ALPHA_A = np.array([1.0, 0.0, -18.0, 32.0, -15.0])
_ALPHA_B = np.array([0.0, 0.0, -12.0, 28.0, -15.0])
_BETA = np.array([0.0, 0.0, 30.0, -60.0, 30.0])


def _alpha_beta(va: np.ndarray, vb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    alpha = va[..., None] * _ALPHA_A + vb[..., None] * _ALPHA_B
    return alpha, np.broadcast_to(_BETA, alpha.shape)


def _velocity(va, vb, aw, s):
    """q̇ at s = u/u_f: α(s) + A w β(s) (aw = A w), written out."""
    s2 = s * s
    return (
        va * (1 + s2 * (-18 + s * (32 - 15 * s)))
        + vb * (s2 * (-12 + s * (28 - 15 * s)))
        + aw * 30 * s2 * (1 - s) ** 2
    )


def _acceleration_over_w(va, vb, aw, s):
    """q̈ / w at s: α'(s) + A w β'(s), written out."""
    return s * (
        va * (-36 + s * (96 - 60 * s))
        + vb * (-24 + s * (84 - 60 * s))
        + aw * 60 * (1 - s) * (1 - 2 * s)
    )


def _peaks(
    va: np.ndarray, vb: np.ndarray, a: np.ndarray, w: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact max |q̇| and max |q̈| over a segment, for w = 1/u_f (broadcast).

    The extrema of q̇ are at the ends or at the roots of q̈ = w s (c0 + c1 s + c2 s²);
    those of q̈ at the roots of the quadratic q⃛ / w² (q̈ is zero at both ends).
    """
    aw = a * w
    c0 = -36 * va - 24 * vb + 60 * aw
    c1 = 96 * va + 84 * vb - 180 * aw
    c2 = -60 * va - 60 * vb + 120 * aw
    r1, r2 = quadratic_roots_in_unit(c0, c1, c2)
    vmax = np.maximum(
        np.maximum(np.abs(va), np.abs(vb)),
        np.maximum(np.abs(_velocity(va, vb, aw, r1)), np.abs(_velocity(va, vb, aw, r2))),
    )
    d1 = 192 * va + 168 * vb - 360 * aw
    d2 = -180 * va - 180 * vb + 360 * aw
    r1, r2 = quadratic_roots_in_unit(c0, d1, d2)
    amax = np.abs(w) * np.maximum(
        np.abs(_acceleration_over_w(va, vb, aw, r1)), np.abs(_acceleration_over_w(va, vb, aw, r2))
    )
    return vmax, amax


def _candidates(
    va: np.ndarray, vb: np.ndarray, a: np.ndarray, vlim: np.ndarray, alim: np.ndarray
) -> np.ndarray:
    """Candidate values of w = 1/u_f where a peak meets a limit, (..., 26), NaN-padded."""
    shape = va.shape
    alpha, beta = _alpha_beta(va, vb)
    alpha1, beta1 = der(alpha), der(beta)
    alpha2, beta2 = der(alpha1), der(beta1)
    one_minus_2s = np.array([1.0, -2.0])
    s_one_minus_s = np.array([0.0, 1.0, -1.0])
    out = []
    for sign in (1.0, -1.0):
        # velocity: 2 (α ∓ V)(1 - 2s) - α' s (1 - s) = 0, then A w = (±V - α) / β
        shifted = alpha.copy()
        shifted[..., 0] -= sign * vlim
        poly = add(2 * mul(shifted, one_minus_2s), -mul(alpha1, s_one_minus_s))
        s = unit_roots(poly.reshape(-1, poly.shape[-1])).reshape(*shape, -1)
        b = evaluate(beta[..., None, :], s)
        numerator = sign * vlim[..., None] - evaluate(alpha[..., None, :], s)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = numerator / (a[..., None] * b)
        # β(s) vanishes at the ends, where the velocity does not depend on w
        out.append(np.where((b > BETA_FLOOR) & (a[..., None] != 0), w, np.nan))
        # acceleration: ±A q̈_M β''² + α'' (α' β'' - α'' β') = 0, w = ±q̈_M β'' / (α' β'' - α'' β')
        cross = add(mul(alpha1, beta2), -mul(alpha2, beta1))
        poly = add(sign * (a * alim)[..., None] * mul(beta2, beta2), mul(alpha2, cross))
        s = unit_roots(poly.reshape(-1, poly.shape[-1])).reshape(*shape, -1)
        denominator = evaluate(cross[..., None, :], s)
        with np.errstate(invalid="ignore", divide="ignore"):
            w = sign * alim[..., None] * evaluate(beta2[..., None, :], s) / denominator
        out.append(np.where(np.abs(denominator) > 0, w, np.nan))
    # a velocity peak at an end point (|q̇_a| = q̇_M) leaves it where q̇''(end) = 0
    with np.errstate(invalid="ignore", divide="ignore"):
        ends = np.stack([(36 * va + 24 * vb) / (60 * a), (24 * va + 36 * vb) / (60 * a)], -1)
    out.append(np.where(a[..., None] != 0, ends, np.nan))
    w = np.concatenate(out, axis=-1)
    return np.where(np.isfinite(w) & (w > 0), w, np.nan)


def segment_durations(
    qa: np.ndarray,
    qb: np.ndarray,
    va: np.ndarray,
    vb: np.ndarray,
    qd_max: np.ndarray,
    qdd_max: np.ndarray,
    *,
    joint_names: Sequence[str] | None = None,
) -> np.ndarray:
    """The shortest feasible duration u_f of each segment (section 5.2).

    Parameters
    ----------
    qa, qb, va, vb
        (m, n) positions and velocities at the start and end of the m segments.
    qd_max, qdd_max
        (n,) finite positive limits.
    joint_names
        Names of the n joints, for messages (default ``joint 0`` ...).

    Returns
    -------
    numpy.ndarray
        (m,) durations: at u_f no joint exceeds a limit and some joint reaches one.

    Raises
    ------
    OptionError
        A segment with no motion at all (equal positions, both at rest).
    LimitError
        No duration keeps a joint within its velocity limit (its boundary velocities
        alone exceed it); ``segment``, ``joint``, ``value`` and ``bound`` are set.
    """
    key = tuple((x.shape, x.tobytes()) for x in map(_floats, (qa, qb, va, vb, qd_max, qdd_max)))
    kept = _LAST.get("durations")
    if kept is not None and kept[0] == key:
        return kept[1].copy()
    names = list(joint_names) if joint_names is not None else [f"{j}" for j in range(qa.shape[1])]
    a = qb - qa
    vlim = np.broadcast_to(qd_max, a.shape)
    alim = np.broadcast_to(qdd_max, a.shape)
    still = np.all((a == 0) & (va == 0) & (vb == 0), axis=1)
    if still.any():
        segment = int(np.argmax(still))
        raise OptionError(
            f"segment {segment}: consecutive points {segment} and {segment + 1} are equal and "
            "both at rest; remove one of them",
            argument="q",
        )
    m = a.shape[0]

    def ratio(w: np.ndarray) -> np.ndarray:
        """Largest peak-to-limit ratio over the joints, (m, K) for w of shape (m, K)."""
        vmax, amax = _peaks(va[:, :, None], vb[:, :, None], a[:, :, None], w[:, None, :])
        return np.maximum(vmax / vlim[:, :, None], amax / alim[:, :, None]).max(axis=1)

    # Candidates approximate every w where the ratio crosses 1; test between them
    # (their midpoints, half the smallest, twice the largest) to find the last feasible
    # interval, then bisect its right end on the exact ratio: no candidate needs to be
    # exact, and the result is feasible by construction.
    candidates = np.sort(_candidates(va, vb, a, vlim, alim).reshape(m, -1), axis=1)
    count = np.sum(np.isfinite(candidates), axis=1)
    if np.any(count == 0):  # cannot happen when the segment moves; kept for safety
        segment = int(np.argmax(count == 0))
        raise LimitError(f"segment {segment}: no duration found for its limits", segment=segment)
    first = candidates[:, :1]
    last = np.take_along_axis(candidates, (count - 1)[:, None], axis=1)
    middles = 0.5 * (candidates[:, :-1] + candidates[:, 1:])
    tests = np.concatenate([0.5 * first, middles, 2 * last], axis=1)
    valid = np.isfinite(tests)
    tests = np.where(valid, tests, 2 * last)  # padding repeats the last test
    feasible = (ratio(tests) <= 1 + PEAK_SLACK) & valid
    index = np.where(feasible.any(axis=1), tests.shape[1] - 1 - np.argmax(feasible[:, ::-1], 1), -1)
    rows = np.arange(m)
    hi = np.where(
        index >= 0, tests[rows, np.minimum(index + 1, tests.shape[1] - 1)], 0.5 * first[:, 0]
    )
    lo = np.where(index >= 0, tests[rows, np.maximum(index, 0)], LOWEST_RATE * first[:, 0])
    if np.any(ratio(lo[:, None])[:, 0] > 1 + PEAK_SLACK):
        segment = int(np.argmax(ratio(lo[:, None])[:, 0] > 1 + PEAK_SLACK))
        vmax0, _ = _peaks(va[segment], vb[segment], a[segment], np.zeros(a.shape[1]))
        joint = int(np.argmax(vmax0 / vlim[segment]))
        raise LimitError(
            f"segment {segment}, joint {names[joint]!r}: no duration keeps the velocity within "
            f"qd_max = {vlim[segment, joint]:g} (the end velocities alone reach "
            f"{vmax0[joint]:g})",
            joint=names[joint],
            segment=segment,
            value=float(vmax0[joint]),
            bound=float(vlim[segment, joint]),
        )
    # an unbounded feasible set: never for a segment that moves (A != 0)
    if np.any(ratio(hi[:, None])[:, 0] <= 1 + PEAK_SLACK):
        segment = int(np.argmax(ratio(hi[:, None])[:, 0] <= 1 + PEAK_SLACK))
        raise LimitError(f"segment {segment}: its limits allow any duration", segment=segment)
    # The crossing is near the candidate between lo and hi: try a bracket of ±1e-7
    # around it first (the candidates' roots are polished to better than that), then
    # bisect (in log scale) to a relative width of DURATION_RTOL. The feasible end is
    # kept: every limit holds by construction.
    inner = candidates[rows, np.maximum(index, 0)]
    tight_lo = np.clip(inner * (1 - BRACKET_RTOL), lo, hi)
    tight_hi = np.clip(inner * (1 + BRACKET_RTOL), lo, hi)
    tight = (
        (index >= 0)
        & (ratio(tight_lo[:, None])[:, 0] <= 1 + PEAK_SLACK)
        & (ratio(tight_hi[:, None])[:, 0] > 1 + PEAK_SLACK)
    )
    lo, hi = np.where(tight, tight_lo, lo), np.where(tight, tight_hi, hi)
    width = np.log(hi / lo).max()
    for _ in range(int(np.ceil(np.log2(max(width, DURATION_RTOL) / DURATION_RTOL)))):
        mid = np.sqrt(lo * hi)
        ok = ratio(mid[:, None])[:, 0] <= 1 + PEAK_SLACK
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    durations = 1.0 / lo
    _LAST["durations"] = (key, durations.copy())
    return durations


#: The last call of :func:`segment_durations`, reused for the same segments and limits: an
#: optimiser's evaluation asks for them once per term on the path (the overshoot, the
#: duration's excess, the torque criterion); measured on a Panda's dynamic design, the
#: three calls took half of each evaluation's time.
_LAST: dict[str, tuple[tuple[tuple[tuple[int, ...], bytes], ...], np.ndarray]] = {}


def _floats(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def coefficients(
    qa: np.ndarray, qb: np.ndarray, va: np.ndarray, vb: np.ndarray, uf: np.ndarray
) -> np.ndarray:
    """Eq. (28): (m, n, 6) coefficients a0..a5 in powers of the local time u."""
    a = qb - qa
    t = uf[:, None]
    out = np.zeros((*a.shape, 6))
    out[..., 0] = qa
    out[..., 1] = va
    out[..., 3] = 10 * a / t**3 - (6 * va + 4 * vb) / t**2
    out[..., 4] = -15 * a / t**4 + (8 * va + 7 * vb) / t**3
    out[..., 5] = 6 * a / t**5 - 3 * (va + vb) / t**4
    return out


def scaled(coefficients: np.ndarray, durations: np.ndarray) -> np.ndarray:
    """Coefficients in s = u / u_f: a_k u_f^k."""
    powers = durations[:, None, None] ** np.arange(coefficients.shape[-1])
    return coefficients * powers


def position_extrema(
    coefficients: np.ndarray, durations: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Lowest and highest position of each segment and joint with where they are:
    (low, s of low, high, s of high), (m, n) each, s = u / u_f in [0, 1]."""
    p = scaled(coefficients, durations)
    m, n, _ = p.shape
    s = unit_roots(der(p).reshape(m * n, -1)).reshape(m, n, -1)
    s = np.concatenate([np.zeros((m, n, 1)), np.ones((m, n, 1)), s], axis=-1)
    values = evaluate(p[:, :, None, :], s)
    values = np.where(np.isnan(values), np.nan, values)
    low = np.nanargmin(values, axis=-1)[..., None]
    high = np.nanargmax(values, axis=-1)[..., None]
    return (
        np.take_along_axis(values, low, -1)[..., 0],
        np.take_along_axis(s, low, -1)[..., 0],
        np.take_along_axis(values, high, -1)[..., 0],
        np.take_along_axis(s, high, -1)[..., 0],
    )


def extrema(
    coefficients: np.ndarray, durations: np.ndarray, order: int
) -> tuple[np.ndarray, np.ndarray]:
    """Min and max over each segment of the ``order``-th time derivative, (m, n) each:
    the values at both ends and at the roots in [0, 1] of the next derivative."""
    p = scaled(coefficients, durations)
    for _ in range(order):
        p = der(p)
    p = p / durations[:, None, None] ** order
    derivative = der(p)
    m, n, size = derivative.shape
    if size > 1:
        s = unit_roots(derivative.reshape(-1, size)).reshape(m, n, -1)
    else:
        s = np.full((m, n, 0), np.nan)
    s = np.concatenate([np.zeros((m, n, 1)), np.ones((m, n, 1)), s], axis=-1)
    values = evaluate(p[:, :, None, :], s)
    return np.nanmin(values, axis=-1), np.nanmax(values, axis=-1)


def active_limits(
    va: np.ndarray,
    vb: np.ndarray,
    a: np.ndarray,
    durations: np.ndarray,
    qd_max: np.ndarray,
    qdd_max: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The limit each segment's time-optimal duration meets: per segment (m,), the
    joint, the kind (0: velocity, 1: acceleration), the s in (0, 1) of the interior peak
    and its sign. It is the largest interior peak-to-limit ratio (1 at the optimum)."""
    w = (1.0 / durations)[:, None]
    aw = a * w
    c0 = -36 * va - 24 * vb + 60 * aw
    c1 = 96 * va + 84 * vb - 180 * aw
    c2 = -60 * va - 60 * vb + 120 * aw
    d1 = 192 * va + 168 * vb - 360 * aw
    d2 = -180 * va - 180 * vb + 360 * aw
    kinds = []
    for kind, (roots, limit) in enumerate(
        ((quadratic_roots_in_unit(c0, c1, c2), qd_max), (quadratic_roots_in_unit(c0, d1, d2),
                                                         qdd_max))
    ):  # fmt: skip
        candidates = []
        for s in roots:
            value = (
                _velocity(va, vb, aw, s) if kind == 0 else w * _acceleration_over_w(va, vb, aw, s)
            )
            interior = (s > _INTERIOR) & (s < 1 - _INTERIOR)
            candidates.append((np.where(interior, np.abs(value) / limit, -np.inf), s, value))
        best = candidates[1][0] > candidates[0][0]
        ratio = np.where(best, candidates[1][0], candidates[0][0])
        where = np.where(best, candidates[1][1], candidates[0][1])
        value = np.where(best, candidates[1][2], candidates[0][2])
        kinds.append((ratio, where, np.sign(value)))
    ratios = np.stack([kinds[0][0], kinds[1][0]], axis=-1)  # (m, n, 2)
    m = ratios.shape[0]
    flat = np.argmax(ratios.reshape(m, -1), axis=1)
    joint, kind = flat // 2, flat % 2
    rows = np.arange(m)
    s = np.where(kind == 0, kinds[0][1][rows, joint], kinds[1][1][rows, joint])
    sign = np.where(kind == 0, kinds[0][2][rows, joint], kinds[1][2][rows, joint])
    return joint, kind, s, sign


def duration_gradient(
    qa: np.ndarray,
    qb: np.ndarray,
    va: np.ndarray,
    vb: np.ndarray,
    durations: np.ndarray,
    qd_max: np.ndarray,
    qdd_max: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """∂u_f/∂q_a, ∂u_f/∂q_b, ∂u_f/∂q̇_a, ∂u_f/∂q̇_b of the time-optimal durations, (m, n)
    each, by implicit differentiation of the active limit (:func:`active_limits`).

    With w = 1/u_f, the active velocity peak satisfies G = σ (α(s) + A w β(s)) - q̇_M = 0
    and the acceleration peak G = σ (w α'(s) + A w² β'(s)) - q̈_M = 0, at an s where
    the peak is stationary in s (so ∂G/∂s = 0 and s drops out: envelope theorem); then
    dw = -∂G/∂θ / ∂G/∂w, du_f = -u_f² dw. Only the active joint's row is non-zero. The
    gradient is that of one smooth piece: it jumps where the active joint or kind
    switches.
    """
    a = qb - qa
    m, n = a.shape
    joint, kind, s, _ = active_limits(va, vb, a, durations, qd_max, qdd_max)
    rows = np.arange(m)
    w = 1.0 / durations
    vaj, vbj, aj = va[rows, joint], vb[rows, joint], a[rows, joint]
    s2 = s * s
    alpha_a = 1 + s2 * (-18 + s * (32 - 15 * s))
    alpha_b = s2 * (-12 + s * (28 - 15 * s))
    beta = 30 * s2 * (1 - s) ** 2
    d_alpha_a = s * (-36 + s * (96 - 60 * s))
    d_alpha_b = s * (-24 + s * (84 - 60 * s))
    d_beta = 60 * s * (1 - s) * (1 - 2 * s)
    velocity = kind == 0
    g_w = np.where(velocity, aj * beta, (vaj * d_alpha_a + vbj * d_alpha_b) + 2 * aj * w * d_beta)
    g_va = np.where(velocity, alpha_a, w * d_alpha_a)
    g_vb = np.where(velocity, alpha_b, w * d_alpha_b)
    g_qb = np.where(velocity, w * beta, w * w * d_beta)
    # du_f = -u_f² dw = u_f² (∂G/∂θ) / (∂G/∂w); the sign σ cancels
    scale = durations**2 / np.where(g_w != 0, g_w, np.inf)
    out = [np.zeros((m, n)) for _ in range(4)]
    for k, value in enumerate((-g_qb, g_qb, g_va, g_vb)):
        out[k][rows, joint] = scale * value
    return out[0], out[1], out[2], out[3]


#: Interior peaks only: an end point's value does not depend on the duration.
_INTERIOR = 1e-9


def quintics(
    qa: np.ndarray,
    qb: np.ndarray,
    va: np.ndarray,
    vb: np.ndarray,
    qd_max: np.ndarray,
    qdd_max: np.ndarray,
    *,
    joint_names: Sequence[str] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Time-optimal quintic segments: durations (m,), coefficients (m, n, 6), and the
    exact lowest and highest position of each segment and joint, (m, n) each."""
    durations = segment_durations(qa, qb, va, vb, qd_max, qdd_max, joint_names=joint_names)
    c = coefficients(qa, qb, va, vb, durations)
    q_lo, q_hi = extrema(c, durations, 0)
    return durations, c, q_lo, q_hi

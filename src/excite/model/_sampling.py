"""Random states within the limits: the one copy (private).

Used to find the base parameters, to detect inert joints, for the random sequences of
section 6.1 and by the tests and benchmarks.
"""

from __future__ import annotations

import numpy as np

from .limits import Limits

__all__ = ["random_states"]


def random_states(
    limits: Limits,
    count: int,
    rng: np.random.Generator,
    *,
    unlimited_speed: float | None = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """``count`` states: q uniform within the position limits, then q̇ uniform within
    ±q̇_M, both drawn from ``rng`` in that order, shapes (count, n).

    A joint without a finite velocity limit draws within ±``unlimited_speed``; with
    ``unlimited_speed=None`` such a joint is a :class:`~excite.errors.LimitError`
    (the random points of section 6.1 need the limits themselves).
    """
    if unlimited_speed is None:
        limits.require_finite("qd_max")
        speed = limits.qd_max
    else:
        speed = np.where(np.isfinite(limits.qd_max), limits.qd_max, unlimited_speed)
    q = rng.uniform(limits.q_min, limits.q_max, size=(count, limits.n))
    qd = rng.uniform(-speed, speed, size=(count, limits.n))
    return q, qd

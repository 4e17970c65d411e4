"""Keeping clear: the collision penalty on the points and on the path between them.

:class:`Avoidance` is a penalty term of :class:`~excite.experiment.problem.ExcitationProblem`
(as :func:`~excite.experiment.feasibility.overshoot_penalty` is): μ C with

    C = Σ_poses Σ_pairs max(0, (target_k - d_k(q)) / scale)²,

d_k the signed hull distance of pair k (:func:`excite.collision.distance.penalty`,
exact gradient from the witness points), over poses of the chain of quintics of section 5:

* the optimised points (their velocities do not matter);
* and the path between them at fixed shares s of every segment: the quintic of eq. (28),

      q(s) = q_a + (q_b - q_a) P₅(s) + u_f (q̇_a a(s) + q̇_b b(s)),
      P₅ = 10s³ - 15s⁴ + 6s⁵,  a = s - 6s³ + 8s⁴ - 3s⁵,  b = -4s³ + 7s⁴ - 3s⁵,

  with the durations u_f held fixed (``durations``), or without ``durations`` its chord
  (the velocity terms left out), which needs none: the chord is the segment itself when
  its end velocities are zero. The first optimisation of a design penalises the chords:
  the quintic through time-optimal durations was measured unfit for L-BFGS (the
  durations jump and have cusps, :mod:`excite.motion.quintic`; penalised through them,
  exact gradient checked, C stalled at 1.9e6 after 167 iterations, UR5, r = 36), and
  durations held over a whole first optimisation moved by up to 17 s once recomputed
  (double pendulum, r = 12). The repair rounds of a design, which start from a path that
  swings into something, hold the durations of that path and keep them afterwards, with
  the limits penalised on the same path (:mod:`excite.experiment.held`): the path they
  optimise is the path run.

The chain's first and last points are the rest points: fixed, so left out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..collision.distance import DistanceCache, penalty
from ..collision.scene import Scene
from ..model.limits import Limits

__all__ = ["SCALE", "Avoidance"]

#: C counts a shortfall in units of this length (m): 1 cm short costs μ.
SCALE = 0.01


@dataclass(frozen=True, eq=False)
class Avoidance:
    """The collision penalty μ C (see the module's docstring).

    Attributes
    ----------
    scene
        The robot in its environment.
    targets
        (P,) the hull distance each pair should keep.
    weight
        μ.
    shares
        Shares s in (0, 1) of every segment where its path is penalised; empty: the
        points only.
    durations
        (k-1,) the durations u_f (s) held for the chain's k-1 segments: the path is the
        quintic; None: its chord.
    cache
        The distances computed so far, which spare the pairs they prove beyond their
        targets (:class:`~excite.collision.distance.DistanceCache`: work, not results;
        shared by the copies ``dataclasses.replace`` makes).
    """

    scene: Scene
    targets: np.ndarray
    weight: float
    shares: tuple[float, ...] = ()
    durations: np.ndarray | None = None
    cache: DistanceCache = field(default_factory=DistanceCache, repr=False, compare=False)

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """μ C for the chain (k, n) of points and velocities, with ∂/∂q and ∂/∂q̇ (zero
        on chords; ``limits``, of the penalty terms' signature, unused)."""
        g_q, g_qd = np.zeros_like(q), np.zeros_like(qd)
        poses, segment, weights = self._poses(q, qd)
        value, grad, _ = penalty(self.scene, poses, self.targets, SCALE, self.cache)
        if value == 0.0:
            return 0.0, g_q, g_qd
        grad = self.weight * grad
        p5, a, b = weights
        np.add.at(g_q, segment, grad * (1 - p5)[:, None])
        np.add.at(g_q, segment + 1, grad * p5[:, None])
        if self.durations is not None:
            np.add.at(g_qd, segment, grad * a[:, None])
            np.add.at(g_qd, segment + 1, grad * b[:, None])
        return self.weight * value, g_q, g_qd

    def poses(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The (N, n) poses penalised for the chain (k, n), in the path's order (which
        :func:`~excite.collision.distance.penalty` bounds each pose from its neighbours
        in): each segment's start (an inner point, s = 0; not the first rest point), then
        its path at the shares."""
        return self._poses(q, qd)[0]

    def _poses(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The poses, the segment each starts (a point: the segment it starts), and the
        weights P5(s), u_f a(s), u_f b(s) of q_b - q_a, q̇_a and q̇_b in it."""
        k = len(q)
        grid = np.r_[0.0, self.shares]  # a segment's start (its point), then the shares
        segment = np.repeat(np.arange(k - 1), len(grid))[1:]  # not the first rest point
        share = np.tile(grid, k - 1)[1:]
        qa, qb = q[segment], q[segment + 1]
        p5 = share**3 * (10 + share * (-15 + 6 * share))
        poses = qa + (qb - qa) * p5[:, None]
        a = b = np.zeros_like(share)
        if self.durations is not None:
            duration = np.asarray(self.durations, dtype=float)[segment]
            a = duration * share * (1 + share**2 * (-6 + share * (8 - 3 * share)))
            b = duration * share**3 * (-4 + share * (7 - 3 * share))
            poses = poses + qd[segment] * a[:, None] + qd[segment + 1] * b[:, None]
        return poses, segment, (p5, a, b)

"""The optimisation problem of section 4: its variables, points and cost.

Find r+1 points (q, q̇) within the joint limits that make the observation matrix W
(eq. 9, shared points of eq. 23a) well conditioned and well scaled, minimising
f = λ1 Cond(W) + λ2 S(W) (eq. 18, :mod:`excite.model.criteria`). :func:`build_problem`
builds it; :func:`excite.experiment.excitation.optimize_excitation` solves it.

Variables (section 4.2). Each point k has one variable per velocity and one per
position of the joints that affect W:

* q̇ = q̇_M sin(x), so |q̇| <= q̇_M;
* q = lo + (hi - lo) sin²(x), with [lo, hi] the position range shrunk on both sides by
  the stopping distance q̇² / (2 q̈_M) (capped at ``MARGIN_CAP`` = 45 % of the range).
  The quintics of section 5 have zero acceleration at every point, so a point closer
  to a limit than that, with its velocity towards it, overshoots it whatever the
  segment duration; the margin keeps every optimised point usable by the interpolation
  whichever way its velocity points: the kinetic energy is even in q̇, so
  h(q, -q̇) = h(q, q̇) and the interpolation may reverse the velocity of a point
  without changing W (:func:`excite.experiment.interpolation.orient_velocities`).
  ``margin=False`` gives the paper's plain change of variables.

Joints that have no effect on W (q1 of a robot whose first axis is vertical) are
detected numerically (:func:`inert_joints`) and left out of the variables (eq. 23b);
their positions are drawn uniformly within the (margin-shrunk) range, as in section
6.2 (paper robot, r = 30: the paper's n_d = 155). ``build_problem(leave_inert=False)``
keeps them in the variables: they do not change W but move the robot among obstacles.

Gradient: dW/dx is assembled sparsely, each point moving only the two rows it belongs
to; the per-point derivatives of h come from
:func:`~excite.model.regressor.energy_regressor_jacobians` (exact in q̇ and in the potential
part, central differences for the kinetic part in q).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._checks import as_points, shown
from .._tolerances import INERT_RTOL
from ..errors import OptionError
from ..model import criteria
from ..model._sampling import random_states
from ..model.base import BaseParameters, base_parameters
from ..model.limits import Limits
from ..model.observation import base_rows, in_base, observation_matrix, shared_differences
from ..model.regressor import energy_regressor_jacobians
from ..model.robot import Robot
from .avoidance import Avoidance
from .feasibility import duration_penalty, overshoot_penalty
from .precision import NoiseModel, expected_error, momentum, noise_model

#: A penalty term on the chain of points: (q, q̇, limits) -> (value, ∂/∂q, ∂/∂q̇).
_Term = Callable[[np.ndarray, np.ndarray, Limits], tuple[float, np.ndarray, np.ndarray]]

__all__ = ["CRITERIA", "MARGIN_CAP", "ExcitationProblem", "build_problem", "inert_joints"]

#: The criteria of section 4: the paper's condition measures (eq. 14-16, 21-22), and
#: ``"noise"``, the expected relative error of the energy model's least squares under
#: a log's noise (:mod:`excite.experiment.precision`).
CRITERIA = (*criteria.CRITERIA, "noise")

#: The stopping margin never takes more than this share of a range.
MARGIN_CAP = 0.45

#: States at which inert_joints tests each joint.
_INERT_STATES = 20


def inert_joints(robot: Robot, base: BaseParameters, *, seed: int = 0) -> tuple[int, ...]:
    """Indices of the joints whose position has no effect on the energy rows h (hence
    on W).

    Numerically: at 20 random states, h (base columns) changes by less than
    ``INERT_RTOL`` (1e-10) of its size when the joint's position moves by a random
    amount within its range.
    """
    rng = np.random.default_rng(seed)
    limits = robot.limits
    q, qd = random_states(limits, _INERT_STATES, rng)
    h = base_rows(robot, base, q, qd)
    scale = np.abs(h).max()
    out = []
    for j in range(robot.n):
        moved = q.copy()
        moved[:, j] = rng.uniform(limits.q_min[j], limits.q_max[j], size=_INERT_STATES)
        change = np.abs(base_rows(robot, base, moved, qd) - h).max()
        if change <= INERT_RTOL * scale:
            out.append(j)
    return tuple(out)


@dataclass(frozen=True, eq=False)
class ExcitationProblem:
    """The optimisation problem of section 4, built by :func:`build_problem`.

    Attributes
    ----------
    robot, base
        The robot (its limits are the constraints, eq. 20) and its base parameters.
    rows
        r, the number of rows of W (r+1 points).
    criterion
        ``"frobenius"``, ``"svd"``, ``"qr"`` or ``"noise"``.
    weights
        (λ1, λ2) of eq. (18); with ``"noise"``, f = λ1 ε + λ2 S.
    noise
        With the criterion ``"noise"``, the noise it designs for
        (:func:`~excite.experiment.precision.noise_model`); else None.
    free
        Indices of the joints whose positions are variables.
    inert
        Indices of the joints left out (no effect on W).
    inert_fraction
        (r+1, len(inert)) fixed values u in [0, 1): the inert joints sit at
        lo + (hi - lo) u.
    margin
        Whether positions keep the stopping distance q̇²/(2 q̈_M) from both limits.
    overshoot_weight, signs, overshoot_limits, overshoot_band
        With a positive weight μ and the (r+1,) signs the point velocities will be
        interpolated with, the cost is f + μ P, P the overshoot of the quintics of
        section 5 beyond ``overshoot_limits`` (default the robot's) moved inwards by
        ``overshoot_band`` of each range (:func:`~excite.experiment.feasibility.overshoot_penalty`,
        with the rest points when given); 0 (default) leaves the paper's f.
    duration_weight, max_duration
        With a positive weight ν, the cost also has ν D, D the squared relative excess of
        the path's time-optimal duration over ``max_duration``
        (:func:`~excite.experiment.feasibility.duration_penalty`).
    avoidance, held
        Penalties on the points or the path: μ C of collisions
        (:class:`~excite.experiment.avoidance.Avoidance`) or None; terms on the path with
        its durations held, each with its weight (:class:`~excite.experiment.effort.TorqueLimit`,
        :class:`~excite.experiment.held.PathLimits`).
    rest
        None (the paper's problem: W has r rows between the r+1 points), or the (2, n)
        positions of the rest points a trajectory starts and ends at (section 6.2),
        at zero velocity: W then also has the rows from the first rest point to point
        0 and from point r to the last rest point, (r+2, b), the matrix an
        identification from the whole trajectory gets. They may lie outside this
        problem's limits (a retry optimises within shrunk ones); interpolation checks
        them against the robot's.
    """

    robot: Robot
    base: BaseParameters
    rows: int
    criterion: str
    weights: tuple[float, float]
    free: tuple[int, ...]
    inert: tuple[int, ...]
    inert_fraction: np.ndarray
    margin: bool
    rest: np.ndarray | None = None
    overshoot_weight: float = 0.0
    signs: np.ndarray | None = None
    overshoot_limits: Limits | None = None
    overshoot_band: float = 0.0
    duration_weight: float = 0.0
    max_duration: float | None = None
    noise: NoiseModel | None = None
    avoidance: Avoidance | None = None
    held: tuple[_Term, ...] = ()
    _rest_rows: np.ndarray | None = field(init=False, repr=False, default=None)
    _beta: np.ndarray | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        if self.criterion == "noise":
            if self.noise is None:
                raise OptionError("noise: the criterion 'noise' needs a NoiseModel",
                                  argument="noise")  # fmt: skip
            object.__setattr__(self, "_beta", self.base.values(self.robot))
        if self.rest is not None:
            rest = np.array(self.rest, dtype=float)
            rest.setflags(write=False)
            rows = base_rows(self.robot, self.base, rest, np.zeros_like(rest))
            object.__setattr__(self, "rest", rest)
            object.__setattr__(self, "_rest_rows", rows)

    @property
    def n_points(self) -> int:
        """r + 1."""
        return self.rows + 1

    @property
    def n_d(self) -> int:
        """Number of variables: (r+1)(n_free + n) (eq. 23a/23b)."""
        return self.n_points * (len(self.free) + self.robot.n)

    # -- variables -> points --------------------------------------------------------
    def _split(self, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float).reshape(self.n_points, len(self.free) + self.robot.n)
        return x[:, : len(self.free)], x[:, len(self.free) :]

    def _bounds(self, qd: np.ndarray) -> tuple[np.ndarray, ...]:
        """lo, hi and their derivatives with respect to q̇ (stopping margin)."""
        limits = self.robot.limits
        lo = np.broadcast_to(limits.q_min, qd.shape).copy()
        hi = np.broadcast_to(limits.q_max, qd.shape).copy()
        dlo = np.zeros_like(qd)
        dhi = np.zeros_like(qd)
        if self.margin:
            cap = MARGIN_CAP * limits.q_range
            stop = qd**2 / (2.0 * limits.qdd_max)
            dstop = qd / limits.qdd_max
            capped = stop >= cap
            stop = np.where(capped, cap, stop)
            dstop = np.where(capped, 0.0, dstop)
            hi, dhi = hi - stop, -dstop
            lo, dlo = lo + stop, dstop
        return lo, hi, dlo, dhi

    def points(self, x: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """The (r+1, n) positions and velocities of the variables x (section 4.2)."""
        xq, xqd = self._split(x)
        qd = self.robot.limits.qd_max * np.sin(xqd)
        lo, hi, _, _ = self._bounds(qd)
        q = np.empty_like(qd)
        free, inert = list(self.free), list(self.inert)
        q[:, free] = lo[:, free] + (hi - lo)[:, free] * np.sin(xq) ** 2
        q[:, inert] = lo[:, inert] + (hi - lo)[:, inert] * self.inert_fraction
        return q, qd

    def variables(self, q: ArrayLike, qd: ArrayLike, inside: float = 0.0) -> np.ndarray:
        """Variables x that give these points (inverse of :meth:`points` on free joints;
        velocities are clipped to ±q̇_M and positions into the margin-shrunk ranges);
        ``inside`` (rad) keeps each variable that far from where sin or sin² is
        stationary, so that a point at a bound can move (its gradient vanishes there)."""
        qd = np.asarray(qd, dtype=float)
        xqd = np.arcsin(np.clip(qd / self.robot.limits.qd_max, -1.0, 1.0))
        lo, hi, _, _ = self._bounds(self.robot.limits.qd_max * np.sin(xqd))
        free = list(self.free)
        fraction = (np.asarray(q, dtype=float)[:, free] - lo[:, free]) / (hi - lo)[:, free]
        xq = np.arcsin(np.sqrt(np.clip(fraction, 0.0, 1.0)))
        edge = np.pi / 2 - inside
        return np.hstack([np.clip(xq, inside, edge), np.clip(xqd, -edge, edge)]).ravel()

    def initial(self, rng: np.random.Generator) -> np.ndarray:
        """Normal random variables, as the paper initialises them (section 4.3)."""
        return rng.normal(size=self.n_d)

    def with_rest(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The points with the rest points (zero velocity) at both ends, if any."""
        if self.rest is None:
            return q, qd
        zero = np.zeros((1, self.robot.n))
        return (np.vstack([self.rest[:1], q, self.rest[1:]]), np.vstack([zero, qd, zero]))

    # -- cost -------------------------------------------------------------------------
    def matrix(self, x: ArrayLike) -> np.ndarray:
        """W at the variables x: (r, b), or (r+2, b) with the rest rows."""
        return observation_matrix(self.robot, self.base, *self.with_rest(*self.points(x)))

    def cost(self, x: ArrayLike, *, smooth: bool = False, w: np.ndarray | None = None,
             penalty: float | None = None) -> float:  # fmt: skip
        """f = λ1 Cond(W) + λ2 S(W) (eq. 18; λ1 ε + λ2 S with ``"noise"``), plus the
        weighted penalties on the path when set; ``smooth`` uses the smooth S_τ; ``w``
        and ``penalty``, W and the penalties at x when already computed."""
        w = self.matrix(x) if w is None else w
        l1, l2 = self.weights
        if self.criterion == "noise":
            value = l1 * self._expected_error(*self.points(x), w)[0] if l1 else 0.0
            if l2:
                value += criteria.cost(w, "svd", (0.0, l2), smooth=smooth)
        else:
            value = criteria.cost(w, self.criterion, self.weights, smooth=smooth)
        if self.penalised:
            value += self.penalties(x)[0] if penalty is None else penalty
        return value

    def _expected_error(
        self, q: np.ndarray, qd: np.ndarray, w: np.ndarray
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """ε at the points (W given) and its gradient in W and in the points' q and q̇:
        Σ's row variances from the velocities at both ends of each row, its point
        variances from the momenta (:mod:`excite.experiment.precision`; the rest points have no
        velocity and no momentum)."""
        noise, beta = self.noise, self._beta
        assert noise is not None and beta is not None
        p, dp_dq, mass = momentum(self.robot, q, qd)
        qd_all = self.with_rest(q, qd)[1]
        p_all = self.with_rest(q, p)[1]
        torque = noise.window / noise.rate * noise.torque**2
        ends = torque * qd_all**2
        row_variance = 0.5 * (ends[:-1] + ends[1:]).sum(axis=1)
        speed = noise.velocity**2
        point_variance = (speed * p_all**2).sum(axis=1)
        value, g_w, g_rows, g_points = expected_error(w, beta, row_variance, point_variance)
        g_ends = np.zeros(len(qd_all))
        g_ends[:-1] += 0.5 * g_rows
        g_ends[1:] += 0.5 * g_rows
        g_qd = (g_ends[:, None] * 2.0 * torque * qd_all)[self._own]
        g_p = g_points[self._own, None] * 2.0 * speed * p  # ∂ε/∂p at the optimised points
        g_qd = g_qd + np.einsum("ki,kij->kj", g_p, mass)
        g_q = np.einsum("ki,kij->kj", g_p, dp_dq)
        return value, g_w, g_q, g_qd

    @property
    def _own(self) -> slice:
        """The optimised points among the points with the rest points."""
        return slice(None) if self.rest is None else slice(1, -1)

    @property
    def penalised(self) -> bool:
        """Whether the cost includes a penalty on the path of section 5."""
        return bool(self.overshoot_weight or self.duration_weight or self.avoidance or self.held)

    def penalties(self, x: ArrayLike) -> tuple[float, np.ndarray, np.ndarray]:
        """μ P + ν D (+ μ C, μ T) at x, with its gradient in the points' q and q̇ (r+1, n)."""

        def weighted(
            q: np.ndarray, qd: np.ndarray, limits: Limits
        ) -> tuple[float, np.ndarray, np.ndarray]:
            value, g_q, g_qd = 0.0, np.zeros_like(q), np.zeros_like(qd)
            terms: tuple[tuple[float, _Term | None], ...] = (
                (self.overshoot_weight, self._overshoot_term),
                (self.duration_weight if self.max_duration is not None else 0.0,
                 self._duration_term),
                (1.0, self.avoidance),  # μ C and the held terms carry their weights
                *((1.0, term) for term in self.held),
            )  # fmt: skip
            for weight, term in terms:
                if weight and term is not None:
                    t, t_q, t_qd = term(q, qd, limits)
                    value, g_q, g_qd = value + weight * t, g_q + weight * t_q, g_qd + weight * t_qd
            return value, g_q, g_qd

        return self._on_path(x, weighted)

    def overshoot(self, x: ArrayLike) -> tuple[float, np.ndarray, np.ndarray]:
        """P at x and its gradient with respect to the points' q and q̇, (r+1, n) each."""
        return self._on_path(x, self._overshoot_term)

    def _overshoot_term(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        return overshoot_penalty(q, qd, limits, band=self.overshoot_band)

    def _duration_term(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        assert self.max_duration is not None
        value, _, g_q, g_qd = duration_penalty(q, qd, limits, self.max_duration)
        return value, g_q, g_qd

    def _on_path(self, x: ArrayLike, term: _Term) -> tuple[float, np.ndarray, np.ndarray]:
        """A penalty on the chain the points will be interpolated as (oriented by
        ``signs``, rest points added), with its gradient brought back to the points."""
        q, qd = self.points(x)
        signs = np.ones(len(q)) if self.signs is None else self.signs
        limits = self.robot.limits if self.overshoot_limits is None else self.overshoot_limits
        value, g_q, g_qd = term(*self.with_rest(q, signs[:, None] * qd), limits)
        if self.rest is not None:
            g_q, g_qd = g_q[1:-1], g_qd[1:-1]
        return value, g_q, signs[:, None] * g_qd

    def cost_and_gradient(self, x: ArrayLike) -> tuple[float, np.ndarray]:
        """f (with the smooth S_τ) and its exact gradient with respect to x."""
        value, grad, _, _ = self.cost_gradient_matrix(x)
        return value, grad

    def cost_gradient_matrix(self, x: ArrayLike) -> tuple[float, np.ndarray, np.ndarray, float]:
        """f, its gradient with respect to x, W and the penalties in f (to reuse them)."""
        q, qd = self.points(x)
        if energy := self.criterion == "noise" or any(self.weights):
            h, dh_dq, dh_dqd = self._rows_and_jacobians(q, qd)
        else:  # f has no energy term: W's rows alone (the record's Cond), not their Jacobians
            h = base_rows(self.robot, self.base, q, qd)
        rest = self._rest_rows
        rows = h if rest is None else np.vstack([rest[:1], h, rest[1:]])
        w = shared_differences(rows)
        extra_q: np.ndarray | float = 0.0
        extra_qd: np.ndarray | float = 0.0
        if self.criterion == "noise":
            l1, l2 = self.weights
            value, g_w = criteria.cost_and_gradient(w, "svd", (0.0, l2)) if l2 else (0.0, 0.0 * w)
            if l1:
                error, e_w, e_q, e_qd = self._expected_error(q, qd, w)  # points once
                value, g_w = value + l1 * error, g_w + l1 * e_w
                extra_q, extra_qd = l1 * e_q, l1 * e_qd
        else:
            value, g_w = criteria.cost_and_gradient(w, self.criterion, self.weights)
        g_q, g_qd = np.zeros_like(q), np.zeros_like(qd)
        if energy:
            g_rows = np.zeros_like(rows)
            g_rows[1:] += g_w
            g_rows[:-1] -= g_w
            g_h = g_rows[self._own]  # the rest points are fixed
            g_q = np.einsum("kb,kbj->kj", g_h, dh_dq) + extra_q
            g_qd = np.einsum("kb,kbj->kj", g_h, dh_dqd) + extra_qd
        penalty = 0.0
        if self.penalised:
            penalty, p_q, p_qd = self.penalties(x)
            value += penalty
            g_q = g_q + p_q
            g_qd = g_qd + p_qd

        xq, xqd = self._split(x)
        limits = self.robot.limits
        lo, hi, dlo, dhi = self._bounds(qd)
        free = list(self.free)
        s2 = np.zeros_like(qd)
        s2[:, free] = np.sin(xq) ** 2
        s2[:, list(self.inert)] = self.inert_fraction  # W does not see them, P does
        # q = lo + (hi - lo) s2 depends on q̇ through the margin
        g_qd_total = g_qd + g_q * (dlo + (dhi - dlo) * s2)
        g_xqd = g_qd_total * limits.qd_max * np.cos(xqd)
        g_xq = g_q[:, free] * (hi - lo)[:, free] * np.sin(2.0 * xq)
        return value, np.hstack([g_xq, g_xqd]).ravel(), w, penalty

    def _rows_and_jacobians(
        self, q: np.ndarray, qd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """h (N, b) and its derivatives (N, b, n) in q and q̇, along the free joints
        only in q (the inert ones have no effect on h)."""
        h, dh_dq, dh_dqd = energy_regressor_jacobians(self.robot, q, qd, free=list(self.free))
        return (
            in_base(self.base, h),
            in_base(self.base, dh_dq).transpose(0, 2, 1),
            in_base(self.base, dh_dqd).transpose(0, 2, 1),
        )


def build_problem(
    robot: Robot,
    rows: int,
    *,
    base: BaseParameters | None = None,
    criterion: str = "frobenius",
    weights: Sequence[float] = (1.0, 0.0),
    margin: bool = True,
    seed: int = 0,
    rest: ArrayLike | None = None,
    noise: NoiseModel | None = None,
    leave_inert: bool = True,
) -> ExcitationProblem:
    """Build the problem of section 4 (see
    :func:`~excite.experiment.excitation.optimize_excitation` for the arguments)."""
    if base is None:
        base = base_parameters(robot)
    if isinstance(rows, bool) or not isinstance(rows, (int, np.integer)) or rows < base.count:
        raise OptionError(
            f"rows: expected an integer r >= b = {base.count} (W must have at least as many "
            f"rows as base parameters), got {shown(rows)}",
            argument="rows",
        )
    if criterion not in CRITERIA:
        raise OptionError(f"criterion: unknown {criterion!r}; accepted: {CRITERIA}",
                          argument="criterion")  # fmt: skip
    if noise is not None and not isinstance(noise, NoiseModel):
        raise OptionError(f"noise: expected a NoiseModel (excite.experiment.precision.noise_"
                          f"model), got {type(noise).__name__}",
                          argument="noise")  # fmt: skip
    if noise is not None and criterion != "noise":
        raise OptionError(f"noise: only the criterion 'noise' uses it, not {criterion!r}",
                          argument="noise")  # fmt: skip
    if criterion == "noise" and noise is None:
        noise = noise_model(robot, seed=seed)
    if noise is not None and noise.torque.shape != (robot.n,):
        raise OptionError(f"noise: made for {noise.torque.size} joints, the robot has "
                          f"{robot.n}", argument="noise")  # fmt: skip
    try:
        l1, l2 = (float(v) for v in weights)
    except (TypeError, ValueError):
        raise OptionError(
            f"weights: expected two numbers (λ1, λ2), got {weights!r}", argument="weights"
        ) from None
    if not (l1 >= 0 and l2 >= 0 and l1 + l2 > 0):
        raise OptionError(f"weights: expected λ1, λ2 >= 0, not both zero, got {weights!r}",
                          argument="weights")  # fmt: skip
    robot.limits.require_finite("qd_max", *(("qdd_max",) if margin else ()))
    ends = None
    if rest is not None:
        ends, _ = as_points(rest, robot.n, "rest", columns=robot.joint_names)
        if ends.shape != (2, robot.n):
            raise OptionError(
                f"rest: expected the 2 rest positions (start, end), shape (2, {robot.n}), "
                f"got {np.shape(rest)}",
                argument="rest",
            )
    inert = inert_joints(robot, base, seed=seed) if leave_inert else ()
    free = tuple(j for j in range(robot.n) if j not in inert)
    rng = np.random.default_rng([seed, 1])
    fraction = rng.uniform(size=(int(rows) + 1, len(inert)))
    fraction.setflags(write=False)
    return ExcitationProblem(
        robot=robot,
        base=base,
        rows=int(rows),
        criterion=criterion,
        weights=(l1, l2),
        free=free,
        inert=inert,
        inert_fraction=fraction,
        margin=bool(margin),
        rest=ends,
        noise=noise,
    )

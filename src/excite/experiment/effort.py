"""Torque limits held by the optimisation: the torque rounds of a design.

A design whose path needs more torque than ``tau_max`` used to be run slower as a whole
(:func:`~excite.experiment.feasibility.torque_factor`: velocities / k, durations × k),
which costs excitation: the kinetic-energy rows of W scale as 1/k² (issue 10 measured
Cond 117 in its test). :func:`within_torques` first moves the points instead: warm-started
L-BFGS rounds of

    f + μ T + μ L (+ μ_C C),

T the torque penalty along the quintics with their durations held
(:class:`TorqueLimit`), L their excess over the position,
velocity and acceleration limits (:class:`~excite.experiment.held.PathLimits`) and, with
collision constraints, C the collision penalty on the same quintics (as the repair rounds
of :func:`~excite.experiment.safety.clear_path`). The durations stay held after the round
(:func:`~excite.experiment.held.held_chain`: the path optimised is the path run, slowed
by one factor when its velocities or accelerations need it), and it is checked: the round
is kept when its path stays within the position limits and clear (the dense check), and
when its identification W, slowed as far as its own torques still need (factor k at the
first check), is better conditioned than the kept one's, slowed likewise (Cond, the
record's yardstick, whatever the criterion): so the rounds do not excite less than slowing
alone, up to the further slowing the design's own checks may still add (a peak between
samples). Each round starts from the chain as it is (its oriented velocities, after any
collision slowing) and optimises the paper's f of the design's problem (no earlier
stage's penalty) plus the penalties. What is left over is slowed as before, so the torque
limits hold at every sample by construction.

Measured (paper robot, r = 20, seed 1, ``tau_max`` 0.8 of the unconstrained design's
peaks; Cond of the identification W, duration, design seconds on this 2-core machine):
slowing alone, Cond 32.01 and 50.7 s long, in 2.8 s; with the torque rounds, Cond 14.79
and 33.9 s long, in 4.0 s (unconstrained: 14.14, 33.9 s, 1.6 s). Re-timing the path after
each round instead (time-optimal again) gave Cond 16.91 in 17.8 s, and 12.75, 11.72 and
10.92 against 12.03, 9.54 and 11.03 held, on seeds 4, 5 and 6: the re-timed path is not
the one whose torques were optimised. The overshoot penalty of the design's penalty rounds
(which solves the time-optimal durations at every evaluation) is not needed: the held
path's positions are penalised directly.

Torque limits inside the optimisation: the penalty on the torques along the path.

The torque penalty, :class:`TorqueLimit`, is a term of
:class:`~excite.experiment.problem.ExcitationProblem` (as the collision penalty
:class:`~excite.experiment.avoidance.Avoidance` is): μ T with

    T = Σ_samples Σ_j max(0, |τ_j| / τ_M,j - (1 - band))²

over the joints with a finite ``tau_max``, τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (+ Ia q̈, the
rotor inertias) by Pinocchio's RNEA at fixed shares s of every segment of the chain of
quintics of section 5 (eq. 28), with their durations u_f held (the states of
:func:`~excite.experiment.held.held_states`, linear in the points). The gradient is exact:
``computeRNEADerivatives`` gives ∂τ/∂q, ∂τ/∂q̇ and ∂τ/∂q̈ = M (+ Ia), and the chain rule
through the held quintics (:func:`~excite.experiment.held.to_points`) brings it to the
points. The durations held, T is smooth in
the points; :func:`~excite.experiment.design.exciting_trajectory` re-times the path
after each round and checks it at ``TORQUE_RATE``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._tolerances import LIMIT_RTOL
from ..collision.clearance import Clearance
from ..collision.scene import Scene
from ..model.limits import Limits
from ..model.robot import Robot
from .dynamic import chain_measure, criterion_terms, objective
from .excitation import ExcitationResult, solve
from .feasibility import PENALTY_BAND, torque_factor
from .held import HeldStates, PathLimits, held_chain, held_states, to_points
from .interpolation import with_rest_points
from .safety import (
    FIRST_WEIGHT,
    PATH_SHARES,
    chain_path,
    check_trajectory,
    path_targets,
)

__all__ = [
    "HELD_WEIGHT",
    "TORQUE_SHARES",
    "TORQUE_WEIGHTS",
    "TorqueLimit",
    "held_round",
    "within_torques",
]

#: Shares of every segment where the torque rounds penalise the torques (0: the point;
#: the peaks between them are what the slowing afterwards catches).
TORQUE_SHARES = tuple(float(s) for s in np.linspace(0.0, 1.0, 25)[:-1])
#: μ of the torque rounds, relative to f, one round each (T is a squared share of the
#: limit: μ = 1e2 f prices a 10 % excess like the whole of f).
TORQUE_WEIGHTS = (1e2, 1e3, 1e4)
#: Iterations of each torque round.
TORQUE_ITERATIONS = 300


def within_torques(
    robot: Robot,
    scene: Scene | None,
    result: ExcitationResult,
    chain: tuple[np.ndarray, ...],
    clear: Clearance | None,
    start: ArrayLike | None,
    end: ArrayLike | None,
    say: Callable[[str], None],
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], Clearance | None, int]:
    """Bring the path of a design within the torque limits by moving its points (the
    module's docstring), as far as :data:`TORQUE_WEIGHTS` rounds go.

    Parameters
    ----------
    robot
        The robot, with its own limits.
    scene
        With collision constraints, the scene the path must stay clear in; else None.
    result, chain, clear
        The design: its points, its chain (points with the rest points, velocities,
        durations, coefficients) and, with a scene, its clearance.
    start, end
        The rest points.
    say
        Where progress is told.

    Returns
    -------
    The result, chain and clearance kept (the given ones when no round is kept) and the
    rounds run.
    """
    factor = torque_factor(robot, chain_path(robot, chain))
    rounds = 0
    original = result.problem
    cond = chain_measure(original, chain, factor) if factor > 1 else 0.0
    # the design's f alone (no penalty of an earlier stage), on the chain's own velocities
    # as they are run (oriented, and after a collision slowing no longer the result's)
    for weight in TORQUE_WEIGHTS:
        if factor == 1.0:
            break
        say(f"{robot.name}: the torques need the path {factor:.4g}x slower; moving its points "
            f"(mu = {weight:g} f)")  # fmt: skip
        rounds += 1
        problem = dataclasses.replace(objective(original, chain[2]), signs=None)
        x0 = problem.variables(chain[0][1:-1], chain[1][1:-1])
        f = problem.cost(x0)
        avoidance = None
        if original.avoidance is not None and scene is not None:
            avoidance = dataclasses.replace(
                original.avoidance, weight=FIRST_WEIGHT, shares=PATH_SHARES,
                durations=chain[2], targets=path_targets(scene),
            )  # fmt: skip
        torques = TorqueLimit(robot=robot, durations=chain[2], weight=weight * f,
                              shares=TORQUE_SHARES, band=PENALTY_BAND)  # fmt: skip
        limits = PathLimits(limits=robot.limits, durations=chain[2], weight=weight * f,
                            shares=PATH_SHARES, band=PENALTY_BAND)  # fmt: skip
        rounded = dataclasses.replace(problem, held=(*problem.held, torques, limits),
                                      avoidance=avoidance)  # fmt: skip
        candidate = solve(rounded, [x0], seed=result.seed, maxiter=TORQUE_ITERATIONS)
        p, v = with_rest_points(robot, candidate.q, candidate.qd, start, end)
        moved = held_chain(robot, p, v, chain[2])
        if moved is None:
            say(f"{robot.name}: the torque round leaves the position limits")
            continue
        path = chain_path(robot, moved)
        moved_factor = torque_factor(robot, path)
        moved_cond = chain_measure(original, moved, moved_factor)
        if moved_cond >= cond:
            say(f"{robot.name}: the torque round excites less ({moved_cond:.4g} slowed "
                f"{moved_factor:.4g}x, against {cond:.4g})")  # fmt: skip
            continue
        moved_clear = None if scene is None else check_trajectory(scene, path)
        if moved_clear is not None and not moved_clear.ok:
            say(f"{robot.name}: the torque round's path is not clear ({moved_clear.summary()})")
            continue
        result = dataclasses.replace(candidate, problem=original)
        chain, clear, factor, cond = moved, moved_clear, moved_factor, moved_cond
    return result, chain, clear, rounds


#: The limit penalty's weight in a dynamic design's held round, relative to its f, and the
#: round's iterations. The penalty's hinge is what the line search trips on: on the Panda's
#: design at 60 s (r = b, seed 0) the round takes 1.78 evaluations an iteration at 1e2
#: (most second ones a step back) and 1.08 without the penalty. Measured at 60 s against
#: the median of five random draws (``python -m excite.benchmarks dynamic``; paper robot,
#: UR5, UR10, xArm7, Panda): 1e2 gives 0.39 / 0.41 / 0.39 / 0.39 / 0.29x, 1e1 0.41 / 0.41 /
#: 0.43 / 0.32 / 0.22x in 0.8-1.0x the time; the UR5 0.37x at 5, 0.34x at 3 and 0.61x at 1,
#: where the round's path leaves the position limits and is refused. On
#: the peer benchmark's UR10 (collision constraints on) 1e1 gives 0.39 / 0.58 / 0.44x the
#: peer's error per √s against 0.62 / 0.68 / 0.54x at 1e2. 1000 iterations in place of
#: 300 (at 1e2) lowered the xArm7's error from 0.39x to 0.28x and the Panda's from 0.29x
#: to 0.20x for 0.9-1.9x the design's time (README, "The gradient's floor"): not kept.
HELD_WEIGHT, HELD_ITERATIONS = 1e1, 300


def held_round(
    robot: Robot,
    scene: Scene | None,
    result: ExcitationResult,
    chain: tuple[np.ndarray, ...],
    start: ArrayLike | None,
    end: ArrayLike | None,
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], int]:
    """A design for the dynamic model, once more on the path with its durations held.

    The first optimisation moves the points on their time-optimal path, whose durations
    have cusps where the active limit switches; at a budget, segments sit at their limits
    and L-BFGS's line search stalls there (UR5 at 60 s: 58 iterations, and restarts move
    nothing). With the chain's durations held the criterion is smooth in the points: one
    round of f + μ L (the limits on the held path, :class:`~excite.experiment.held.
    PathLimits`, μ = :data:`HELD_WEIGHT` f; with collision constraints their penalty on
    the same path), the durations kept after it (:func:`~excite.experiment.held.held_chain`,
    slowed when it must be). Kept when its positions stay within the limits, it lasts no
    longer than the budget (or the chain) and the criterion of the path run is lower.
    Returns the result, the chain and the rounds run (0 for an energy design)."""
    problem = result.problem
    if not criterion_terms(problem):
        return result, chain, 0
    durations = chain[2]
    criterion = dataclasses.replace(objective(problem, durations), signs=None)  # as run
    x0 = problem.variables(chain[0][1:-1], chain[1][1:-1])
    weight = HELD_WEIGHT * criterion.cost(x0)
    avoidance = None
    if problem.avoidance is not None and scene is not None:
        avoidance = dataclasses.replace(problem.avoidance, weight=FIRST_WEIGHT,
                                        shares=PATH_SHARES, durations=durations,
                                        targets=path_targets(scene))  # fmt: skip
    limits = PathLimits(limits=robot.limits, durations=durations, weight=weight,
                        shares=PATH_SHARES, band=PENALTY_BAND)  # fmt: skip
    rounded = dataclasses.replace(criterion, held=(*criterion.held, limits), avoidance=avoidance)
    moved = solve(rounded, [x0], seed=result.seed, maxiter=HELD_ITERATIONS)
    p, v = with_rest_points(robot, moved.q, moved.qd, start, end)
    candidate = held_chain(robot, p, v, durations)
    longest = max(float(durations.sum()), problem.max_duration or np.inf) * (1 + LIMIT_RTOL)
    if (candidate is None or float(candidate[2].sum()) > longest
            or chain_measure(problem, candidate) >= chain_measure(problem, chain)):  # fmt: skip
        return result, chain, 1
    return dataclasses.replace(moved, problem=problem), candidate, 1


@dataclass(frozen=True, eq=False)
class TorqueLimit:
    """The torque penalty μ T (see the module's docstring).

    Attributes
    ----------
    robot
        The robot whose ``tau_max`` is kept (its finite entries).
    durations
        (k-1,) the durations u_f (s) held for the chain's k-1 segments, positive (section
        5 refuses two equal points at rest in a row).
    weight
        μ.
    shares
        Shares s in [0, 1) of every segment where the torques are penalised (0: the
        segment's first point).
    band
        T starts at (1 - band) τ_M: a quadratic penalty's minimiser lands a little
        beyond where it starts.
    """

    robot: Robot
    durations: np.ndarray
    weight: float
    shares: tuple[float, ...]
    band: float

    def __call__(
        self, q: np.ndarray, qd: np.ndarray, limits: Limits
    ) -> tuple[float, np.ndarray, np.ndarray]:
        """μ T for the chain (k, n) of points and velocities, with ∂/∂q and ∂/∂q̇
        (``limits``, of the penalty terms' signature, unused: the robot's own
        ``tau_max`` is kept)."""
        tau, states = self._samples(q, qd)
        bound = self.robot.limits.tau_max
        finite = np.isfinite(bound)
        ratio = np.zeros_like(tau)
        ratio[:, finite] = np.abs(tau[:, finite]) / bound[finite]
        excess = np.maximum(ratio - (1.0 - self.band), 0.0)
        value = float(np.sum(excess**2))
        if value == 0.0:
            return 0.0, np.zeros_like(q), np.zeros_like(qd)
        # ∂T/∂τ, then through the RNEA derivatives at the samples that exceed
        g_tau = np.zeros_like(tau)
        g_tau[:, finite] = 2.0 * excess[:, finite] * np.sign(tau[:, finite]) / bound[finite]
        model, data = self.robot.model, self.robot.model.createData()
        pos, vel, acc = states.q, states.qd, states.qdd
        configurations = self.robot.configuration(pos)
        g_pos, g_vel, g_acc = (np.zeros_like(pos) for _ in range(3))
        rotor = self.robot.rotor_inertias
        for i in np.flatnonzero(excess.any(axis=1)):
            d_q, d_v, d_a = pin.computeRNEADerivatives(
                model, data, configurations[i], vel[i], acc[i]
            )
            mass = np.triu(d_a) + np.triu(d_a, 1).T + np.diag(rotor)
            g_pos[i], g_vel[i], g_acc[i] = g_tau[i] @ d_q, g_tau[i] @ d_v, g_tau[i] @ mass
        g_q, g_qd = to_points(states, g_pos, g_vel, g_acc, len(q))
        return self.weight * value, self.weight * g_q, self.weight * g_qd

    def samples(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, ...]:
        """The torques (N, n) penalised for the chain (k, n), and the states (q, q̇, q̈)
        (N, n) each where they are evaluated: each segment at the shares, in order."""
        tau, states = self._samples(q, qd)
        return tau, states.q, states.qd, states.qdd

    def _samples(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, HeldStates]:
        states = held_states(q, qd, self.durations, self.shares)
        return self.robot.inverse_dynamics(states.q, states.qd, states.qdd), states

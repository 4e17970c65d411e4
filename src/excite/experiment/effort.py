"""Torque limits held by the optimisation: the torque rounds of a design.

A design whose path needs more torque than ``tau_max`` used to be run slower as a whole
(:func:`~excite.experiment.feasibility.torque_factor`: velocities / k, durations × k),
which costs excitation: the kinetic-energy rows of W scale as 1/k² (issue 10 measured
Cond 117 in its test). :func:`within_torques` first moves the points instead: warm-started
L-BFGS rounds of

    f + μ T + μ L (+ μ_C C),

T the torque penalty along the quintics with their durations held
(:class:`~excite.experiment.torques.TorqueLimit`), L their excess over the position,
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
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..collision.clearance import Clearance
from ..collision.scene import Scene
from ..model.robot import Robot
from .excitation import ExcitationResult, solve
from .feasibility import PENALTY_BAND, torque_factor
from .held import PathLimits, held_chain
from .interpolation import with_rest_points
from .safety import (
    FIRST_WEIGHT,
    PATH_SHARES,
    chain_path,
    check_trajectory,
    path_targets,
)
from .torque_criterion import chain_measure, objective
from .torques import TorqueLimit

__all__ = ["TORQUE_SHARES", "TORQUE_WEIGHTS", "within_torques"]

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

"""Designs clear of collisions: the scene, the checks and the repair rounds of a design.

:func:`~excite.experiment.design.exciting_trajectory` keeps its trajectory at least the
clearance away from the robot itself, the floor and the obstacles, as it keeps the
limits:

1. the rest points must already be clear (else a CollisionError naming the pair);
2. the first optimisation (section 4) carries the collision penalty on the points and on
   the chords between them at :data:`SHARES` of every segment
   (:class:`~excite.experiment.avoidance.Avoidance`, weight :data:`FIRST_WEIGHT`);
3. the path of section 5 is checked densely (:func:`excite.collision.clearance.check_path`,
   with its bound between checks); while it is not proven clear, repair rounds penalise the
   quintics themselves and their limits, their durations held and kept (:func:`clear_path`),
   and the slowing of unsafe segments down to their chords is the last resort; the
   record's Cond is that of the final points;
4. a design still not clear is refused (CollisionError naming the pair, the time and the
   distance).

Hull targets: each pair's hull requirement
(:attr:`~excite.collision.scene.Scene.hull_required`) plus :data:`TARGET_MARGIN`, which
covers the few tenths of a millimetre a quadratic penalty leaves short and some of what a
chord sags between its shares; the check then proves the path where it keeps 2δ more
(δ ≤ :data:`excite.collision.clearance.DELTA`) and refines it elsewhere. A pair held at
its rest distance is targeted at no more than its rest distance.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..collision.clearance import Clearance, check_pose
from ..collision.distance import DistanceCache
from ..collision.obstacles import Environment
from ..collision.scene import Scene, build_scene
from ..errors import CollisionError
from ..model.robot import Robot
from ..motion.trajectory import Trajectory
from .avoidance import Avoidance
from .dynamic import chain_signs, objective
from .excitation import ExcitationResult, solve
from .feasibility import PENALTY_BAND
from .held import PathLimits, held_chain
from .interpolation import (
    leaving,
    make_trajectory,
    segments,
    with_rest_points,
)

__all__ = [
    "FIRST_WEIGHT",
    "PATH_SHARES",
    "SHARES",
    "TARGET_MARGIN",
    "chain_path",
    "check_trajectory",
    "clear_path",
    "clearer",
    "collision_line",
    "first_avoidance",
    "instants_of",
    "near_rest",
    "path_targets",
    "prepare",
    "seed_of",
]

#: μ of the collision penalty in the first optimisation (C counts 1 per cm
#: short; 10 was measured too weak: the excitation pulled points across a sphere, double
#: pendulum r = 12).
FIRST_WEIGHT = 1000.0
#: Shares of every segment where the first optimisation penalises the chord, and where
#: the repair rounds penalise the quintic (24: a chord of 8 shares missed a 4 cm sphere
#: between two of them, double pendulum, r = 12, and let a 3-DOF UR5 put points on both
#: sides of a 5 cm wall, r = 15, whose chords then crossed it).
SHARES = tuple(float(s) for s in np.linspace(0.0, 1.0, 26)[1:-1])
PATH_SHARES = SHARES
#: The hull targets' margin beyond what the check must prove (m): 2 δ + 3 mm (13 mm) was
#: measured too much, for a UR5 standing upright holds its upper arm 2.9 cm above the
#: table (its hull), under the 3.3 cm target, so no start about the rest pose was clear.
TARGET_MARGIN = 0.005


def prepare(robot: Robot, environment: Environment, rest: np.ndarray) -> Scene | None:
    """The scene, with both rest points (2, n) checked clear (CollisionError)."""
    scene = build_scene(robot, environment, rest)
    if scene is not None:
        for label, pose in zip(("the start pose", "the end pose"), rest, strict=True):
            check_pose(scene, pose, label)
    return scene


def targets(scene: Scene) -> np.ndarray:
    """The hull distance each pair aims at (module docstring)."""
    held = scene.hull_required < scene.required
    aim = scene.hull_required + TARGET_MARGIN
    return np.where(held, np.minimum(aim, scene.rest_hulls), aim)


def path_targets(scene: Scene) -> np.ndarray:
    """The hull distance each pair aims at in the rounds on the path itself:
    :data:`PATH_MARGIN` beyond :func:`targets`, but no farther than :data:`REST_SLACK`
    short of what the rest poses keep."""
    aim = targets(scene)
    return np.minimum(aim + PATH_MARGIN, np.maximum(aim, scene.rest_hulls - REST_SLACK))


def first_avoidance(scene: Scene) -> Avoidance:
    """The penalty of the first optimisation: the points and the path at SHARES."""
    return Avoidance(scene=scene, targets=targets(scene), weight=FIRST_WEIGHT, shares=SHARES)


def near_rest(
    robot: Robot, rest: np.ndarray, rows: int, seed: int, avoidance: Avoidance
) -> tuple[np.ndarray, ...]:
    """The first start of a design with collisions: r+1 points about the start pose
    ``rest[0]``, clear with their chords (those from ``rest[0]`` and to ``rest[1]``
    included), seeded; their velocities a tenth of the velocity limits.

    The points are the start pose plus normal steps of a tenth of each joint's range
    (within the limits), all scaled by 2^-m, m = 0, 1, ... up to :data:`START_HALVINGS`:
    the first scale whose points and chords keep their targets (``avoidance`` is zero)
    wins, else the smallest.

    The free space can be cut in pieces (a UR5's shoulder over ±2π is clear of the table
    on [-π, 0] and again on [π, 2π]; a joint swinging past an obstacle), and a chord
    between points in two pieces crosses what separates them: the penalty cannot move a
    point across it. Random starts over the whole range were measured stuck there (double
    pendulum beside a sphere, r = 12: C = 252 at the optimum), and so were points about
    the rest pose at the full scale, some already past the sphere (C = 11 after the
    rounds of :func:`clearer`); starting clear in the rest pose's piece, the points spread
    from there."""
    rng = np.random.default_rng([seed, 18])
    limits = robot.limits
    steps = 0.1 * limits.q_range * rng.standard_normal((rows + 1, robot.n))
    qd = 0.1 * limits.qd_max * rng.standard_normal((rows + 1, robot.n))
    low, high = limits.q_min + 0.01 * limits.q_range, limits.q_max - 0.01 * limits.q_range
    ends = np.zeros((1, robot.n))
    for halving in range(START_HALVINGS + 1):
        q = np.clip(rest[0] + 2.0**-halving * steps, low, high)
        chain = np.vstack([rest[0], q, rest[1]])
        if avoidance(chain, np.vstack([ends, qd, ends]), limits)[0] == 0.0:
            break
    return q, qd


#: How many times :func:`near_rest` may halve its points' spread about the rest pose.
START_HALVINGS = 8


def check_trajectory(scene: Scene, trajectory: Trajectory) -> Clearance:
    """The dense check of a trajectory (:meth:`Trajectory.clearance_in`)."""
    return trajectory.clearance_in(scene)


def instants_of(trajectory: Trajectory, times: tuple[float, ...]) -> tuple[tuple[int, float], ...]:
    """``(segment, share)`` of each time on the trajectory's chain of segments."""
    t = np.asarray(times, dtype=float)
    segment = np.clip(np.searchsorted(trajectory.times, t, side="right") - 1, 0,
                      trajectory.segments - 1)  # fmt: skip
    share = (t - trajectory.times[segment]) / trajectory.durations[segment]
    return tuple((int(i), float(s)) for i, s in zip(segment, np.clip(share, 0, 1), strict=True))


def seed_of(options: dict[str, Any]) -> int:
    """The seed for the start about the rest pose (a bad one: 0, and optimize_excitation
    refuses it)."""
    seed = options.get("seed", 0)
    return seed if isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0 else 0


def clearer(result: ExcitationResult) -> tuple[ExcitationResult, int]:
    """While the first optimisation's points or chords fall short of their hull
    targets (a quadratic penalty leaves some shortfall), warm-started rounds with the
    penalty's weight multiplied by CHORD_WEIGHT_STEP each (chords are smooth in the
    points: no durations). Returns the result and the rounds run."""
    problem = result.problem
    avoidance = problem.avoidance
    assert avoidance is not None
    rounds = 0
    while rounds < CHORD_ROUNDS:
        q, qd = problem.with_rest(result.q, result.qd)
        if avoidance(q, qd, problem.robot.limits)[0] == 0.0:
            break
        rounds += 1
        avoidance = dataclasses.replace(avoidance, weight=avoidance.weight * CHORD_WEIGHT_STEP)
        problem = dataclasses.replace(problem, avoidance=avoidance)
        x0 = problem.variables(result.q, result.qd)
        result = solve(problem, [x0], seed=result.seed, maxiter=CHORD_ITERATIONS)
    return result, rounds


#: Rounds that drive the chords' shortfall to zero, the weight's step between them, and
#: the iterations of each (those of a penalty round of the design).
CHORD_ROUNDS, CHORD_WEIGHT_STEP, CHORD_ITERATIONS = 3, 100.0, 300


def clear_path(
    robot: Robot,
    scene: Scene,
    result: ExcitationResult,
    trajectory: tuple[np.ndarray, ...],
    start: ArrayLike | None,
    end: ArrayLike | None,
    say: Callable[[str], None],
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], Clearance, int, bool]:
    """Check the design's path densely and repair it until it is proven clear.

    1. Repair rounds (at most :data:`PATH_ROUNDS`): warm-started from the points, one
       L-BFGS run of f + μ C + μ_L L each, on the path with the durations of the chain as
       it is held, and kept held after the round: the path optimised is the path run, a
       smooth function of the points (:mod:`excite.experiment.held`). C is the collision
       penalty on these quintics at :data:`PATH_SHARES` of every segment
       (:class:`Avoidance` with ``durations``), aiming :data:`PATH_MARGIN` beyond the
       targets (no farther than the rest poses keep); L is their excess over the robot's
       position, velocity and acceleration limits at the same shares
       (:class:`~excite.experiment.held.PathLimits`). μ starts at :data:`FIRST_WEIGHT` and
       grows by :data:`PATH_WEIGHT_STEP` each round, μ_L with it (from
       :data:`PENALTY_WEIGHT` f); after a round beyond the position limits μ stays and μ_L
       alone grows by that step (with the ratio held, every round of a Kinova design left
       joint 3 20-27 % of its range beyond; the third, at 100 μ_L, was clear). The exact
       extrema are checked after a round: a path beyond the position limits is refused;
       one beyond the velocity or acceleration limits is run slower by the smallest factor
       k that brings it within (velocities / k, durations × k: the same poses, so the same
       clearance). The repaired points keep their velocities, so the excitation of the
       kinetic energy. Re-timed after the round instead, the path swung anew (UR5 upright,
       r = 36: 4 rounds of 77 s, none clear, Cond 27.7 by slowing; held, one round of 57 s
       cleared 0.42 m, Cond 5.87; the UR10's 0.75 m, 14.69 against 99.34). When the held
       rounds fall short, as many re-timed rounds follow (:func:`_retimed`, the former
       repair: the overshoot of the re-timed quintics penalised, ``RETIMED_WEIGHT`` f, and
       weighed more in the same way); and when the chords themselves are not clear on the
       dense check (penalised at SHARES only), one round moves the points off them
       (:func:`_off_chords`), for step 2 falls back on them.
    2. Then, while still not clear, the velocities at both ends of each unsafe segment
       are halved (:data:`HALVING_ROUNDS`), then stopped (the path re-timed): a segment
       between points at rest is their chord, which the first optimisation kept clear;
       at the last of :data:`VELOCITY_ROUNDS` every point is stopped.

    A repaired path still not clear is kept only when it falls short by less and its chords
    keep their targets (the first optimisation's penalty is zero): step 2 falls back on them.

    Returns the result whose points the path goes through, the chain (points, velocities,
    durations, coefficients), its clearance, the repair rounds run and whether the chain's
    velocities are no longer the result's (oriented): slowed by step 1's k or step 2.
    Raises a CollisionError when the path is still not clear."""
    clear = check_trajectory(scene, chain_path(robot, trajectory))
    avoidance = result.problem.avoidance
    assert avoidance is not None
    repairs, slowed = 0, False
    for held in (True, False):  # re-timed rounds only when the held ones fall short
        weight, boost = FIRST_WEIGHT, 1.0
        for _ in range(PATH_ROUNDS):
            if clear.ok:
                break
            how = f"{'its durations held' if held else 're-timed after'} (mu = {weight:g}"
            say(f"{robot.name}: {clear.summary()}; repairing the path, {how}, limits x{boost:g})")
            round_ = _along_path if held else _retimed
            repaired = round_(robot, scene, result, trajectory, start, end, weight, boost)
            repairs += 1
            if repaired is None:  # the same μ, the limits weighed more
                say(f"{robot.name}: the repaired path leaves the position limits")
                boost *= PATH_WEIGHT_STEP
                continue
            weight *= PATH_WEIGHT_STEP
            candidate = check_trajectory(scene, chain_path(robot, repaired[1]))
            chords = avoidance(*result.problem.with_rest(repaired[0].q, repaired[0].qd),
                               robot.limits)[0]  # fmt: skip
            if candidate.ok or (_shortfall(candidate) < _shortfall(clear) and chords == 0.0):
                (result, trajectory, slowed), clear = repaired, candidate
    if not clear.ok:  # step 2 falls back on the chords: they must be clear themselves
        chords_clear = check_trajectory(scene, chain_path(robot, _stopped(robot, trajectory)))
        if not chords_clear.ok:
            say(f"{robot.name}: its chords are not clear either ({chords_clear.summary()}); "
                "moving the points off")  # fmt: skip
            result, trajectory, slowed = _off_chords(robot, scene, result, start, end)
            repairs += 1
            clear = check_trajectory(scene, chain_path(robot, trajectory))
    p, v, durations, coefficients = trajectory
    factor = np.ones(len(p))
    rounds = 0
    path = chain_path(robot, trajectory)
    while not clear.ok and rounds < VELOCITY_ROUNDS:
        rounds += 1
        slowed = True
        say(f"{robot.name}: {clear.summary()}; slowing the unsafe segments")
        unsafe = np.unique([i for i, _ in instants_of(path, clear.unsafe)]).astype(int)
        if not len(unsafe):  # found on the meshes only: the segment of the least clearance
            unsafe = np.array([i for i, _ in instants_of(path, (clear.time,))], dtype=int)
        step = 0.5 if rounds <= HALVING_ROUNDS else 0.0
        if rounds == VELOCITY_ROUNDS:  # the last: every point at rest, every segment a chord
            unsafe = np.arange(len(p) - 1)
        factor[unsafe] *= step
        factor[unsafe + 1] *= step
        # a slowed swing that leaves the limits: stop those too (chords never do)
        v, durations, coefficients, stopped = _stop_leaving(
            robot, p, trajectory[1] * factor[:, None]
        )
        factor[stopped] = 0.0
        path = chain_path(robot, (p, v, durations, coefficients))
        clear = check_trajectory(scene, path)
    if not clear.ok:
        raise CollisionError(f"{robot.name}: the design is not clear, even with its unsafe "
                             f"segments along their chords: {clear.summary()}; fewer rows, "
                             "narrower joint ranges (q_min=, q_max=) or fewer obstacles leave "
                             "more room", pair=clear.pair, time=clear.time)  # fmt: skip
    return result, (p, v, durations, coefficients), clear, repairs, slowed


#: The repair rounds' weight step: the check, not the penalty, proves the path (the targets
#: keep TARGET_MARGIN beyond what it must prove), so μ need not grow until no shortfall is
#: left; x100 a round spent the excitation (3-DOF UR5, wall, r = 15: μ = 1e7, Cond 74).
PATH_WEIGHT_STEP = 10.0
#: What the repair rounds aim beyond the first optimisation's targets (m): the path is
#: re-timed after them, its durations time-optimal again, and swings as much farther as
#: they grow (measured short by 2 mm without it, a 3-DOF UR5 before a wall, r = 15).
PATH_MARGIN = 0.01
#: How far short of a rest distance the repair rounds' targets stop (m). At the rest
#: distance, a pair that keeps it whatever its joints do (the UR5's wrist 2 and flange box)
#: sat short by GJK's 1e-9 m at 1350 of 1849 poses: computed with its Jacobians every time
#: (1.26 million pairs in one design, a third of its penalty's time).
REST_SLACK = 0.001
#: Repair rounds on the path itself; slowing rounds after them: the first HALVING_ROUNDS
#: halve the velocities at the ends of unsafe segments, the next stop them (a stopped end
#: changes its other segment too), the last stops every point.
PATH_ROUNDS = 4
HALVING_ROUNDS = 3
VELOCITY_ROUNDS = 8


def chain_path(robot: Robot, chain: tuple[np.ndarray, ...]) -> Trajectory:
    """The trajectory of a chain (points, velocities, durations, coefficients)."""
    p, v, durations, coefficients = chain
    return make_trajectory(robot, p, v, durations, coefficients, None, None)


def _shortfall(clear: Clearance) -> float:
    """How far a clearance falls short of its pair's requirement (m)."""
    return clear.required - clear.distance


def _along_path(
    robot: Robot,
    scene: Scene,
    result: ExcitationResult,
    trajectory: tuple[np.ndarray, ...],
    start: ArrayLike | None,
    end: ArrayLike | None,
    weight: float,
    boost: float = 1.0,
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], bool] | None:
    """One repair round of :func:`clear_path`, from the chain's points and velocities (as
    oriented: the problem's signs dropped, W does not change with a point's sign): the
    repaired result, its chain (the durations held, slowed by k when its velocities or
    accelerations need it) and whether it was slowed; None when it leaves the position
    limits."""
    problem = result.problem
    avoidance = problem.avoidance
    assert avoidance is not None
    # from the chain as it is: its points and oriented (perhaps slowed) velocities
    x0 = problem.variables(trajectory[0][1:-1], trajectory[1][1:-1])
    held = trajectory[2]
    criterion = dataclasses.replace(objective(problem, held), signs=None)  # on this path
    f = criterion.cost(x0)
    repair = dataclasses.replace(
        criterion,
        avoidance=dataclasses.replace(avoidance, weight=weight, shares=PATH_SHARES,
                                      durations=held, targets=path_targets(scene)),
        held=(*criterion.held, PathLimits(limits=robot.limits, durations=held,
                                          weight=PENALTY_WEIGHT * f * weight * boost
                                          / FIRST_WEIGHT,
                                          shares=PATH_SHARES, band=PENALTY_BAND)),
    )  # fmt: skip
    repaired = solve(repair, [x0], seed=result.seed, maxiter=CHORD_ITERATIONS)
    p, v = with_rest_points(robot, repaired.q, repaired.qd, start, end)
    chain = held_chain(robot, p, v, held)
    if chain is None:
        return None
    return dataclasses.replace(repaired, problem=problem), chain, bool(chain[2][0] > held[0])


def _stopped(robot: Robot, chain: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """The chain's points at rest: every segment its chord (time-optimal)."""
    v = np.zeros_like(chain[1])
    durations, coefficients, _, _ = segments(robot, chain[0], v)
    return chain[0], v, durations, coefficients


def _off_chords(
    robot: Robot,
    scene: Scene,
    result: ExcitationResult,
    start: ArrayLike | None,
    end: ArrayLike | None,
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], bool]:
    """When the chords themselves fall short on the dense check (the first optimisation
    penalised them at SHARES only): one round of f + μ C on the chords, aiming at the
    path targets (PATH_MARGIN farther), μ = FIRST_WEIGHT × CHORD_WEIGHT_STEP. Returns the
    result, its time-optimal chain (oriented; the ends of segments that leave the position
    limits stopped) and whether any was stopped."""
    problem = result.problem
    avoidance = problem.avoidance
    assert avoidance is not None
    chords = dataclasses.replace(avoidance, targets=path_targets(scene), durations=None,
                                 shares=SHARES, weight=FIRST_WEIGHT * CHORD_WEIGHT_STEP,
                                 cache=DistanceCache())  # fmt: skip
    x0 = problem.variables(result.q, result.qd, inside=INSIDE)
    moved = solve(dataclasses.replace(objective(problem), avoidance=chords), [x0],
                  seed=result.seed, maxiter=CHORD_ITERATIONS)  # fmt: skip
    signs = chain_signs(robot, problem, moved.q, moved.qd, start, end)
    p, v = with_rest_points(robot, moved.q, signs[:, None] * moved.qd, start, end)
    v, durations, coefficients, stopped = _stop_leaving(robot, p, v)
    chain = (p, v, durations, coefficients)
    return dataclasses.replace(moved, problem=problem), chain, bool(len(stopped))


def _stop_leaving(
    robot: Robot, p: np.ndarray, v: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The time-optimal segments through the points (k, n) with the velocities, the ends
    of those that leave the position limits stopped, again while any does (a stopped end
    changes its other segment too; chords never leave): the velocities, durations,
    coefficients and the indices of the points stopped."""
    v, stopped = v.copy(), np.zeros(len(p), dtype=bool)
    while True:
        durations, coefficients, q_lo, q_hi = segments(robot, p, v)
        over = np.flatnonzero(leaving(robot.limits, q_lo, q_hi))
        if not len(over):
            return v, durations, coefficients, np.flatnonzero(stopped)
        v[over], v[over + 1], stopped[over], stopped[over + 1] = 0.0, 0.0, True, True


def _retimed(
    robot: Robot,
    scene: Scene,
    result: ExcitationResult,
    trajectory: tuple[np.ndarray, ...],
    start: ArrayLike | None,
    end: ArrayLike | None,
    weight: float,
    boost: float = 1.0,
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], bool] | None:
    """A repair round whose path is re-timed after it (time-optimal again, the durations
    held only within the round, the overshoot of the re-timed quintics penalised): the
    repaired result, its chain (oriented as the result's points) and False (its velocities
    are the result's); None when it leaves the position limits."""
    problem = result.problem
    avoidance = problem.avoidance
    assert avoidance is not None
    signs = chain_signs(robot, problem, result.q, result.qd, start, end)
    x0 = problem.variables(result.q, result.qd)
    f = objective(problem).cost(x0)
    repair = dataclasses.replace(
        objective(problem),  # with the budget of a shortened design, if any
        duration_weight=problem.duration_weight, max_duration=problem.max_duration,
        avoidance=dataclasses.replace(avoidance, weight=weight, shares=PATH_SHARES,
                                      durations=trajectory[2], targets=path_targets(scene)),
        signs=signs,
        overshoot_weight=RETIMED_WEIGHT * f * weight * boost / FIRST_WEIGHT,
        overshoot_limits=robot.limits,
        overshoot_band=PENALTY_BAND,
    )  # fmt: skip
    repaired = solve(repair, [x0], seed=result.seed, maxiter=CHORD_ITERATIONS)
    p, v = with_rest_points(robot, repaired.q, signs[:, None] * repaired.qd, start, end)
    durations, coefficients, q_lo, q_hi = segments(robot, p, v)
    if leaving(robot.limits, q_lo, q_hi).any():
        return None
    return dataclasses.replace(repaired, problem=problem), (p, v, durations, coefficients), False


#: The overshoot penalty's weight in the first re-timed round, relative to f.
RETIMED_WEIGHT = 1e2


#: How far (rad) :func:`_off_chords` starts its variables from the stationary points of
#: the parametrisation (problem.variables): the first optimisation leaves many points at
#: a velocity or position bound, where the gradient vanishes, so they could not move.
INSIDE = 0.1
#: The limit penalty's weight in the first held repair round, relative to f; it grows with
#: μ, round after round. Weighed against the collision penalty's instead (1e4 μ: 1 % of a
#: range costs 1 cm short), with the chords penalised beside, the inert joints moved and
#: the variables started INSIDE, the UR5 was designed in 81.2 s with Cond 9.54 and the UR10
#: in 182.4 s with 16.36, against 76.6 s, 5.93 and 76.5 s, 17.44 (r = 2b, seed 0), and the
#: UR5 before a wall was not freed either.
PENALTY_WEIGHT = 1e2


def collision_line(asked: bool, scene: Scene | None, clear: Clearance | None, factor: float) -> str:
    """What the record says about collisions."""
    if not asked:
        return "not checked (collisions=False)"
    if scene is None or clear is None:
        return "not checked: the robot has no collision geometry"
    when = clear.time * factor  # a slower run of the same path: the same poses, later
    return (f"kept {scene.environment.describe()}; least {clear.distance:.4g} m at "
            f"t = {when:.3f} s ({clear.pair[0]} - {clear.pair[1]})")  # fmt: skip

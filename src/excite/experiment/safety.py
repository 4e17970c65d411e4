"""Designs clear of collisions: the scene, the checks and the repair rounds of a design.

:func:`~excite.experiment.design.exciting_trajectory` keeps its trajectory at least the
clearance away from the robot itself, the floor and the obstacles, as it keeps the
limits:

1. the rest points must already be clear (else a CollisionError naming the pair);
2. the first optimisation (section 4) carries the collision penalty on the points and on
   the chords between them at :data:`SHARES` of every segment
   (:class:`~excite.experiment.avoidance.Avoidance`, weight :data:`FIRST_WEIGHT`);
3. the path of section 5 is checked densely (:func:`excite.collision.clearance.check_path`,
   with its bound between checks); while it is not proven clear, the velocities at both
   ends of each unsafe segment are halved (the segments re-timed) for
   :data:`~excite.experiment.design.HALVING_ROUNDS` rounds, then stopped, and at the last
   of :data:`~excite.experiment.design.VELOCITY_ROUNDS` every point is stopped: a segment
   between points at rest is its chord, which step 2 kept clear. The kinetic-energy rows of those
   points lose some excitation: the record's Cond is that of the final points;
4. a design still not clear is refused (CollisionError naming the pair, the time and the
   distance).

Capsule targets: each pair's capsule requirement
(:attr:`~excite.collision.scene.Scene.capsule_required`) plus :data:`TARGET_MARGIN`, which
covers the check's 2δ (δ ≤ :data:`excite.collision.clearance.DELTA`) and the few tenths of a
millimetre a quadratic penalty leaves short; a pair held at its rest distance is targeted
at no more than its rest distance.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..collision.clearance import DELTA, Clearance, check_pose
from ..collision.obstacles import Environment
from ..collision.scene import Scene, build_scene
from ..model.robot import Robot
from ..motion.trajectory import Trajectory
from .avoidance import Avoidance
from .excitation import ExcitationResult, solve

__all__ = [
    "FIRST_WEIGHT",
    "SHARES",
    "TARGET_MARGIN",
    "check_trajectory",
    "clearer",
    "collision_line",
    "first_avoidance",
    "instants_of",
    "near_rest",
    "prepare",
    "seed_of",
]

#: μ of the collision penalty in the first optimisation (C counts 1 per cm
#: short; 10 was measured too weak: the excitation pulled points across a sphere, double
#: pendulum r = 12).
FIRST_WEIGHT = 1000.0
#: Shares of every segment where the first optimisation penalises the chord (24: a
#: chord of 8 shares missed a 4 cm sphere between two of them, double pendulum, r = 12).
SHARES = tuple(float(s) for s in np.linspace(0.0, 1.0, 26)[1:-1])
#: The capsule targets' margin beyond what the check must prove (m).
TARGET_MARGIN = 2 * DELTA + 0.003


def prepare(robot: Robot, environment: Environment, rest: np.ndarray) -> Scene | None:
    """The scene, with both rest points (2, n) checked clear (CollisionError)."""
    scene = build_scene(robot, environment, rest)
    if scene is not None:
        for label, pose in zip(("the start pose", "the end pose"), rest, strict=True):
            check_pose(scene, pose, label)
    return scene


def targets(scene: Scene) -> np.ndarray:
    """The capsule distance each pair aims at (module docstring)."""
    held = scene.capsule_required < scene.required
    aim = scene.capsule_required + TARGET_MARGIN
    return np.where(held, np.minimum(aim, scene.rest_capsules), aim)


def first_avoidance(scene: Scene) -> Avoidance:
    """The penalty of the first optimisation: the points and the path at SHARES."""
    return Avoidance(scene=scene, targets=targets(scene), weight=FIRST_WEIGHT, shares=SHARES)


def near_rest(robot: Robot, rest: np.ndarray, rows: int, seed: int) -> tuple[np.ndarray, ...]:
    """The first start of a design with collisions: r+1 points about the rest pose (a
    tenth of each range, within the limits) at a tenth of the velocity limits, seeded.

    The free space can be cut in pieces (a UR5's shoulder over ±2π is clear of the table
    on [-π, 0] and again on [π, 2π]; a joint swinging past an obstacle), and a chord
    between points in two pieces crosses what separates them: the penalty cannot move a
    point across it. Random starts over the whole range were measured stuck there (double
    pendulum beside a sphere, r = 12: C = 252 at the optimum); starting in the rest pose's
    piece, the points spread from there."""
    rng = np.random.default_rng([seed, 18])
    limits = robot.limits
    q = rest + 0.1 * limits.q_range * rng.standard_normal((rows + 1, robot.n))
    q = np.clip(q, limits.q_min + 0.01 * limits.q_range, limits.q_max - 0.01 * limits.q_range)
    qd = 0.1 * limits.qd_max * rng.standard_normal((rows + 1, robot.n))
    return q, qd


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
    """While the first optimisation's points or chords fall short of their capsule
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


def collision_line(asked: bool, scene: Scene | None, clear: Clearance | None, factor: float) -> str:
    """What the record says about collisions."""
    if not asked:
        return "not checked (collisions=False)"
    if scene is None or clear is None:
        return "not checked: the robot has no collision geometry"
    when = clear.time * factor  # a slower run of the same path: the same poses, later
    return (f"kept {scene.environment.describe()}; least {clear.distance:.4g} m at "
            f"t = {when:.3f} s ({clear.pair[0]} - {clear.pair[1]})")  # fmt: skip

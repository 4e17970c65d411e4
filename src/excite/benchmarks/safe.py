"""``python -m excite.benchmarks safe``: designs that keep clear, beside the same designs
without collision constraints (issue 18's benchmark).

For each robot at r = 2b, seed 0: the design's seconds, duration, the Cond of the energy
model's identification W (rest rows included) and the least clearance over the whole path
on the robot's own collision meshes (:meth:`~excite.motion.trajectory.Trajectory.clearance`,
the dense check with its bound between checks), with ``collisions=True`` (the floor at
z = 0 and a 2 cm clearance) and with ``collisions=False`` in the same run; then a UR5 with
a box wall in front of it. A design that is refused prints its error.

``python -m excite.benchmarks penalty``: the collision penalty of a design's first
optimisation with the :class:`~excite.collision.distance.DistanceCache` an optimisation
keeps, with a fresh one (the neighbours' bounds alone) and with every pair computed, along
random walks of its points.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from ..collision.obstacles import Box, Obstacle
from ..errors import ExciteError
from ..experiment.design import exciting_trajectory
from ..model.base import base_parameters
from ..model.robot import load_robot

__all__ = ["SAFE_ROBOTS", "bench_penalty", "bench_safe"]

#: The UR5 and UR10 rest upright: at q = 0 their wrists lie below the plane of the base.
UPRIGHT = [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]
_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
#: (label, robot, load keywords, design keywords, obstacles)
SAFE_ROBOTS: tuple[tuple[str, str, dict[str, Any], dict[str, Any], tuple[Obstacle, ...]], ...] = (
    ("ur5", "ur5", {"qdd_max": 10.0}, {"start": UPRIGHT, "end": UPRIGHT}, ()),
    ("ur10", "ur10", {"qdd_max": 10.0}, {"start": UPRIGHT, "end": UPRIGHT}, ()),
    ("panda", "panda", {"locked_joints": _FINGERS, "qdd_max": 10.0}, {}, ()),
    ("xarm7", "xarm7", {"qdd_max": 10.0}, {}, ()),
    ("kinova", "kinova", {"qdd_max": 10.0}, {}, ()),
    ("ur5 + wall", "ur5", {"qdd_max": 10.0}, {"start": UPRIGHT, "end": UPRIGHT},
     (Box(center=(0.45, 0.0, 0.4), size=(0.05, 1.2, 0.8), name="wall"),)),
)  # fmt: skip


def bench_safe(robots: tuple[str, ...] | None = None) -> None:
    """The table of the module's docstring (``robots``: labels to run, default all)."""
    print("exciting_trajectory at r = 2b, seed 0, with and without collision constraints "
          "(floor z = 0, clearance 0.02 m); least clearance on the collision meshes over the "
          "whole path (dense check, bound between checks)")  # fmt: skip
    print(f"{'robot':<11} {'collisions':<10} {'r':>4} {'s':>7} {'T s':>7} {'Cond':>7} "
          f"{'least m':>9} {'pair':<34} ok")  # fmt: skip
    for label, name, load, design, obstacles in SAFE_ROBOTS:
        if robots is not None and label not in robots:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(name, **load)
        base = base_parameters(robot)
        rows = 2 * base.count
        for collisions in (True, False):
            started = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    # without collisions the obstacles are only checked, after
                    kept = list(obstacles) if collisions else None
                    traj = exciting_trajectory(robot, rows, base=base, seed=0,
                                               collisions=collisions, obstacles=kept,
                                               **design, model="energy")  # fmt: skip
            except ExciteError as exc:
                print(f"{label:<11} {collisions!s:<10} {rows:>4} "
                      f"{time.perf_counter() - started:>7.1f} refused: {exc}")  # fmt: skip
                continue
            seconds = time.perf_counter() - started
            assert traj.excitation is not None
            least = traj.clearance(robot, obstacles=list(obstacles))
            pair = f"{least.pair[0]} - {least.pair[1]}"
            print(f"{label:<11} {collisions!s:<10} {rows:>4} {seconds:>7.1f} "
                  f"{traj.duration:>7.1f} {traj.excitation.cond:>7.2f} {least.distance:>9.4f} "
                  f"{pair:<34} {'yes' if least.ok else 'NO'}", flush=True)  # fmt: skip


def bench_penalty(evaluations: int = 30) -> None:
    """The collision penalty on a UR5 standing upright, the floor at z = 0: the 949 poses
    of a first optimisation's chain of 37 points (normal about the upright pose with
    σ = 1 rad, and the chords between them at the 24 shares, in the path's order), the
    points moved by normal steps (an optimisation's iterations) ``evaluations`` times. Each
    evaluation with the cache kept from the last one, with a fresh cache (the neighbours'
    bounds alone) and with every pair computed (``distances`` at every pose, then C): the
    median times, the share of the pairs computed with the cache and the fresh one, C's
    largest relative difference from every pair's and its median."""
    from ..collision.distance import DistanceCache, distances, penalty
    from ..collision.obstacles import environment
    from ..experiment.safety import first_avoidance, prepare

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = load_robot("ur5", qdd_max=10.0)
    rest = np.array([UPRIGHT, UPRIGHT])
    scene = prepare(robot, environment(None, 0.0, 0.02), rest)
    assert scene is not None
    avoidance = first_avoidance(scene)
    targets = avoidance.targets
    print(f"collision penalty, UR5 upright, {scene.n_pairs} pairs, 949 poses an evaluation "
          f"(37 points and their chords), {evaluations} evaluations a walk (medians)")  # fmt: skip
    print(f"{'step rad':>8} {'kept ms':>8} {'fresh ms':>9} {'every ms':>9} {'ratio':>6} "
          f"{'computed kept':>13} {'fresh':>6} {'max rel diff':>12} {'C':>9}")  # fmt: skip
    for step in (0.001, 0.01, 0.05):
        rng = np.random.default_rng(0)
        points = np.vstack([UPRIGHT, UPRIGHT + rng.normal(0.0, 1.0, (37, robot.n)), UPRIGHT])
        cache = DistanceCache()
        penalty(scene, avoidance.poses(points, points), targets, 0.01, cache)
        kept, fresh, every, computed, diff, values = [], [], [], [], 0.0, []
        for _ in range(evaluations):
            points[1:-1] += rng.normal(0.0, step, points[1:-1].shape)
            poses = avoidance.poses(points, points)  # chords: the velocities unused
            started = time.perf_counter()
            value, _, lower = penalty(scene, poses, targets, 0.01, cache)
            kept.append(time.perf_counter() - started)
            started = time.perf_counter()
            _, _, alone = penalty(scene, poses, targets, 0.01)
            fresh.append(time.perf_counter() - started)
            started = time.perf_counter()
            short = np.maximum(0.0, targets - distances(scene, robot.configuration(poses))) / 0.01
            reference = float(np.sum(short**2))
            every.append(time.perf_counter() - started)
            computed.append((float(np.mean(lower != targets)), float(np.mean(alone != targets))))
            diff = max(diff, abs(value - reference) / max(abs(reference), 1e-300))
            values.append(reference)
        a, b, c = (float(np.median(t)) for t in (kept, fresh, every))
        shares = np.median(computed, axis=0)
        print(f"{step:>8g} {a * 1e3:>8.2f} {b * 1e3:>9.2f} {c * 1e3:>9.2f} {c / a:>6.2f} "
              f"{shares[0]:>13.3f} {shares[1]:>6.3f} {diff:>12.1e} "
              f"{np.median(values):>9.4g}")  # fmt: skip

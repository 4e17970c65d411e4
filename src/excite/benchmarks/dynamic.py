"""``python -m excite.benchmarks dynamic``: designs for each identification model at equal
duration (issue 19's benchmark).

For each robot, seed 0, r = b points (the fewest the energy model identifies from) and a
budget of :data:`BUDGET` seconds, without collision constraints (as the ``design``
benchmark; their cost is the ``safe`` benchmark's):

* the energy criterion's design (``exciting_trajectory``, shortened to the budget by its
  rounds),
* the dynamic criterion's design (``model="dynamic"``: the budget is a term of its
  optimisation),
* random points (section 6.1) with the same rows within the energy design's limits.

Each is simulated at 1 kHz and identified with both models under 2 % torque noise
(relative to each joint's peak), 20 draws, the median relative error of β reported **at
the budget**: a path of T seconds has its error scaled by √(T / budget), the law of an
experiment repeated or cut (its information grows in proportion to its length), so that a
design that ends up shorter or longer than the budget, or random points that last longer,
are compared at the same length. ``ratio`` is the error against random points' at the
same duration; ``s`` the design's seconds, and ``cost`` the dynamic design's seconds over
the energy design's in the same run.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from ..errors import ExciteWarning
from ..experiment.design import exciting_trajectory
from ..model.base import base_parameters
from ..model.robot import load_robot

__all__ = ["BUDGET", "DYNAMIC_ROBOTS", "bench_dynamic"]

#: The experiment's length every design is compared at (s).
BUDGET = 60.0
_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
#: (robot, load keywords)
DYNAMIC_ROBOTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("gautier_khalil_3r", {}),
    ("ur5", {"qdd_max": 10.0}),
    ("ur10", {"qdd_max": 10.0}),
    ("xarm7", {"qdd_max": 10.0}),
    ("panda", {"locked_joints": _FINGERS, "qdd_max": 10.0}),
)
#: The (noise, model) cases reported.
CASES = ("tau/dynamic", "tau/energy")


def bench_dynamic(robots: tuple[tuple[str, dict[str, Any]], ...] = DYNAMIC_ROBOTS) -> None:
    """The module's docstring: each model's design against random points at equal
    duration."""
    from .run import DESIGN_DRAWS, _errors, _random_trajectory

    print(
        f"designs at r = b, seed 0, for a {BUDGET:g} s budget, against random points with the "
        f"same rows; median relative error of β over {DESIGN_DRAWS} draws of 2 % torque "
        f"noise, scaled to {BUDGET:g} s by sqrt(T / {BUDGET:g}); ratio = design / random"
    )
    print(
        f"{'robot':<18} {'design':<8} {'r':>3} {'s':>6} {'T s':>6} {'Cond':>7} {'tCond':>6} | "
        + " ".join(f"{case:>18}" for case in CASES)
        + f" | {'cost':>5}"
    )
    for name, keywords in robots:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(name, **keywords)
        base = base_parameters(robot)
        truth = base.values(robot)
        rows = base.count
        designs: dict[str, tuple[Any, float]] = {}
        for model in ("energy", "dynamic"):
            started = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExciteWarning)  # Cond, or beyond the budget
                traj = exciting_trajectory(robot, rows, base=base, seed=0, collisions=False,
                                           model=model, max_duration=BUDGET)  # fmt: skip
            designs[model] = (traj, time.perf_counter() - started)
        limits = designs["energy"][0].design_limits
        random = _random_trajectory(robot, rows, limits, seed=0)
        theirs = _at_budget(_errors(robot, base, random, truth), random.duration)
        for model, (traj, seconds) in designs.items():
            ours = _at_budget(_errors(robot, base, traj, truth), traj.duration)
            record = traj.excitation
            cost = seconds / designs["energy"][1]
            print(
                f"{robot.name:<18} {model:<8} {rows:>3} {seconds:>6.1f} {traj.duration:>6.1f} "
                f"{record.cond:>7.3g} {record.torque_cond:>6.3g} | "
                + " ".join(f"{ours[c]:>11.3g} {ours[c] / theirs[c]:>5.2f}x" for c in CASES)
                + f" | {cost:>4.1f}x",
                flush=True,
            )
        print(
            f"{'':<18} {'random':<8} {rows:>3} {'':>6} {random.duration:>6.1f} {'':>7} {'':>6} | "
            + " ".join(f"{theirs[c]:>18.3g}" for c in CASES),
            flush=True,
        )


def _at_budget(errors: dict[str, float], duration: float) -> dict[str, float]:
    """Errors of a path of ``duration`` seconds scaled to the budget (√T law)."""
    return {case: value * float(np.sqrt(duration / BUDGET)) for case, value in errors.items()}

"""``python -m excite.benchmarks dynamic``: designs for each identification model at equal
duration (issue 19's benchmark).

For each robot, seed 0, r = b points (the fewest the energy model identifies from) and a
budget of :data:`BUDGET` seconds, without collision constraints (as the ``design``
benchmark; their cost is the ``safe`` benchmark's):

* the energy criterion's design (``exciting_trajectory``, shortened to the budget by its
  rounds),
* the dynamic criterion's design (``model="dynamic"``: the budget is a term of its
  optimisation),
* random points (section 6.1) with the same rows within the energy design's limits,
  :data:`RANDOM_DRAWS` of them (seeds 0, 1, ...): the baseline is their median error (one
  draw's differs from another's by ~15 %: the UR5's 0.99e-3 and 1.16e-3 at 60 s).

Each is simulated at 1 kHz and identified with both models (``identify``'s defaults)
under 2 % torque noise (relative to each joint's peak), 20 draws, the median relative
error of β reported **at
the budget**: a path of T seconds has its error scaled by √(T / budget), the law of an
experiment repeated or cut (its information grows in proportion to its length), so that a
design that ends up shorter or longer than the budget, or random points that last longer,
are compared at the same length. ``ratio`` is the error against random points' at the
same duration; ``s`` the design's seconds, and ``cost`` the dynamic design's seconds over
the energy design's in the same run.

``python -m excite.benchmarks noise``: what
:func:`~excite.experiment.precision.expected_dynamic_error` predicts for each model's
design of the paper robot and the UR5 at the budget (the UR5 resting upright), against the
RMS error of ``identify``'s defaults over :data:`DESIGN_DRAWS` simulated logs, under 2 %
torque noise and under 1e-4 rad position noise (velocities estimated). The prediction is
that of one log with both noises, whose low-pass cutoff (the last column) the position
noise picks; the torque column's logs, without it, are fit at the noise-free cutoff (the
torque part hardly depends on it).
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from ..errors import ExciteWarning, LimitError
from ..experiment.design import exciting_trajectory
from ..experiment.interpolation import interpolate, orient_velocities
from ..experiment.precision import NoiseModel, expected_dynamic_error
from ..identification.identification import identify
from ..identification.measurements import Measurements, estimate_velocity
from ..identification.simulation import simulate
from ..model.base import base_parameters
from ..model.limits import Limits
from ..model.robot import Robot, load_robot
from ..motion.trajectory import Trajectory
from .studies import random_points

__all__ = ["BUDGET", "DYNAMIC_ROBOTS", "NOISE_ROBOTS", "bench_dynamic", "bench_noise"]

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
#: Noise draws per case, log rate (Hz), torque noise (share of each joint's peak |τ|)
#: and position noise (rad, velocities then estimated from the noisy positions).
DESIGN_DRAWS, DESIGN_RATE, TORQUE_NOISE, POSITION_NOISE = 20, 1000.0, 0.02, 1e-4


def _random_trajectory(robot: Robot, rows: int, limits: Limits, seed: int) -> Trajectory:
    """Random points of section 6.1 within ``limits``, oriented and interpolated; drawn
    again (next seed) until the trajectory stays within the robot's limits."""
    design = robot.with_limits(
        q_min=limits.q_min, q_max=limits.q_max, qd_max=limits.qd_max, qdd_max=limits.qdd_max
    )
    for attempt in range(200):
        q, qd = random_points(design, rows, np.random.default_rng([seed, attempt]))
        signs = orient_velocities(robot, q, qd)
        try:
            return interpolate(robot, q, signs[:, None] * qd)
        except LimitError:
            continue
    raise LimitError(f"{robot.name}: no random trajectory within the limits in 200 draws")


def _noisy_log(clean: Measurements, case: str, draw: int) -> Measurements:
    """One draw of the benchmarks' noise on a noise-free log: ``tau`` on the torques
    (:data:`TORQUE_NOISE` of each joint's peak), ``q`` on the positions
    (:data:`POSITION_NOISE`, the velocities then estimated from them)."""
    if case == "tau":
        return clean.with_noise(tau=TORQUE_NOISE, relative=True, seed=draw)
    noisy = clean.with_noise(q=POSITION_NOISE, seed=draw)
    return Measurements(noisy.t, noisy.q, estimate_velocity(noisy.t, noisy.q), noisy.tau, True)


def _errors(
    robot: Robot,
    base: Any,
    traj: Trajectory,
    truth: np.ndarray,
    cases: tuple[str, ...] = (),
    **options: Any,
) -> dict[str, float]:
    """Median relative error of β over the noise draws, per (noise, model), identified
    with ``identify``'s defaults (joint terms, physically consistent: what a user gets;
    the simulated robot has no friction, so the terms are estimated near zero) or
    ``options``: noise ``tau`` on the torques, ``q`` on the positions (velocities then
    estimated); ``cases`` limits them (all four by default)."""
    clean = simulate(robot, traj, rate=DESIGN_RATE)
    wanted = cases or ("tau/energy", "tau/dynamic", "q/energy", "q/dynamic")
    out: dict[str, list[float]] = {}
    for draw in range(DESIGN_DRAWS):
        logs = {"tau": _noisy_log(clean, "tau", draw)}
        if any(case.startswith("q/") for case in wanted):
            logs["q"] = _noisy_log(clean, "q", draw)
        for case in wanted:
            noise, model = case.split("/")
            windows = traj if model == "energy" else None
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # poorly conditioned random designs
                ident = identify(robot, base, logs[noise], windows, model=model, **options)
            estimate = ident.estimate[: base.count]
            error = np.linalg.norm(estimate - truth) / np.linalg.norm(truth)
            out.setdefault(case, []).append(float(error))
    return {key: float(np.median(values)) for key, values in out.items()}


#: Random trajectories of the baseline (their median error and duration are reported).
RANDOM_DRAWS = 5
#: The (noise, model) cases reported.
CASES = ("tau/dynamic", "tau/energy")


def bench_dynamic(robots: tuple[tuple[str, dict[str, Any]], ...] = DYNAMIC_ROBOTS) -> None:
    """The module's docstring: each model's design against random points at equal
    duration."""
    print(
        f"designs at r = b, seed 0, for a {BUDGET:g} s budget, against random points with the "
        f"same rows; median relative error of β over {DESIGN_DRAWS} draws of 2 % torque "
        f"noise, scaled to {BUDGET:g} s by sqrt(T / {BUDGET:g}); ratio = design / the median "
        f"of {RANDOM_DRAWS} random draws"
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
        randoms = [
            _random_trajectory(robot, rows, limits, seed=seed) for seed in range(RANDOM_DRAWS)
        ]
        each = [_at_budget(_errors(robot, base, r, truth, CASES), r.duration) for r in randoms]
        theirs = {case: float(np.median([e[case] for e in each])) for case in each[0]}
        span = np.median([r.duration for r in randoms])
        for model, (traj, seconds) in designs.items():
            ours = _at_budget(_errors(robot, base, traj, truth, CASES), traj.duration)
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
            f"{'':<18} {'random':<8} {rows:>3} {'':>6} {span:>6.1f} {'':>7} {'':>6} | "
            + " ".join(f"{theirs[c]:>18.3g}" for c in CASES),
            flush=True,
        )


def _at_budget(errors: dict[str, float], duration: float) -> dict[str, float]:
    """Errors of a path of ``duration`` seconds scaled to the budget (√T law)."""
    return {case: value * float(np.sqrt(duration / BUDGET)) for case, value in errors.items()}


#: (robot, load keywords, design keywords) of the noise benchmark.
_UPRIGHT = [0.0, -np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0]
NOISE_ROBOTS: tuple[tuple[str, dict[str, Any], dict[str, Any]], ...] = (
    ("gautier_khalil_3r", {}, {}),
    ("ur5", {"qdd_max": 10.0}, {"start": _UPRIGHT, "end": _UPRIGHT}),
)


def bench_noise(
    robots: tuple[tuple[str, dict[str, Any], dict[str, Any]], ...] = NOISE_ROBOTS,
) -> None:
    """The module's docstring: the dynamic model's expected error against simulation."""
    print(f"expected_dynamic_error against identify's defaults on {DESIGN_DRAWS} simulated "
          f"logs at {DESIGN_RATE:g} Hz (RMS of ||beta^ - beta|| / ||beta||); designs at r = b, "
          f"seed 0, a {BUDGET:g} s budget; noise {TORQUE_NOISE:g} of each joint's peak torque "
          f"(tau) or {POSITION_NOISE:g} rad (q, velocities estimated)")  # fmt: skip
    print(f"{'robot':<18} {'design':<8} {'T s':>6} {'s':>5} | {'tau: expected':>13} "
          f"{'measured':>9} {'ratio':>5} | {'q: expected':>11} {'bias':>8} {'measured':>9} "
          f"{'ratio':>5} {'cutoff':>6}")  # fmt: skip
    for name, load, design in robots:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(name, **load)
        base = base_parameters(robot)
        truth = base.values(robot)
        for model in ("energy", "dynamic"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ExciteWarning)
                traj = exciting_trajectory(robot, base.count, base=base, seed=0, collisions=False,
                                           model=model, max_duration=BUDGET, **design)  # fmt: skip
            clean = simulate(robot, traj, rate=DESIGN_RATE)
            noise = NoiseModel(torque=TORQUE_NOISE * np.abs(clean.torques).max(axis=0),
                               position=np.full(robot.n, POSITION_NOISE), rate=DESIGN_RATE,
                               window=1.0)  # fmt: skip
            started = time.perf_counter()
            expected = expected_dynamic_error(robot, base, traj, noise)
            seconds = time.perf_counter() - started
            measured = {}
            for case in ("tau", "q"):
                squares = []
                for draw in range(DESIGN_DRAWS):
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        log = _noisy_log(clean, case, draw)
                        estimate = identify(robot, base, log).estimate[: base.count]
                    squares.append(float(np.sum((estimate - truth) ** 2)))
                measured[case] = float(np.sqrt(np.mean(squares)) / np.linalg.norm(truth))
            print(f"{robot.name:<18} {model:<8} {traj.duration:>6.1f} {seconds:>5.1f} | "
                  f"{expected.torque:>13.3g} {measured['tau']:>9.3g} "
                  f"{expected.torque / measured['tau']:>5.2f} | {expected.position:>11.3g} "
                  f"{expected.bias:>8.3g} {measured['q']:>9.3g} "
                  f"{expected.position / measured['q']:>5.2f} {expected.cutoff:>6.1f}",
                  flush=True)  # fmt: skip

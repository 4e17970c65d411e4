"""The exciting trajectory: sections 4 and 5 together, with the retry of section 5.2.

:func:`exciting_trajectory` optimises the points (:mod:`excite.experiment.excitation`), orients
their velocities and joins them with time-optimal quintics
(:mod:`excite.experiment.interpolation`); while the positions leave the robot's limits between
points, it optimises again within shrunk limits.
"""

from __future__ import annotations

import dataclasses
import sys
import time
import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import positive
from .._tolerances import LIMIT_RTOL
from ..errors import ExciteWarning, LimitError, OptionError
from ..model.criteria import condition_number, poorly_conditioned, scaling
from ..model.observation import observation_matrix
from ..model.robot import Robot
from ..motion.quintic import coefficients as quintic_coefficients
from ..motion.trajectory import Trajectory
from .excitation import ExcitationResult, optimize_excitation, solve
from .interpolation import (
    check_positions,
    make_trajectory,
    orient_velocities,
    overshoot,
    segments,
    with_rest_points,
)

__all__ = ["FEASIBILITY", "exciting_trajectory"]


def exciting_trajectory(
    robot: Robot,
    rows: int,
    *,
    shrink: float | None = None,
    retries: int = 10,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
    feasibility: str = "shrink",
    max_duration: float | None = None,
    **optimize_options: Any,
) -> Trajectory:
    """Sections 4 and 5 together, with the retry loop of section 5.2.

    The points are optimised (:func:`~excite.experiment.excitation.optimize_excitation`, with
    ``optimize_options``; with several ``starts``, the start of lowest criterion whose
    trajectory stays within the limits is kept, so more starts are never worse in the
    criterion among feasible designs) within the robot's limits, for the W that an identification
    from the whole trajectory gets: the rows to and from the rest points at both ends
    (``start``, ``end``, default :func:`~excite.model.limits.rest_position`) are part of it,
    so the record's Cond is that W's (r + 2 rows). Their velocities are oriented
    (:func:`~excite.experiment.interpolation.orient_velocities`, which leaves W unchanged) and
    interpolated. While some
    joint's positions overshoot its limits, the points are optimised again (from the
    same seeded starts) with that joint's position range (about its middle) multiplied
    by a factor f and its velocity limit by sqrt(f) (distances travelled while the
    velocity reverses grow as q̇²), at most ``retries`` times (section 5.2 shrinks the
    limits; shrinking only the joints that overshoot keeps the others' excitation).
    A retry starts cold, from the same seeded starts: warm-starting it from the previous
    optimum scaled into the shrunk limits was measured worse (seed 0, r = 2b: paper robot
    Cond 6.74 against 6.28, UR5 6.45 against 6.37, Panda 8.35 against 4.18), an
    optimum for the wider limits being a poor start for the narrower ones.
    f is ``shrink`` when given, else h / (h + overshoot) with h half the joint's range,
    clipped to [0.5, 0.9]: one retry usually suffices. The
    trajectory is always checked against the robot's own limits; the limits the points
    were optimised within are recorded as ``design_limits``; the record's ``attempts``
    counts every optimisation run and its ``seconds`` is the wall time of all the work
    (problems built, runs, orientation and checks).

    ``feasibility="penalty"`` first tries to bring an overshooting optimum inside the
    limits without shrinking them: warm-started from it, L-BFGS minimises f + μ P
    (``PENALTY_WEIGHTS``), P the squared overshoot of the quintics beyond the robot's own
    position limits with its exact gradient (:mod:`excite.experiment.feasibility`: envelope theorem
    for the extrema, implicit differentiation of the durations); each round is counted
    in ``attempts``, and the shrinking retry remains the fallback. It is not the default
    because it was measured slower and mostly worse (seed 0, r = 2b, this 2-core
    machine; Cond of the identification W, total seconds): paper robot 9.57 in 11.4 s
    against 6.28 in 1.7 s, UR5 4.00 in 23.1 s against 6.37 in 13.5 s, Panda 7.94 in
    75.5 s (the penalty rounds failed, then the retry) against 4.18 in 24.3 s. Each
    penalised evaluation solves the time-optimal durations again (~8 ms for 32
    segments), which dominates; and at an optimum many point velocities sit at q̇_M,
    where ∂u_f/∂q̇ grows like 1/sqrt(q̇_M - |q̇|) (the duration has a cusp there in the
    variable x of q̇ = q̇_M sin x), so the penalised landscape is badly scaled. In this
    mode the record's criterion (``start_costs``) includes μ P.

    Finite torque limits are enforced along the path (sampled at ``TORQUE_RATE`` Hz
    and at every point): when a peak exceeds ``tau_max``, the same path is run slower by
    the smallest factor k that brings every sample within (velocities / k, durations
    × k; the record's q̇, Cond and S are then those of the slower points).

    With ``progress=True`` (passed on to :func:`~excite.experiment.excitation.optimize_excitation`,
    whose bars follow the iterations), each stage is announced on stderr as it starts:
    the optimisation and its retries, the quintics, the penalty and shortening rounds,
    the torque check.

    ``max_duration`` (seconds, default None: no budget): a design that lasts longer is
    shortened within the limits by warm-started rounds of f + ν D + μ P (D the squared
    relative excess of the time-optimal duration, with its exact gradient by implicit
    differentiation of the durations; P the overshoot), counted in ``attempts``; the
    shortest design within the limits is kept, and an ExciteWarning says so when it
    still lasts longer (fewer rows are the other lever). The trade-off is
    excitation: a shorter design has a larger Cond (the ConditionWarning says when).

    Raises
    ------
    OptionError
        ``max_duration`` not a positive finite number.
    LimitError
        Still overshooting after ``retries`` retries (the overshoot is named), or
        gravity alone exceeding a torque limit on the path.
    """
    if shrink is not None and not (isinstance(shrink, (int, float)) and 0 < shrink < 1):
        raise OptionError(
            f"shrink: expected a number in (0, 1) or None, got {shrink!r}", argument="shrink"
        )
    if max_duration is not None:
        positive(max_duration, "max_duration", "a positive number of seconds or None")
    if not isinstance(feasibility, str) or feasibility not in FEASIBILITY:
        raise OptionError(
            f"feasibility: unknown {feasibility!r}; accepted: {FEASIBILITY}",
            argument="feasibility",
        )
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise OptionError(f"retries: expected an integer >= 0, got {retries!r}", argument="retries")
    for keyword in ("initial", "rest"):
        if keyword in optimize_options:
            raise OptionError(
                "initial, rest: not accepted here (every attempt starts from the seeded "
                "starts; start= and end= set the rest points)",
                argument=keyword,
            )
    limits = robot.limits
    middle = limits.middle
    position_factor = np.ones(robot.n)
    velocity_factor = np.ones(robot.n)
    design = robot
    empty = np.empty((0, robot.n))
    rest = with_rest_points(robot, empty, empty, start, end)[0]  # checked before any work
    started = time.perf_counter()
    attempts = 0
    progress = bool(optimize_options.get("progress", False))
    for retry in range(retries + 1):
        if retry:  # the first run's bars say section 4 (after its arguments are checked)
            shrunk = [name for name, f in zip(robot.joint_names, position_factor, strict=True)
                      if f < 1]  # fmt: skip
            _stage(progress, f"{robot.name}: section 5.2, retry {retry}: optimising again "
                   f"within shrunk limits of {', '.join(shrunk)}")  # fmt: skip
        result = optimize_excitation(design, rows, rest=rest, **optimize_options)
        attempts += 1
        _stage(progress, f"{robot.name}: section 5, time-optimal quintics and the limits")
        result, trajectory = _best_within(robot, result, start, end)
        if trajectory is None and feasibility == "penalty":  # warm-started rounds
            for weight in PENALTY_WEIGHTS:
                _stage(progress, f"{robot.name}: penalty round, μ = {weight:g} f")
                result = _penalised(robot, result, start, end, weight)
                attempts += 1
                trajectory = _within(robot, result, start, end)
                if trajectory is not None:
                    break
        if trajectory is not None and max_duration is not None:
            _stage(progress, f"{robot.name}: shortening the design to {max_duration:g} s")
            result, trajectory, rounds = _shorter(robot, result, trajectory, start, end,
                                                  float(max_duration))  # fmt: skip
            attempts += rounds
        if trajectory is not None:
            p, v, durations, coefficients = trajectory
            record = result.record
            factor = 1.0
            if np.isfinite(robot.limits.tau_max).any():
                _stage(progress, f"{robot.name}: torques along the path at {TORQUE_RATE:g} Hz")
            for _ in range(TORQUE_ROUNDS):  # the peak may lie between the samples: check again
                k = _torque_factor(robot, make_trajectory(robot, p, v, durations, coefficients,
                                                          None, None))  # fmt: skip
                if k == 1.0:
                    break
                # the same path, slower: inertial torques fall as 1/k²
                v, durations, factor = v / k, durations * k, factor * k
                coefficients = quintic_coefficients(p[:-1], p[1:], v[:-1], v[1:], durations)
            if factor > 1:
                w = observation_matrix(robot, result.problem.base, p, v)
                record = dataclasses.replace(
                    record, qd=record.qd / factor, cond=condition_number(w), scaling=scaling(w)
                )
            else:
                w = result.W
            seconds = time.perf_counter() - started  # all work: problems, runs, checks
            record = dataclasses.replace(record, seconds=seconds, attempts=attempts)
            poorly_conditioned(w, result.problem.base.names,
                               f"{robot.name}: the exciting trajectory", stacklevel=3)  # fmt: skip
            return make_trajectory(robot, p, v, durations, coefficients, design.limits, record)
        p, v, durations, coefficients, q_lo, q_hi = _segments(robot, result, start, end)
        over = overshoot(limits, q_lo, q_hi).max(axis=0)
        overshooting = over > LIMIT_RTOL * limits.q_range
        half = 0.5 * limits.q_range
        step = np.clip(half / (half + over), 0.5, 0.9) if shrink is None else shrink
        step = np.where(overshooting, step, 1.0)
        position_factor = position_factor * step
        velocity_factor = velocity_factor * np.sqrt(step)
        half = half * position_factor
        design = robot.with_limits(
            q_min=middle - half, q_max=middle + half, qd_max=limits.qd_max * velocity_factor
        )
    # still overshooting: the LimitError of the last attempt's worst overshoot
    check_positions(limits, q_lo, q_hi)
    raise AssertionError("unreachable: the last attempt overshoots")  # pragma: no cover


def _stage(progress: bool, text: str) -> None:
    """Say what the design does now (with ``progress``: on stderr, between tqdm's bars)."""
    if progress:
        from tqdm.auto import tqdm

        tqdm.write(text, file=sys.stderr)


#: How exciting_trajectory brings the trajectory within the position limits.
FEASIBILITY = ("shrink", "penalty")

#: The penalty rounds after an optimum that overshoots: μ relative to the cost f there,
#: each round warm-started from the previous one (P is a squared share of the range,
#: so μ = 1e3 f prices a 3 % overshoot like the whole of f).
PENALTY_WEIGHTS = (1e2, 1e4)
#: The penalty aims this share of the range inside the position limits (a quadratic
#: penalty's minimiser lands a little beyond its bound).
PENALTY_BAND = 0.01
#: Iterations of each penalty round.
PENALTY_ITERATIONS = 300


def _segments(
    robot: Robot, result: ExcitationResult, start: ArrayLike | None, end: ArrayLike | None
) -> tuple[np.ndarray, ...]:
    """The oriented points with the rest points, and their time-optimal segments."""
    signs = orient_velocities(robot, result.q, result.qd, start=start, end=end)
    p, v = with_rest_points(robot, result.q, signs[:, None] * result.qd, start, end)
    durations, coefficients, q_lo, q_hi = segments(robot, p, v)
    return p, v, durations, coefficients, q_lo, q_hi


def _within(
    robot: Robot, result: ExcitationResult, start: ArrayLike | None, end: ArrayLike | None
) -> tuple[np.ndarray, ...] | None:
    """(points, velocities, durations, coefficients) when the trajectory through the
    result's points stays within the robot's limits, else None."""
    p, v, durations, coefficients, q_lo, q_hi = _segments(robot, result, start, end)
    limits = robot.limits
    if np.any(overshoot(limits, q_lo, q_hi) > LIMIT_RTOL * limits.q_range):
        return None
    return p, v, durations, coefficients


#: Torques are checked along the path at this rate (Hz) and at every point, and the
#: path slowed again at most this many times (a peak may fall between the samples).
TORQUE_RATE = 1000.0
TORQUE_ROUNDS = 5


def _torque_factor(robot: Robot, traj: Trajectory) -> float:
    """The time-scaling factor k >= 1 that brings the peak torques within the finite
    ``tau_max`` (sampled at ``TORQUE_RATE`` and at the points): along the same path run
    k times slower, τ = g + (τ₁ - g) / k², g the gravity torques (velocities scale as
    1/k, accelerations as 1/k², the path and its position extrema do not change).

    Raises
    ------
    LimitError
        Gravity alone exceeds a torque limit somewhere on the path (joint named).
    """
    tau_max = robot.limits.tau_max
    finite = np.isfinite(tau_max)
    if not finite.any():
        return 1.0
    peaks = traj.peak_torques(robot, rate=TORQUE_RATE)
    if np.all(peaks.ratio <= 1 + LIMIT_RTOL):
        return 1.0
    q, qd, qdd = traj.sample(peaks.times)
    tau = robot.inverse_dynamics(q, qd, qdd)[:, finite]
    gravity = robot.inverse_dynamics(q, np.zeros_like(qd), np.zeros_like(qdd))[:, finite]
    bound = tau_max[finite]
    if np.any(np.abs(gravity) > bound):
        sample, joint = (int(i) for i in np.argwhere(np.abs(gravity) > bound)[0])
        name = [n for n, f in zip(robot.joint_names, finite, strict=True) if f][joint]
        raise LimitError(
            f"joint {name!r}: gravity alone needs {abs(gravity[sample, joint]):.4g} N m "
            f"(or N) at t = {peaks.times[sample]:.3f} s, beyond tau_max = {bound[joint]:g}; "
            "no slower run of this path is within the torque limits",
            joint=name,
            value=float(abs(gravity[sample, joint])),
            bound=float(bound[joint]),
        )
    excess = tau - gravity
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(excess > 0, (bound - gravity) / excess, (bound + gravity) / -excess)
    share = np.where(excess == 0, np.inf, share)  # x = 1/k² that keeps each sample within
    x = float(np.min(share))
    return 1.0 if x >= 1 else 1.0 / np.sqrt(x) * (1 + LIMIT_RTOL)


#: Duration rounds when a design lasts longer than max_duration: ν relative to f (D is
#: the squared relative excess, so ν = 1e2 f prices a 10 % excess like the whole of f).
DURATION_WEIGHTS = (1e2, 1e4)


def _shorter(
    robot: Robot,
    result: ExcitationResult,
    trajectory: tuple[np.ndarray, ...],
    start: ArrayLike | None,
    end: ArrayLike | None,
    max_duration: float,
) -> tuple[ExcitationResult, tuple[np.ndarray, ...], int]:
    """Shorten a design within the limits towards ``max_duration``: warm-started
    rounds of f + ν D + μ P (D the duration's excess, P the overshoot, both with exact
    gradients). Returns the shortest design within the limits found (the given one
    if none is shorter) and the rounds run; warns when it still lasts too long."""
    best, best_trajectory, rounds = result, trajectory, 0
    duration = float(trajectory[2].sum())
    for weight in DURATION_WEIGHTS:
        if duration <= max_duration:
            break
        candidate = _penalised(robot, best, start, end, weight, max_duration)
        rounds += 1
        found = _within(robot, candidate, start, end)
        if found is not None and float(found[2].sum()) < duration:
            best, best_trajectory, duration = candidate, found, float(found[2].sum())
    if duration > max_duration * (1 + LIMIT_RTOL):
        warnings.warn(
            f"{robot.name}: the exciting trajectory lasts {duration:.4g} s, beyond "
            f"max_duration = {max_duration:g} s, after {rounds} shortening rounds; fewer rows "
            "shorten it",
            ExciteWarning,
            stacklevel=3,
        )
    return best, best_trajectory, rounds


def _best_within(
    robot: Robot, result: ExcitationResult, start: ArrayLike | None, end: ArrayLike | None
) -> tuple[ExcitationResult, tuple[np.ndarray, ...] | None]:
    """The start of lowest criterion whose trajectory stays within the robot's limits,
    with that trajectory; else the best start and None."""
    for index in np.argsort(result.start_costs, kind="stable"):
        candidate = result.start(int(index))
        trajectory = _within(robot, candidate, start, end)
        if trajectory is not None:
            return candidate, trajectory
    return result, None


def _penalised(
    robot: Robot,
    result: ExcitationResult,
    start: ArrayLike | None,
    end: ArrayLike | None,
    weight: float,
    max_duration: float | None = None,
) -> ExcitationResult:
    """The optimum of f + μ P (+ ν D with ``max_duration``) from ``result``'s points (one
    L-BFGS run): P the overshoot of its quintics beyond the robot's own limits, D the
    excess of their duration, with the orientation they have now; μ = ν = weight × f."""
    problem = result.problem
    x0 = problem.variables(result.q, result.qd)
    scale = weight * problem.cost(x0, w=result.W)  # relative to f alone
    penalised = dataclasses.replace(
        problem,
        overshoot_weight=scale,
        signs=orient_velocities(robot, result.q, result.qd, start=start, end=end),
        overshoot_limits=robot.limits,
        overshoot_band=PENALTY_BAND,
        duration_weight=0.0 if max_duration is None else scale,
        max_duration=max_duration,
    )
    return solve(penalised, [x0], seed=result.seed, maxiter=PENALTY_ITERATIONS)

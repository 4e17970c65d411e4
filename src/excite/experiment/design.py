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
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._checks import positive
from .._tolerances import LIMIT_RTOL
from ..collision.obstacles import CLEARANCE, FLOOR, Obstacle, environment
from ..errors import ExciteWarning, OptionError
from ..model.criteria import (
    POOR_SCALED_CONDITION,
    condition_number,
    poorly_conditioned,
    scaling,
)
from ..model.observation import observation_matrix
from ..model.robot import Robot
from ..motion.quintic import coefficients as quintic_coefficients
from ..motion.trajectory import Trajectory
from .dynamic import at_rate, chain_signs, criterion_terms, first_options, objective
from .effort import held_round, within_torques
from .excitation import ExcitationResult, optimize_excitation, solve
from .feasibility import PENALTY_BAND, TORQUE_RATE, TORQUE_ROUNDS, torque_factor
from .interpolation import (
    check_positions,
    leaving,
    make_trajectory,
    overshoot,
    segments,
    with_rest_points,
)
from .safety import (
    clear_path,
    clearer,
    collision_line,
    first_avoidance,
    near_rest,
    prepare,
    seed_of,
)
from .torque_criterion import MODELS, torque_condition

__all__ = ["FEASIBILITY", "exciting_trajectory"]


def exciting_trajectory(
    robot: Robot,
    rows: int,
    *,
    shrink: float | None = None,
    retries: int = 10,
    start: ArrayLike | None = None,
    end: ArrayLike | None = None,
    feasibility: str | None = None,
    max_duration: float | None = None,
    obstacles: Sequence[Obstacle] | None = None,
    floor: float | None = FLOOR,
    clearance: float = CLEARANCE,
    collisions: bool = True,
    model: str = "dynamic",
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

    ``model``: the identification model the design is for, ``"dynamic"`` (the default, as
    :func:`~excite.identification.identification.identify`'s: the torque criterion along
    the path, the velocities' signs kept; ``max_duration`` is then a term of the first
    optimisation) or ``"energy"`` (the paper's). At a 60 s budget (``python -m
    excite.benchmarks dynamic``) each model's design gives its own model the lowest error:
    the dynamic design 0.22-0.43x random points' error with the dynamic model (identify's
    defaults) on Panda, xArm7, UR5 and UR10 (AVX-512; 0.29-0.47x on two CPUs with the last
    round's limit penalty at 100 f; the energy design 0.67-0.98x), the energy design
    0.04-0.08x with the energy model (two CPUs). ``"both"`` weighs the two criteria, equal
    at the energy optimum it starts from (:func:`~excite.experiment.dynamic.
    dynamic_problem`), for a user who identifies with the torque model and keeps the
    paper's model as a cross-check: energy Cond and the torque model's expected error (seed
    0, AVX-512) 9.10 and 0.0153 on the paper robot (r = 30, 40 s; energy design 6.13,
    0.0204; dynamic 36.70, 0.0095), 7.36 and 0.0109 on a UR5 (r = b, 60 s; energy 16.34,
    0.0163; dynamic 171, 0.0080).
    Either samples the path at ``design_rate`` x :data:`~excite.experiment.dynamic.FIRST_RATE`
    in its first optimisation and at ``design_rate`` in every round after it.

    ``feasibility="penalty"`` first tries to bring an overshooting optimum inside the
    limits without shrinking them: warm-started from it, L-BFGS minimises f + μ P
    (``PENALTY_WEIGHTS``), P the squared overshoot of the quintics beyond the robot's own
    position limits with its exact gradient (:mod:`excite.experiment.feasibility`: envelope
    theorem for the extrema, implicit differentiation of the durations); each round is
    counted in ``attempts``, and the shrinking retry remains the fallback. The default
    (None) is ``"penalty"`` with collision constraints and ``"shrink"`` otherwise: with
    them a retry is a cold first optimisation with the chord penalty, whose result must be
    cleared again, where the penalty rounds start from a clear optimum and keep its
    collision penalty. Measured when chosen (energy, r = 2b, seed 0, Cond and s, against
    shrink): xArm7 6.97 in 102 against 40.49 in 219, Panda 8.03 in 126 against 6.03 in 192,
    Kinova 26.54 in 125 against 17.94 in 107; at 826e0a9 (AVX-512, 100 penalty iterations;
    300 at 4fa69dd gave Panda 3.43 in 41-48, Kinova 18.59 in 33-36, the xArm7 the same):
    xArm7 4.55 in 88 against 3.76 in 52, Panda 4.06 in 29-33 against 4.00 in 32, Kinova
    18.79 in 29-34 against 15.43 in 44; the UR5, UR10 and UR5 before a wall need neither. Without
    collisions it was slower and mostly worse (paper robot 9.57 in 11.4 against 6.28 in 1.7,
    UR5 4.00 in 23.1 against 6.37 in 13.5, Panda 7.94 in 75.5, its penalty rounds failed,
    against 4.18 in 24.3). Each penalised evaluation solves the time-optimal durations again
    (~8 ms for 32 segments; 26 ms for the Panda's 87), which dominates; at an optimum many
    point velocities sit at q̇_M, where ∂u_f/∂q̇ grows like 1/sqrt(q̇_M - |q̇|) (a cusp in x
    of q̇ = q̇_M sin x): the penalised landscape is badly scaled. The record's criterion
    (``start_costs``) then includes μ P.

    Finite torque limits are enforced along the path (sampled at ``TORQUE_RATE`` Hz
    and at every point). When a peak exceeds ``tau_max``, torque rounds first move the
    points (:func:`~excite.experiment.effort.within_torques`: f + μ T, T the torques'
    excess along the quintics with their durations held, exact gradient through
    Pinocchio's RNEA derivatives; with collision constraints, their penalty on the same
    path), each kept only when it stays within the position limits, clear, and excites
    more than slowing alone; then the path is run slower by the smallest factor k that
    brings every sample within (velocities / k, durations × k; the record's q̇, Cond and
    S are then those of the slower points). Measured (paper robot, r = 20, seed 1,
    ``tau_max`` 0.8 of the free design's peaks): Cond 14.79 against 32.01 by slowing
    alone (14.14 free).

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

    **Collisions** (``collisions=True``, the default). The trajectory keeps at least
    ``clearance`` (m, default 0.02) from the robot itself, from the floor (the plane
    z = ``floor`` of the base frame, default 0: the plane the base stands on; None: no
    floor) and from each of ``obstacles`` (:class:`~excite.collision.obstacles.Box`,
    ``Sphere``, ``Cylinder``, in the base frame), at every instant, on the robot's own
    collision meshes; pairs of bodies are those of :attr:`Robot.collision_model
    <excite.model.robot.Robot>` (the base and the first moving bodies may touch the
    floor). How (:mod:`excite.experiment.safety`): the first optimisation penalises the
    distances between convex hulls of the meshes at the points and along the chords
    between them, from a start about the rest pose clear with its chords; the path is
    checked densely with a bound that holds between the checks — between checks each body
    moves at most δ = Σ_j reach_j (|Δq_j| + q̈_M,j h²/8), so two bodies may close by 2δ and
    a body and an obstacle by δ, and a check must find at least clearance + 2δ
    (clearance + δ); tighter, each pair counts only the joints that move one body
    relative to the other (:mod:`excite.collision.clearance`); while it is not proven
    clear, repair rounds move the points with the durations of the path held and kept,
    penalising collisions and the position, velocity and acceleration limits on that very
    path (:func:`~excite.experiment.safety.clear_path`; a uniform slowing brings what is
    left of the velocities and accelerations within, the poses unchanged), and, last, the
    velocities at the ends of the unsafe segments are halved, then stopped (the segment
    is then its chord); the record's Cond is that of the final points.
    The record's ``collisions`` line says what was kept and the least clearance found;
    ``trajectory.environment`` keeps the environment. A robot without collision geometry
    (the paper robot) is designed without these constraints, as the record says (with an
    ExciteWarning when ``obstacles`` or a floor other than the default were asked for).
    ``collisions=False`` designs as excite 0.2 did (for comparison: nothing is kept
    clear). The rest poses must be clear (a CollisionError names the pair): the UR5's and
    UR10's default rest pose (q = 0) holds the wrist below the plane the base stands on,
    so their designs need ``start=``/``end=`` (e.g. upright, (0, -π/2, 0, -π/2, 0, 0)).
    The cost (``python -m excite.benchmarks safe``, this 2-core machine, seed 0, r = 2b,
    q̈ ≤ 10, energy, at 2385729): UR5 standing upright, 40.1 s and Cond 5.96 against 19.8 s
    and Cond 6.03 without (whose path swings the wrist 0.84 m through the table); UR10 42.6 s
    and Cond 10.21 against 52.7 s and 11.84 (its first path swings wrist 1 8.8 cm into
    the floor between clear chords, and one repair round, its durations held, clears it;
    at e615288, re-timed after each round, the repair left the flange 16 cm in and the
    halving that cleared it gave Cond 99.34).

    Raises
    ------
    OptionError
        ``max_duration`` not a positive finite number; ``design_rate`` not a positive
        rate within the noise model's (before any work); an obstacle, floor or clearance
        that is not valid (excite.collision.obstacles.environment), or given with
        ``collisions=False``.
    LimitError
        Still overshooting after ``retries`` retries (the overshoot is named), or
        gravity alone exceeding a torque limit on the path.
    CollisionError
        A rest point closer than the clearance to the floor or an obstacle (the pair
        named), or a design still not clear after the repair rounds.
    """
    if shrink is not None and not (isinstance(shrink, (int, float)) and 0 < shrink < 1):
        raise OptionError(
            f"shrink: expected a number in (0, 1) or None, got {shrink!r}", argument="shrink"
        )
    if max_duration is not None:
        positive(max_duration, "max_duration", "a positive number of seconds or None")
    if feasibility is not None and (not isinstance(feasibility, str)
                                    or feasibility not in FEASIBILITY):  # fmt: skip
        raise OptionError(
            f"feasibility: unknown {feasibility!r}; accepted: {FEASIBILITY}",
            argument="feasibility",
        )
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise OptionError(f"retries: expected an integer >= 0, got {retries!r}", argument="retries")
    if model not in MODELS:  # before any work
        raise OptionError(f"model: unknown {model!r}; accepted: {MODELS}", argument="model")
    first_options(model, optimize_options)  # design_rate checked before any work
    for keyword in ("initial", "rest"):
        if keyword in optimize_options:
            raise OptionError(
                "initial, rest: not accepted here (every attempt starts from the seeded "
                "starts; start= and end= set the rest points)",
                argument=keyword,
            )
    surroundings = environment(obstacles, floor, clearance)
    if not isinstance(collisions, bool):
        raise OptionError(f"collisions: expected True or False, got {collisions!r}",
                          argument="collisions")  # fmt: skip
    if not collisions and (surroundings.obstacles or floor != FLOOR or clearance != CLEARANCE):
        given = [name for name, value, default in (("obstacles", surroundings.obstacles, ()),
                 ("floor", floor, FLOOR), ("clearance", clearance, CLEARANCE))
                 if value != default]  # fmt: skip
        raise OptionError(f"{', '.join(given)}: given with collisions=False, which keeps clear "
                          "of nothing; drop one or the other", argument=given[0])  # fmt: skip
    limits = robot.limits
    middle = limits.middle
    position_factor = np.ones(robot.n)
    velocity_factor = np.ones(robot.n)
    design = robot
    empty = np.empty((0, robot.n))
    rest = with_rest_points(robot, empty, empty, start, end)[0]  # checked before any work
    started = time.perf_counter()
    scene = prepare(robot, surroundings, rest) if collisions else None
    if collisions and scene is None and (surroundings.obstacles or floor != FLOOR):
        warnings.warn(f"{robot.name}: no collision geometry, so the floor and obstacles "
                      "asked for are not kept clear of", ExciteWarning, stacklevel=2)  # fmt: skip
    if feasibility is None:  # see the docstring
        feasibility = "shrink" if scene is None else "penalty"
    if scene is not None:
        avoidance = first_avoidance(scene)
        start_points = near_rest(robot, rest, rows, seed_of(optimize_options), avoidance)
        optimize_options = {**optimize_options, "avoidance": avoidance,
                            "initial": start_points}  # fmt: skip
    attempts = 0
    progress = bool(optimize_options.get("progress", False))
    for retry in range(retries + 1):
        if retry:  # the first run's bars say section 4 (after its arguments are checked)
            shrunk = [name for name, f in zip(robot.joint_names, position_factor, strict=True)
                      if f < 1]  # fmt: skip
            _stage(progress, f"{robot.name}: section 5.2, retry {retry}: optimising again "
                   f"within shrunk limits of {', '.join(shrunk)}")  # fmt: skip
            if scene is not None:  # clear starts within the shrunk limits, not clipped ones
                start_points = near_rest(design, rest, rows, seed_of(optimize_options),
                                         optimize_options["avoidance"])  # fmt: skip
                optimize_options = {**optimize_options, "initial": start_points}
        budget = None if model == "energy" else max_duration  # a term of its optimisation
        first, rate = first_options(model, optimize_options)  # the rounds after it at rate
        result = at_rate(optimize_excitation(design, rows, rest=rest, model=model,
                                             max_duration=budget, **first), rate)  # fmt: skip
        if scene is not None:
            result, rounds = clearer(result)
            attempts += rounds
        attempts += 1
        _stage(progress, f"{robot.name}: section 5, time-optimal quintics and the limits")
        result, trajectory = _best_within(robot, result, start, end)
        if trajectory is None and feasibility == "penalty":  # warm-started rounds
            for weight in PENALTY_WEIGHTS:
                _stage(progress, f"{robot.name}: penalty round, μ = {weight:g} f")
                result = _penalised(robot, result, start, end, weight, PENALTY_ITERATIONS)
                attempts += 1
                trajectory = _within(robot, result, start, end)
                if trajectory is not None:
                    break
        if trajectory is not None and max_duration is not None:
            _stage(progress, f"{robot.name}: shortening the design to {max_duration:g} s")
            result, trajectory, rounds = _shorter(robot, result, trajectory, start, end,
                                                  float(max_duration))  # fmt: skip
            attempts += rounds
        if trajectory is not None and criterion_terms(result.problem):
            _stage(progress, f"{robot.name}: the torque criterion on the path, durations held")
            result, trajectory, rounds = held_round(robot, scene, result, trajectory, start, end)
            attempts += rounds
        clear, slowed = None, False
        if trajectory is not None and scene is not None:
            _stage(progress, f"{robot.name}: collisions along the path ({surroundings.describe()})")
            result, trajectory, clear, repairs, slowed = clear_path(
                robot, scene, result, trajectory, start, end, lambda text: _stage(progress, text)
            )
            attempts += repairs
            if max_duration is not None and trajectory[2].sum() > max_duration * (1 + LIMIT_RTOL):
                warnings.warn(f"{robot.name}: the design lasts {trajectory[2].sum():.4g} s after "
                              f"its collision repair, beyond max_duration = {max_duration:g} s",
                              ExciteWarning, stacklevel=2)  # fmt: skip
        if trajectory is not None and np.isfinite(robot.limits.tau_max).any():
            _stage(progress, f"{robot.name}: torques along the path at {TORQUE_RATE:g} Hz")
            result, trajectory, clear, rounds = within_torques(
                robot, scene, result, trajectory, clear, start, end,
                lambda text: _stage(progress, text),
            )  # fmt: skip
            attempts += rounds
        if trajectory is not None:
            p, v, durations, coefficients = trajectory
            record = result.record
            factor = 1.0
            for _ in range(TORQUE_ROUNDS):  # the peak may lie between the samples: check again
                k = torque_factor(robot, make_trajectory(robot, p, v, durations, coefficients,
                                                          None, None))  # fmt: skip
                if k == 1.0:
                    break
                # the same path, slower: inertial torques fall as 1/k²
                v, durations, factor = v / k, durations * k, factor * k
                coefficients = quintic_coefficients(p[:-1], p[1:], v[:-1], v[1:], durations)
            if factor > 1 or slowed:
                w = observation_matrix(robot, result.problem.base, p, v)
                qd = v[1:-1] if slowed else record.qd / factor
                record = dataclasses.replace(
                    record, qd=qd, cond=condition_number(w), scaling=scaling(w)
                )
            else:
                w = result.W
            base = result.problem.base
            torque_cond, a = torque_condition(robot, base, p, v, durations)
            seconds = time.perf_counter() - started  # all work: problems, runs, checks
            line = collision_line(collisions, scene, clear, factor)
            least = np.inf if clear is None else clear.distance
            record = dataclasses.replace(record, seconds=seconds, attempts=attempts,
                                         collisions=line, clearance=least,
                                         torque_cond=torque_cond)  # fmt: skip
            what = f"{robot.name}: the exciting trajectory"
            if criterion_terms(result.problem):  # the dynamic model's W is the torque regressor
                poorly_conditioned(a, base.names, what, stacklevel=3, scaled=True,
                                   threshold=POOR_SCALED_CONDITION)  # fmt: skip
            else:
                poorly_conditioned(w, base.names, what, stacklevel=3)
            made = make_trajectory(robot, p, v, durations, coefficients, design.limits, record)
            kept = surroundings if scene is not None else None
            return dataclasses.replace(made, environment=kept)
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
#: each round warm-started from the previous one (P is a squared share of the range, so
#: μ = 1e3 f prices a 3 % overshoot like the whole of f), and the iterations of each (300
#: until 826e0a9: see the docstring's figures).
PENALTY_WEIGHTS, PENALTY_ITERATIONS = (1e2, 1e4), 100


def _segments(
    robot: Robot, result: ExcitationResult, start: ArrayLike | None, end: ArrayLike | None
) -> tuple[np.ndarray, ...]:
    """The oriented points with the rest points, and their time-optimal segments."""
    signs = chain_signs(robot, result.problem, result.q, result.qd, start, end)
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
    if leaving(limits, q_lo, q_hi).any():
        return None
    return p, v, durations, coefficients


#: Duration rounds when a design lasts longer than max_duration: ν relative to f (D is the
#: squared relative excess: ν = 1e2 f prices a 10 % excess like the whole of f), and the
#: iterations of each (at 100 the UR10's energy design at 60 s had Cond 144, not 65.9).
DURATION_WEIGHTS, DURATION_ITERATIONS = (1e2, 1e4), 300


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
        candidate = _penalised(robot, best, start, end, weight, DURATION_ITERATIONS, max_duration)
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
    maxiter: int,
    max_duration: float | None = None,
) -> ExcitationResult:
    """The optimum of f + μ P (+ ν D with ``max_duration``) from ``result``'s points (one
    L-BFGS run, ``maxiter`` iterations at most): P the overshoot of its quintics beyond the
    robot's own limits, D the excess of their duration, with the orientation they have now;
    μ = ν = weight × f (the collision penalty of the first optimisation, if any, kept)."""
    problem = result.problem
    x0 = problem.variables(result.q, result.qd)
    scale = weight * objective(problem).cost(x0, w=result.W)  # f
    penalised = dataclasses.replace(
        problem, overshoot_weight=scale, overshoot_limits=robot.limits,
        signs=chain_signs(robot, problem, result.q, result.qd, start, end),
        overshoot_band=PENALTY_BAND, duration_weight=0.0 if max_duration is None else scale,
        max_duration=max_duration, avoidance=problem.avoidance,
    )  # fmt: skip
    return solve(penalised, [x0], seed=result.seed, maxiter=maxiter)

"""Solving the problem of section 4: seeded starts, methods, and the result.

:func:`optimize_excitation` builds the problem (:func:`excite.experiment.problem.build_problem`)
and solves it from one or more seeded starts, serially or on an executor.

Methods:

* ``"lbfgs"`` (default): scipy's L-BFGS-B with the exact gradient
  (:meth:`~excite.experiment.problem.ExcitationProblem.cost_and_gradient`).
* the paper's three methods through scipy.optimize, with finite differences where a
  gradient is needed: ``"nelder-mead"``, ``"bfgs-fd"`` (quasi-Newton), ``"powell"``.
  They minimise f with the true scaling S.

Convergence: L-BFGS-B minimises log f (same minimisers, a better scale for its line
search) and stops when log f changes by less than ``LBFGS_FTOL`` in one iteration, or
when f has improved by less than ``STALL_RTOL`` = 0.1 % over the last ``STALL_WINDOW``
= 50 iterations; Powell at scipy's tolerances (f changes by < 1e-4 over a sweep).

The result always reports the true S and the 2-norm condition, whatever the criterion;
a trajectory keeps its :class:`~excite.motion.record.ExcitationRecord` (no problem).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from .._checks import as_executor, as_points, positive, shown
from .._moved import forward
from .._report import progress_bar
from ..errors import OptionError
from ..identification.terms import as_terms
from ..model.base import BaseParameters
from ..model.criteria import condition_number, scaling
from ..model.robot import Robot
from ..motion.record import ExcitationRecord
from .avoidance import Avoidance
from .dynamic import criterion_name, dynamic_problem, warm_starts
from .precision import NoiseModel
from .problem import ExcitationProblem, build_problem
from .torque_criterion import DESIGN_RATE, MODELS

__all__ = ["METHODS", "ExcitationResult", "optimize_excitation", "solve"]

#: Optimisation methods: the fast default first, then the paper's three.
METHODS = ("lbfgs", "nelder-mead", "bfgs-fd", "powell")
_SCIPY_METHOD = {"lbfgs": "L-BFGS-B", "nelder-mead": "Nelder-Mead", "bfgs-fd": "BFGS",
                 "powell": "Powell"}  # fmt: skip

#: Convergence: L-BFGS-B stops when log f changes by less than this (relative) ...
LBFGS_FTOL = 1e-6
#: ... or when f has improved by less than STALL_RTOL (relative) over the last
#: STALL_WINDOW iterations: the long tail of tiny L-BFGS steps changes Cond by < 0.1 %.
STALL_WINDOW = 50
STALL_RTOL = 1e-3
#: Powell stops when f changes by less than this (relative), scipy's default.
POWELL_FTOL = 1e-4


@dataclass(frozen=True, eq=False)
class ExcitationResult:
    """Optimised points (section 4) and their checks.

    Attributes
    ----------
    q, qd
        (r+1, n) positions and velocities of the points.
    cond
        The 2-norm condition of W (eq. 16), whatever the criterion.
    scaling
        S of eq. (19).
    W
        The observation matrix at the points: (r, b), or (r+2, b) with the rest rows.
    history
        (iteration, cost, cond) rows of the best start, the first at the initial point.
    seconds
        Wall time of the whole optimisation (all starts).
    method, criterion
        As given.
    n_d
        Number of variables.
    inert_joints
        Names of the joints left out of the variables (no effect on W).
    start_conds, start_costs
        The final 2-norm condition and cost f of each start, in seed order.
    seed, starts
        The seed and the number of seeded starts.
    problem
        The problem that was solved (with its robot and Pinocchio model); a trajectory
        keeps :attr:`record` instead.
    """

    q: np.ndarray
    qd: np.ndarray
    cond: float
    scaling: float
    W: np.ndarray
    history: np.ndarray
    seconds: float
    method: str
    criterion: str
    n_d: int
    inert_joints: tuple[str, ...]
    start_conds: tuple[float, ...]
    start_costs: tuple[float, ...]
    problem: ExcitationProblem = field(repr=False)
    seed: int = 0
    starts: int = 1
    outcomes: tuple[tuple[np.ndarray, np.ndarray], ...] = field(default=(), repr=False)

    def start(self, index: int) -> ExcitationResult:
        """The result as if start ``index`` (seed order) had been the best: its points,
        W, figures and history; the per-start figures stay those of all starts."""
        if not 0 <= index < len(self.outcomes):
            raise OptionError(
                f"index: expected a start in [0, {len(self.outcomes)}), got {shown(index)}",
                argument="index",
            )
        x, history = self.outcomes[index]
        q, qd = self.problem.points(x)
        w = self.problem.matrix(x)
        for array in (q, qd, w):
            array.setflags(write=False)
        return dataclasses.replace(
            self, q=q, qd=qd, W=w, cond=condition_number(w), scaling=scaling(w), history=history
        )

    @property
    def rows(self) -> int:
        """r, the number of rows between the r+1 optimised points (W has two more with
        the rest rows)."""
        return self.problem.rows

    @property
    def rest_rows(self) -> bool:
        """Whether W includes the rows to and from the rest points."""
        return self.problem.rest is not None

    @property
    def record(self) -> ExcitationRecord:
        """What a trajectory keeps: points and figures (no W, history or problem)."""
        names = [item.name for item in dataclasses.fields(ExcitationRecord)]
        values = {
            name: getattr(self, name)
            for name in names
            if name not in ("weights", "attempts", "collisions", "clearance", "torque_cond")
        }
        return ExcitationRecord(weights=self.problem.weights, **values)


def _solve_start(
    problem: ExcitationProblem,
    x0: np.ndarray,
    method: str,
    maxiter: int | None,
    on_iteration: Callable[[float], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """One start: the final variables and the history (iteration, cost, cond);
    ``on_iteration(cond)`` is called at every iteration (a progress bar's update)."""
    try:  # keep BLAS at one thread in worker processes
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - scipy depends on threadpoolctl
        threadpool_limits = None
    history: list[tuple[float, float, float]] = []
    last: dict[str, np.ndarray] = {}

    def record(x: np.ndarray) -> None:
        seen = "x" in last and np.array_equal(last["x"], x)  # evaluated: reuse W and penalty
        w = last["w"] if seen else problem.matrix(x)
        cost = problem.cost(x, w=w, penalty=float(last["penalty"]) if seen else None)
        history.append((len(history), cost, condition_number(w, "svd")))
        if on_iteration is not None:
            on_iteration(history[-1][2])
        if method == "lbfgs" and len(history) > STALL_WINDOW:
            before, now = history[-1 - STALL_WINDOW][1], history[-1][1]
            if before - now < STALL_RTOL * now:
                raise StopIteration  # scipy ends the run and returns the current x

    def log_cost(x: np.ndarray) -> tuple[float, np.ndarray]:
        value, grad, w, penalty = problem.cost_gradient_matrix(x)
        last["x"], last["w"], last["penalty"] = np.array(x), w, np.array(penalty)
        return float(np.log(value)), grad / value

    record(x0)
    options: dict[str, object] = {}
    if maxiter is not None:
        options["maxiter"] = int(maxiter)
    if method == "lbfgs":
        # log f has the minimisers of f and a far better scale for the line search
        options.setdefault("maxiter", 5000)
        options.update(maxcor=30, ftol=LBFGS_FTOL, gtol=1e-10)
        fun: Callable[[np.ndarray], Any] = log_cost
        jac = True
    else:
        if method == "powell":
            options.update(xtol=1e-4, ftol=POWELL_FTOL)
        if method == "nelder-mead":
            options.setdefault("maxiter", 200 * problem.n_d)
            options.setdefault("maxfev", 200 * problem.n_d)
            options.update(adaptive=True, xatol=1e-6, fatol=1e-9)
        fun, jac = problem.cost, False
    context = threadpool_limits(1) if threadpool_limits is not None else contextlib.nullcontext()
    with context:
        solution = scipy.optimize.minimize(
            fun, x0, jac=jac, method=_SCIPY_METHOD[method], options=options, callback=record
        )
    x = solution.x
    if len(history) == 1 or not np.array_equal(x, last.get("x", x)):
        record(x)
    return x, np.array(history)


def optimize_excitation(
    robot: Robot,
    rows: int,
    *,
    base: BaseParameters | None = None,
    criterion: str | None = None,
    weights: Sequence[float] = (1.0, 0.0),
    method: str = "lbfgs",
    seed: int = 0,
    starts: int = 1,
    executor: concurrent.futures.Executor | Any = None,
    maxiter: int | None = None,
    margin: bool = True,
    progress: bool = False,
    initial: tuple[ArrayLike, ArrayLike] | None = None,
    rest: ArrayLike | None = None,
    noise: NoiseModel | None = None,
    avoidance: Avoidance | None = None,
    model: str = "energy",
    design_rate: float = DESIGN_RATE,
    max_duration: float | None = None,
    friction: bool | str | Sequence[str] = False,
) -> ExcitationResult:
    """Optimise r+1 exciting points (section 4).

    Parameters
    ----------
    robot
        The robot; its limits (``Robot.with_limits`` gives shrunk ones) are the
        constraints of eq. (20). ``qd_max`` (and ``qdd_max`` with ``margin``) must be
        finite.
    rows
        r >= b, the number of rows of W.
    base
        The base parameters; computed when None.
    criterion
        Energy model: ``"frobenius"`` (default; the paper's fastest-converging measure, eq.
        21), ``"svd"`` (eq. 16), ``"qr"`` (derivative-free methods only), or ``"noise"``: ε,
        the expected relative error of the least squares under the log's noise
        (:mod:`excite.experiment.precision`; it halves the design benchmark's error under
        position noise only, README). Dynamic model: ``"noise"`` (default), ``"svd"`` or
        ``"logdet"`` (:mod:`excite.experiment.torque_criterion`).
    weights
        (λ1, λ2) of eq. (18): condition and scaling weights.
    method
        ``"lbfgs"`` (default, exact gradient), ``"nelder-mead"``, ``"bfgs-fd"`` or
        ``"powell"`` (the paper's three).
    seed
        Seed of the starts and of the inert joints' positions: start i uses
        ``numpy.random.default_rng([seed, 0, i])``.
    starts
        Number of seeded starts; the one with the lowest cost is kept.
    executor
        A ``concurrent.futures.Executor`` to run the starts on (e.g. a
        ``ProcessPoolExecutor``), or a ``dask.distributed.Client`` (``pip install
        "excite[dask]"``; ``Client("tcp://scheduler:8786")`` runs them on a real
        cluster). The workers get the problem without the robot's meshes. The result is
        the serial one, bit for bit, where the workers run the same numpy and BLAS.
    maxiter
        Iteration cap per start (default: the method's, 5000 for ``"lbfgs"``; the module
        docstring has the convergence tests).
    margin
        Keep the stopping distance q̇²/(2 q̈_M) from the position limits.
    progress
        Show tqdm bars (on stderr): serially, one per start over its iterations with
        the current Cond; on an executor, one over the starts with the best Cond so far.
    initial
        Points ``(q, qd)`` of shape (r+1, n) for the first start instead of random
        variables (e.g. an optimum found within wider limits, as in the retry of
        section 5.2): velocities are clipped to ±q̇_M and positions into the
        margin-shrunk ranges. The other starts stay random.
    rest
        The (2, n) rest positions the trajectory will start and end at (zero velocity):
        W then includes the two rows to and from them, (r+2, b), which is what an
        identification from the whole trajectory sees; None (default) gives the paper's
        W of the r+1 points alone (r, b).
    noise
        With ``criterion="noise"``, the noise to design for
        (:func:`excite.experiment.precision.noise_model`; default: its defaults, 2 % of the peak
        torques, 1e-4 rad, 1 kHz).
    avoidance
        A collision penalty added to f (:class:`~excite.experiment.avoidance.Avoidance`,
        built by :func:`~excite.experiment.design.exciting_trajectory`), or None; with
        it the inert joints are variables too: they move the robot among obstacles.
    model, design_rate, max_duration
        ``"energy"`` (the paper's W) or ``"dynamic"``: the torque regressor along the path
        of the points at ``design_rate`` Hz, from each start's energy optimum, within the
        budget ``max_duration`` (s) or per second (:func:`~excite.experiment.dynamic.
        dynamic_problem`; inert joints are variables; W and cond stay the energy model's);
        ``"both"`` adds the two criteria, weighted equal at the energy optimum.
    friction
        Dynamic model: ``identify``'s friction terms, columns beside β's (``terms``).

    Returns
    -------
    ExcitationResult
    """
    if method not in METHODS:
        raise OptionError(f"method: unknown {method!r}; accepted: {METHODS}", argument="method")
    if isinstance(starts, bool) or not isinstance(starts, (int, np.integer)) or starts < 1:
        raise OptionError(f"starts: expected an integer >= 1, got {starts!r}", argument="starts")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise OptionError(f"seed: expected an integer >= 0, got {seed!r}", argument="seed")
    executor = as_executor(executor)
    if maxiter is not None and (not isinstance(maxiter, (int, np.integer)) or maxiter < 1):
        raise OptionError(
            f"maxiter: expected a positive integer or None, got {maxiter!r}", argument="maxiter"
        )
    if method == "lbfgs" and criterion == "qr":
        raise OptionError(
            "criterion='qr' has no gradient; use method='powell', 'nelder-mead' or "
            "'bfgs-fd' with it, or criterion='frobenius' or 'svd'",
            argument="criterion",
        )
    if model not in MODELS:
        raise OptionError(f"model: unknown {model!r}; accepted: {MODELS}", argument="model")
    positive(design_rate, "design_rate", "a positive rate (Hz)")
    dynamic = model in ("dynamic", "both")
    if (terms := as_terms(friction, False)) and not dynamic:
        raise OptionError("friction: the energy criterion has no friction columns; model="
                          "'dynamic' designs for them", argument="friction")  # fmt: skip
    if max_duration is not None and positive(max_duration, "max_duration") and not dynamic:
        raise OptionError("max_duration: a term of the dynamic model's optimisation only "
                          "(exciting_trajectory shortens designs)",
                          argument="max_duration")  # fmt: skip
    energy_criterion = "frobenius" if dynamic or criterion is None else criterion
    problem = build_problem(
        robot, rows, base=base, criterion=energy_criterion, weights=weights, margin=margin,
        seed=seed, rest=rest, noise=None if dynamic else noise,
        leave_inert=avoidance is None and not dynamic,
    )  # fmt: skip
    if avoidance is not None:  # exciting_trajectory's collision penalty on the points
        problem = dataclasses.replace(problem, avoidance=avoidance)
    x0 = [problem.initial(np.random.default_rng([seed, 0, i])) for i in range(starts)]
    if initial is not None:
        q0, _ = as_points(initial[0], robot.n, "initial q", columns=robot.joint_names)
        qd0, _ = as_points(initial[1], robot.n, "initial qd", columns=robot.joint_names)
        if q0.shape != (problem.n_points, robot.n) or qd0.shape != q0.shape:
            raise OptionError(
                f"initial: expected (q, qd) of shape ({problem.n_points}, {robot.n}), got "
                f"{q0.shape} and {qd0.shape}",
                argument="initial",
            )
        x0[0] = problem.variables(q0, qd0)
    options: dict[str, Any] = {"method": method, "seed": seed, "maxiter": maxiter,
                               "executor": executor, "progress": progress}  # fmt: skip
    if not dynamic:
        return solve(problem, x0, **options)
    energy = solve(problem, x0, **options)  # warm starts: the fast criterion first
    x0 = warm_starts(energy)
    problem = dynamic_problem(problem, x0[0], criterion or "noise", design_rate, noise,
                              max_duration, terms, both=model == "both")  # fmt: skip
    result = solve(problem, x0, **options)
    return dataclasses.replace(result, seconds=energy.seconds + result.seconds)


def solve(
    problem: ExcitationProblem,
    x0: Sequence[np.ndarray],
    *,
    method: str = "lbfgs",
    seed: int = 0,
    maxiter: int | None = None,
    executor: concurrent.futures.Executor | Any = None,
    progress: bool = False,
) -> ExcitationResult:
    """Solve a built problem from the given starting variables, one run each, and keep
    the run with the lowest cost f (the criterion optimised, penalty included): more
    starts are never worse in it. ``seed`` is only recorded."""
    executor = as_executor(executor)
    if method not in METHODS:
        raise OptionError(f"method: unknown {method!r}; accepted: {METHODS}", argument="method")
    starts = [np.asarray(x, dtype=float) for x in x0]
    if not starts or any(x.shape != (problem.n_d,) for x in starts):
        raise OptionError(
            f"x0: expected one or more starts of {problem.n_d} variables each, got "
            f"{[x.shape for x in starts]}",
            argument="x0",
        )
    started = time.perf_counter()
    outcomes = _run_starts(problem, starts, method, maxiter, executor, progress)
    seconds = time.perf_counter() - started

    costs = [problem.cost(x) for x, _ in outcomes]
    best = int(np.argmin(costs))
    x, history = outcomes[best]
    q, qd = problem.points(x)
    w = problem.matrix(x)
    start_conds = tuple(condition_number(problem.matrix(xi), "svd") for xi, _ in outcomes)
    q.setflags(write=False)
    qd.setflags(write=False)
    w.setflags(write=False)
    history.setflags(write=False)
    return ExcitationResult(
        q=q,
        qd=qd,
        cond=condition_number(w, "svd"),
        scaling=scaling(w),
        W=w,
        history=history,
        seconds=seconds,
        method=method,
        criterion=criterion_name(problem),
        n_d=problem.n_d,
        inert_joints=tuple(problem.robot.joint_names[j] for j in problem.inert),
        start_conds=start_conds,
        start_costs=tuple(float(c) for c in costs),
        problem=problem,
        seed=int(seed),
        starts=len(outcomes),
        outcomes=tuple(outcomes),
    )


def _run_starts(
    problem: ExcitationProblem,
    initial: list[np.ndarray],
    method: str,
    maxiter: int | None,
    executor: concurrent.futures.Executor | None,
    progress: bool,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every start, serially (with ``progress``, a bar over each start's iterations
    with its current Cond) or on the executor (a bar over the starts, the best Cond)."""
    outcomes: list[tuple[np.ndarray, np.ndarray]]
    if executor is None:
        outcomes = []
        for i, x0 in enumerate(initial):
            bar = (
                progress_bar(None, f"section 4, start {i + 1}/{len(initial)}", "it")
                if progress
                else None
            )
            on_iteration = None
            if bar is not None:

                def on_iteration(cond: float, bar: Any = bar) -> None:
                    bar.set_postfix(cond=f"{cond:.4g}", refresh=False)
                    bar.update(1)

            try:
                outcomes.append(_solve_start(problem, x0, method, maxiter, on_iteration))
            finally:
                if bar is not None:
                    bar.close()
        return outcomes
    bar = progress_bar(len(initial), "excitation starts", "start") if progress else None
    best = np.inf

    def done(outcome: tuple[np.ndarray, np.ndarray]) -> None:
        nonlocal best
        if bar is not None:
            best = min(best, float(outcome[1][-1, 2]))
            bar.set_postfix(cond=f"{best:.4g}")
            bar.update(1)

    # the workers need the model, not the meshes (a UR5's visual model pickles to 177 MB)
    light = dataclasses.replace(
        problem, robot=dataclasses.replace(problem.robot, visual_model=None)
    )
    futures = [executor.submit(_solve_start, light, x0, method, maxiter) for x0 in initial]
    try:
        for future in concurrent.futures.as_completed(futures):
            done(future.result())
    finally:
        if bar is not None:
            bar.close()
    return [future.result() for future in futures]


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "CRITERIA": "excite.model.criteria:CRITERIA",
        "inert_joints": "excite.experiment.problem:inert_joints",
        "random_points": "excite.benchmarks.studies:random_points",
    },
)

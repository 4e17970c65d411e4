"""``python -m excite.benchmarks [NAME ...]``: timings and ratios, printed as tables.

Each benchmark measures excite next to a baseline timed in the same run, and prints
medians over repeats (this kind of machine is noisy: read the ratios).

Benchmarks
----------
regressor
    ``energy_regressor`` over 1000 states against the bare Pinocchio loop (the two
    regressor calls per state, no reordering or checks): the overhead of excite's
    layer.
excitation
    ``optimize_excitation`` (L-BFGS-B, exact gradient) on the paper robot at r = 30
    against scipy's Powell on the same cost from the same start, both to convergence;
    then a UR5 and a Panda at r = 2b, and the time per gradient evaluation against r
    and n next to its two parts (the regressor rows, one SVD of W).
interpolation
    ``interpolate`` through the 31 points of the paper robot's r = 30 exciting
    trajectory and its two rest points (32 time-optimal segments, exact extrema),
    against checking the same trajectory's limits by sampling it at 1 kHz.
table2
    Table 2 and Fig. 2: for r = 15 ... 500 on the paper robot, the min, mean and max
    Cond(W) of 10 random sequences and the optimum found (one start, seed 0), with
    the paper's figures beside them.
tables
    The noise study of section 6.3 (Tables 3-12) on Y = W X with Table 6's X: the
    optimised trajectory against random points with the same r, at r = 30 and r = 15,
    with the paper's ||δX||/||X|| beside ours.
base
    ``base_parameters`` on the paper robot, a UR5 and a Panda, against one SVD of the
    same Δh matrix (the linear-algebra floor of the method).
design
    ``exciting_trajectory`` on the paper robot (r = 30), UR5, UR10, xArm7 and Panda
    (r = 2b), without collision constraints (the paper's method, as 0.2 measured it; with
    them: ``safe``), judged by time, criterion, Cond of the identification W,
    duration, peak ratios, and the parameter error of least squares on simulated noisy
    logs (energy and dynamic models) beside random points with the same rows.
safe
    ``exciting_trajectory`` with and without collision constraints on UR5, UR10, Panda,
    xArm7, Kinova and a UR5 before a wall: seconds, duration, Cond, least clearance
    (:mod:`excite.benchmarks.safe`).
dynamic
    Designs for each identification model at equal duration (60 s, r = b), against random
    points, identified with both models (:mod:`excite.benchmarks.dynamic`).
peer
    excite's UR10 design against FIGAROH's published one within its joint box and 24 s,
    on the dynamic benchmark's yardstick (:mod:`excite.benchmarks.peer`).
penalty
    The collision penalty with the distance cache an optimisation keeps, with a fresh one
    and with every pair computed, along random walks of a UR5 design's points.
startup
    ``excite --help`` (the lazy face and command line) against a bare Python, ``import
    pinocchio`` and importing every stage (what each call cost before they were lazy).
readme
    Every row of the README's "Measured" table (:mod:`excite.benchmarks._measured`), printed (and
    with ``--readme`` written into README.md between its markers), under the line that
    names the environment; tests/test_readme.py checks the fast figures against
    the code (exactly in that environment, within each row's spread elsewhere).

Every run starts with the line naming its environment (Python, numpy, scipy, pin, the
BLAS kernels, the CPU). With ``--readme``, the output of each benchmark whose markers
README.md holds (``<!-- BEGIN output of python -m excite.benchmarks NAME -->``; the
"Measured" table for ``readme``) is written there too, in a source checkout:
``.ci/refresh`` uses it to rewrite the README's figures.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
import warnings
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.linalg

from .._moved import forward
from ..errors import ConditionWarning
from ..experiment.design import exciting_trajectory
from ..experiment.excitation import optimize_excitation
from ..experiment.interpolation import interpolate
from ..experiment.problem import build_problem
from ..identification.identification import RIGID_FIT
from ..model import paper as published
from ..model._sampling import random_states
from ..model.base import base_parameters, sample_rows
from ..model.criteria import condition_number
from ..model.observation import observation_matrix
from ..model.regressor import energy_regressor, energy_regressor_jacobians
from ..model.robot import Robot, load_robot
from ..motion.trajectory import Trajectory
from . import _measured, _realdata
from ._measured import _median_seconds, _robot
from .dynamic import (
    DESIGN_DRAWS,
    DESIGN_RATE,
    POSITION_NOISE,
    TORQUE_NOISE,
    _errors,
    _random_trajectory,
    bench_dynamic,
    bench_noise,
)
from .peer import bench_peer
from .safe import bench_penalty, bench_safe
from .studies import median_random_points, noise_study, table2_rows

__all__ = ["main"]


def _robots() -> list[Robot]:
    return [_robot(name) for name in ("gautier_khalil_3r", "ur5", "panda")]


def bench_regressor(repeats: int = 7) -> None:
    """energy_regressor against the bare Pinocchio loop."""
    print(f"energy_regressor, 1000 states (median of {repeats} runs)")
    print(f"{'robot':<20} {'n':>2} {'excite µs/state':>16} {'bare pin µs/state':>18} {'ratio':>6}")
    for robot in _robots():
        q, qd = random_states(robot.limits, 1000, np.random.default_rng(0))
        configs = robot.configuration(q)
        model, data = robot.model, robot.model.createData()

        def bare(configs=configs, qd=qd, model=model, data=data) -> None:
            for config, velocity in zip(configs, qd, strict=True):
                pin.computeKineticEnergyRegressor(model, data, config, velocity)
                pin.computePotentialEnergyRegressor(model, data, config)

        ours = _median_seconds(partial(energy_regressor, robot, q, qd), repeats)
        base = _median_seconds(bare, repeats)
        print(
            f"{robot.name:<20} {robot.n:>2} {ours * 1e3:>16.2f} {base * 1e3:>18.2f} "
            f"{ours / base:>6.2f}"
        )


def bench_base(repeats: int = 5) -> None:
    """base_parameters against one SVD of the same Δh matrix."""
    print(f"base_parameters (median of {repeats} runs)")
    print(f"{'robot':<20} {'b':>3} {'rows x cols':>12} {'base ms':>9} {'SVD ms':>11} {'ratio':>6}")
    for robot in _robots():
        rows = max(8 * 10 * robot.n, 200)
        delta = sample_rows(robot, rows, seed=0)
        ours = _median_seconds(partial(base_parameters, robot), repeats)
        svd = _median_seconds(partial(scipy.linalg.svdvals, delta), repeats)
        count = base_parameters(robot).count
        shape = f"{delta.shape[0]}x{delta.shape[1]}"
        print(
            f"{robot.name:<20} {count:>3} {shape:>12} {ours * 1e3:>9.2f} {svd * 1e3:>11.2f} "
            f"{ours / svd:>6.2f}"
        )


def bench_excitation() -> None:
    """optimize_excitation against Powell, larger robots, and the cost per iteration."""
    paper, ur5, panda = _robots()
    base = base_parameters(paper)
    print("paper robot, r = 30, criterion frobenius, same start (seed 0), to convergence")
    print(f"{'method':<8} {'cond':>8} {'iterations':>11} {'seconds':>9}")
    runs = {}
    for method in ("lbfgs", "powell"):
        result = optimize_excitation(paper, 30, base=base, method=method, seed=0)
        runs[method] = result
        print(
            f"{method:<8} {result.cond:>8.3f} {len(result.history) - 1:>11} {result.seconds:>9.2f}"
        )
    print(f"time ratio powell / lbfgs: {runs['powell'].seconds / runs['lbfgs'].seconds:.1f}")
    conds = [optimize_excitation(paper, 30, base=base, seed=s).cond for s in range(10)]
    print(
        f"lbfgs over seeds 0-9: cond min {min(conds):.2f}, median "
        f"{statistics.median(conds):.2f}, max {max(conds):.2f}"
    )

    print("\nlarger robots, r = 2b, one start (seed 0)")
    print(
        f"{'robot':<20} {'b':>3} {'r':>4} {'n_d':>5} {'cond':>8} {'iterations':>11} {'seconds':>9}"
    )
    for robot in (ur5, panda):
        b = base_parameters(robot)
        result = optimize_excitation(robot, 2 * b.count, base=b, seed=0)
        print(
            f"{robot.name:<20} {b.count:>3} {2 * b.count:>4} {result.n_d:>5} "
            f"{result.cond:>8.3f} {len(result.history) - 1:>11} {result.seconds:>9.2f}"
        )

    print("\none gradient evaluation (median of 20) and its parts")
    print(
        f"{'robot':<20} {'n':>2} {'r':>4} {'gradient ms':>12} {'h, dh ms':>9} "
        f"{'SVD of W ms':>12} {'h, dh share':>12} {'noise ms':>9} {'ratio':>6}"
    )
    for robot in (paper, ur5, panda):
        b = base_parameters(robot)
        for rows in (2 * b.count, 8 * b.count):
            problem = build_problem(robot, rows, base=b)
            x = problem.initial(np.random.default_rng(0))
            q, qd = problem.points(x)
            w = problem.matrix(x)
            free = list(problem.free)
            grad = _median_seconds(partial(problem.cost_and_gradient, x), 20)
            rows_time = _median_seconds(
                partial(energy_regressor_jacobians, robot, q, qd, free=free),
                20,
            )
            svd = _median_seconds(partial(scipy.linalg.svd, w, full_matrices=False), 20)
            noisy = build_problem(robot, rows, base=b, criterion="noise")
            noise = _median_seconds(partial(noisy.cost_and_gradient, x), 20)
            print(
                f"{robot.name:<20} {robot.n:>2} {rows:>4} {grad * 1e3:>12.2f} "
                f"{rows_time * 1e3:>9.2f} {svd * 1e3:>12.3f} {rows_time / grad:>12.0%} "
                f"{noise * 1e3:>9.2f} {noise / grad:>6.2f}"
            )
    print(
        "the limit: h and its derivatives, (3 + 2 n_free) Pinocchio regressor calls per point "
        "and gradient, linear in r and n; one SVD of W is a few per cent; the criterion "
        "'noise' adds the momenta and their derivatives (one RNEA derivative per point)"
    )


def bench_table2() -> None:
    """Table 2 / Fig. 2 on the paper robot."""
    paper, paper_table = _robots()[0], published.TABLE_2
    print("Table 2: Cond(W) of 10 random sequences, and the optimum (one start, seed 0)")
    print(
        f"{'r':>4} | {'min':>8} {'mean':>8} {'max':>8} {'optimum':>8} {'s':>6} | "
        f"{'paper min':>9} {'mean':>8} {'max':>8} {'optimum':>8}"
    )
    for rows, low, mean, high, optimum, seconds in table2_rows(paper, tuple(paper_table)):
        p_low, p_mean, p_high, p_opt = paper_table[int(rows)]
        p_opt_text = f"{p_opt:>8.0f}" if p_opt is not None else f"{'failed':>8}"
        print(
            f"{rows:>4} | {low:>8.1f} {mean:>8.1f} {high:>8.1f} {optimum:>8.2f} "
            f"{seconds:>6.2f} | {p_low:>9.4g} {p_mean:>8.4g} {p_high:>8.4g} {p_opt_text}"
        )
    print(
        "(our robot's inertials are the consistent fit of robots/README.md and its limits "
        "are documented there; the paper's are not published, so compare the trends)"
    )


def bench_startup(repeats: int = 5) -> None:
    """``excite --help`` against a bare Python, Pinocchio alone and every stage."""
    import subprocess

    cases = {
        "python -c pass (baseline)": "pass",
        "excite --help": "from excite.cli import main\n"
        "try: main(['--help'])\nexcept SystemExit: pass",
        "import pinocchio": "import pinocchio",
        "every stage imported": "import excite.cli, excite.model, excite.motion, "
        "excite.experiment, excite.identification, excite.benchmarks, excite.view",
    }
    print(f"start-up, seconds (median of {repeats} fresh processes)")
    medians = {}
    for label, code in cases.items():
        run = partial(subprocess.run, [sys.executable, "-c", code], capture_output=True, check=True)
        medians[label] = _median_seconds(run, repeats)
        ratio = medians[label] / medians["python -c pass (baseline)"]
        print(f"  {label:<28} {medians[label]:6.3f}  {ratio:5.1f}x the bare Python")


#: README.md of a source checkout (absent in an installed package).
README = Path(__file__).resolve().parents[3] / "README.md"


def bench_readme() -> None:
    """Every row of the README's "Measured" table (written into README.md by _run)."""
    print(_measured.table(timed=True))


def _run(name: str, readme: Path | None) -> None:
    """Run one benchmark; with ``readme``, write its output into that file's block for
    it (:func:`excite.benchmarks._measured.write_output`)."""
    with _measured.kept_output() as output:
        measured = BENCHMARKS[name]()
    if readme is not None and measured is not False:  # False: skipped, nothing measured
        if _measured.write_output(readme, name, output.getvalue()):
            print(f"wrote the output of {name} into {readme}")


def bench_interpolation(repeats: int = 30) -> None:
    """interpolate on the paper robot's exciting points against a 1 kHz sampled check."""
    paper = _robots()[0]
    traj = exciting_trajectory(paper, 30, seed=0, model="energy")
    q, qd = traj.q[1:-1], traj.qd[1:-1]
    ours = _median_seconds(lambda: interpolate(paper, q, qd), repeats)
    grid = np.arange(0.0, traj.duration, 1e-3)
    sampled = _median_seconds(lambda: traj.sample(grid), repeats)
    print(
        f"interpolate, paper robot r = 30: {traj.segments} segments, duration "
        f"{traj.duration:.2f} s (median of {repeats} runs)"
    )
    print(f"{'interpolate (exact u_f and extrema)':<40} {ours * 1e3:>8.2f} ms")
    print(f"{'sampling it at 1 kHz (' + str(grid.size) + ' samples)':<40} {sampled * 1e3:>8.2f} ms")
    print(f"ratio interpolate / sampling: {ours / sampled:.2f}")
    print(traj.check_limits().table())


def bench_tables() -> None:
    """Tables 3-12: the noise study on the optimised and a random W."""
    paper = _robots()[0]
    base = base_parameters(paper)
    for rows, parameter_k, tables in ((30, 0.01, "3-7"), (15, 0.001, "8-12")):
        traj = exciting_trajectory(paper, rows, base=base, seed=0, model="energy")
        random = median_random_points(paper, base, rows)
        study = noise_study(paper, base, [traj, random], labels=["optimised", "random"],
                            seed=0, parameter_k=parameter_k)  # fmt: skip
        print(
            f"==== Tables {tables} (r = {rows}); paper: Cond {published.COND[rows][0]:g} "
            f"(optimised) and {published.COND[rows][1]:g} (random)"
        )
        print(study.format())
        print(f"\n||dX||/||X|| beside the paper's (k = 0.001, 0.01, 0.1), r = {rows}:")
        for kind, title in (("on_y", "dW = 0"), ("on_w", "dY = 0"), ("on_both", "both")):
            column = 2 if kind != "on_both" else 3
            ours = [[f"{v:.3g}" for v in case.__getattribute__(kind)[:, column]]
                    for case in study.cases]  # fmt: skip
            theirs = [[f"{v:.3g}" for v in values] for values in published.DX[(rows, kind)]]
            print(f"  {title:<7} optimised {ours[0]} paper {theirs[0]}")
            print(f"  {'':<7} random    {ours[1]} paper {theirs[1]}")
        print()


#: Robots of the design benchmark: (name, load_robot keywords, rows or None for 2b).
DESIGN_ROBOTS: tuple[tuple[str, dict[str, Any], int | None], ...] = (
    ("gautier_khalil_3r", {}, 30),
    ("ur5", {"qdd_max": 10.0}, None),
    ("ur10", {"qdd_max": 10.0}, None),
    ("xarm7", {"qdd_max": 10.0}, None),
    ("panda", {"locked_joints": ["panda_finger_joint1", "panda_finger_joint2"],
               "qdd_max": 10.0}, None),
)  # fmt: skip


def bench_design(criteria: tuple[str, ...] = ("frobenius", "noise")) -> None:
    """exciting_trajectory on five robots with each criterion, judged by the
    identification it gives (the rigid bodies' least squares, ``RIGID_FIT``: the
    paper's and 0.2's; ``dynamic`` judges with identify's defaults), beside random
    points with the same rows within the same limits (those of the first criterion's
    design)."""
    print(
        f"exciting_trajectory (seed 0, default options but the criterion) against random "
        f"points with the same rows within the same limits; median relative error of β "
        f"over {DESIGN_DRAWS} noise draws, {TORQUE_NOISE:.0%} torque noise (tau) or "
        f"{POSITION_NOISE:g} rad position noise with velocities estimated (q), simulated "
        f"at {DESIGN_RATE:g} Hz; ratio = excite / random; for the dynamic model also "
        "error x sqrt(duration)"
    )
    print(
        f"{'robot':<18} {'crit':<9} {'r':>3} {'s':>6} {'value':>7} {'Cond':>6} {'T s':>6} "
        f"{'q':>5} {'qd':>5} {'qdd':>5} {'tau':>5} | "
        + " ".join(f"{case:>12}" for case in DESIGN_CASES)
        + f" | {'dyn*sqrtT tau, q':>16}"
    )
    for name, keywords, rows in DESIGN_ROBOTS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = load_robot(name, **keywords)
        base = base_parameters(robot)
        r = rows if rows is not None else 2 * base.count
        truth = base.values(robot)
        random: Trajectory | None = None
        theirs: dict[str, float] = {}
        for criterion in criteria:
            started = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConditionWarning)
                # the paper's method as 0.2 measured it: collisions are the safe benchmark's
                traj = exciting_trajectory(robot, r, base=base, seed=0, criterion=criterion,
                                           collisions=False, model="energy")  # fmt: skip
            seconds = time.perf_counter() - started
            record = traj.excitation
            assert record is not None and traj.design_limits is not None
            if random is None:
                random = _random_trajectory(robot, r, traj.design_limits, seed=0)
                theirs = _errors(robot, base, random, truth, **RIGID_FIT)
            check = traj.check_limits()
            torque = traj.peak_torques(robot).ratio.max()
            ours = _errors(robot, base, traj, truth, **RIGID_FIT)
            ratios = " ".join(
                f"{ours[case]:>6.3g} {ours[case] / theirs[case]:>4.2f}x" for case in DESIGN_CASES
            )
            roots = [
                ours[case] * np.sqrt(traj.duration) / (theirs[case] * np.sqrt(random.duration))
                for case in ("tau/dynamic", "q/dynamic")
            ]
            print(
                f"{robot.name:<18} {criterion:<9} {r:>3} {seconds:>6.1f} "
                f"{min(record.start_costs):>7.3g} {record.cond:>6.2f} {traj.duration:>6.1f} "
                f"{check.q.max():>5.2f} {check.qd.max():>5.2f} {check.qdd.max():>5.2f} "
                f"{torque:>5.2f} | {ratios} | {roots[0]:>7.2f}x {roots[1]:>6.2f}x",
                flush=True,
            )
        assert random is not None
        print(
            f"{'':<18} {'random':<9} {r:>3} {'':>6} {'':>7} {_cond(robot, base, random):>6.3g} "
            f"{random.duration:>6.1f} "
            + " " * 24
            + "| "
            + " ".join(f"{theirs[case]:>12.3g}" for case in DESIGN_CASES),
            flush=True,
        )


#: The (noise, model) cases of the design benchmark.
DESIGN_CASES = ("tau/energy", "tau/dynamic", "q/energy", "q/dynamic")


def _cond(robot: Robot, base: Any, traj: Trajectory) -> float:
    return condition_number(observation_matrix(robot, base, traj.q, traj.qd))


BENCHMARKS: dict[str, Callable[[], bool | None]] = {
    "tables": bench_tables,
    "interpolation": bench_interpolation,
    "table2": bench_table2,
    "regressor": bench_regressor,
    "base": bench_base,
    "excitation": bench_excitation,
    "startup": bench_startup,
    "readme": bench_readme,
    "design": bench_design,
    "real": _realdata.bench_real,
    "safe": bench_safe,
    "dynamic": bench_dynamic,
    "noise": bench_noise,
    "peer": bench_peer,
    "penalty": bench_penalty,
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m excite.benchmarks", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "names", nargs="*", help=f"benchmarks to run (default: all of {list(BENCHMARKS)})"
    )
    parser.add_argument(
        "--readme",
        action="store_true",
        help="write each benchmark's output into its block of the source checkout's "
        "README.md ('readme' writes the Measured table)",
    )
    args = parser.parse_args(argv)
    unknown = [name for name in args.names if name not in BENCHMARKS]
    if unknown:
        parser.error(f"unknown benchmarks {unknown}; choose from {list(BENCHMARKS)}")
    if args.readme and not README.is_file():
        parser.error(f"--readme: no README.md at {README} (run from a source checkout)")
    print(_measured.environment_line(_measured.environment()))
    for name in args.names or list(BENCHMARKS):
        print()
        _run(name, README if args.readme else None)
    return 0


if __name__ == "__main__":
    sys.exit(main())


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "PAPER_TABLE_2": "excite.model.paper:TABLE_2",
        "PAPER_COND": "excite.model.paper:COND",
        "PAPER_DX": "excite.model.paper:DX",
    },
)

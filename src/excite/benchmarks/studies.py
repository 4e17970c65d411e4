"""Studies of the paper: random sequences (section 6.1), Table 2, the noise study of
section 6.3 (Tables 3-12).

:func:`random_points` draws the random sequences the optimised points are compared
with; :func:`table2_rows` gives Table 2 (Cond(W) of random sequences and of the
optimum against r); :func:`noise_study` perturbs Y = W X, W or both and solves by SVD.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import as_executor
from .._tolerances import NEGLIGIBLE_RTOL
from ..errors import OptionError
from ..experiment.excitation import ExcitationResult, optimize_excitation
from ..identification.fits import solve
from ..model import paper as published
from ..model._sampling import random_states
from ..model.base import BaseParameters, base_parameters
from ..model.criteria import condition_number, scaling
from ..model.observation import observation_matrix
from ..model.robot import Robot
from ..motion.record import ExcitationRecord
from ..motion.trajectory import Trajectory

__all__ = [
    "NoiseCase",
    "NoiseStudy",
    "median_random_points",
    "noise_study",
    "random_points",
    "table2_rows",
]


def random_points(
    robot: Robot, rows: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """r+1 random points as in section 6.1: q uniform within the position limits and q̇
    uniform within ±q̇_M (which must be finite)."""
    return random_states(robot.limits, rows + 1, rng, unlimited_speed=None)


def median_random_points(
    robot: Robot, base: BaseParameters, rows: int, *, count: int = 10
) -> tuple[np.ndarray, np.ndarray]:
    """Of ``count`` random sequences (seeds 0, 1, ...), the one whose Cond(W) is the
    median: the "random" W that the noise study compares the optimised one with."""
    randoms = [random_points(robot, rows, np.random.default_rng(s)) for s in range(count)]
    conds = [condition_number(observation_matrix(robot, base, *p)) for p in randoms]
    return randoms[int(np.argsort(conds)[len(conds) // 2])]


def table2_rows(
    robot: Robot,
    rows_list: Sequence[int] = tuple(published.TABLE_2),
    *,
    sequences: int = 10,
    seed: int = 0,
) -> list[tuple[float, ...]]:
    """Table 2 for this robot: per r (default the paper's, 15 to 500), (r, min, mean,
    max of Cond(W) over ``sequences`` random sequences (seeds 0, 1, ...), the optimum of
    one start with ``seed``, and its seconds)."""
    base = base_parameters(robot)
    out: list[tuple[float, ...]] = []
    for rows in rows_list:
        conds = []
        for s in range(sequences):
            q, qd = random_points(robot, rows, np.random.default_rng(s))
            conds.append(condition_number(observation_matrix(robot, base, q, qd)))
        result = optimize_excitation(robot, rows, base=base, seed=seed)
        out.append(
            (rows, min(conds), float(np.mean(conds)), max(conds), result.cond, result.seconds)
        )
    return out


@dataclass(frozen=True, eq=False)
class NoiseCase:
    """One observation matrix under the perturbations of section 6.3.

    ``on_y`` rows: (k, ||δY||/||Y||, ||δX||/||X||, κ ||δY|| ||X|| / (||Y|| ||δX||)) with
    δW = 0 (Tables 3, 8); ``on_w`` rows: (k, ||δW||/||W||, ||δX||/||X||, Cond(W + δW))
    with δY = 0 (Tables 4, 9); ``on_both`` rows: (k, ||δY||/||Y||, ||δW||/||W||,
    ||δX||/||X||) (Tables 5, 10). ``parameters`` rows, at ``parameter_k`` with δW = 0:
    (X, X̂, X - X̂, (X - X̂)/X, σ_X) per base parameter (Tables 6, 7, 11, 12), σ_X from
    the known noise level σ_ρ = k/4 max|Y| as in section 6.3 (so also at r = b). The
    relative error (X - X̂)/X is NaN where |X| is negligible (below ``NEGLIGIBLE_RTOL``
    = 1e-9 of the largest |X|: zero to rounding, e.g. a product of inertia of a
    symmetric link), where it is not defined.
    """

    label: str
    rows: int
    cond: float
    scaling: float
    on_y: np.ndarray
    on_w: np.ndarray
    on_both: np.ndarray
    parameter_k: float
    parameters: np.ndarray


@dataclass(frozen=True, eq=False)
class NoiseStudy:
    """The tables of section 6.3 for several observation matrices."""

    names: tuple[str, ...]
    reference: np.ndarray
    reference_source: str
    cases: tuple[NoiseCase, ...]

    def format(self) -> str:
        """The tables as plain text, in the paper's layout."""
        lines = [f"X: {self.reference_source}"]
        for case in self.cases:
            lines.append(
                f"\n== {case.label}: r = {case.rows}, Cond(W) = {case.cond:.4g}, "
                f"S = {case.scaling:.3g}"
            )
            lines.append("dW = 0:   k       |dY|/|Y|   |dX|/|X|   k|dY||X|/(|Y||dX|)")
            lines += [
                f"        {r[0]:<7g} {r[1]:>10.3g} {r[2]:>10.3g} {r[3]:>12.3g}" for r in case.on_y
            ]
            lines.append("dY = 0:   k       |dW|/|W|   |dX|/|X|   Cond(W+dW)")
            lines += [
                f"        {r[0]:<7g} {r[1]:>10.3g} {r[2]:>10.3g} {r[3]:>12.5g}" for r in case.on_w
            ]
            lines.append("both:     k       |dY|/|Y|   |dW|/|W|   |dX|/|X|")
            lines += [
                f"        {r[0]:<7g} {r[1]:>10.3g} {r[2]:>10.3g} {r[3]:>10.3g}"
                for r in case.on_both
            ]
            lines.append(f"k = {case.parameter_k:g}, dW = 0:")
            lines.append(f"{'':8}{'X':>9} {'X^':>9} {'X-X^':>9} {'(X-X^)/X':>9} {'sigma_X':>9}")
            for name, row in zip(self.names, case.parameters, strict=True):
                cells = [f"{v:>9.4f}" if np.isfinite(v) else f"{'n/a':>9}" for v in row]
                lines.append(f"{name:<8}" + " ".join(cells))
        negligible = int(np.count_nonzero(self.negligible))
        if negligible:
            lines.append(
                f"n/a: {negligible} of {len(self.names)} parameters have |X| below "
                f"{NEGLIGIBLE_RTOL:g} max|X| (zero to rounding): their relative error is "
                "not defined"
            )
        return "\n".join(lines)

    @property
    def negligible(self) -> np.ndarray:
        """Whether each |X| is negligible (its relative error is then NaN)."""
        return _negligible(self.reference)


def _negligible(x: np.ndarray) -> np.ndarray:
    return np.abs(x) <= NEGLIGIBLE_RTOL * np.abs(x).max()


def _points(item: object) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(item, Trajectory):
        if item.excitation is not None:
            return np.asarray(item.excitation.q), np.asarray(item.excitation.qd)
        return item.q[1:-1], item.qd[1:-1]
    if isinstance(item, (ExcitationResult, ExcitationRecord)):
        return np.asarray(item.q), np.asarray(item.qd)
    try:
        q, qd = item  # type: ignore[misc]
        return np.asarray(q, dtype=float), np.asarray(qd, dtype=float)  # type: ignore[has-type]
    except (TypeError, ValueError):
        raise OptionError(
            "trajectories: expected Trajectory, ExcitationResult or (q, qd) items, "
            f"got {type(item).__name__}",
            argument="trajectories",
        ) from None


def noise_study(
    robot: Robot,
    base: BaseParameters,
    trajectories: Sequence[object],
    k: Sequence[float] = (0.001, 0.01, 0.1),
    *,
    seed: int = 0,
    parameter_k: float = 0.01,
    labels: Sequence[str] | None = None,
    executor: Any = None,
) -> NoiseStudy:
    """The experiments of section 6.3 (Tables 3-12) on Y = W X.

    X is the robot's ``reference_values`` where it has them (the paper robot: Table 6),
    else ``base.values(robot)``. For each observation matrix W (from the points of a
    Trajectory or ExcitationResult, or (q, qd) arrays) and each k, zero-mean Gaussian
    noise perturbs Y (σ = k/4 max|Y|), the points (σ = k/4 |q_F - q_I| on q and k/4 q̇_M
    on q̇, giving W + δW), or both, and X̂ is the least-squares solution by SVD. The
    relative error of a parameter whose |X| is negligible is NaN (see
    :class:`NoiseCase`), and :meth:`NoiseStudy.format` says so.

    Parameters
    ----------
    robot, base
        The robot and its base parameters.
    trajectories
        The observation matrices to compare (e.g. an optimised and a random one).
    k
        Noise levels.
    seed
        Seed of the noise; each (trajectory, k, kind) draws from its own stream.
    parameter_k
        Noise level of the per-parameter table (the paper: 0.01 at r = 30, Tables 6-7;
        0.001 at r = 15, Tables 11-12).
    labels
        Names of the trajectories in the tables.
    executor
        A ``concurrent.futures.Executor`` or a ``dask.distributed.Client``: each
        observation matrix's draws run there (the result is the serial one).
    """
    if robot.reference_values:
        missing = [name for name in base.names if name not in robot.reference_values]
        if missing:
            raise OptionError(
                f"robot.reference_values lacks base parameters {missing}", argument="robot"
            )
        x = np.array([robot.reference_values[name] for name in base.names])
        source = robot.reference_source
    else:
        x = base.values(robot)
        source = f"base.values of {robot.name}'s URDF inertials"
    levels = [float(v) for v in k]
    if not levels or any(not np.isfinite(v) or v < 0 for v in levels):
        raise OptionError(f"k: expected non-negative noise levels, got {k!r}", argument="k")
    labels = list(labels) if labels is not None else [f"W{i + 1}" for i in range(len(trajectories))]
    if len(labels) != len(trajectories):
        raise OptionError(
            f"labels: {len(labels)} labels for {len(trajectories)} trajectories", argument="labels"
        )
    robot.limits.require_finite("qd_max")  # the noise on q̇ is k/4 q̇_M
    settings = (robot, base, x, levels, seed, float(parameter_k))
    jobs = [(index, _points(item), label) for index, (item, label) in
            enumerate(zip(trajectories, labels, strict=True))]  # fmt: skip
    pool = as_executor(executor)
    if pool is None:
        cases = [_noise_case(settings, *job) for job in jobs]
    else:  # the draws of each W on the executor; each (W, k) has its own seeded stream
        light = (dataclasses.replace(robot, visual_model=None), *settings[1:])
        cases = [f.result() for f in [pool.submit(_noise_case, light, *job) for job in jobs]]
    return NoiseStudy(names=base.names, reference=x, reference_source=source, cases=tuple(cases))


def _noise_case(
    settings: tuple[Robot, BaseParameters, np.ndarray, list[float], int, float],
    index: int,
    points: tuple[np.ndarray, np.ndarray],
    label: str,
) -> NoiseCase:
    """The perturbations of section 6.3 for one observation matrix (seeded by index)."""
    robot, base, x, levels, seed, parameter_k = settings
    limits = robot.limits
    q, qd = points
    w = observation_matrix(robot, base, q, qd)
    y = w @ x
    norm_x, norm_y, norm_w = np.linalg.norm(x), np.linalg.norm(y), np.linalg.norm(w, 2)
    kappa = condition_number(w)
    on_y, on_w, on_both = [], [], []
    for level_index, level in enumerate(levels):
        rng = np.random.default_rng([seed, index, level_index])
        dy = rng.normal(size=y.shape) * level / 4 * np.abs(y).max()
        dq = rng.normal(size=q.shape) * level / 4 * limits.q_range
        dqd = rng.normal(size=qd.shape) * level / 4 * limits.qd_max
        dw = observation_matrix(robot, base, q + dq, qd + dqd) - w
        # δW = 0
        dx = solve(w, y + dy).x - x
        ratio = np.linalg.norm(dx) / norm_x
        rel_y = np.linalg.norm(dy) / norm_y
        on_y.append((level, rel_y, ratio, kappa * rel_y / ratio if ratio > 0 else np.inf))
        # δY = 0
        dx = solve(w + dw, y).x - x
        on_w.append((level, np.linalg.norm(dw, 2) / norm_w, np.linalg.norm(dx) / norm_x,
                     condition_number(w + dw)))  # fmt: skip
        # both
        dx = solve(w + dw, y + dy).x - x
        on_both.append((level, rel_y, np.linalg.norm(dw, 2) / norm_w,
                        np.linalg.norm(dx) / norm_x))  # fmt: skip
    rng = np.random.default_rng([seed, index, len(levels)])
    sigma = parameter_k / 4 * np.abs(y).max()
    dy = rng.normal(size=y.shape) * sigma
    fit = solve(w, y + dy, sigma=sigma)  # σ_X with the known σ_ρ, as in section 6.3
    negligible = _negligible(x)
    safe = np.where(negligible, 1.0, x)
    relative = np.where(negligible, np.nan, (x - fit.x) / safe)
    table = np.column_stack([x, fit.x, x - fit.x, relative, fit.std])
    return NoiseCase(
        label=label,
        rows=w.shape[0],
        cond=kappa,
        scaling=scaling(w),
        on_y=np.array(on_y),
        on_w=np.array(on_w),
        on_both=np.array(on_both),
        parameter_k=float(parameter_k),
        parameters=table,
    )

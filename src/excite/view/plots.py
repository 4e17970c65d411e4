"""Figures with matplotlib (imported on demand): Figs. 2-5 and identification results."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import OptionError
from ..identification.identification import Identification
from ..model.limits import Limits
from ..motion.trajectory import Trajectory

__all__ = ["plot_condition_vs_rows", "plot_identification", "plot_trajectory"]


def _pyplot() -> Any:
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise OptionError(
            'plots need matplotlib: pip install "excite[plot]" (or pip install matplotlib)'
        ) from None
    return plt


def plot_trajectory(traj: Trajectory, limits: Limits | None = None, *, samples: int = 2000) -> Any:
    """q, q̇, q̈ of each joint against time with the limits dashed (Figs. 3-5).

    Returns the matplotlib Figure: one row per joint, columns q, q̇, q̈; the point
    times are marked on the time axis.
    """
    plt = _pyplot()
    limits = traj.limits if limits is None else limits
    t = np.linspace(0.0, traj.duration, samples)
    q, qd, qdd = traj.sample(t)
    n = traj.n
    fig, axes = plt.subplots(n, 3, figsize=(12, 2.4 * n), sharex=True, squeeze=False)
    bounds = [(limits.q_min, limits.q_max), (-limits.qd_max, limits.qd_max),
              (-limits.qdd_max, limits.qdd_max)]  # fmt: skip
    for j in range(n):
        for column, (values, label, (lo, hi)) in enumerate(
            zip((q, qd, qdd), _QUANTITIES, bounds, strict=True)
        ):
            ax = axes[j, column]
            ax.plot(t, values[:, j], lw=1.0)
            for bound in (lo[j], hi[j]):
                if np.isfinite(bound):
                    ax.axhline(bound, color="k", ls="--", lw=0.8)
            ax.plot(traj.times, np.interp(traj.times, t, values[:, j]), "o", ms=2.5, color="C3")
            ax.set_ylabel(f"{traj.joint_names[j]}\n{label}", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    fig.suptitle(f"exciting trajectory, {traj.segments} segments, {traj.duration:.1f} s")
    fig.tight_layout()
    return fig


#: Axis labels with units (a joint is revolute, in rad, or prismatic, in m).
_QUANTITIES = ("q (rad | m)", "q̇ (rad/s | m/s)", "q̈ (rad/s² | m/s²)")


def plot_condition_vs_rows(
    rows: Sequence[int],
    random_min: Sequence[float],
    random_mean: Sequence[float],
    random_max: Sequence[float],
    optimum: Sequence[float] | None = None,
) -> Any:
    """Cond(W) against r (Fig. 2): random sequences (min, mean, max) and the optimum.

    The inputs are the columns of Table 2, e.g. from
    ``excite.benchmarks.studies.table2_rows(robot, rows)``. Returns the Figure.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.fill_between(rows, random_min, random_max, alpha=0.25, label="random (min-max)")
    ax.plot(rows, random_mean, "o-", label="random (mean)")
    if optimum is not None:
        ax.plot(rows, optimum, "s-", label="optimised")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("r (rows of W)")
    ax.set_ylabel("Cond(W)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def plot_identification(ident: Identification, truth: ArrayLike | None = None) -> Any:
    """Estimates with 2σ bars (SI units: kg m², kg m, kg; N m s/rad, N m for friction),
    beside the true values when given, and then a second panel with each estimate's
    error in units of its σ, (estimate - truth) / σ, which stays finite where a true
    value is 0 (19 of a UR5's 36 base parameters). Returns the Figure."""
    plt = _pyplot()
    count = len(ident.names)
    x = np.arange(count)
    rows = 2 if truth is not None else 1
    fig, axes = plt.subplots(rows, 1, figsize=(max(6, 0.45 * count), 3.5 * rows),
                             sharex=True, squeeze=False)  # fmt: skip
    ax = axes[0, 0]
    ax.errorbar(x, ident.estimate, yerr=2 * ident.std, fmt="o", capsize=3, label="estimate ± 2σ")
    ax.set_ylabel("value (SI)")
    if truth is not None:
        values = np.asarray(truth, dtype=float)
        if values.shape != (count,) and values.shape[0] <= count:
            values = np.concatenate([values, np.full(count - values.shape[0], np.nan)])
        ax.plot(x, values, "x", color="C3", label="truth")
        with np.errstate(divide="ignore", invalid="ignore"):
            z = (ident.estimate - values) / ident.std
        low = axes[1, 0]
        low.bar(x, z, color="C0")
        for level in (-3.0, 3.0):
            low.axhline(level, color="k", ls="--", lw=0.8)
        low.set_ylabel("(estimate - truth) / σ")
    axes[-1, 0].set_xticks(x, ident.names, rotation=60)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_title(f"{ident.model} model, Cond(W) = {ident.cond:.3g}")
    ax.legend()
    fig.tight_layout()
    return fig

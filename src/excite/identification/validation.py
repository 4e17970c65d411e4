"""Cross-validation: an estimate judged on the motions it was not fitted on.

A model fitted on one log reproduces that log's torques better than any other's: what a
user needs is the torques of other motions (the tasks the arm will do). A real log
repeated in time measures repeatability; two logs of different motions measure
generalisation. :func:`cross_validate` fits on each log (or each fold of one log, in
time) and predicts every other one, with :meth:`Identification.residuals
<excite.identification.identification.Identification.residuals>`: per joint and overall,
relative to the measured torques and as an RMSE in N m, over the samples away from the
filter's edges.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DataError, OptionError
from ..model.base import BaseParameters
from ..model.robot import Robot
from .identification import Identification, TorqueResiduals, identify
from .measurements import Measurements, check_moving

__all__ = ["CrossValidation", "HeldOut", "cross_validate"]


@dataclass(frozen=True, eq=False)
class HeldOut:
    """One fit judged on one other log: ``fitted`` and ``predicted`` index
    :attr:`CrossValidation.labels`."""

    fitted: int
    predicted: int
    residuals: TorqueResiduals


@dataclass(frozen=True, eq=False)
class CrossValidation:
    """Every fit against every log it was not fitted on.

    Attributes
    ----------
    labels
        The logs or folds, in order (``log 1``, or ``fold 1 (0.0-4.2 s)``).
    pairs
        One :class:`HeldOut` per (fitted, predicted) pair, fitted ≠ predicted.
    joint_names
        The robot's joints, the columns of the per-joint figures.
    fits
        The estimate of each log or fold.
    """

    labels: tuple[str, ...]
    pairs: tuple[HeldOut, ...]
    joint_names: tuple[str, ...]
    fits: tuple[Identification, ...]

    @property
    def overall(self) -> float:
        """Mean over the pairs of ‖τ - τ̂‖ / ‖τ‖ (each pair's over all joints)."""
        return float(np.mean([pair.residuals.overall for pair in self.pairs]))

    @property
    def worst(self) -> float:
        """The largest pair's ‖τ - τ̂‖ / ‖τ‖."""
        return float(max(pair.residuals.overall for pair in self.pairs))

    @property
    def rmse(self) -> float:
        """Mean over the pairs of the RMSE over all joints and samples (N m)."""
        return float(np.mean([pair.residuals.overall_rmse for pair in self.pairs]))

    def table(self) -> str:
        """One line per pair: per-joint and overall relative errors, then the RMSE."""
        width = max(len(label) for label in self.labels)
        column = max(8, *(len(name) for name in self.joint_names))
        lines = [
            f"{'fitted on':<{width}}  {'predicted':<{width}}  "
            + " ".join(f"{name:>{column}}" for name in self.joint_names)
            + f"  {'overall':>8}  {'RMSE N m':>8}"
        ]
        for pair in self.pairs:
            res = pair.residuals
            lines.append(
                f"{self.labels[pair.fitted]:<{width}}  {self.labels[pair.predicted]:<{width}}  "
                + " ".join(f"{e:>{column}.2%}" for e in res.per_joint)
                + f"  {res.overall:>8.2%}  {res.overall_rmse:>8.4g}"
            )
        lines.append(
            f"mean of the held-out errors {self.overall:.2%} (worst {self.worst:.2%}), "
            f"RMSE {self.rmse:.4g} N m"
        )
        return "\n".join(lines)


def _folds(log: Measurements, folds: int) -> tuple[list[Measurements], list[str]]:
    """``folds`` contiguous pieces of one log, of equal duration."""
    edges = np.linspace(log.t[0], log.t[-1], folds + 1)
    pieces, labels = [], []
    for k in range(folds):
        last = k == folds - 1
        keep = (log.t >= edges[k]) & ((log.t <= edges[k + 1]) if last else (log.t < edges[k + 1]))
        try:
            pieces.append(log.select(keep))
        except DataError as exc:
            raise OptionError(f"folds: fold {k + 1} of {folds} is too short ({exc})",
                              argument="folds") from None  # fmt: skip
        labels.append(f"fold {k + 1} ({edges[k]:.1f}-{edges[k + 1]:.1f} s)")
    return pieces, labels


def cross_validate(
    robot: Robot,
    base: BaseParameters,
    logs: Measurements | Sequence[Measurements],
    *,
    folds: int | None = None,
    **options: Any,
) -> CrossValidation:
    """Fit on each log (or fold) and predict each of the others.

    Parameters
    ----------
    robot, base
        As for :func:`~excite.identification.identification.identify`.
    logs
        Two or more logs of the robot (different motions: what generalisation means), or
        one log with ``folds``.
    folds
        Cut one log into this many contiguous pieces of equal duration (at least two),
        each fitted on its own and predicting the others: a time split, which on a
        repeated motion measures repeatability rather than generalisation.
    options
        :func:`~excite.identification.identification.identify`'s keywords (``model``,
        ``friction``, ``physical``, ``transmission``, ...), the same for every fit. The
        energy model takes ``windows="auto"`` or a length in seconds here (each log's
        own clock); other windows belong to one log and are refused.

    Returns
    -------
    CrossValidation
    """
    many = list(logs) if not isinstance(logs, Measurements) else [logs]
    if not all(isinstance(log, Measurements) for log in many):
        raise OptionError("logs: expected excite.Measurements (one, or a list of them)",
                          argument="logs")  # fmt: skip
    windows = options.get("windows")
    if windows is not None and (
        isinstance(windows, bool) or not isinstance(windows, (str, int, float))
    ):
        raise OptionError(
            "windows: cross-validation takes 'auto' or a window length in seconds (each "
            "log's own clock), not the windows of one log",
            argument="windows",
        )
    if folds is not None:
        if len(many) != 1:
            raise OptionError(f"folds: cuts one log; {len(many)} logs are folds already",
                              argument="folds")  # fmt: skip
        if isinstance(folds, bool) or not isinstance(folds, (int, np.integer)) or folds < 2:
            raise OptionError(f"folds: expected an integer >= 2, got {folds!r}",
                              argument="folds")  # fmt: skip
        many, labels = _folds(many[0], int(folds))
    else:
        if len(many) < 2:
            raise OptionError(
                f"logs: cross-validation needs at least two logs, got {len(many)}; or cut "
                "one into folds (folds=K)",
                argument="logs",
            )
        labels = [f"log {k + 1}" for k in range(len(many))]
    for label, log in zip(labels, many, strict=True):
        check_moving(log, label)
    fits = []
    for label, log in zip(labels, many, strict=True):
        try:
            fits.append(identify(robot, base, log, **options))
        except DataError as exc:
            raise DataError(f"{label}: {exc}", row=exc.row, column=exc.column) from None
    pairs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a joint that never moves: 0/0
        for i, fit in enumerate(fits):
            for j, log in enumerate(many):
                if i != j:
                    pairs.append(HeldOut(i, j, fit.residuals(log)))
    return CrossValidation(tuple(labels), tuple(pairs), tuple(robot.joint_names), tuple(fits))

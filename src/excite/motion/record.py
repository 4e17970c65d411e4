"""The record of an optimisation of section 4 that a trajectory keeps.

:class:`ExcitationRecord` holds the optimised points and the figures of the run (Cond,
S, criterion, method, seed, starts, timings), all plain values that go into a
trajectory's JSON, and not the problem with its robot and Pinocchio model, nor W and
the history (:class:`~excite.experiment.excitation.ExcitationResult` has those).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..errors import OptionError

__all__ = ["ExcitationLike", "ExcitationRecord", "Recorded", "as_record"]


class Recorded(Protocol):
    """Anything with an ExcitationRecord (an ExcitationResult)."""

    @property
    def record(self) -> ExcitationRecord: ...


@dataclass(frozen=True, eq=False)
class ExcitationRecord:
    """What a trajectory keeps of the optimisation of section 4: its points and figures.

    Attributes
    ----------
    q, qd
        (r+1, n) positions and velocities of the optimised points.
    cond
        The 2-norm condition of W (eq. 16) at the points.
    scaling
        S of eq. (19).
    rows
        r.
    criterion, method, weights
        As given to :func:`~excite.experiment.excitation.optimize_excitation`.
    seed, starts
        The seed and the number of seeded starts.
    seconds
        Wall time of the whole optimisation (all starts).
    n_d
        Number of variables.
    inert_joints
        Names of the joints left out of the variables.
    start_conds, start_costs
        The final 2-norm condition and cost f of each start, in seed order.
    rest_rows
        Whether W included the rows to and from the rest points (then ``cond`` is that
        of the matrix an identification from the whole trajectory gets).
    attempts
        How many optimisations :func:`~excite.experiment.design.exciting_trajectory` ran
        (1 for a plain :func:`~excite.experiment.excitation.optimize_excitation`);
        ``seconds`` covers them all.
    collisions
        What the design kept clear of and the least clearance it found (a line), or why
        collisions were not checked; empty for a plain optimisation.
    clearance
        The least distance (m) on the collision meshes over the trajectory; ``inf`` when
        not checked.
    torque_cond
        The dynamic model's yardstick: the 2-norm condition of the torque base regressor
        stacked along the trajectory (at ``DESIGN_RATE``, each joint's rows divided by 2 %
        of its smooth peak torque, the columns scaled to unit norm;
        :class:`~excite.experiment.torque_criterion.TorqueCriterion`, ``kind="cond"``),
        whichever model the design was made for; NaN for a plain optimisation (no path).
    """

    q: np.ndarray
    qd: np.ndarray
    cond: float
    scaling: float
    rows: int
    criterion: str
    method: str
    weights: tuple[float, float]
    seed: int
    starts: int
    seconds: float
    n_d: int
    inert_joints: tuple[str, ...]
    start_conds: tuple[float, ...]
    start_costs: tuple[float, ...]
    rest_rows: bool = False
    attempts: int = 1
    collisions: str = ""
    clearance: float = float("inf")
    torque_cond: float = float("nan")

    def __post_init__(self) -> None:
        # plain types whatever was given (numpy scalars, lists from JSON)
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if item.name in ("q", "qd"):
                value = np.array(value, dtype=float)
                value.setflags(write=False)
            elif item.name == "inert_joints":
                value = tuple(str(v) for v in value)
            elif item.name in ("weights", "start_conds", "start_costs"):
                value = tuple(float(v) for v in value)
            elif item.name in ("rows", "seed", "starts", "n_d", "attempts"):
                value = int(value)
            elif item.name == "rest_rows":
                value = bool(value)
            elif item.name in ("criterion", "method", "collisions"):
                value = str(value)
            elif item.name == "clearance" and value is None:  # JSON has no inf
                value = float("inf")
            elif item.name == "torque_cond" and value is None:  # nor NaN
                value = float("nan")
            else:
                value = float(value)
            object.__setattr__(self, item.name, value)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-able values, one per field."""
        out: dict[str, Any] = {}
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if isinstance(value, np.ndarray):
                value = value.tolist()
            elif isinstance(value, tuple):
                value = list(value)
            elif isinstance(value, float) and not np.isfinite(value):
                value = None
            out[item.name] = value
        return out

    @classmethod
    def from_dict(cls, document: dict[str, Any]) -> ExcitationRecord:
        """The inverse of :meth:`as_dict` (KeyError, TypeError or ValueError on a bad
        document)."""
        return cls(
            **{
                item.name: document[item.name]
                for item in dataclasses.fields(cls)
                if item.name in document or item.default is dataclasses.MISSING
            }
        )

    def __getattr__(self, name: str) -> Any:
        # what ExcitationResult has and the record does not keep (excite 0.1's
        # Trajectory.excitation was the whole result)
        if name in _NOT_KEPT:
            raise AttributeError(
                f"ExcitationRecord has no {name!r}: a trajectory keeps the points and figures "
                f"of its optimisation, not {_NOT_KEPT[name]}"
            )
        raise AttributeError(f"'ExcitationRecord' object has no attribute {name!r}")


#: What ``excitation=`` accepts: a record, or a result (kept as its record).
ExcitationLike = ExcitationRecord | Recorded


def as_record(excitation: ExcitationLike | None) -> ExcitationRecord | None:
    """The record itself, an ExcitationResult's record, or None.

    Raises
    ------
    OptionError
        Anything else.
    """
    if excitation is None or isinstance(excitation, ExcitationRecord):
        return excitation
    record = getattr(excitation, "record", None)
    if not isinstance(record, ExcitationRecord):
        raise OptionError(
            "excitation: expected an ExcitationRecord or an ExcitationResult, got "
            f"{type(excitation).__name__}",
            argument="excitation",
        )
    return record


_NOT_KEPT = {
    "W": "W (excite.observation_matrix(robot, base, record.q, record.qd) gives it)",
    "history": "its history (optimize_excitation's result has it)",
    "problem": "the problem and its Pinocchio model (excite.experiment.build_problem builds it)",
}

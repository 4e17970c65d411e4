"""Transmissions: the gears (and couplings) between the motors and the joints.

Many arms log the **motor** side: encoder angles and motor torques (or currents)
before the gears, and some couple motors to several joints (the Stäubli TX40's motor 6
turns with joints 5 and 6). A :class:`Transmission` is the linear map between the two
sides, the convention of Khalil & Dombre (2002) and FIGAROH::

    q_motor = R q,      τ = Rᵀ τ_motor     (power balance: τᵀ q̇ = τ_motorᵀ q̇_motor)

with R the (n, n) ``matrix``: row m says how motor m's angle follows the joints
(``R = diag(N)`` for gear ratios N; a coupled motor has more than one non-zero in its
row). :meth:`~excite.identification.measurements.Measurements.to_joint_side` turns a
motor-side log into the joint-side log that the rigid-body model explains, and
``identify(..., transmission=)`` puts the rotor inertias and friction on the motor axes
(:mod:`excite.identification.terms`), where they act: motor m's viscous friction
Fv_m q̇_m reaches the joints as Rᵀ e_m Fv_m (R q̇)_m, its rotor inertia as
Rᵀ diag(Ia) R q̈, with off-diagonal terms where a motor is coupled.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ExciteWarning, OptionError

__all__ = ["SINGULAR_CONDITION", "Transmission", "encoder_offsets", "matrix_of", "warn_motor_side"]

#: A matrix whose condition number exceeds this is singular for a transmission.
SINGULAR_CONDITION = 1e12


@dataclass(frozen=True, eq=False)
class Transmission:
    """The map q_motor = ``matrix`` @ q, τ = ``matrix``ᵀ τ_motor (module docstring).

    Attributes
    ----------
    matrix
        (n, n) finite and invertible: row m is motor m, column j joint j (the robot's
        joint order).
    """

    matrix: np.ndarray

    def __post_init__(self) -> None:
        try:
            matrix = np.array(self.matrix, dtype=float)
        except (TypeError, ValueError):
            raise OptionError(
                f"matrix: expected an (n, n) array of numbers, got {self.matrix!r}",
                argument="matrix",
            ) from None
        if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or matrix.size == 0:
            raise OptionError(
                f"matrix: expected a square (n, n) array, got shape {matrix.shape}",
                argument="matrix",
            )
        bad = np.argwhere(~np.isfinite(matrix))
        if bad.size:
            m, j = (int(i) for i in bad[0])
            raise OptionError(
                f"matrix: entry [{m}, {j}] (motor {m + 1}, joint {j + 1}) is "
                f"{matrix[m, j]!r}, not a finite number",
                argument="matrix",
            )
        for m, row in enumerate(matrix):
            if not np.any(row):
                raise OptionError(
                    f"matrix: row {m} (motor {m + 1}) is zero: the motor turns with no "
                    "joint, so the transmission is singular",
                    argument="matrix",
                )
        cond = float(np.linalg.cond(matrix))
        if not cond < SINGULAR_CONDITION:
            raise OptionError(
                f"matrix: singular (condition number {cond:.3g}): the joints' angles "
                "cannot be recovered from the motors'",
                argument="matrix",
            )
        matrix.setflags(write=False)
        object.__setattr__(self, "matrix", matrix)

    @classmethod
    def from_ratios(
        cls, ratios: ArrayLike, coupling: Mapping[tuple[int, int], float] | None = None
    ) -> Transmission:
        """Gear ratios on the diagonal (q_motor_m = N_m q_m, negative for a reversed
        motor), and ``coupling={(motor, joint): value}`` (0-based) the off-diagonal
        entries: the TX40's ``{(5, 4): 32.0}`` (motor 6 turns 32 times for a turn of joint 5
        as of joint 6)."""
        try:
            n = np.array(ratios, dtype=float)
        except (TypeError, ValueError):
            raise OptionError(f"ratios: expected numbers, got {ratios!r}",
                              argument="ratios") from None  # fmt: skip
        if n.ndim != 1 or n.size == 0:
            raise OptionError(f"ratios: expected one ratio per joint, got shape {n.shape}",
                              argument="ratios")  # fmt: skip
        zero = np.flatnonzero(~(np.isfinite(n) & (n != 0)))
        if zero.size:
            raise OptionError(
                f"ratios: joint {int(zero[0]) + 1}'s ratio is {n[zero[0]]!r}; a gear ratio is "
                "a finite non-zero number",
                argument="ratios",
            )
        matrix = np.diag(n)
        if coupling is not None and not isinstance(coupling, Mapping):
            raise OptionError(
                "coupling: expected {(motor, joint): value} (0-based indices), got "
                f"{type(coupling).__name__}",
                argument="coupling",
            )
        for key, value in (coupling or {}).items():
            try:
                m, j = key
                if not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool)
                           for i in (m, j)):  # fmt: skip
                    raise TypeError
                value = float(value)
            except (TypeError, ValueError):
                raise OptionError(
                    "coupling: expected (motor, joint) pairs of 0-based integer indices and "
                    f"numbers, got {key!r}: {value!r}",
                    argument="coupling",
                ) from None
            if not (0 <= m < n.size and 0 <= j < n.size) or m == j:
                raise OptionError(
                    f"coupling: ({m}, {j}) is not an off-diagonal entry of a {n.size}-joint "
                    "transmission (0-based motor, joint)",
                    argument="coupling",
                )
            matrix[m, j] = value
        return cls(matrix)

    # -- the two sides ------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints (and motors)."""
        return int(self.matrix.shape[0])

    @property
    def coupled(self) -> tuple[int, ...]:
        """The motors (0-based) that turn with more than one joint."""
        return tuple(int(m) for m in np.flatnonzero(np.count_nonzero(self.matrix, axis=1) > 1))

    def motor_positions(self, q: ArrayLike) -> np.ndarray:
        """q_motor = R q for (N, n) joint positions (or velocities, accelerations)."""
        return np.asarray(q, dtype=float) @ self.matrix.T

    def joint_positions(self, q_motor: ArrayLike) -> np.ndarray:
        """q = R⁻¹ q_motor for (N, n) motor positions (or velocities, accelerations)."""
        return np.linalg.solve(self.matrix, np.asarray(q_motor, dtype=float).T).T

    def joint_torques(self, tau_motor: ArrayLike) -> np.ndarray:
        """τ = Rᵀ τ_motor for (N, n) motor torques."""
        return np.asarray(tau_motor, dtype=float) @ self.matrix

    def motor_torques(self, tau: ArrayLike) -> np.ndarray:
        """τ_motor = R⁻ᵀ τ for (N, n) joint torques."""
        return np.linalg.solve(self.matrix.T, np.asarray(tau, dtype=float).T).T

    def reflected_inertia(self, rotor_inertias: ArrayLike) -> np.ndarray:
        """Rᵀ diag(Ia) R: the motors' rotor inertias (kg m², one per motor) as the joints
        feel them, (n, n), off-diagonal where a motor is coupled."""
        ia = np.asarray(rotor_inertias, dtype=float)
        return self.matrix.T @ (ia[:, None] * self.matrix)

    # -- files ------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """``{"matrix": [[...], ...]}``, what :meth:`from_json` reads."""
        return {"matrix": self.matrix.tolist()}

    @classmethod
    def from_dict(cls, value: Any, source: str = "transmission") -> Transmission:
        """From ``{"matrix": [[...]]}`` or ``{"ratios": [...], "coupling": [[motor, joint,
        value], ...]}`` (0-based), as :meth:`to_dict` writes or a user does by hand."""
        if not isinstance(value, Mapping) or not ({"matrix", "ratios"} & set(value)):
            raise OptionError(
                f"{source}: expected an object with 'matrix' (rows: motors) or 'ratios' "
                "(and 'coupling': [[motor, joint, value], ...], 0-based)",
                argument="transmission",
            )
        try:
            if "matrix" in value:
                return cls(value["matrix"])
            coupling = {(int(m), int(j)): float(v) for m, j, v in value.get("coupling", [])}
            return cls.from_ratios(value["ratios"], coupling)
        except OptionError as exc:
            raise OptionError(f"{source}: {exc}", argument="transmission") from None
        except (TypeError, ValueError):
            raise OptionError(
                f"{source}: 'coupling' must be a list of [motor, joint, value] triples",
                argument="transmission",
            ) from None

    @classmethod
    def from_json(cls, path: str | os.PathLike[str]) -> Transmission:
        """Read a transmission file (:meth:`from_dict`'s layouts)."""
        path = Path(path)
        try:
            value = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise OptionError(f"{path}: cannot read the transmission: {exc}",
                              argument="transmission") from None  # fmt: skip
        return cls.from_dict(value, str(path))


def matrix_of(transmission: object, n: int, of: str) -> np.ndarray | None:
    """A ``transmission=`` argument's matrix (None for None), checked to be a
    :class:`Transmission` of ``n`` motors; ``of`` names what has the n joints."""
    if transmission is None:
        return None
    if not isinstance(transmission, Transmission):
        raise OptionError(
            f"transmission: expected an excite.Transmission, got {type(transmission).__name__}",
            argument="transmission",
        )
    if transmission.n != n:
        raise OptionError(f"transmission: {transmission.n} motors for {of}'s {n} joints",
                          argument="transmission")  # fmt: skip
    return transmission.matrix


def encoder_offsets(offsets: ArrayLike | None, n: int) -> np.ndarray:
    """``offsets=``: the n joint angles at the encoders' zeros (zeros for None), finite,
    or an OptionError."""
    try:
        shift = np.zeros(n) if offsets is None else np.asarray(offsets, dtype=float)
    except (TypeError, ValueError):
        shift = np.full(n + 1, np.nan)  # refused below
    if shift.shape != (n,) or not np.isfinite(shift).all():
        raise OptionError(f"offsets: expected {n} finite joint angles, got {offsets!r}",
                          argument="offsets")  # fmt: skip
    return shift


def warn_motor_side(
    q: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    names: tuple[str, ...],
    kinds: tuple[str, ...],
) -> None:
    """Warn when a log's angles look motor-side: a revolute or prismatic joint beyond its
    range by more than the range's own width (a gear ratio of 10 puts a joint's motor
    angle ~10 ranges out). Continuous joints turn freely and are not judged."""
    width = q_max - q_min
    beyond = np.maximum(q.max(axis=0) - q_max, q_min - q.min(axis=0))
    far = [
        f"{name} ({float(q[:, j].min()):.3g} to {float(q[:, j].max()):.3g}, range "
        f"{float(q_min[j]):.3g} to {float(q_max[j]):.3g})"
        for j, name in enumerate(names)
        if kinds[j] != "continuous" and beyond[j] > width[j]
    ]
    if far:
        warnings.warn(
            f"the log's angles lie far beyond the joint ranges: {', '.join(far)}; a motor-side "
            "log? convert it with log.to_joint_side(excite.Transmission.from_ratios(...))",
            ExciteWarning,
            stacklevel=3,
        )

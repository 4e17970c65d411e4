"""Base parameters: the identifiable combinations of the standard parameters.

The energy model ΔH = Δh X (eq. 5) does not determine all 10n standard parameters:
some columns of Δh are zero (the parameter has no effect) and others are linear
combinations of the rest. The b base parameters β = K X are what the data determine
(section 2; Gautier 1990's numeric method). They are found here from Δh rows at
random states:

1. columns whose norm is negligible next to the largest column of the same kind
   (inertia, first moment, mass: the comparison is unit-free) are unidentifiable;
2. the remaining columns, scaled to unit norm, are factorised by a QR decomposition
   taken in a fixed priority order: ``|R_kk|`` is the distance of column k from the
   span of the columns before it, so column k is kept when ``|R_kk| > tolerance``
   and regrouped otherwise. The order, link 1 first and per link
   ``XX XY XZ YY YZ ZZ MX MY MZ M``, reproduces Khalil's choice (for the paper robot:
   ZZR1 XXR2 XY2 XZR2 YZ2 ZZR2 MXR2 MY2 XXR3 XY3 XZ3 YZ3 ZZ3 MX3 MY3);
3. the regrouping coefficients are the least-squares solution of
   ``Δh_kept C = Δh_regrouped``, so that ``Δh X = Δh_kept (X_kept + C X_regrouped)``.

A QR with column pivoting checks the rank independently (``BaseParameters.rank``).

The tolerance, 1e-6 by default, is relative (columns are unit-norm). Real URDFs carry
rounded numbers (``rpy="1.57079632679 ..."``) that turn exact dependencies into
near-dependencies: example-robot-data's ``kinova`` shows two, at 1.2e-8 and 7e-10
relative, before the clean gap to 1e-16. A tolerance near machine epsilon, or even at
1e-8, would count them as parameters that no experiment can identify. On every
example-robot-data arm tried (ur5, ur10, xarm7, panda, z1, kinova, talos_arm) the
smallest genuine singular value is above 0.1, so 1e-6 sits deep inside the gap on both
sides. When the priority-order count and the pivoted-QR rank disagree, a near-dependency
sits at the tolerance itself; an :class:`~excite.errors.ExciteWarning` says so.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ..errors import ExciteWarning, OptionError, RobotError
from ._sampling import random_states
from .regressor import energy_regressor
from .robot import PARAMETER_KINDS, Robot

__all__ = ["DEFAULT_TOLERANCE", "BaseParameters", "base_parameters"]

#: Relative tolerance of the rank decisions (see the module docstring).
DEFAULT_TOLERANCE = 1e-6

# Kind of each of the 10 parameters of a link: inertia (0), first moment (1), mass (2).
_KIND_GROUP = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1, 2])


@dataclass(frozen=True, eq=False)
class BaseParameters:
    """The base parameters of a robot, β = K X (section 2).

    Attributes
    ----------
    names
        The b base-parameter names: the kept standard parameter's name, with the suffix
        R before the link number when others are regrouped into it (``ZZR1``).
    indices
        Indices of the kept standard parameters in the 10n vector (priority order).
    matrix
        K, of shape (b, 10n): ``beta = matrix @ X_standard``. ``K[:, indices]`` is the
        identity; unidentifiable parameters have zero columns.
    standard_names
        The 10n standard parameter names.
    tolerance
        The relative tolerance used for the rank decisions.
    singular_values
        Singular values of the unit-column Δh matrix of the identifiable columns,
        largest first (a diagnostic: b of them stand clearly above the rest).
    rank
        The rank found independently by QR with column pivoting at the same tolerance;
        it equals ``count``.
    """

    names: tuple[str, ...]
    indices: tuple[int, ...]
    matrix: np.ndarray
    standard_names: tuple[str, ...]
    tolerance: float
    singular_values: np.ndarray
    rank: int

    @property
    def count(self) -> int:
        """b, the number of base parameters."""
        return len(self.names)

    @property
    def kept(self) -> tuple[str, ...]:
        """The standard parameters kept, one per base parameter."""
        return tuple(self.standard_names[i] for i in self.indices)

    @property
    def unidentifiable(self) -> tuple[str, ...]:
        """Standard parameters with no effect on the model (zero columns of K)."""
        zero = ~np.any(self.matrix != 0, axis=0)
        return tuple(name for name, z in zip(self.standard_names, zero, strict=True) if z)

    @property
    def relations(self) -> tuple[str, ...]:
        """Readable regrouping relations, e.g. ``"ZZR1 = ZZ1 + YY2 + YY3 + 0.4 MZ3 + 0.29 M3"``."""
        out = []
        for row, (name, kept) in enumerate(zip(self.names, self.indices, strict=True)):
            terms = [self.standard_names[kept]]
            for col in np.flatnonzero(self.matrix[row]):
                if col == kept:
                    continue
                coef = self.matrix[row, col]
                label = self.standard_names[col]
                sign = "-" if coef < 0 else "+"
                magnitude = f"{abs(coef):.6g}"
                terms.append(
                    f"{sign} {label}" if magnitude == "1" else f"{sign} {magnitude} {label}"
                )
            out.append(f"{name} = " + " ".join(terms))
        return tuple(out)

    def values(self, robot: Robot) -> np.ndarray:
        """β of this robot's URDF inertials: ``matrix @ robot.standard_parameters``."""
        return self.project(robot.standard_parameters)

    def project(self, standard: ArrayLike) -> np.ndarray:
        """β = K X for standard parameters X of shape (10n,) or (N, 10n)."""
        x = np.asarray(standard, dtype=float)
        if x.shape[-1:] != (self.matrix.shape[1],):
            raise OptionError(
                f"standard parameters: expected {self.matrix.shape[1]} values (10 per link), "
                f"got shape {x.shape}",
                argument="standard",
            )
        return x @ self.matrix.T

    def table(self) -> str:
        """A plain-text table: base names and relations."""
        width = max(len(n) for n in self.names)
        lines = [f"{self.count} base parameters (of {len(self.standard_names)} standard)"]
        lines += [
            f"  {name:<{width}}  {relation.split(' = ', 1)[1]}"
            for name, relation in zip(self.names, self.relations, strict=True)
        ]
        return "\n".join(lines)


def sample_rows(robot: Robot, rows: int, seed: int) -> np.ndarray:
    """Δh rows between independent random states within the robot's limits (a joint
    without a finite velocity limit moves within ±1 rad/s or m/s)."""
    q, qd = random_states(robot.limits, 2 * rows, np.random.default_rng(seed))
    h = energy_regressor(robot, q, qd)
    return h[1::2] - h[0::2]


def base_parameters(
    robot: Robot,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    samples: int | None = None,
    seed: int = 0,
) -> BaseParameters:
    """Base parameters by numeric QR on Δh rows of random states (Gautier 1990).

    Parameters
    ----------
    robot
        The robot.
    tolerance
        Relative rank tolerance (see the module docstring for why 1e-6).
    samples
        Number of Δh rows; default ``max(8 * 10n, 200)``.
    seed
        Seed of the random states. The count, kept parameters and names do not depend
        on it; K does only to rounding.

    Returns
    -------
    BaseParameters
    """
    if not (isinstance(tolerance, (int, float)) and 0 < tolerance < 1):
        raise OptionError(
            f"tolerance: expected a number in (0, 1), got {tolerance!r}", argument="tolerance"
        )
    p = 10 * robot.n
    if samples is None:
        samples = max(8 * p, 200)
    if not isinstance(samples, (int, np.integer)) or samples < p:
        raise OptionError(
            f"samples: expected an integer >= 10n = {p}, got {samples!r}", argument="samples"
        )
    delta = sample_rows(robot, int(samples), seed)

    norms = np.linalg.norm(delta, axis=0)
    group = np.tile(_KIND_GROUP, robot.n)
    reference = np.array([norms[group == g].max() for g in range(3)])
    active = np.flatnonzero(norms > tolerance * reference[group])
    if active.size == 0:
        raise RobotError(
            f"{robot.name}: the robot's energy does not depend on any inertial parameter",
            path=str(robot.urdf_path),
        )
    scaled = delta[:, active] / norms[active]

    # Greedy selection in priority order: |R_kk| is the distance of column k from the
    # span of the columns before it (all unit norm).
    r = scipy.linalg.qr(scaled, mode="r", pivoting=False)[0]
    diagonal = np.abs(np.diag(r))
    keep = diagonal > tolerance
    kept = active[keep]
    regrouped = active[~keep]

    # Independent rank check: QR with column pivoting.
    r_pivoted = scipy.linalg.qr(scaled, mode="r", pivoting=True)[0]
    pivots = np.abs(np.diag(r_pivoted))
    rank = int(np.count_nonzero(pivots > tolerance * pivots[0]))
    singular_values = scipy.linalg.svdvals(scaled)
    if rank != kept.size:
        warnings.warn(
            f"{robot.name}: {kept.size} base parameters in priority order but rank {rank} by "
            f"pivoted QR at tolerance {tolerance:g}: a near-dependency lies at the tolerance "
            f"(singular values {singular_values[min(kept.size, rank) - 1 : rank + 1]}); "
            "pass another tolerance= to base_parameters",
            ExciteWarning,
            stacklevel=2,
        )

    # Regrouping coefficients, solved on unit columns and scaled back.
    kept_scaled = scaled[:, keep]
    coefficients = np.zeros((kept.size, regrouped.size))
    if regrouped.size:
        solution = scipy.linalg.lstsq(kept_scaled, scaled[:, ~keep])[0]
        solution[np.abs(solution) < tolerance] = 0.0
        coefficients = solution * norms[regrouped][None, :] / norms[kept][:, None]

    matrix = np.zeros((kept.size, p))
    matrix[np.arange(kept.size), kept] = 1.0
    matrix[:, regrouped] = coefficients
    matrix.setflags(write=False)
    singular_values.setflags(write=False)

    standard_names = robot.parameter_names
    names = []
    for row, index in enumerate(kept):
        kind = PARAMETER_KINDS[index % 10]
        link = index // 10 + 1
        grouped = np.any(coefficients[row] != 0) if regrouped.size else False
        names.append(f"{kind}R{link}" if grouped else f"{kind}{link}")

    return BaseParameters(
        names=tuple(names),
        indices=tuple(int(i) for i in kept),
        matrix=matrix,
        standard_names=standard_names,
        tolerance=float(tolerance),
        singular_values=singular_values,
        rank=rank,
    )

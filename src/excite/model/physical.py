"""Physical consistency of inertial parameters (Wensing, Kim & Slotine 2017).

A link's 10 standard parameters, in the paper's order ``XX XY XZ YY YZ ZZ MX MY MZ M``
(inertia I about the joint frame's origin, first moments h = m c, mass m), are those
of a rigid body exactly when its pseudo-inertia

    J = [[½ tr(I) 1 - I, h], [hᵀ, m]]

is positive semidefinite. This module owns that map in both directions
(:func:`pseudo_inertias`, :data:`PSEUDO_TO_STANDARD`), the split of a link into mass,
centre of mass and inertia about it (:func:`bodies`), the semidefinite least squares
over consistent bodies (:func:`consistent_fit`, a semidefinite program with cvxpy) used by
``identify(physical=True)`` and by ``robots/make_gautier_khalil_3r.py``, and
:func:`write_urdf`, which writes consistent parameters back into a URDF.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._tolerances import PSD_RTOL
from ..errors import DataError, OptionError
from . import _urdf
from .robot import Robot

__all__ = [
    "PSEUDO_TO_STANDARD",
    "ConsistentFit",
    "bodies",
    "consistent_fit",
    "pseudo_inertias",
    "write_urdf",
]


def _pseudo_to_standard() -> np.ndarray:
    """The (10, 16) matrix M with x = M vec(J) for a symmetric pseudo-inertia J.

    With Σ = J[:3, :3], I = tr(Σ) 1 - Σ; off-diagonal entries are weighted half on
    (r, c) and half on (c, r), so that the row- or column-major order of vec does not
    matter.
    """
    out = np.zeros((10, 16))

    def at(row: int, r: int, c: int, weight: float) -> None:
        out[row, 4 * r + c] += 0.5 * weight
        out[row, 4 * c + r] += 0.5 * weight

    for row, (a, b) in enumerate([(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]):
        if a == b:  # I_aa = tr(Σ) - Σ_aa
            for k in range(3):
                if k != a:
                    at(row, k, k, 1.0)
        else:  # I_ab = -Σ_ab
            at(row, a, b, -1.0)
    for row, r in ((6, 0), (7, 1), (8, 2)):
        at(row, r, 3, 1.0)
    at(9, 3, 3, 1.0)
    return out


#: x = PSEUDO_TO_STANDARD @ vec(J): a link's 10 standard parameters (paper order) from
#: its symmetric 4x4 pseudo-inertia, flattened in either order. Linear, so it applies
#: to cvxpy variables as well.
PSEUDO_TO_STANDARD = _pseudo_to_standard()
PSEUDO_TO_STANDARD.setflags(write=False)


def _links(standard: ArrayLike, name: str = "standard") -> np.ndarray:
    x = np.asarray(standard, dtype=float)
    if x.ndim != 1 or x.size % 10 or x.size == 0:
        raise OptionError(
            f"{name}: expected 10 standard parameters per link, got shape {x.shape}",
            argument=name,
        )
    return x.reshape(-1, 10)


def pseudo_inertias(standard: ArrayLike) -> np.ndarray:
    """(n, 4, 4) pseudo-inertias J = [[½ tr(I) 1 - I, m c], [m cᵀ, m]] from 10n
    standard parameters in the paper's order (inertia about the frame's origin)."""
    x = _links(standard)
    out = np.zeros((x.shape[0], 4, 4))
    for j, (xx, xy, xz, yy, yz, zz, mx, my, mz, m) in enumerate(x):
        inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out[j, :3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
        out[j, :3, 3] = out[j, 3, :3] = (mx, my, mz)
        out[j, 3, 3] = m
    return out


def bodies(standard: ArrayLike) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Per link: mass m, centre of mass c and inertia about c (a URDF ``<inertial>``),
    from 10n standard parameters: I_c = I_origin - m (c·c 1 - c cᵀ).

    Raises
    ------
    OptionError
        A link with mass <= 0 (its centre of mass is undefined).
    """
    out = []
    for j, (xx, xy, xz, yy, yz, zz, mx, my, mz, m) in enumerate(_links(standard)):
        if not m > 0:
            raise OptionError(f"link {j + 1}: mass {m} <= 0", argument="standard")
        c = np.array([mx, my, mz]) / m
        about_origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        out.append((float(m), c, about_origin - m * (c @ c * np.eye(3) - np.outer(c, c))))
    return out


def inconsistent_link(standard: ArrayLike) -> int | None:
    """The 0-based index of the first link that is not a rigid body (mass <= 0, or an
    inertia about the centre of mass that is not positive semidefinite to
    ``PSD_RTOL``), or None."""
    x = _links(standard)
    for j in range(x.shape[0]):
        if not x[j, 9] > 0:
            return j
        _, _, inertia = bodies(x[j])[0]
        if np.linalg.eigvalsh(inertia).min() < -PSD_RTOL * max(1.0, np.abs(inertia).max()):
            return j
    return None


@dataclass(frozen=True, eq=False)
class ConsistentFit:
    """The solution of :func:`consistent_fit`.

    Attributes
    ----------
    standard
        (10n,) physically consistent standard parameters.
    extra
        The non-negative extra unknowns (e.g. friction), or an empty array.
    objective
        The optimal value of the objective.
    """

    standard: np.ndarray
    extra: np.ndarray
    objective: float


def consistent_fit(
    a: ArrayLike,
    y: ArrayLike,
    links: int,
    *,
    extra: ArrayLike | None = None,
    nonnegative: ArrayLike | None = None,
    prior: ArrayLike | None = None,
    ridge: float = 0.0,
    margin: float = 0.0,
) -> ConsistentFit:
    """min ||A x + E f - y||² + ridge ||x - prior||² over rigid bodies x (and f >= 0
    where ``nonnegative``): a semidefinite program, every link's pseudo-inertia J ⪰
    ``margin`` 1, solved by cvxpy with CLARABEL (a global optimum; one that meets only
    CLARABEL's reduced tolerances, "optimal inaccurate", is accepted: on real logs the
    full ones are sometimes out of reach by rounding).

    Why not the log-Cholesky parameters of Rucker & Wensing (2022), J = U Uᵀ with U's
    diagonal e^d, rigid by construction and solved by scipy's least squares: measured at
    commit 2af2425 (that fit, an exact Jacobian, the QR-reduced rows), the real Panda
    log's fit takes it 4.5 s for an objective 0.36 % above the program's (0.53 s), and
    the projection of Table 6 72k evaluations (48 s) for +0.09 %: the optimum has links
    on the cone's boundary (J singular, which matters most when consistency is what the
    fit adds), reached only as some d → -∞, where the iterations crawl.

    Parameters
    ----------
    a
        (m, 10n) columns of the standard parameters x (e.g. W K).
    y
        (m,) observations.
    links
        n, the number of links.
    extra
        (m, k) columns of extra unknowns f (friction coefficients ...), or None.
    nonnegative
        (k,) which of f are kept >= 0 (default all).
    prior, ridge
        A ridge towards ``prior`` (default zero) that makes the solution unique (the
        parameters that A does not see would otherwise be free).
    margin
        Every pseudo-inertia is at least ``margin`` times the identity (0: positive
        semidefinite; a positive margin leaves room, in SI units).

    Raises
    ------
    OptionError
        cvxpy is not installed.
    DataError
        The solver fails or ends without an optimal solution.
    """
    try:
        import cvxpy as cp
    except ImportError:
        raise OptionError(
            "physically consistent fits need cvxpy, a dependency of excite that is "
            "missing here: pip install cvxpy",
            argument="physical",
        ) from None
    a = np.asarray(a, dtype=float)
    y = np.asarray(y, dtype=float)
    e = np.zeros((y.size, 0)) if extra is None else np.asarray(extra, dtype=float)
    # ||[A E] z - y||² = ||R z - Qᵀ y||² + (||y||² - ||Qᵀ y||²): the program sees the
    # 10n + k rows of R, not the log's m (20k samples: 11 s -> well under a second)
    p = a.shape[1]
    if y.size > p + e.shape[1]:
        q, r = scipy.linalg.qr(np.hstack([a, e]), mode="economic")
        c = q.T @ y
        rest = max(float(y @ y - c @ c), 0.0)
        a, e, y = r[:, :p], r[:, p:], c
    else:
        rest = 0.0
    blocks = [cp.Variable((4, 4), symmetric=True) for _ in range(links)]
    x = cp.hstack([PSEUDO_TO_STANDARD @ cp.reshape(j, (16,), order="F") for j in blocks])
    constraints: list[Any] = [j >> margin * np.eye(4) for j in blocks]
    model = a @ x
    f = None
    if e.shape[1]:
        f = cp.Variable(e.shape[1])
        mask = np.ones(e.shape[1], bool) if nonnegative is None else np.asarray(nonnegative, bool)
        if mask.any():
            constraints.append(f[np.flatnonzero(mask)] >= 0)
        model = model + e @ f
    objective = cp.sum_squares(model - y)
    if ridge:
        centre = np.zeros(10 * links) if prior is None else np.asarray(prior, dtype=float)
        objective = objective + ridge * cp.sum_squares(x - centre)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    try:
        with warnings.catch_warnings():
            # cvxpy's "Solution may be inaccurate" (CLARABEL's reduced tolerances, met):
            # such an optimum is accepted, as the docstring says, without cvxpy's words
            warnings.filterwarnings("ignore", "Solution may be inaccurate", UserWarning)
            problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError as exc:
        raise DataError(f"the semidefinite program failed: {exc}") from None
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise DataError(f"the semidefinite program ended {problem.status}")
    return ConsistentFit(
        standard=np.asarray(x.value, dtype=float),
        extra=np.zeros(0) if f is None else np.asarray(f.value, dtype=float),
        objective=float(problem.value) + rest,
    )


def write_urdf(
    robot: Robot,
    standard: ArrayLike,
    path: str | os.PathLike[str],
    *,
    absolute_meshes: bool = True,
) -> Path:
    """Write a copy of the robot's URDF with these standard parameters as inertials.

    Joint j's 10 parameters (inertia about the joint frame's origin) become the
    ``<inertial>`` of its child link (mass, centre of mass, inertia about the centre of
    mass, in the link frame, which is the joint frame). Links welded to that body (by
    fixed or locked joints), whose inertia Pinocchio had merged into it, get an
    ``<inertial>`` of mass 0: the whole identified body is carried by the child link. With
    ``absolute_meshes`` (default), mesh references (``package://`` or relative) are
    rewritten as absolute paths, so that the copy loads from any folder.

    Raises
    ------
    OptionError
        Parameters of the wrong length, or a link that is not physically consistent
        (mass <= 0 or an inertia that is not positive semidefinite): write the
        ``physical=True`` estimate.
    """
    x = np.asarray(standard, dtype=float)
    if x.shape != (10 * robot.n,) or not np.isfinite(x).all():
        raise OptionError(
            f"standard: expected {10 * robot.n} finite values, got shape {x.shape}",
            argument="standard",
        )
    bad = inconsistent_link(x)
    if bad is not None:
        name = robot.joint_names[bad]
        m = x[10 * bad + 9]
        what = (
            f"mass {m} <= 0"
            if not m > 0
            else ("the inertia about the centre of mass is not positive semidefinite")
        )
        raise OptionError(
            f"joint {name!r}: {what}; write the physical=True estimate", argument="standard"
        )
    welded = set(robot.locked_joints)
    return _urdf.write_inertials(
        robot.urdf,
        Path(path),
        dict(zip(robot.joint_names, bodies(x), strict=True)),
        welded,
        urdf_path=robot.urdf_path,
        package_dirs=robot.package_dirs,
        absolute_meshes=absolute_meshes,
    )

"""The observation matrix W of the energy model (eq. 5, 7, 9): the one place it is built.

Row i of W is Δh = h(end state of window i) - h(start state of window i), restricted
to the base parameters' columns, so that ``W @ base.values(robot)`` is the energy
difference ΔH of each window. The optimisation of section 4 shares points between
windows (point i ends row i and starts row i+1, eq. 23a: :func:`observation_matrix`);
a log's windows have their own bounds (:func:`window_matrix`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import OptionError
from .base import BaseParameters
from .regressor import energy_regressor
from .robot import Robot

__all__ = ["base_rows", "in_base", "observation_matrix", "shared_differences", "window_matrix"]


def in_base(base: BaseParameters | None, rows: np.ndarray) -> np.ndarray:
    """The base parameters' columns of rows (or derivatives of rows) over the 10n
    standard columns, along the last axis; all of them when ``base`` is None."""
    return rows if base is None else rows[..., list(base.indices)]


def shared_differences(rows: np.ndarray) -> np.ndarray:
    """W of eq. (23a) from the rows h of r+1 shared points: row i = h_{i+1} - h_i."""
    return np.diff(rows, axis=0)


def base_rows(robot: Robot, base: BaseParameters | None, q: ArrayLike, qd: ArrayLike) -> np.ndarray:
    """h(q, q̇) in the base columns, (N, b) (all 10n columns when ``base`` is None)."""
    return in_base(base, energy_regressor(robot, q, qd))


def observation_matrix(
    robot: Robot, base: BaseParameters | None, q: ArrayLike, qd: ArrayLike
) -> np.ndarray:
    """The observation matrix W of eq. (9) from r+1 shared points (eq. 23a).

    Point i ends row i and starts row i+1: row i is ``h(point i+1) - h(point i)``.

    Parameters
    ----------
    robot
        The robot.
    base
        Its base parameters; W then has b columns, and ``W @ base.values(robot)`` is
        the energy difference along each row. ``None`` gives the 10n standard columns.
    q, qd
        ``(r+1, n)`` positions and velocities of the points.

    Returns
    -------
    numpy.ndarray
        ``(r, b)`` (or ``(r, 10n)`` when ``base`` is None).
    """
    rows = base_rows(robot, base, q, qd)
    if rows.ndim != 2 or rows.shape[0] < 2:
        raise OptionError(
            f"q and qd: need at least 2 points (r+1 rows), got shape {np.shape(q)}", argument="q"
        )
    return shared_differences(rows)


def window_matrix(
    robot: Robot,
    base: BaseParameters | None,
    start: tuple[ArrayLike, ArrayLike],
    end: tuple[ArrayLike, ArrayLike],
) -> np.ndarray:
    """W of eq. (9) for windows with their own bounds: row i is
    ``h(end[0][i], end[1][i]) - h(start[0][i], start[1][i])``, (m, b).

    ``start`` and ``end`` are ``(q, qd)`` pairs of shape (m, n) each.
    """
    h_a = base_rows(robot, base, *start)
    h_b = base_rows(robot, base, *end)
    if h_a.shape != h_b.shape:
        raise OptionError(
            f"start and end: {h_a.shape[0]} and {h_b.shape[0]} states", argument="end"
        )
    return np.atleast_2d(h_b - h_a)

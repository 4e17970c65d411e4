"""Input checks shared by the pipeline stages (private).

Each helper turns user input into a float array of a known shape, or raises the
:mod:`excite.errors` subclass that names the argument, row and column at fault.
"""

from __future__ import annotations

import concurrent.futures
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .errors import DataError, ExciteError, LimitError, OptionError


def shown(value: object) -> str:
    """A value as a message shows it: numpy scalars and arrays as plain numbers and lists
    (``0.101``, not ``np.float64(0.101)``), anything else by its repr."""
    if isinstance(value, (np.generic, np.ndarray)):
        return repr(np.asarray(value).tolist())
    if isinstance(value, (list, tuple)) and any(isinstance(v, np.generic) for v in value):
        return repr([v.item() if isinstance(v, np.generic) else v for v in value])
    return repr(value)


def _error(
    error: type[ExciteError],
    message: str,
    name: str,
    row: int | None = None,
    column: str | None = None,
) -> ExciteError:
    """An ``error`` with the fields its class carries."""
    if issubclass(error, DataError):
        return error(message, row=row, column=column)
    if issubclass(error, OptionError):
        return error(message, argument=name)
    return error(message)


def as_points(
    value: ArrayLike,
    width: int,
    name: str,
    *,
    columns: Sequence[str] | None = None,
    error: type[ExciteError] = OptionError,
) -> tuple[np.ndarray, bool]:
    """Return ``value`` as a finite ``(N, width)`` array and whether it was one point.

    Parameters
    ----------
    value
        One point of shape ``(width,)`` or stacked points of shape ``(N, width)``.
    width
        The number of coordinates per point (the robot's DOF count).
    name
        The argument's name, used in error messages.
    columns
        Names of the columns (joint names), used in error messages.
    error
        The error class to raise.

    Raises
    ------
    ExciteError
        ``error`` when the array is not numeric, has the wrong shape, or holds a
        non-finite value (the message names the row and column).
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise _error(
            error, f"{name}: expected numbers, got {type(value).__name__} ({exc})", name
        ) from None
    single = array.ndim == 1
    if single:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != width:
        raise _error(
            error,
            f"{name}: expected shape ({width},) or (N, {width}) with one value per "
            f"degree of freedom, got shape {np.shape(value)}",
            name,
        )
    bad = ~np.isfinite(array)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        label = columns[col] if columns is not None else f"column {col}"
        where = f"{label}" if single else f"sample {row} (0-based), {label}"
        raise _error(
            error, f"{name}: non-finite value {array[row, col]} at {where}", name, row, label
        )
    return array, single


def as_states(
    width: int, columns: Sequence[str], **arrays: ArrayLike
) -> tuple[list[np.ndarray], bool]:
    """Each of the named arrays (e.g. ``q=..., qd=...``) as a finite ``(N, width)``
    array by :func:`as_points`, all of the same N; and whether all were single points.

    Raises
    ------
    OptionError
        One array is malformed, or their shapes differ (all are named).
    """
    out, singles = [], []
    for name, value in arrays.items():
        array, single = as_points(value, width, name, columns=columns)
        out.append(array)
        singles.append(single)
    shapes = {name: np.shape(value) for name, value in arrays.items()}
    if len({array.shape for array in out}) > 1:
        names = " and ".join(shapes)
        raise OptionError(
            f"{names}: shapes differ, " + ", ".join(f"{s}" for s in shapes.values()),
            argument=list(shapes)[-1],
        )
    return out, all(singles)


def per_joint(
    value: ArrayLike | Mapping[str, float],
    n: int,
    name: str,
    joint_names: Sequence[str],
    *,
    error: type[ExciteError] = OptionError,
) -> np.ndarray:
    """Broadcast a scalar, a sequence of ``n`` values or a ``{joint: value}`` mapping.

    A mapping may name some joints only; the others get NaN, meaning "not given". A
    value of the wrong type or shape raises ``error``; a NaN value is a
    :class:`~excite.errors.LimitError` naming the joint.
    """
    if isinstance(value, Mapping):
        out = np.full(n, np.nan)
        for joint, item in value.items():
            if joint not in joint_names:
                known = list(joint_names)
                raise _error(
                    error, f"{name}: unknown joint {joint!r}; the joints are {known}", name
                )
            value = _scalar(item, f"{name}[{joint!r}]", error)
            if np.isnan(value):
                raise LimitError(
                    f"{name}: NaN given for joint {joint!r}; a limit is a number (inf for none)",
                    joint=joint,
                    value=value,
                )
            out[list(joint_names).index(joint)] = value
        return out
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _error(
            error,
            f"{name}: expected a number, {n} numbers or a {{joint: number}} mapping, "
            f"got {shown(value)}",
            name,
        ) from None
    if array.ndim == 0:
        array = np.full(n, float(array))
    if array.shape != (n,):
        raise _error(
            error,
            f"{name}: expected a scalar or {n} values (one per degree of freedom: "
            f"{list(joint_names)}), got shape {array.shape}",
            name,
        )
    if np.isnan(array).any():
        joint = joint_names[int(np.argmax(np.isnan(array)))]
        raise LimitError(
            f"{name}: NaN given for joint {joint!r}; a limit is a number (inf for none)",
            joint=joint,
            value=float("nan"),
        )
    return array


def _scalar(value: object, name: str, error: type[ExciteError]) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise _error(error, f"{name}: expected a number, got {shown(value)}", name) from None
    return out


def drive_gains_of(gains: ArrayLike, n: int) -> np.ndarray:
    """Drive gains: one finite non-zero value per joint (a scalar applies to all), or an
    OptionError naming ``gains``."""
    try:
        g = np.broadcast_to(np.asarray(gains, dtype=float), (n,))
    except (TypeError, ValueError):
        raise OptionError(
            f"gains: expected one drive gain per joint ({n}), got {shown(gains)}",
            argument="gains",
        ) from None
    if not (np.isfinite(g).all() and np.all(g != 0)):
        raise OptionError(
            f"gains: expected finite non-zero gains, got {shown(gains)}", argument="gains"
        )
    return np.array(g)


def positive(value: object, name: str, what: str = "a positive number") -> float:
    """``value`` as a positive finite float, or an OptionError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise OptionError(f"{name}: expected {what}, got {shown(value)}", argument=name)
    if not (np.isfinite(value) and value > 0):
        raise OptionError(f"{name}: expected {what}, got {shown(value)}", argument=name)
    return float(value)


def as_executor(executor: object) -> concurrent.futures.Executor | None:
    """A ``concurrent.futures.Executor``: the one given, or a Dask client's
    (``dask.distributed.Client.get_executor()``, for starts on a cluster); None stays
    None (serial).

    Raises
    ------
    OptionError
        Anything else.
    """
    if executor is None or isinstance(executor, concurrent.futures.Executor):
        return executor
    get_executor = getattr(executor, "get_executor", None)
    if callable(get_executor):
        converted = get_executor()
        if isinstance(converted, concurrent.futures.Executor):
            return converted
    raise OptionError(
        "executor: expected a concurrent.futures.Executor or a dask.distributed.Client, got "
        f"{type(executor).__name__}",
        argument="executor",
    )

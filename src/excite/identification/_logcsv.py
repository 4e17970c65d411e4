"""Reading a log's CSV file: excite's own header, or a map of the file's own columns.

Real logs come in their own layouts: no header, other names (``timestamp``,
``actual_q_0``, ...), motor currents instead of torques, extra columns. A column map
says where each quantity is: ``{"t": "timestamp", "q": ["actual_q_0", ...],
"current": [...]}``, by name (the file has a header) or by 0-based index (with or
without one). Without a map the header must be excite's: ``t, q1.., [qd1..,]
tau1..`` or ``current1..`` (any column order).

Every problem is a :class:`~excite.errors.DataError` naming the file and its line
(1-based, as an editor shows it) or the column.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..errors import DataError, OptionError

__all__ = ["QUANTITIES", "read_columns"]

#: The quantities a log may hold, in the order of Measurements' fields.
QUANTITIES = ("t", "q", "qd", "tau", "current")

#: Prefix of each joint quantity's columns in excite's own header (q1, qd1, tau1, current1).
_PREFIX = {"q": "q", "qd": "qd", "tau": "tau", "current": "current"}

ColumnMap = Mapping[str, str | int | Sequence[str | int]]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _rows(path: Path) -> list[tuple[int, list[str]]]:
    """Non-blank rows with their 1-based line numbers."""
    try:
        with path.open(newline="") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read the log: {exc}") from None
    numbered = [(i + 1, [c.strip() for c in row]) for i, row in enumerate(rows)]
    return [(i, row) for i, row in numbered if row and any(row)]


def _count(header: list[str], prefix: str) -> int:
    n = 0
    while f"{prefix}{n + 1}" in header:
        n += 1
    return n


def _own_layout(path: Path, header: list[str], timed: bool = True) -> dict[str, list[int]]:
    """Column indices of excite's own header (``timed``: with its t column)."""
    if not timed and "t" in header:
        raise OptionError(
            f"rate: given, but {path} has a 't' column; a log has one clock: drop rate= "
            "to use the file's times",
            argument="rate",
        )
    if timed and "t" not in header:
        raise DataError(
            f"{path}: no header with a 't' column (got {header[:4]}...); expected "
            "t, q1.., qd1.., tau1.. (or current1..), or pass columns= to map the file's own",
            row=1,
        )
    n = _count(header, "q")
    if n == 0:
        raise DataError(f"{path}: no position columns q1, q2, ...")
    layout = {"q": [header.index(f"q{j}") for j in range(1, n + 1)]}
    if timed:
        layout["t"] = [header.index("t")]
    for name in ("qd", "tau", "current"):
        count = _count(header, _PREFIX[name])
        if count == 0:
            continue
        if count != n:
            kind = {"qd": "velocity", "tau": "torque", "current": "current"}[name]
            raise DataError(f"{path}: {count} {kind} columns for {n} positions", column=name)
        layout[name] = [header.index(f"{_PREFIX[name]}{j}") for j in range(1, n + 1)]
    if "tau" not in layout and "current" not in layout:
        raise DataError(
            f"{path}: {n} position columns but no tau1.. or current1.. columns", column="tau"
        )
    return layout


def _mapped_layout(
    path: Path, columns: ColumnMap, header: list[str] | None, width: int, timed: bool = True
) -> dict[str, list[int]]:
    """Column indices of a column map, checked against the file (``timed``: the map
    names the time column)."""
    unknown = sorted(set(columns) - set(QUANTITIES))
    if unknown:
        raise OptionError(
            f"columns: unknown quantities {unknown}; accepted: {QUANTITIES}", argument="columns"
        )
    if not timed and "t" in columns:
        raise OptionError(
            "rate: given with columns['t']; a log has one clock: drop one of them",
            argument="rate",
        )
    for needed in ("t", "q") if timed else ("q",):
        if needed not in columns:
            raise OptionError(f"columns: no {needed!r} entry", argument="columns")
    if "tau" not in columns and "current" not in columns:
        raise OptionError("columns: needs 'tau' or 'current'", argument="columns")

    def index(name: str, key: str | int) -> int:
        if isinstance(key, bool):
            raise OptionError(f"columns[{name!r}]: {key!r} is not a column", argument="columns")
        if isinstance(key, int):
            if not 0 <= key < width:
                raise DataError(
                    f"{path}: columns[{name!r}] names column {key} (0-based); the file has {width}",
                    column=name,
                )
            return key
        if not isinstance(key, str):
            raise OptionError(
                f"columns[{name!r}]: expected column names or 0-based indices, got {key!r}",
                argument="columns",
            )
        if header is None:
            raise DataError(
                f"{path}: columns[{name!r}] names column {key!r}, but the file has no header "
                "(use 0-based indices)",
                column=name,
            )
        if key not in header:
            raise DataError(
                f"{path}: columns[{name!r}] names column {key!r}, not in the header "
                f"{header[:6]}{'...' if len(header) > 6 else ''}",
                column=key,
            )
        return header.index(key)

    layout: dict[str, list[int]] = {}
    for name, keys in columns.items():
        if name == "t":
            if not isinstance(keys, (str, int)):
                raise OptionError("columns['t']: expected one column", argument="columns")
            layout[name] = [index(name, keys)]
            continue
        if isinstance(keys, (str, int)):
            keys = [keys]
        if not isinstance(keys, (list, tuple)):
            raise OptionError(
                f"columns[{name!r}]: expected a column or a list of columns (names or "
                f"0-based indices), got {keys!r}",
                argument="columns",
            )
        layout[name] = [index(name, key) for key in keys]
    widths = {name: len(ids) for name, ids in layout.items() if name != "t"}
    if len(set(widths.values())) != 1:
        raise OptionError(f"columns: one column per joint for each, got {widths}",
                          argument="columns")  # fmt: skip
    return layout


def read_columns(
    path: str | os.PathLike[str],
    columns: ColumnMap | None = None,
    *,
    header: bool | None = None,
    timed: bool = True,
) -> tuple[dict[str, np.ndarray], list[int]]:
    """The quantities of a log's CSV file, and the file's line of each data row.

    Parameters
    ----------
    path
        The file.
    columns
        None: excite's own header. Else a map from quantities (``t``, ``q``, ``qd``,
        ``tau``, ``current``) to the file's columns, by name or 0-based index.
    header
        Whether the first row is a header; None: it is when some cell of it is not a
        number.
    timed
        Whether the file has a time column (False: the caller's clock, ``rate=``).

    Returns
    -------
    values, lines
        ``{"t": (N,), "q": (N, n), ...}`` and the N data rows' line numbers.
    """
    path = Path(path)
    numbered = _rows(path)
    if not numbered:
        raise DataError(f"{path}: empty file")
    first = numbered[0][1]
    has_header = (not all(_is_number(c) for c in first)) if header is None else bool(header)
    names = first if has_header else None
    if names is not None and len(set(names)) != len(names):
        duplicates = sorted({h for h in names if names.count(h) > 1})
        raise DataError(f"{path}: duplicate columns {duplicates}", row=numbered[0][0])
    if columns is None:
        if names is None:
            raise DataError(
                f"{path}: no header; pass columns= (0-based indices) to say where t, q, tau are",
                row=numbered[0][0],
            )
        layout = _own_layout(path, names, timed)
    else:
        if not isinstance(columns, Mapping):
            raise OptionError(
                f"columns: expected a mapping such as {{'t': 0, 'q': [1, 2]}}, got "
                f"{type(columns).__name__}",
                argument="columns",
            )
        layout = _mapped_layout(path, columns, names, len(first), timed)
    body = numbered[1:] if has_header else numbered
    width = len(first)
    used = sorted({j for ids in layout.values() for j in ids})  # other columns may be text
    data = np.full((len(body), width), np.nan)
    for i, (number, row) in enumerate(body):
        if len(row) != width:
            raise DataError(
                f"{path}: line {number} has {len(row)} values for {width} columns", row=number
            )
        for j in used:
            cell = row[j]
            try:
                data[i, j] = float(cell)
            except ValueError:
                label = names[j] if names is not None else f"column {j}"
                where = f"column {names[j]!r}" if names is not None else f"column {j} (0-based)"
                raise DataError(
                    f"{path}: line {number}, {where}: not a number: {cell!r}",
                    row=number,
                    column=label,
                ) from None
    values = {name: data[:, ids] for name, ids in layout.items()}
    if timed:
        values["t"] = values["t"][:, 0]
    return values, [number for number, _ in body]

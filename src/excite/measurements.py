"""Measurements: sampled t, q, q̇, τ from a simulation or a real robot's log.

A :class:`Measurements` is validated on construction (times strictly increasing,
finite values, matching widths, enough samples); every problem is a
:class:`~excite.errors.DataError` that names the column or row. Logs are read and
written as CSV with the header ``t, q1.., qd1.., tau1..``; the ``qd`` columns are
optional, and when they are absent the velocities are estimated (see
:func:`estimate_velocity`).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from ._tolerances import UNIFORM_CLOCK_RTOL
from .errors import DataError, OptionError

__all__ = ["MIN_SAMPLES", "Measurements", "estimate_velocity"]

#: Fewest samples a log may have.
MIN_SAMPLES = 8

#: Savitzky-Golay differentiator: window (s) and polynomial order (see estimate_velocity).
SAVGOL_WINDOW = 0.011
SAVGOL_ORDER = 4


def estimate_velocity(t: ArrayLike, q: ArrayLike) -> np.ndarray:
    """Velocities from sampled positions.

    On a uniform clock (steps equal to 1e-6 relative), a Savitzky-Golay differentiator
    (``scipy.signal.savgol_filter``, order 4, a window of 11 ms rounded to an odd
    number of samples and at least 5, ``mode="interp"`` at the ends): exact for
    polynomials of degree 4, and a low-pass filter for measurement noise. On a
    non-uniform clock, second-order central differences (``numpy.gradient``).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    steps = np.diff(t)
    if np.allclose(steps, steps[0], rtol=UNIFORM_CLOCK_RTOL, atol=0):
        dt = float(np.mean(steps))
        window = max(5, round(SAVGOL_WINDOW / dt) | 1)
        if window > len(t):
            window = len(t) if len(t) % 2 else len(t) - 1
        if window > SAVGOL_ORDER:
            return scipy.signal.savgol_filter(
                q, window, SAVGOL_ORDER, deriv=1, delta=dt, axis=0, mode="interp"
            )
    return np.gradient(q, t, axis=0, edge_order=2)


@dataclass(frozen=True, eq=False)
class Measurements:
    """Sampled joint positions, velocities and torques.

    Attributes
    ----------
    t
        (N,) times (s), strictly increasing, in the log's own clock.
    q, qd, tau
        (N, n) positions, velocities and torques (or forces), one column per DOF.
    qd_estimated
        Whether ``qd`` was estimated from ``q`` (no velocity columns in the log).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    qd_estimated: bool = False

    def __post_init__(self) -> None:
        t = _array(self.t, "t")
        if t.ndim != 1:
            raise DataError(f"t: expected a 1-D array of times, got shape {t.shape}", column="t")
        if t.size < MIN_SAMPLES:
            raise DataError(f"t: {t.size} samples; a log needs at least {MIN_SAMPLES}", column="t")
        _finite(t[:, None], "t")
        bad = np.flatnonzero(np.diff(t) <= 0)
        if bad.size:
            row = int(bad[0]) + 1
            raise DataError(
                f"t: time not strictly increasing at sample {row} (0-based): "
                f"{float(t[row - 1])!r} then {float(t[row])!r}",
                row=row,
                column="t",
            )
        arrays = {}
        for name in ("q", "qd", "tau"):
            value = _array(getattr(self, name), name)
            if value.ndim == 1:
                value = value[:, None]
            if value.ndim != 2 or value.shape[0] != t.size:
                raise DataError(
                    f"{name}: expected {t.size} rows (one per time), got shape {value.shape}",
                    column=name,
                )
            _finite(value, name)
            arrays[name] = value
        widths = {name: value.shape[1] for name, value in arrays.items()}
        if len(set(widths.values())) != 1:
            raise DataError(f"q, qd and tau: widths differ, {widths}", column="tau")
        for name, value in (("t", t), *arrays.items()):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def n(self) -> int:
        """Number of joints (columns of q)."""
        return int(self.q.shape[1])

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def rate(self) -> float:
        """Mean sampling rate (Hz)."""
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))

    # -- CSV --------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike[str], *, velocities: bool = True) -> Path:
        """Write ``t, q1.., qd1.., tau1..`` (``velocities=False`` leaves out qd)."""
        n = self.n
        names = ["t", *(f"q{j}" for j in range(1, n + 1))]
        blocks = [self.t[:, None], self.q]
        if velocities:
            names += [f"qd{j}" for j in range(1, n + 1)]
            blocks.append(self.qd)
        names += [f"tau{j}" for j in range(1, n + 1)]
        blocks.append(self.tau)
        path = Path(path)
        try:
            with path.open("w", newline="") as handle:
                writer = csv.writer(handle)
                writer.writerow(names)
                for row in np.hstack(blocks):
                    writer.writerow([repr(float(v)) for v in row])
        except OSError as exc:
            raise OptionError(f"{path}: cannot write the log: {exc}", argument="path") from None
        return path

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Measurements:
        """Read a log with the header ``t, q1.., [qd1..,] tau1..`` (any column order).

        Without ``qd`` columns the velocities are estimated by
        :func:`estimate_velocity` and ``qd_estimated`` is True.
        """
        path = Path(path)
        try:
            with path.open(newline="") as handle:
                rows = list(csv.reader(handle))
        except (OSError, UnicodeDecodeError) as exc:
            raise DataError(f"{path}: cannot read the log: {exc}") from None
        # line numbers of the file (1-based), blank lines skipped but counted
        numbered = [(i + 1, row) for i, row in enumerate(rows)]
        numbered = [(i, row) for i, row in numbered if row and any(c.strip() for c in row)]
        if not numbered:
            raise DataError(f"{path}: empty file; expected a header t, q1.., qd1.., tau1..")
        header = [cell.strip() for cell in numbered[0][1]]
        if "t" not in header:
            raise DataError(
                f"{path}: no header with a 't' column (got {header[:4]}...); expected "
                "t, q1.., qd1.., tau1..",
                row=numbered[0][0],
            )
        if len(set(header)) != len(header):
            duplicates = sorted({h for h in header if header.count(h) > 1})
            raise DataError(f"{path}: duplicate columns {duplicates}")
        n = _count(header, "q")
        if n == 0:
            raise DataError(f"{path}: no position columns q1, q2, ...")
        missing = [f"tau{j}" for j in range(1, n + 1) if f"tau{j}" not in header]
        if missing:
            raise DataError(f"{path}: {n} position columns but no {missing}")
        nqd = _count(header, "qd")
        if nqd not in (0, n):
            raise DataError(f"{path}: {nqd} velocity columns for {n} positions")
        body = numbered[1:]
        data = np.empty((len(body), len(header)))
        for i, (number, row) in enumerate(body):
            if len(row) != len(header):
                raise DataError(
                    f"{path}: line {number} has {len(row)} values for {len(header)} columns",
                    row=number,
                )
            for j, cell in enumerate(row):
                try:
                    data[i, j] = float(cell)
                except ValueError:
                    raise DataError(
                        f"{path}: line {number}, column {header[j]!r}: not a number: {cell!r}",
                        row=number,
                        column=header[j],
                    ) from None

        def columns(prefix: str) -> np.ndarray:
            return data[:, [header.index(f"{prefix}{j}") for j in range(1, n + 1)]]

        t = data[:, header.index("t")]
        q, tau = columns("q"), columns("tau")
        try:
            if nqd:
                return cls(t, q, columns("qd"), tau)
            probe = cls(t, q, q, tau)  # validates t and q before differentiating
            return cls(probe.t, probe.q, estimate_velocity(probe.t, probe.q), probe.tau, True)
        except DataError as exc:
            # the array's 0-based sample index is the file's line of that data row
            line: int | None = None if exc.row is None else body[exc.row][0]
            message = str(exc)
            if line is not None:
                message = message.replace(f"sample {exc.row} (0-based)", f"line {line}")
            raise DataError(f"{path}: {message}", row=line, column=exc.column) from None

    # -- noise ------------------------------------------------------------------------
    def with_noise(
        self,
        *,
        tau: ArrayLike | None = None,
        q: ArrayLike | None = None,
        qd: ArrayLike | None = None,
        relative: bool = False,
        seed: int = 0,
    ) -> Measurements:
        """A copy with zero-mean Gaussian noise added (for studies like section 6.3).

        Parameters
        ----------
        tau, q, qd
            Standard deviations: a scalar or one value per joint; None adds none.
        relative
            Read the standard deviations as fractions of each column's peak |value|.
        seed
            Seed of the noise (``numpy.random.default_rng``).
        """
        rng = np.random.default_rng(seed)
        out = {}
        for name, sigma in (("q", q), ("qd", qd), ("tau", tau)):
            value = getattr(self, name)
            if sigma is None:
                out[name] = value
                continue
            try:
                sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (self.n,))
            except ValueError:
                raise OptionError(
                    f"{name}: expected a standard deviation or {self.n} of them, got {sigma!r}",
                    argument=name,
                ) from None
            if np.any(sigma < 0) or not np.isfinite(sigma).all():
                raise OptionError(
                    f"{name}: standard deviations must be finite and >= 0", argument=name
                )
            if relative:
                sigma = sigma * np.abs(value).max(axis=0)
            out[name] = value + rng.normal(size=value.shape) * sigma
        return Measurements(self.t, out["q"], out["qd"], out["tau"], self.qd_estimated)


def _array(value: object, name: str) -> np.ndarray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise DataError(
            f"{name}: expected numbers, got {type(value).__name__}", column=name
        ) from None


def _finite(value: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(value)
    if bad.any():
        row, col = (int(i) for i in np.argwhere(bad)[0])
        label = name if name == "t" else f"{name}{col + 1}"
        raise DataError(
            f"{label}: non-finite value {float(value[row, col])} at sample {row} (0-based)",
            row=row,
            column=label,
        )


def _count(header: list[str], prefix: str) -> int:
    n = 0
    while f"{prefix}{n + 1}" in header:
        n += 1
    return n

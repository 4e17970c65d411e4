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
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import scipy.interpolate
import scipy.signal
from numpy.typing import ArrayLike

from .._checks import drive_gains_of, positive, shown
from .._tolerances import UNIFORM_CLOCK_RTOL
from ..errors import DataError, ExciteWarning, OptionError
from ._logcsv import ColumnMap, read_columns
from .transmission import Transmission, encoder_offsets, matrix_of

if TYPE_CHECKING:
    from ..model.robot import Robot

__all__ = ["MIN_SAMPLES", "STILL", "Measurements", "check_moving", "estimate_velocity"]

#: Fewest samples a log may have.
MIN_SAMPLES = 8
#: A log whose joints all move less than this (rad or m, peak to peak) is still.
STILL = 1e-6

#: Savitzky-Golay differentiator: window (s) and polynomial order (see estimate_velocity).
SAVGOL_WINDOW = 0.011
SAVGOL_ORDER = 4


def uniform_clock(t: np.ndarray) -> bool:
    """Whether the (N,) times step evenly (to ``UNIFORM_CLOCK_RTOL``)."""
    steps = np.diff(t)
    return bool(np.allclose(steps, steps[0], rtol=UNIFORM_CLOCK_RTOL, atol=0))


def estimate_velocity(t: ArrayLike, q: ArrayLike, window: float = SAVGOL_WINDOW) -> np.ndarray:
    """Velocities from sampled positions.

    On a uniform clock (steps equal to 1e-6 relative), a Savitzky-Golay differentiator
    (``scipy.signal.savgol_filter``, order 4, a ``window`` of 11 ms by default, rounded
    to an odd number of samples and at least 5, ``mode="interp"`` at the ends): exact
    for polynomials of degree 4, and a low-pass filter for measurement noise. On a
    non-uniform clock, second-order central differences (``numpy.gradient``).
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if uniform_clock(t):
        dt = float(np.mean(np.diff(t)))
        window = max(5, round(window / dt) | 1)
        if window > len(t):
            window = len(t) if len(t) % 2 else len(t) - 1
        if window > SAVGOL_ORDER:
            return scipy.signal.savgol_filter(
                q, window, SAVGOL_ORDER, deriv=1, delta=dt, axis=0, mode="interp"
            )
    return np.gradient(q, t, axis=0, edge_order=2)


@dataclass(frozen=True, eq=False)
class Measurements:
    """Sampled joint positions, velocities and torques (or motor currents).

    Attributes
    ----------
    t
        (N,) times (s), strictly increasing, in the log's own clock.
    q
        (N, n) positions, one column per DOF.
    qd
        (N, n) velocities; None (the default) estimates them from q
        (:func:`estimate_velocity`) and sets ``qd_estimated``.
    tau
        (N, n) joint torques (or forces); None for a log of motor currents.
    qd_estimated
        Whether ``qd`` was estimated from ``q`` (no velocity columns in the log).
    current
        (N, n) motor currents (keyword), for arms that log them instead of torques;
        :meth:`to_torques` multiplies them by the drive gains
        (:func:`~excite.identification.gains.drive_gains`). A log holds tau, current or both.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray = None  # type: ignore[assignment]  # None: estimated in __post_init__
    tau: np.ndarray | None = None
    qd_estimated: bool = False
    current: np.ndarray | None = field(default=None, kw_only=True)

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
        if self.tau is None and self.current is None:
            raise DataError("tau and current: a log needs torques or motor currents", column="tau")
        arrays = {}
        for name in ("q", "qd", "tau", "current"):
            value = getattr(self, name)
            if value is None:
                continue
            value = _array(value, name)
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
            raise DataError(f"q, qd, tau, current: widths differ, {widths}", column="tau")
        if "qd" not in arrays:
            arrays["qd"] = estimate_velocity(t, arrays["q"])
            object.__setattr__(self, "qd_estimated", True)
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

    @property
    def torques(self) -> np.ndarray:
        """τ, or a DataError saying that the log holds currents without gains."""
        if self.tau is None:
            raise DataError(
                "tau: this log holds motor currents, not torques; convert it with "
                "log.to_torques(gains) (gains from excite.drive_gains)",
                column="tau",
            )
        return self.tau

    def to_torques(self, gains: ArrayLike) -> Measurements:
        """The torque log τ = gains ⊙ current (gains (n,) in N m per unit of current,
        e.g. from :func:`~excite.identification.gains.drive_gains`)."""
        if self.current is None:
            raise DataError("current: this log holds no motor currents", column="current")
        g = drive_gains_of(gains, self.n)
        return Measurements(self.t, self.q, self.qd, self.current * g, self.qd_estimated)

    def to_joint_side(
        self, transmission: Transmission, offsets: ArrayLike | None = None
    ) -> Measurements:
        """The joint-side log of a motor-side one: q = R⁻¹ q_motor + ``offsets``,
        q̇ = R⁻¹ q̇_motor, τ = Rᵀ τ_motor (:class:`~excite.identification.transmission.
        Transmission`; ``offsets`` (n,) the joint angles at the encoders' zeros, e.g.
        the TX40's (0, -π/2, π/2, 0, 0, 0)). A log of motor currents must be converted to
        motor torques first (:meth:`to_torques`: the drive gains act on the motor side);
        a log with both keeps its torques only."""
        matrix_of(transmission, self.n, "the log")
        if self.tau is None:
            raise DataError(
                "current: a log of motor currents; convert it to motor torques first "
                "(log.to_torques(gains)), then to the joint side",
                column="current",
            )
        q = transmission.joint_positions(self.q) + encoder_offsets(offsets, self.n)
        qd = transmission.joint_positions(self.qd)
        return Measurements(self.t, q, qd, transmission.joint_torques(self.tau),
                            self.qd_estimated)  # fmt: skip

    def select(self, keep: ArrayLike) -> Measurements:
        """The log restricted to some samples (a boolean mask or indices, in order)."""
        try:
            index = np.arange(self.samples)[np.asarray(keep)]
        except (IndexError, TypeError, ValueError):
            raise OptionError(
                f"keep: expected a mask of {self.samples} booleans or indices below "
                f"{self.samples}, got shape {np.shape(keep)}",
                argument="keep",
            ) from None
        sub = {name: None if (v := getattr(self, name)) is None else v[index]
               for name in ("tau", "current")}  # fmt: skip
        return Measurements(self.t[index], self.q[index], self.qd[index], sub["tau"],
                            self.qd_estimated, current=sub["current"])  # fmt: skip

    def repeated(self) -> np.ndarray:
        """Mask of the samples whose logged values (q, q̇ unless estimated, τ, current)
        all equal the previous sample's: a logger that wrote a stale value again at a new
        time (an estimated q̇ is not logged: it differs even where the log repeats)."""
        velocity = None if self.qd_estimated else self.qd
        blocks = [v for v in (self.q, velocity, self.tau, self.current) if v is not None]
        values = np.hstack(blocks)
        out = np.zeros(self.samples, dtype=bool)
        out[1:] = np.all(values[1:] == values[:-1], axis=1)
        return out

    def resample(self, rate: float | None = None) -> Measurements:
        """The log on a uniform clock, for filters that assume one.

        Repeated samples (:meth:`repeated`: stale values at a new time) are dropped
        first, with an :class:`~excite.errors.ExciteWarning` that counts them; q, q̇, τ
        (and currents) are then interpolated by cubic splines
        (``scipy.interpolate.make_interp_spline``) at ``rate`` Hz from the first sample
        on; velocities that were estimated are estimated again on the uniform clock.
        ``rate`` defaults to the median rate of the remaining steps; a rate above it
        would invent samples and is an OptionError.
        """
        keep = ~self.repeated()
        dropped = int((~keep).sum())
        if dropped:
            warnings.warn(
                f"resample: dropped {dropped} of {self.samples} samples that repeat the "
                "previous sample's values (stale values at a new time)",
                ExciteWarning,
                stacklevel=2,
            )
        t = self.t[keep]
        median = float(1.0 / np.median(np.diff(t)))
        if rate is None:
            rate = median
        if (
            isinstance(rate, bool)
            or not isinstance(rate, (int, float, np.number))
            or not (np.isfinite(rate) and 0 < rate <= median * (1 + UNIFORM_CLOCK_RTOL))
        ):
            raise OptionError(
                f"rate: expected a positive rate up to the log's median rate {median:.6g} Hz, "
                f"got {shown(rate)}",
                argument="rate",
            )
        grid = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * rate * (1 + 1e-12))) + 1) / rate

        def interpolate(value: np.ndarray) -> np.ndarray:
            spline = scipy.interpolate.make_interp_spline(t, value[keep], k=3, axis=0)
            return np.asarray(spline(grid))

        tau = None if self.tau is None else interpolate(self.tau)
        current = None if self.current is None else interpolate(self.current)
        q = interpolate(self.q)
        if self.qd_estimated:  # estimated again on the uniform clock, from clean samples
            return Measurements(grid, q, None, tau, current=current)  # type: ignore[arg-type]
        return Measurements(grid, q, interpolate(self.qd), tau, current=current)

    # -- CSV --------------------------------------------------------------------------
    def to_csv(self, path: str | os.PathLike[str], *, velocities: bool = True) -> Path:
        """Write ``t, q1.., qd1.., tau1.., current1..`` (``velocities=False`` leaves
        out qd; tau or current when the log has them)."""
        n = self.n
        names = ["t", *(f"q{j}" for j in range(1, n + 1))]
        blocks = [self.t[:, None], self.q]
        if velocities:
            names += [f"qd{j}" for j in range(1, n + 1)]
            blocks.append(self.qd)
        for prefix, value in (("tau", self.tau), ("current", self.current)):
            if value is not None:
                names += [f"{prefix}{j}" for j in range(1, n + 1)]
                blocks.append(value)
        path = Path(path)
        try:
            with path.open("w", newline="") as handle:
                writer = csv.writer(handle, lineterminator="\n")
                writer.writerow(names)
                for row in np.hstack(blocks):
                    writer.writerow([repr(float(v)) for v in row])
        except OSError as exc:
            raise OptionError(f"{path}: cannot write the log: {exc}", argument="path") from None
        return path

    @classmethod
    def from_csv(
        cls,
        path: str | os.PathLike[str],
        *,
        columns: ColumnMap | None = None,
        header: bool | None = None,
        rate: float | None = None,
    ) -> Measurements:
        """Read a log from CSV.

        Without ``columns``, the header must be excite's: ``t, q1.., [qd1..,] tau1..``
        and/or ``current1..`` (any column order). ``columns`` maps a file's own layout:
        ``{"t": "timestamp", "q": ["actual_q_0", ...], "current": [...]}`` by name, or
        by 0-based index (with or without a header; ``header=None`` detects one: a
        first row with a cell that is not a number). Columns the map does not name
        are ignored. Without velocity columns, they are estimated
        (:func:`estimate_velocity`) and ``qd_estimated`` is True. ``rate`` (Hz) reads a
        log without a time column (the Stäubli TX40's, at 5 kHz): t = k / rate from 0,
        and a time column as well is an OptionError (which clock would be meant?).
        """
        if rate is not None:
            rate = positive(rate, "rate", "a positive sampling rate in Hz")
        values, lines = read_columns(path, columns, header=header, timed=rate is None)
        if rate is not None:
            values["t"] = np.arange(len(lines)) / rate
        try:
            probe = cls(values["t"], values["q"], values["q"], values.get("tau"),
                        current=values.get("current"))  # fmt: skip
            velocity = values.get("qd")  # None: estimated from the validated q
            return cls(probe.t, probe.q, velocity, probe.tau, current=probe.current)  # type: ignore[arg-type]
        except DataError as exc:
            # the array's 0-based sample index is the file's line of that data row
            line: int | None = None if exc.row is None else lines[exc.row]
            message = str(exc)
            if line is not None:
                message = message.replace(f"sample {exc.row} (0-based)", f"line {line}")
            raise DataError(f"{path}: {message}", row=line, column=exc.column) from None

    @classmethod
    def from_bag(
        cls,
        path: str | os.PathLike[str],
        topic: str = "/joint_states",
        *,
        robot: Robot,
        quantity: str = "torque",
        progress: bool = False,
    ) -> Measurements:
        """Read a log from the ``sensor_msgs/JointState`` messages of a ROS bag (ROS 2:
        sqlite3 or mcap; ROS 1 ``.bag``), with the extra ``excite[ros]``
        (:func:`excite.ros.bag.read_joint_states`, which says how the messages are
        matched, merged and checked).

        The columns are ``robot``'s joints, matched by name (any order, other joints
        ignored); t from the header stamps, from 0; continuous joints unwrapped; a locked
        joint that moves in the bag is announced. ``effort`` is the joint torques
        (``quantity="torque"``) or the motor currents (``quantity="current"``); without
        velocities (empty arrays) they are estimated from q, as :meth:`from_csv` does.
        A bag without efforts is a DataError: identification needs them.
        """
        from ..ros.bag import read_joint_states

        if quantity not in ("torque", "current"):
            raise OptionError(f"quantity: expected 'torque' or 'current', got {shown(quantity)}",
                              argument="quantity")  # fmt: skip
        kinds = zip(robot.joint_names, robot.joint_types, strict=True)
        states = read_joint_states(
            path, robot.joint_names, topic=topic, locked=robot.locked_joints, progress=progress,
            continuous=[joint for joint, kind in kinds if kind == "continuous"],
        )  # fmt: skip
        if states.effort is None:
            raise DataError(f"{states.path}: {topic}: the messages carry no effort; identification "
                            "needs the torques or the currents", column="effort")  # fmt: skip
        effort = {"tau" if quantity == "torque" else "current": states.effort}
        try:
            return cls(states.t, states.position, states.velocity, **effort)  # type: ignore[arg-type]
        except DataError as exc:
            raise DataError(
                f"{states.path}: {topic}: {exc}", row=exc.row, column=exc.column
            ) from None

    # -- noise ------------------------------------------------------------------------
    def with_noise(
        self,
        *,
        tau: ArrayLike | None = None,
        q: ArrayLike | None = None,
        qd: ArrayLike | None = None,
        relative: bool = False,
        seed: int = 0,
        current: ArrayLike | None = None,
    ) -> Measurements:
        """A copy with zero-mean Gaussian noise added (for studies like section 6.3).

        Parameters
        ----------
        tau, q, qd, current
            Standard deviations: a scalar or one value per joint; None adds none.
        relative
            Read the standard deviations as fractions of each column's peak |value|.
        seed
            Seed of the noise (``numpy.random.default_rng``).
        """
        rng = np.random.default_rng(seed)
        out = {}
        for name, sigma in (("q", q), ("qd", qd), ("tau", tau), ("current", current)):
            value = getattr(self, name)
            if sigma is None:
                out[name] = value
                continue
            if value is None:
                raise OptionError(f"{name}: this log has no {name} to add noise to",
                                  argument=name)  # fmt: skip
            try:
                sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (self.n,))
            except ValueError:
                raise OptionError(
                    f"{name}: expected a standard deviation or {self.n} of them, "
                    f"got {shown(sigma)}",
                    argument=name,
                ) from None
            if np.any(sigma < 0) or not np.isfinite(sigma).all():
                raise OptionError(
                    f"{name}: standard deviations must be finite and >= 0", argument=name
                )
            if relative:
                sigma = sigma * np.abs(value).max(axis=0)
            out[name] = value + rng.normal(size=value.shape) * sigma
        return Measurements(self.t, out["q"], out["qd"], out["tau"], self.qd_estimated,
                            current=out["current"])  # fmt: skip


def check_moving(meas: Measurements, label: str = "the log") -> None:
    """A DataError when every joint of ``meas`` is still (peak to peak below ``STILL``):
    such a log identifies nothing, and saying so beats a rank-deficient W."""
    if np.all(np.ptp(meas.q, axis=0) < STILL):
        raise DataError(f"{label}: every joint is still (peak to peak < {STILL:g}); a log "
                        "without motion identifies nothing", column="q")  # fmt: skip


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

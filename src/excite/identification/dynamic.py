"""The torque (dynamic) model from a log: filtered states and regressor rows.

τ = Φ(q, q̇, q̈) β (+ friction), Φ Pinocchio's joint-torque regressor in the base
columns. A log gives q, q̇ and τ with noise; q̈ must be estimated. q, q̇ and τ go
through the same zero-phase Butterworth low-pass (order ``DYNAMIC_ORDER``, cutoff
min(``DYNAMIC_CUTOFF_HZ``, 0.4 Nyquist), ``scipy.signal.filtfilt``), q̈ is the
derivative of the filtered q̇ (:func:`~excite.identification.measurements.estimate_velocity`;
on a jittery clock passed through the same low-pass once more, :func:`filtered_states`), and
``DYNAMIC_EDGE`` seconds at each end, where the filter has no data on one side, are not
used. :func:`dynamic_observations` decimates the rows to about five samples per cutoff
period (neighbouring filtered samples carry the same information);
:func:`predicted_torques` predicts every sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal

from ..errors import DataError, OptionError
from ..model.base import BaseParameters
from ..model.regressor import torque_regressor
from ..model.robot import Robot
from .measurements import SAVGOL_WINDOW, Measurements, estimate_velocity, uniform_clock
from .terms import Column, TermAxes, as_columns, torque_columns

__all__ = [
    "TorqueFilter",
    "dynamic_observations",
    "edge_responses",
    "filtered_states",
    "impulse_kernels",
    "predicted_torques",
    "response_power",
    "torque_noise",
    "torque_rows",
]

#: Dynamic model: Butterworth low-pass (order, cutoff as a fraction of Nyquist, at most
#: DYNAMIC_CUTOFF_HZ) applied forward and backward to q, q̇ and τ, then decimation to
#: about 5 times the cutoff, and DYNAMIC_EDGE seconds dropped at both ends.
DYNAMIC_ORDER = 4
DYNAMIC_CUTOFF_HZ = 20.0
DYNAMIC_EDGE = 0.1
#: cutoff="auto": this many times the motion's bandwidth, and at least this (Hz).
BANDWIDTH_FACTOR = 10.0
MIN_CUTOFF_HZ = 1.0


def armature_torques(robot: Robot, qdd: np.ndarray) -> np.ndarray:
    """Ia q̈ of the rotor inertias the robot's metadata records (``Robot.armature``;
    zero without): known, so identification takes them out of the measured torques
    (as :meth:`~excite.model.robot.Robot.inverse_dynamics` puts them in)."""
    return robot.rotor_inertias * qdd


def check_width(robot: Robot, meas: Measurements) -> None:
    """A DataError unless the log has one column per degree of freedom of the robot."""
    if meas.n != robot.n:
        raise DataError(f"the log has {meas.n} joints, the robot {robot.n}", column="q")


@dataclass(frozen=True)
class TorqueFilter:
    """How the torque model preprocesses a log (defaults: this module's constants).

    Attributes
    ----------
    cutoff
        Low-pass cutoff (Hz); ``"auto"`` (default): ``BANDWIDTH_FACTOR`` (10) times the
        motion's bandwidth, the frequency below which 99.9 % of the power of q̇ lies
        (``scipy.signal.welch``), within [``MIN_CUTOFF_HZ``, 0.4 Nyquist] (the rule of
        thumb that the filter pass the dynamics up to ten times their bandwidth); None:
        excite 0.1's min(``DYNAMIC_CUTOFF_HZ``, 0.4 Nyquist); ``math.inf``: no low-pass
        (a noise-free simulation). On the real Panda log (motion within 0.5 Hz) "auto"
        gives 5 Hz and held-out torque errors of 2.95 % / 2.93 % (friction FV FS) where
        20 Hz gives 3.65 % / 3.48 %.
    order
        Butterworth order (applied forward and backward, so twice this in effect).
    step
        Keep every step-th row; None: about five rows per cutoff period (every row
        without a low-pass).
    edge
        Seconds not used at each end of the log (where the filter lacks data on one side).
    derivative
        Window (s) of the Savitzky-Golay differentiator that gives q̈ from the filtered
        q̇ (:func:`~excite.identification.measurements.estimate_velocity`); a shorter one follows the
        jerk's jumps of a noise-free simulation more closely.
    """

    cutoff: float | str | None = "auto"
    order: int = DYNAMIC_ORDER
    step: int | None = None
    edge: float = DYNAMIC_EDGE
    derivative: float = SAVGOL_WINDOW

    def __post_init__(self) -> None:
        c = self.cutoff
        if (
            c != "auto"
            and c is not None
            and (isinstance(c, bool) or not isinstance(c, (int, float)) or not c > 0)
        ):
            raise OptionError(
                f"filter.cutoff: expected 'auto', a positive frequency (Hz), None or math.inf, "
                f"got {c!r}",
                argument="filter",
            )
        if isinstance(self.order, bool) or not isinstance(self.order, int) or self.order < 1:
            raise OptionError(
                f"filter.order: expected an integer >= 1, got {self.order!r}", argument="filter"
            )
        step = self.step
        if step is not None and (isinstance(step, bool) or not isinstance(step, int) or step < 1):
            raise OptionError(
                f"filter.step: expected an integer >= 1 or None, got {step!r}", argument="filter"
            )
        edge = self.edge
        if isinstance(edge, bool) or not isinstance(edge, (int, float)) or not edge >= 0:
            raise OptionError(
                f"filter.edge: expected seconds >= 0, got {edge!r}", argument="filter"
            )
        d = self.derivative
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not (np.isfinite(d) and d > 0):
            raise OptionError(
                f"filter.derivative: expected seconds > 0, got {d!r}", argument="filter"
            )

    def at(self, rate: float, qd: np.ndarray | None = None) -> tuple[float, int]:
        """The cutoff (Hz, inf for none) and the decimation step at this sample rate
        (``qd``, the log's velocities, for ``"auto"``)."""
        nyquist = rate / 2
        if self.cutoff == "auto":
            if qd is None:
                raise OptionError("filter.cutoff 'auto' needs the log's velocities",
                                  argument="filter")  # fmt: skip
            cutoff = float(np.clip(BANDWIDTH_FACTOR * bandwidth(qd, rate), MIN_CUTOFF_HZ,
                                   0.4 * nyquist))  # fmt: skip
        elif self.cutoff is None:
            cutoff = min(DYNAMIC_CUTOFF_HZ, 0.4 * nyquist)
        else:
            cutoff = float(self.cutoff)
        if np.isfinite(cutoff) and cutoff >= nyquist:
            raise OptionError(
                f"filter.cutoff: {cutoff:g} Hz is not below the log's Nyquist frequency "
                f"{nyquist:g} Hz",
                argument="filter",
            )
        if self.step is not None:
            return cutoff, self.step
        return cutoff, 1 if not np.isfinite(cutoff) else max(1, round(rate / (5 * cutoff)))


def bandwidth(qd: np.ndarray, rate: float, share: float = 0.999) -> float:
    """The frequency (Hz) below which ``share`` of the power of the velocities lies
    (Welch periodogram of the mean-free q̇, all joints summed, 8 s segments)."""
    segment = int(min(qd.shape[0], 8 * rate))
    f, p = scipy.signal.welch(qd - qd.mean(axis=0), fs=rate, nperseg=segment, axis=0)
    power = p.sum(axis=1)
    if not power.sum() > 0:
        return 0.0
    cumulative = np.cumsum(power) / power.sum()
    return float(f[min(int(np.searchsorted(cumulative, share)), f.size - 1)])


def as_filter(value: TorqueFilter | None) -> TorqueFilter:
    """The filter given, or the default one."""
    if value is None:
        return TorqueFilter()
    if not isinstance(value, TorqueFilter):
        raise OptionError(
            "filter: expected an excite.identification.dynamic.TorqueFilter, got "
            f"{type(value).__name__}",
            argument="filter",
        )
    return value


def filtered_states(
    meas: Measurements, signal: np.ndarray | None = None, filter: TorqueFilter | None = None
) -> tuple[np.ndarray, ...]:
    """Filtered q, q̇, τ (or ``signal``, e.g. the motor currents), the estimated q̈, and
    the mask of the samples away from the edges (all (N, n) but the (N,) mask).

    q̈ is the derivative of the filtered q̇ on the log's own clock. On a uniform clock
    that is the Savitzky-Golay derivative, an LTI filter that commutes with the
    low-pass: q̈ is then filtered as q, q̇ and τ are, exactly. On a jittery clock
    (steps of 0.7 to 8.8 ms on the real Panda log) it is central differences, which add
    broadband noise of their own, so q̈ goes through the same low-pass once more.
    Measured on the Panda log (cutoff 5 Hz, the defaults, fit on 60 %): without the
    second pass q̈ carried 0.1-0.15 rad/s² above 10 Hz, and the held-out torque errors
    were 3.68 % / 3.33 % instead of 2.85 % / 2.85 %; differentiating the raw q̇ and
    filtering once gave 2.96 % / 2.99 %. On a uniform clock a second pass would bias q̈
    against τ (the paper robot's noise-free residual 1e-5 -> 5e-4).
    """
    settings = as_filter(filter)
    rate = meas.rate
    cutoff, _ = settings.at(rate, meas.qd)
    signal = meas.torques if signal is None else signal
    if np.isfinite(cutoff):
        b, a = scipy.signal.butter(settings.order, cutoff / (rate / 2))
        try:
            q, qd, tau = (scipy.signal.filtfilt(b, a, x, axis=0) for x in (meas.q, meas.qd, signal))
        except ValueError:
            raise DataError(
                f"the log is too short for the dynamic model's filter ({meas.samples} samples)"
            ) from None
    else:
        q, qd, tau = meas.q, meas.qd, signal
    qdd = estimate_velocity(meas.t, qd, settings.derivative)
    if np.isfinite(cutoff) and not uniform_clock(meas.t):
        qdd = scipy.signal.filtfilt(b, a, qdd, axis=0)
    inner = (meas.t >= meas.t[0] + settings.edge) & (meas.t <= meas.t[-1] - settings.edge)
    return q, qd, qdd, tau, inner


def correlation_factor(meas: Measurements, filter: TorqueFilter | None = None) -> float:
    """How much to widen σ computed as if the rows were independent: the low-passed
    noise is correlated over about 1/(2 f_c), and the rows are ``step`` samples apart, so
    sqrt(max(1, (f_s / step) / (2 f_c))) rows carry one independent error (sqrt(2.5) by
    default; 1 without a low-pass). Measured on the paper robot's drive gains under 2 %
    current noise: the spread over 20 draws was 1.6-1.7x the uncorrected σ."""
    cutoff, step = as_filter(filter).at(meas.rate, meas.qd)
    if not np.isfinite(cutoff):
        return 1.0
    return float(np.sqrt(max(1.0, meas.rate / step / (2.0 * cutoff))))


def usable_rows(meas: Measurements, inner: np.ndarray, filter: TorqueFilter | None) -> np.ndarray:
    """Indices of the samples the fit uses: away from the edges, decimated."""
    _, step = as_filter(filter).at(meas.rate, meas.qd)
    return np.flatnonzero(inner)[::step]


def torque_rows(
    robot: Robot,
    base: BaseParameters,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    *,
    friction: bool | Sequence[Column] = False,
    axes: TermAxes | None = None,
) -> np.ndarray:
    """Rows of the torque model at (N, n) states, sample-major ((N n, b + k): row
    k n + j is joint j at sample k), then the term columns (:mod:`excite.identification.terms`;
    ``friction=True``: q̇_j (FVj) and s(q̇_j) (FSj, :mod:`.terms`) on every joint; ``axes``: the
    terms' axes and Coulomb scales)."""
    rows = torque_regressor(robot, q, qd, qdd)[:, list(base.indices)]
    columns = as_columns(friction, robot.n)
    if columns:
        rows = np.hstack([rows, torque_columns(columns, qd, qdd, axes)])
    return rows


def dynamic_observations(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    *,
    friction: bool | Sequence[Column] = False,
    filter: TorqueFilter | None = None,
    axes: TermAxes | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """W and Y of the torque model τ = Φ(q, q̇, q̈) β from a log (module docstring).
    With ``friction``, the columns q̇_j (FVj) and s(q̇_j) (FSj) are appended (on
    ``axes``, as :func:`torque_rows`)."""
    check_width(robot, meas)
    q, qd, qdd, tau, inner = filtered_states(meas, filter=filter)
    keep = usable_rows(meas, inner, filter)
    if keep.size * robot.n < base.count:
        raise DataError(f"the log holds {keep.size} usable samples: too few for the dynamic model")
    rows = torque_rows(robot, base, q[keep], qd[keep], qdd[keep], friction=friction, axes=axes)
    # a rotor inertia the robot's metadata records is known: its torque is not fitted
    return rows, (tau[keep] - armature_torques(robot, qdd[keep])).ravel()


def predicted_torques(
    robot: Robot,
    base: BaseParameters,
    meas: Measurements,
    estimate: np.ndarray,
    friction: bool | Sequence[Column],
    filter: TorqueFilter | None = None,
    axes: TermAxes | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The (N, n) torques ``estimate`` predicts at every sample of the log (filtered
    states as above; NaN rows within the edges) and the filtered measured torques."""
    check_width(robot, meas)
    q, qd, qdd, tau, inner = filtered_states(meas, filter=filter)
    out = np.full((meas.samples, robot.n), np.nan)
    rows = torque_rows(robot, base, q[inner], qd[inner], qdd[inner], friction=friction,
                       axes=axes)  # fmt: skip
    out[inner] = (rows @ estimate).reshape(-1, robot.n) + armature_torques(robot, qdd[inner])
    return out, tau


def torque_noise(meas: Measurements, filter: TorqueFilter | None = None) -> np.ndarray:
    """σ_j of the white torque noise of each joint, estimated from the log: the part of
    τ_j above the torque filter's cutoff, scaled by sqrt(f_N / (f_N - f_c))."""
    _, _, _, smooth, inner = filtered_states(meas, filter=filter)
    cutoff, _ = as_filter(filter).at(meas.rate, meas.qd)
    nyquist = meas.rate / 2
    if not np.isfinite(cutoff):
        raise OptionError("weighted: the energy model's weights need a finite filter cutoff",
                          argument="filter")  # fmt: skip
    high = (meas.torques - smooth)[inner]
    return np.std(high, axis=0) * np.sqrt(nyquist / (nyquist - cutoff))


# The preprocessing's responses to unit impulses of the positions and of the torques, for
# predicting the error of a fit (:func:`excite.experiment.precision.expected_dynamic_error`).
# Every step of it is linear: its response to noise follows from them exactly.


def _chains(
    t: np.ndarray, impulses: np.ndarray, settings: TorqueFilter, estimated: bool
) -> np.ndarray:
    """The filtered q, q̇ (estimated from q, or zero), q̈ and τ of :func:`filtered_states`
    for positions and torques ``impulses`` (N, m) on the clock t: (4, N, m)."""
    qd = estimate_velocity(t, impulses) if estimated else np.zeros_like(impulses)
    q_f, qd_f, qdd, tau_f, _ = filtered_states(Measurements(t, impulses, qd, impulses, estimated),
                                               filter=settings)  # fmt: skip
    return np.stack([q_f, qd_f, qdd, tau_f])


def impulse_kernels(rate: float, settings: TorqueFilter, estimated: bool) -> np.ndarray:
    """The responses (4, 2h + 1) to an impulse in the middle of a log at ``rate``, centred:
    there the preprocessing is time-invariant, and these are its kernels. h covers 20
    cutoff periods (the low-pass's response fades) and the differentiators' windows;
    ``settings`` has a numeric cutoff (Hz, or inf)."""
    half = _half_length(rate, settings)
    impulse = np.zeros((2 * half + 1, 1))
    impulse[half] = 1.0
    return _chains(np.arange(2 * half + 1) / rate, impulse, settings, estimated)[:, :, 0]


def _half_length(rate: float, settings: TorqueFilter) -> int:
    """The kernels' half-length (samples): 20 cutoff periods and the differentiators."""
    cutoff = float(settings.cutoff)  # type: ignore[arg-type]  # numeric (the callers')
    reach = 20.0 / cutoff if math.isfinite(cutoff) else 0.0
    return math.ceil(rate * (reach + 2.0 * settings.derivative + 2.0 * SAVGOL_WINDOW)) + 5


def edge_responses(
    t: np.ndarray, settings: TorqueFilter, estimated: bool, rows: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The exact responses (4, len(rows), E) at the samples ``rows`` of a log on the clock
    t to impulses at the E samples near its ends where the preprocessing is not
    time-invariant, and those samples (E,). At the start that is the low-pass's padding and
    initial state and the Savitzky-Golay end fits (their windows); at the end also the
    backward pass's initial state, which holds every input within the forward pass's
    memory (``END_MEMORY`` cutoff periods). The impulses are run in blocks on the part of
    the log their responses reach (the kernel's half-length beyond them)."""
    samples = len(t)
    rate = (samples - 1) / (t[-1] - t[0])
    window = math.ceil(max(settings.derivative, SAVGOL_WINDOW) * rate) + 1
    first = min(samples // 2, 3 * (settings.order + 1) + 4 * window + 10)
    cutoff = float(settings.cutoff)  # type: ignore[arg-type]  # numeric
    memory = math.ceil(END_MEMORY * rate / cutoff) if math.isfinite(cutoff) else 0
    last = min(samples - first, first + memory)
    reach = _half_length(rate, settings) + first
    near = np.r_[np.arange(first), np.arange(samples - last, samples)]
    out = np.zeros((4, len(rows), near.size))
    for lo in range(0, near.size, _BLOCK):
        block = near[lo : lo + _BLOCK]
        begin, end = max(0, int(block[0]) - reach), min(samples, int(block[-1]) + reach + 1)
        if block[-1] >= samples - last:  # the end's state: the log's last sample included
            end = samples
        if block[0] < first:
            begin = 0
        impulses = np.zeros((end - begin, block.size))
        impulses[block - begin, np.arange(block.size)] = 1.0
        inside = (rows >= begin) & (rows < end)
        responses = _chains(t[begin:end], impulses, settings, estimated)
        out[:, inside, lo : lo + block.size] = responses[:, rows[inside] - begin]
    return out, near


#: Cutoff periods of the forward low-pass's memory that the backward pass's initial state
#: at the log's end carries (an order-4 Butterworth's response is ~1e-7 of its peak after
#: 6 periods), and impulses run together by :func:`edge_responses`.
END_MEMORY, _BLOCK = 6.0, 128


def response_power(
    kernel: np.ndarray, edge: np.ndarray, near: np.ndarray, rows: np.ndarray, samples: int
) -> np.ndarray:
    """Σ_l R(k, l)² over the log's samples l at the samples k = ``rows``: the variance of a
    unit white noise after one chain, from its kernel (the samples l of the log only) and
    its exact responses ``edge`` (len(rows), E) to the impulses at ``near``."""
    half = (len(kernel) - 1) // 2
    total = np.r_[0.0, np.cumsum(kernel**2)]  # Σ κ(m)² for m < offset: total[offset + half]
    low = np.clip(rows - (samples - 1) + half, 0, len(kernel))  # m = k - l, l in [0, N)
    high = np.clip(rows + half + 1, 0, len(kernel))
    offset = rows[:, None] - near[None, :]
    inside = np.abs(offset) <= half
    at_near = np.where(inside, kernel[np.clip(offset + half, 0, len(kernel) - 1)], 0.0)
    return total[high] - total[low] + np.sum(edge**2 - at_near**2, axis=1)

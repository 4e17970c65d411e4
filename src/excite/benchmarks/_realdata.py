"""Real robots' logs for tests and benchmarks: where they are, and the fit / held-out split.

The logs are not part of excite (their licences differ, e.g. GPL-3.0 for the Panda
log of Gaz et al. 2019): they are read from a data folder, found in this order: the
path given, the environment variable ``EXCITE_DATA``, ``../shared/data`` relative to
the working directory (a clone's root, where CI has ``../shared`` beside it), then
relative to the source tree. Missing data is not an error: callers skip.
"""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import scipy.signal

from ..errors import ExciteWarning
from ..identification.dynamic import TorqueFilter, filtered_states, torque_noise
from ..identification.identification import identify
from ..identification.measurements import Measurements
from ..identification.transmission import Transmission
from ..identification.validation import cross_validate
from ..model.base import BaseParameters, base_parameters
from ..model.robot import Robot, load_robot

__all__ = ["PANDA_LOG", "TX40", "bench_real", "data_folder", "split", "time_slice", "tx40_log"]

#: The Panda log of Gaz et al. (2019), inside the data folder.
PANDA_LOG = Path("panda_gaz2019") / "log.csv"

#: The Stäubli TX40 log shipped with FIGAROH, inside the data folder (its README): motor
#: side, 5 kHz, no time column, motor 6 coupled to joints 5 and 6.
TX40 = Path("staubli_tx40")
TX40_RATE = 5000.0
TX40_RATIOS = (32.0, 32.0, 45.0, -48.0, 45.0, 32.0)
TX40_COUPLING = {(5, 4): 32.0}
#: The model's joint angles at the encoders' zeros.
TX40_OFFSETS = (0.0, -np.pi / 2, np.pi / 2, 0.0, 0.0, 0.0)
#: FIGAROH's training RMSE on the log (N m), and the cutoff of the reference torques (Hz).
TX40_FIGAROH, TX40_REFERENCE_HZ = 2.99, 100.0

#: The default terms with the Stribeck bump (excite.identification.terms).
STRIBECK_TERMS = ("viscous", "coulomb", "stribeck", "offset")

#: The share of the log fitted; the rest is held out.
FIT_SHARE = 0.6
#: The Panda log's motion repeats with this period (s): its two halves are two motions.
PANDA_PERIOD = 13.33


def data_folder(path: str | os.PathLike[str] | None = None) -> Path | None:
    """The folder of real logs, or None when none is found."""
    candidates = []
    if path is not None:
        candidates.append(Path(path))
    if os.environ.get("EXCITE_DATA"):
        candidates.append(Path(os.environ["EXCITE_DATA"]))
    candidates.append(Path.cwd().parent / "shared" / "data")
    candidates.append(Path(__file__).resolve().parents[4] / "shared" / "data")
    for folder in candidates:
        if folder.is_dir():
            return folder
    return None


def time_slice(log: Measurements, start: float, stop: float) -> Measurements:
    """The samples with start <= t < stop (the log's own clock)."""
    return log.select((log.t >= start) & (log.t < stop))


def split(log: Measurements, *, first: bool = True) -> tuple[Measurements, Measurements]:
    """(fit, held out): the first 60 % and the last 40 % (``first``), or the last 60 %
    and the first 40 %."""
    t0, t1 = float(log.t[0]), float(log.t[-1])
    if first:
        cut = t0 + FIT_SHARE * (t1 - t0)
        return time_slice(log, t0, cut), time_slice(log, cut, np.inf)
    cut = t1 - FIT_SHARE * (t1 - t0)
    return time_slice(log, cut, np.inf), time_slice(log, t0, cut)


#: The published model's held-out errors on the Panda log (its README): last 40 %,
#: first 40 % of the log, against the raw torques.
PANDA_PUBLISHED = (0.0534, 0.0478)


def tx40_log(folder: Path) -> tuple[Robot, Transmission, Measurements, np.ndarray] | None:
    """The TX40's robot, transmission, joint-side log and reference torques (the joint
    torques low-passed at 100 Hz, 4th-order Butterworth forward and backward, as FIGAROH
    filters them), or None when the data is absent. The two CSV files (positions,
    torques) share their rows; the clock is k / 5 kHz."""
    root = folder / TX40
    urdf = root / "staubli_tx40_description" / "urdf" / "tx40_mdh_modified.urdf"
    if not urdf.is_file():
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no acceleration limits in the URDF
        robot = load_robot(urdf, package_dirs=[root])
    transmission = Transmission.from_ratios(TX40_RATIOS, TX40_COUPLING)
    q = np.loadtxt(root / "pos_read_data.csv", delimiter=",", skiprows=1)
    tau = np.loadtxt(root / "curr_data.csv", delimiter=",", skiprows=1)
    motor = Measurements(np.arange(len(q)) / TX40_RATE, q, None, tau)  # type: ignore[arg-type]
    log = motor.to_joint_side(transmission, offsets=TX40_OFFSETS)
    b, a = scipy.signal.butter(4, TX40_REFERENCE_HZ / (TX40_RATE / 2))
    return robot, transmission, log, scipy.signal.filtfilt(b, a, log.torques, axis=0)


def _rmse(ident: Any, log: Measurements, reference: np.ndarray) -> tuple[float, np.ndarray]:
    """RMSE (N m) over all joints and samples, and per joint, of the torques ``ident``
    predicts against ``reference`` (the samples within the filter's edges left out)."""
    predicted = ident.torques(log)
    rows = ~np.isnan(predicted).any(axis=1)
    error = reference[rows] - predicted[rows]
    return float(np.sqrt(np.mean(error**2))), np.sqrt(np.mean(error**2, axis=0))


def _bench_tx40(folder: Path) -> bool:
    """The TX40 rows of ``python -m excite.benchmarks real``."""
    found = tx40_log(folder)
    if found is None:
        print(f"real TX40: skipped, no {TX40} under the data folder")
        return False
    robot, transmission, log, reference = found
    base = base_parameters(robot)
    cut = float(log.t[0] + FIT_SHARE * (log.t[-1] - log.t[0]))
    fit, held = log.t < cut, log.t >= cut
    print(
        f"real TX40 log ({log.samples} samples at {TX40_RATE:g} Hz, {log.t[-1]:.1f} s, motor "
        "side, coupled wrist): fit on the first 60 %, RMSE (N m) against the torques "
        f"low-passed at {TX40_REFERENCE_HZ:g} Hz on both parts; FIGAROH's training RMSE "
        f"{TX40_FIGAROH} N m"
    )
    print(f"{'model, options':<40} {'s':>5} {'fit':>6} {'held':>6} {'held per joint':>38}")
    plain = {"armature": True, "physical": False}
    cases: list[tuple[str, dict[str, Any]]] = [
        ("joint axes, FV FS FO IA, sign(q̇) (0.2)", {**plain, "coulomb_share": 0}),
        ("joint axes, FV FS FO IA", plain),
        ("motor axes, FV FS FO IA, sign(u)", {**plain, "transmission": transmission,
                                              "coulomb_share": 0}),
        ("motor axes, FV FS FO IA", {**plain, "transmission": transmission}),
        ("motor axes, the defaults (+ physical)", {"transmission": transmission}),
        ("motor axes, the defaults + Stribeck", {"transmission": transmission,
                                                 "friction": STRIBECK_TERMS}),
    ]  # fmt: skip
    for label, keywords in cases:
        started = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExciteWarning)  # Cond, negative terms: the table says
            ident = identify(robot, base, log.select(fit), model="dynamic", **keywords)
        seconds = time.perf_counter() - started
        on_fit, _ = _rmse(ident, log.select(fit), reference[fit])
        on_held, joints = _rmse(ident, log.select(held), reference[held])
        per_joint = " ".join(f"{e:.2f}" for e in joints)
        print(f"{label:<40} {seconds:>5.1f} {on_fit:>6.2f} {on_held:>6.2f} {per_joint:>38}",
              flush=True)  # fmt: skip
    return True


def bench_real() -> bool:
    """``python -m excite.benchmarks real``: identification from the real Panda log
    (Gaz et al. 2019), held out; ``False`` when the log is absent (skipped)."""
    folder = data_folder()
    if folder is None:
        print("real: skipped, no data folder (EXCITE_DATA or ../shared/data)")
        return False
    ran = _bench_tx40(folder)
    if not (folder / PANDA_LOG).is_file():
        print(f"real Panda: skipped, no {PANDA_LOG} under the data folder")
        return ran
    log = Measurements.from_csv(folder / PANDA_LOG)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no acceleration limits in the URDF
        robot = load_robot("panda", locked_joints=["panda_finger_joint1", "panda_finger_joint2"])
    base = base_parameters(robot)
    print(
        f"real Panda log ({log.samples} samples, {log.t[-1] - log.t[0]:.1f} s): fit on 60 %, "
        "‖τ - τ̂‖/‖τ‖ on the other 40 % against the raw torques (per joint, then overall); "
        "the motion repeats every 13.3 s, so a time split measures repeatability more "
        "than generalisation"
    )
    print(
        f"{'model, options':<34} {'held out':<10} {'s':>5} {'per joint':>42} {'overall':>8} "
        f"{'published':>9}"
    )
    fv_fs_fo = ("viscous", "coulomb", "offset")
    bare = {"model": "dynamic", "armature": False, "physical": False}
    energy = {"model": "energy", "windows": "auto", "armature": False, "physical": False}
    cases: list[tuple[str, dict[str, Any]]] = [
        ("dynamic, the defaults", {}),
        ("dynamic, the defaults + Stribeck", {"friction": STRIBECK_TERMS}),
        ("dynamic, no terms (0.2's defaults)", {**bare, "friction": False}),
        ("dynamic, FV FS, 20 Hz (0.1)", {**bare, "friction": True,
                                         "filter": TorqueFilter(cutoff=20.0)}),
        ("dynamic, FV FS", {**bare, "friction": True}),
        ("dynamic, FV FS, sign(q̇) (0.2)", {**bare, "friction": True, "coulomb_share": 0}),
        ("dynamic, FV FS FO", {**bare, "friction": fv_fs_fo}),
        ("dynamic, FV FS FO IA", {**bare, "friction": fv_fs_fo, "armature": True}),
        ("dynamic, FV FS FO, WLS", {**bare, "friction": fv_fs_fo, "weighted": True}),
        ("dynamic, FV FS FO, physical", {**bare, "friction": fv_fs_fo, "physical": True}),
        ("energy, auto windows, FV FS", {**energy, "friction": True}),
        ("energy, 0.1 s windows, FV FS", {**energy, "windows": 0.1, "friction": True}),
        ("energy, auto windows, FV FS FO", {**energy, "friction": fv_fs_fo}),
        ("energy, auto windows, FV FS, WLS", {**energy, "friction": True, "weighted": True}),
    ]  # fmt: skip
    for label, keywords in cases:
        _held_out(robot, base, log, label, keywords)
    # the same motion, torques from the dynamic fit plus white noise at the levels
    # estimated from the log: the model is exact, what is left is information
    dyn = identify(robot, base, log, model="dynamic", friction=True, armature=False,
                   physical=False)  # fmt: skip
    q, qd, _, _, inner = filtered_states(log)
    tau = dyn.torques(log)[inner]
    noise = np.random.default_rng(0).normal(size=tau.shape) * torque_noise(log)
    synthetic = Measurements(log.t[inner], q[inner], qd[inner], tau + noise)
    print("synthetic log on the same motion (the dynamic fit's torques + white noise):")
    for label, keywords in (cases[4], cases[10]):
        _held_out(robot, base, synthetic, label, keywords, published=False)
    _halves(robot, base, log, [cases[0], cases[2], cases[6], cases[9]])
    return True


def _halves(
    robot: Robot, base: BaseParameters, log: Measurements, cases: list[tuple[str, dict[str, Any]]]
) -> None:
    """Cross-motion on the Panda: one period of its motion cut in two halves, each fitted
    and the other predicted (``cross_validate(..., folds=2)``): states the fit never saw."""
    one = time_slice(log, float(log.t[0]), float(log.t[0]) + PANDA_PERIOD)
    half = PANDA_PERIOD / 2
    print(f"real Panda log, cross-motion: one period ({PANDA_PERIOD:g} s) cut in halves of "
          f"{half:.2f} s, fit on one, ‖τ - τ̂‖/‖τ‖ on the other (raw torques)")  # fmt: skip
    print(f"{'model, options':<34} {'1st -> 2nd':>10} {'2nd -> 1st':>10} {'mean':>8}")
    for label, keywords in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExciteWarning)
            result = cross_validate(robot, base, one, folds=2, **keywords)
        errors = [pair.residuals.overall for pair in result.pairs]
        print(f"{label:<34} {errors[0]:>10.2%} {errors[1]:>10.2%} {result.overall:>8.2%}",
              flush=True)  # fmt: skip


def _held_out(
    robot: Robot,
    base: BaseParameters,
    log: Measurements,
    label: str,
    keywords: dict[str, Any],
    *,
    published: bool = True,
) -> None:
    """One row per held-out part: fit on 60 % of ``log``, errors on the rest of it."""
    for first, theirs in zip((True, False), PANDA_PUBLISHED, strict=True):
        fit, held = split(log, first=first)
        started = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExciteWarning)  # Cond, negative terms: the table says
            ident = identify(robot, base, fit, **keywords)
        seconds = time.perf_counter() - started
        residuals = ident.residuals(held)
        joints = " ".join(f"{e:.3f}" for e in residuals.per_joint)
        part = "last 40%" if first else "first 40%"
        reference = f"{theirs:>9.2%}" if published else f"{'':>9}"
        print(
            f"{label:<34} {part:<10} {seconds:>5.1f} {joints:>42} "
            f"{residuals.overall:>8.2%} {reference}",
            flush=True,
        )

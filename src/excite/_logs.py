"""The command line's logs (private): the flags that read a log (its columns, header,
clock, resampling), the drive gains, the transmission of a motor-side log, and the torque
model's preprocessing, shared by ``excite identify`` and ``excite gains``."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from ._hints import UsageError, number

if TYPE_CHECKING:
    from .identification.dynamic import TorqueFilter
    from .identification.measurements import Measurements
    from .identification.transmission import Transmission

__all__ = ["add_log_options", "gains_from", "read_log", "torque_filter", "transmission_from"]


def read_log(path: str, args) -> Measurements:
    """A log with the column map, header and resampling the arguments give."""
    from .identification.measurements import Measurements

    columns = None
    if args.columns is not None:
        text = args.columns
        try:
            if text.startswith("@"):
                text = Path(text[1:]).read_text()
            columns = json.loads(text)
        except (OSError, json.JSONDecodeError) as exc:
            raise UsageError(f"--columns: expected a JSON map or @file.json ({exc})") from None
    header = {"auto": None, "yes": True, "no": False}[args.header]
    rate = None if args.rate is None else number(args.rate, "--rate")
    log = Measurements.from_csv(path, columns=columns, header=header, rate=rate)
    if args.resample is not None:
        rate = None if args.resample == "median" else number(args.resample, "--resample")
        log = log.resample(rate)
    return log


def gains_from(text: str) -> list[float]:
    """Gains from 'g1,g2,...' or a JSON file written by 'excite gains --out'."""
    if Path(text).suffix == ".json":
        try:
            return [float(g) for g in json.loads(Path(text).read_text())["gains"]]
        except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
            raise UsageError(f"--gains: cannot read gains from {text} ({exc})") from None
    return [number(g, "--gains") for g in text.split(",")]


def torque_filter(args) -> TorqueFilter:
    from .identification.dynamic import TorqueFilter

    cutoff: float | str | None
    if args.cutoff == "auto":
        cutoff = "auto"
    elif args.cutoff == "none":
        cutoff = math.inf
    else:
        cutoff = number(args.cutoff, "--cutoff")
    return TorqueFilter(cutoff=cutoff, order=args.order, step=args.step, edge=args.edge)


def add_log_options(parser: argparse.ArgumentParser) -> None:
    """Reading a log, and the torque model's preprocessing."""
    parser.add_argument(
        "--columns",
        default=None,
        help='the file\'s own columns, JSON: \'{"t": "time", "q": ["q0", '
        '...], "current": [...]}\' (names or 0-based indices) or @map.json',
    )
    parser.add_argument(
        "--header",
        choices=("auto", "yes", "no"),
        default="auto",
        help="whether the first row is a header (auto: detect)",
    )
    parser.add_argument(
        "--rate",
        default=None,
        help="the log has no time column: its sampling rate in Hz (t = k / rate)",
    )
    parser.add_argument(
        "--resample", default=None, help="resample to a uniform clock: a rate in Hz, or 'median'"
    )
    parser.add_argument(
        "--cutoff",
        default="auto",
        help="torque model low-pass (Hz), 'auto' (10x the motion's bandwidth) or 'none'",
    )
    parser.add_argument("--order", type=int, default=4, help="Butterworth order")
    parser.add_argument("--step", type=int, default=None, help="keep every step-th row")
    parser.add_argument("--edge", type=float, default=0.1, help="seconds left out at each end")


def transmission_from(path: str) -> tuple[Transmission, list[float] | None]:
    """``--transmission FILE.json``: {"ratios": [...], "coupling": [[motor, joint, value],
    ...]} or {"matrix": [[...]]} (:meth:`Transmission.from_dict`), and "offsets": the joint
    angles at the encoders' zeros (optional)."""
    from .errors import OptionError
    from .identification.transmission import Transmission

    try:
        document = json.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"--transmission: cannot read {path} ({exc})") from None
    try:
        transmission = Transmission.from_dict(document, path)
    except OptionError as exc:
        raise UsageError(f"--transmission: {exc}") from None
    offsets = document.get("offsets")
    if offsets is not None and (
        not isinstance(offsets, list) or not all(isinstance(v, (int, float)) for v in offsets)
    ):
        raise UsageError(f"--transmission: {path}: 'offsets' must be a list of numbers")
    return transmission, offsets

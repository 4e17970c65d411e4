"""The command line's logs (private): the flags that read a log (a CSV's columns, header,
clock; a ROS bag's topic; resampling), the drive gains, the transmission of a motor-side
log, the torque model's preprocessing and the fit's keywords, shared by ``excite
identify``, ``cross-validate`` and ``gains``; ``excite bag-info``."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._hints import UsageError, number

if TYPE_CHECKING:
    from .identification.dynamic import TorqueFilter
    from .identification.measurements import Measurements
    from .identification.transmission import Transmission
    from .model.robot import Robot

__all__ = [
    "add_log_options",
    "bag_info_command",
    "fit_keywords",
    "fit_log",
    "gains_from",
    "is_bag",
    "read_log",
    "torque_filter",
    "transmission_from",
]


#: A log path read as a ROS bag: a folder (ROS 2) or one of these files.
BAG_SUFFIXES = (".bag", ".db3", ".mcap")


def is_bag(path: str) -> bool:
    """Whether ``path`` names a ROS bag rather than a CSV log."""
    return Path(path).is_dir() or Path(path).suffix in BAG_SUFFIXES


def read_log(path: str, args, robot: Robot, quantity: str | None = None) -> Measurements:
    """A log with the column map, header and resampling the arguments give; a ROS bag
    (:func:`is_bag`) through ``--topic`` and ``--effort`` (``quantity`` overrides it:
    ``excite gains`` reads currents)."""
    from .identification.measurements import Measurements

    if quantity is not None and args.effort not in (None, quantity):
        raise UsageError(f"--effort: this command reads a bag's efforts as {quantity}s")
    if is_bag(path):
        for flag, given in (("--columns", args.columns), ("--rate", args.rate),
                            ("--header", args.header != "auto")):  # fmt: skip
            if given:
                raise UsageError(f"{flag}: {path} is a ROS bag, whose messages name their "
                                 "joints and stamp their times; it is for CSV logs")  # fmt: skip
        log = Measurements.from_bag(path, args.topic or "/joint_states", robot=robot,
                                    quantity=quantity or args.effort or "torque",
                                    progress=True)  # fmt: skip
        return _resampled(log, args)
    if args.topic is not None or args.effort is not None:
        flag = "--topic" if args.topic is not None else "--effort"
        raise UsageError(f"{flag}: {path} is a CSV log (a ROS bag is a folder, .bag, .db3 or "
                         ".mcap); the flag is for bags")  # fmt: skip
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
    return _resampled(Measurements.from_csv(path, columns=columns, header=header, rate=rate), args)


def _resampled(log: Measurements, args) -> Measurements:
    if args.resample is None:
        return log
    rate = None if args.resample == "median" else number(args.resample, "--resample")
    return log.resample(rate)


def fit_log(path: str, args, robot: Robot) -> tuple[Transmission | None, Measurements]:
    """A log to fit: read, currents to torques (--gains), motor side to joint side
    (--transmission, whose matrix the fit then takes)."""
    log = read_log(path, args, robot)
    if args.gains is not None:
        log = log.to_torques(gains_from(args.gains))
    if args.transmission is None:
        return None, log
    transmission, offsets = transmission_from(args.transmission)
    return transmission, log.to_joint_side(transmission, offsets)


def fit_keywords(args) -> dict[str, Any]:
    """identify's keywords from the fit's flags (shared by identify and cross-validate)."""
    friction: bool | tuple[str, ...] | None = None  # identify's default for the model
    if args.friction is not None:
        friction = False if args.friction == "none" else tuple(args.friction.split(","))
    return {"friction": friction, "model": args.model, "armature": args.armature,
            "weighted": args.weighted, "filter": torque_filter(args),
            "physical": args.physical,
            "coulomb_share": number(args.coulomb_share, "--coulomb-share")}  # fmt: skip


def bag_info_command(args) -> int:
    """``excite bag-info BAG``: topics, message counts, joint names, the time span."""
    from .ros.bag import bag_info

    print(bag_info(args.bag, progress=True).table())
    return 0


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
        "--topic", default=None, help="a ROS bag's sensor_msgs/JointState topic (/joint_states)"
    )
    parser.add_argument(
        "--effort",
        choices=("torque", "current"),
        default=None,
        help="what a ROS bag's JointState effort holds (default torque; gains: current)",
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

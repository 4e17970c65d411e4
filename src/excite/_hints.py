"""The command line's words (private), both ways, for both entry points (``excite`` and
``python -m excite``): the flags they share read into load_robot's and exciting_trajectory's
keywords, checked before any work (a bad value is a UsageError that names its flag); the
Python keywords that messages name, as the command line's flags; warnings as one line; the
stages of long work announced."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ExciteError

if TYPE_CHECKING:
    from .collision.obstacles import Environment
    from .model.robot import Robot

__all__ = [
    "UsageError",
    "add_design_options",
    "add_robot_options",
    "add_surroundings_options",
    "as_command_line",
    "check_output",
    "design_keywords",
    "limit_values",
    "number",
    "robot_from",
    "say",
    "show_warning",
    "surroundings_from",
]


class UsageError(Exception):
    """A bad command-line argument (one line on stderr, exit status 2)."""


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """--lock, --qd-max, --qdd-max, --tau-max, --package-dir: what load_robot takes."""
    parser.add_argument("--lock", action="append", default=[], metavar="JOINT[=VALUE]",
                        help="lock a joint (at VALUE, rad or m); repeatable")  # fmt: skip
    for flag in ("qd-max", "qdd-max", "tau-max"):
        parser.add_argument(f"--{flag}", default=None, metavar="X[,X...]",
                            help=f"{flag.replace('-', '_')}: one value for all joints or a "
                                 "comma list")  # fmt: skip
    parser.add_argument("--package-dir", action="append", default=[], metavar="DIR",
                        help="a folder searched for package:// meshes; repeatable")  # fmt: skip


def limit_values(text: str | None, flag: str) -> float | list[float] | None:
    if text is None:
        return None
    values = [number(v, flag) for v in text.split(",")]
    return values[0] if len(values) == 1 else values


def robot_from(args: argparse.Namespace) -> Robot:
    """load_robot(args.robot) with the robot options of :func:`add_robot_options`."""
    from .model.robot import load_robot

    locks = [item.split("=", 1) for item in args.lock]
    locked: list[str] | dict[str, float]
    if all(len(item) == 1 for item in locks):
        locked = [item[0] for item in locks]
    elif all(len(item) == 2 for item in locks):
        locked = {name: number(value, "--lock") for name, value in locks}
    else:
        raise UsageError("--lock: give every locked joint a value (JOINT=VALUE) or none")
    return load_robot(
        args.robot,
        locked_joints=locked,
        package_dirs=args.package_dir,
        qd_max=limit_values(args.qd_max, "--qd-max"),
        qdd_max=limit_values(args.qdd_max, "--qdd-max"),
        tau_max=limit_values(args.tau_max, "--tau-max"),
        srdf=getattr(args, "srdf", None),
    )


def add_design_options(parser: argparse.ArgumentParser) -> None:
    """--start, --end, --[no-]collisions and the surroundings: exciting_trajectory's
    keywords."""
    for flag in ("start", "end"):
        parser.add_argument(f"--{flag}", default=None, metavar="Q1,Q2,...",
                            help=f"the {flag} rest pose (rad or m; default q = 0, or the middle "
                                 "of a range without 0; it must be clear of the floor: a UR5's "
                                 "or UR10's q = 0 is not)")  # fmt: skip
    parser.add_argument("--collisions", action=argparse.BooleanOptionalAction, default=True,
                        help="keep clear of the robot itself, the floor and the obstacles "
                             "(default); --no-collisions designs as excite 0.2 did")  # fmt: skip
    parser.add_argument("--model", choices=("dynamic", "energy", "both"), default="dynamic",
                        help="the identification model the design is for: the torque "
                             "(dynamic) model, its criterion along the path (default, as "
                             "'excite identify'), the paper's energy model, or both "
                             "weighed equally")  # fmt: skip
    add_surroundings_options(parser, "0, the plane the base stands on", "0.02")


def add_surroundings_options(parser: argparse.ArgumentParser, floor: str, clearance: str) -> None:
    """--floor, --obstacle, --clearance, --srdf (``floor``, ``clearance``: their defaults)."""
    parser.add_argument("--floor", default=None, metavar="Z|none",
                        help=f"the floor's height (m, base frame) or none (default: "
                             f"{floor})")  # fmt: skip
    parser.add_argument("--obstacle", action="append", default=[], metavar="SPEC",
                        help="box:cx,cy,cz,sx,sy,sz, sphere:cx,cy,cz,r or cylinder:cx,cy,cz,r,"
                             "length (m, base frame; a box's full edges); repeatable")  # fmt: skip
    parser.add_argument("--clearance", default=None, metavar="M",
                        help=f"the least distance kept between any two bodies (m; default: "
                             f"{clearance})")  # fmt: skip
    parser.add_argument("--srdf", default=None, metavar="PATH",
                        help="an SRDF whose disabled pairs are never checked (default: the one "
                             "example-robot-data ships, if any)")  # fmt: skip


def surroundings_from(args: argparse.Namespace, kept: Environment | None = None) -> Environment:
    """--floor, --obstacle and --clearance, checked; those not given stay ``kept``'s (or the
    defaults: floor at 0, no obstacle, 2 cm); the obstacles given replace all of ``kept``'s."""
    from .collision.obstacles import environment, parse_obstacle

    kept = environment() if kept is None else kept
    floor, clearance, obstacles = kept.floor, kept.clearance, list(kept.obstacles)
    if args.floor is not None:
        floor = None if args.floor.lower() == "none" else number(
            args.floor, "--floor", "a height in metres or none", finite=True)  # fmt: skip
    if args.clearance is not None:
        clearance = number(args.clearance, "--clearance", "a distance in metres > 0", finite=True)
        if clearance <= 0:
            raise UsageError(f"--clearance: expected a distance in metres > 0, got "
                             f"{args.clearance!r}")  # fmt: skip
    if args.obstacle:
        obstacles = []
    for text in args.obstacle:
        try:
            obstacles.append(parse_obstacle(text))
        except ExciteError as exc:  # a shape's own words (its size...), with the flag's
            said = str(exc)
            if not said.startswith("--obstacle"):
                said = f"--obstacle {text!r}: {said.split(': ', 1)[-1]}"
            raise UsageError(said) from None
    return environment(obstacles, floor, clearance)


def design_keywords(args: argparse.Namespace) -> dict[str, Any]:
    """exciting_trajectory's keywords from :func:`add_design_options`' flags, checked."""
    asked = bool(args.obstacle or args.floor or args.clearance or args.srdf)
    if args.collisions is False and asked:
        raise UsageError("--no-collisions: keeps clear of nothing; drop it or --floor, "
                         "--obstacle, --clearance and --srdf")  # fmt: skip
    collisions = bool(args.collisions)
    rest = {flag: None if text is None else [number(v, f"--{flag}") for v in text.split(",")]
            for flag, text in (("start", args.start), ("end", args.end))}  # fmt: skip
    surroundings = surroundings_from(args)
    return {**rest, "obstacles": list(surroundings.obstacles), "floor": surroundings.floor,
            "clearance": surroundings.clearance, "collisions": collisions,
            "model": args.model}  # fmt: skip


def check_output(path: str | None, flag: str) -> None:
    """Before any work: an output path must be a file in an existing, writable folder."""
    if path is None or path == "":
        return
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise UsageError(f"{flag}: {path} is a folder, not a file")
    if not folder.is_dir():
        raise UsageError(f"{flag}: cannot write {path}: no folder {folder}")
    if not os.access(folder, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise UsageError(f"{flag}: cannot write {path}: permission denied")


def number(text: str, flag: str, what: str = "a number", *, finite: bool = False) -> float:
    """``text`` as a float (``finite``: refusing inf and nan), or a UsageError naming ``flag``."""
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{flag}: expected {what}, got {text!r}") from None
    if finite and not math.isfinite(value):
        raise UsageError(f"{flag}: expected {what}, got {text!r}")
    return value


#: Python keywords named in messages, and the command line's flags for them.
_FLAGS = (
    (re.compile(r"\(shift the windows with shift=\)"), "(shift the windows with --shift)"),
    (re.compile(r"locked_joints=\[('[^']*')\]"), lambda m: f"--lock {m.group(1)[1:-1]}"),
    (re.compile(r"\bpass qd_max= or tau_max="), "pass --qd-max or --tau-max"),
    (re.compile(r"\bPass qdd_max= to load_robot"), "Pass --qdd-max"),
    (
        re.compile(r"\bpass q_min= and q_max=( to load_robot)?"),
        "pass q_min= and q_max= to load_robot (Python; the command line has no flag for them)",
    ),
    (
        re.compile(r"\bpass (qd_max|qdd_max|tau_max)= to load_robot or Robot.with_limits"),
        lambda m: f"pass --{m.group(1).replace('_', '-')}",
    ),
    (
        re.compile(r"; pass (qd_max|qdd_max|tau_max)=$"),
        lambda m: f"; pass --{m.group(1).replace('_', '-')}",
    ),
    (re.compile(r"^rate: (.*) Hz cannot resolve"), r"--rate: \1 Hz cannot resolve"),
    (
        re.compile(r"\bfrom (qd_max|qdd_max)= given to load_robot"),
        lambda m: f"from --{m.group(1).replace('_', '-')}",
    ),
    (
        re.compile(r"\bpass columns= \(0-based indices\)"),
        "pass --columns (a JSON map of names or 0-based indices)",
    ),
    (re.compile(r"\bpass columns= to map"), "pass --columns to map"),
    (
        re.compile(
            r"^windows: the energy model needs the window times, a Trajectory, a window length "
            r"in seconds or 'auto' \(or model='dynamic'\)"
        ),
        "--windows: the energy model needs the trajectory JSON that was run, a window length "
        "in seconds or auto (or use --model dynamic)",
    ),
    (
        re.compile(r"load_robot\(\.\.\., package_dirs=\[\.\.\.\]\), excite --package-dir DIR"),
        "--package-dir DIR",
    ),
    (re.compile(r"^(start|end): expected shape"), r"--\1: expected shape"),
    (re.compile(r"^srdf: (.*): no such file"), r"--srdf: \1: no such file"),
    (
        re.compile(r"\bmove it \(start=, end=\), the floor \(floor=\)"),
        "move it (--start, --end), the floor (--floor)",
    ),
    (re.compile(r"\bmove it \(start=, end=\) or"), "move it (--start, --end) or"),
    (re.compile(r"\(collisions=False\)"), "(--no-collisions)"),
    (
        re.compile(
            r"^windows: given without model; (.*): pass model='energy' to identify on "
            r"the windows, or drop them"
        ),
        r"--windows: given without --model; \1: pass --model energy to identify on the "
        r"windows, or drop --windows",
    ),
)


def as_command_line(message: str) -> str:
    """A message with its Python keyword hints replaced by the command line's flags."""
    for pattern, flag in _FLAGS:
        message = pattern.sub(flag, message)
    return message


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings as one line, ``excite: warning: ...`` (both entry points), with the
    command line's flags in their hints."""
    print(f"excite: warning: {as_command_line(str(message))}", file=sys.stderr)


def say(text: str) -> None:
    """Announce a stage of long work, ``excite: ...`` on stderr (stdout stays the result)."""
    print(f"excite: {text}", file=sys.stderr, flush=True)

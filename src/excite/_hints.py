"""The command line's words (private): the Python keywords that messages name, as the
command line's flags; warnings as one line; the stages of long work announced."""

from __future__ import annotations

import re
import sys

__all__ = ["as_command_line", "say", "show_warning"]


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

"""``python -m excite [ROBOT] [--rows R] [--seed S] [--starts K] [--html PATH]``: the pipeline.

For ROBOT (default: the paper's robot of Table 1), prints the b base parameters of the
energy model with their URDF values, the literature's values where the robot ships
them (the paper robot: Table 6) and the regrouping relations; designs the exciting
trajectory of sections 4 and 5 (r = R rows, default 2b: 30 for the paper robot, as
in its section 6.2; the best of 3 seeded starts; clear of the floor, the obstacles and the
robot itself, as ``excite design`` takes them) and prints its condition number,
duration, segments and each joint's peak ratio to its limits; and writes a standalone
replay page (default ``replay.html``; ``--html ''`` skips it) to open in any browser.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ._hints import (
    UsageError,
    add_design_options,
    add_robot_options,
    as_command_line,
    check_output,
    design_keywords,
    robot_from,
    say,
    show_warning,
)
from ._report import print_base, print_trajectory
from .errors import ExciteError, ExciteWarning


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m excite", description=__doc__.splitlines()[0])
    parser.add_argument(
        "robot",
        nargs="?",
        default="gautier_khalil_3r",
        help="a robots/ name, an example-robot-data name or a URDF path",
    )
    parser.add_argument("--rows", type=int, default=None, help="r, rows of W (default 2b)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the optimisation")
    parser.add_argument("--starts", type=int, default=3, help="seeded starts, best kept")
    parser.add_argument("--html", default="replay.html", help="replay page to write")
    add_robot_options(parser)
    add_design_options(parser)
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("default", ExciteWarning)  # each shown once, as one line
        warnings.showwarning = show_warning  # one form for both entry points
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from .experiment.design import exciting_trajectory
    from .model.base import base_parameters  # here, so that --help answers at once

    try:
        check_output(args.html, "--html")  # before any work
        keywords = design_keywords(args)
        robot = robot_from(args)
        base = base_parameters(robot)
        print_base(robot, base)
        rows = args.rows if args.rows is not None else 2 * base.count
        traj = exciting_trajectory(
            robot, rows, base=base, seed=args.seed, starts=args.starts, **keywords
        )
        print()
        print_trajectory(robot, traj)
        if traj.excitation is not None and traj.excitation.collisions:
            print(as_command_line(f"collisions: {traj.excitation.collisions}"))
        if args.html:
            from .view.viz import export_html

            say(f"building the replay page of {robot.name} ({traj.duration:.1f} s)")
            path = export_html(robot, traj, args.html)
            print(f"\nreplay: open {path.resolve()} in a browser")
    except (ExciteError, UsageError) as exc:
        print(f"excite: error: {as_command_line(str(exc))}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""The ``excite`` command.

    excite base ROBOT                                  base parameters and relations
    excite design ROBOT --rows N --out traj.json       optimise + interpolate (sections 4-5)
    excite export traj.json --csv out.csv --rate 1000  samples for a robot controller
    excite export traj.json --html replay.html         standalone replay page
    excite identify ROBOT log.csv --windows traj.json  estimates with σ (section 6.3)

ROBOT is anything :func:`excite.load_robot` accepts. Bad arguments and bad input give
one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from collections.abc import Sequence
from typing import NoReturn

from ._moved import forward
from .base import BaseParameters, base_parameters
from .design import exciting_trajectory
from .errors import ExciteError
from .identification import MODELS, identify
from .measurements import Measurements
from .robot import Robot, load_robot
from .trajectory import Trajectory

__all__ = ["main", "print_base", "print_trajectory"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _warning(message, category, filename, lineno, file=None, line=None) -> None:
    print(f"excite: warning: {message}", file=sys.stderr)


def print_base(robot: Robot, base: BaseParameters) -> None:
    """The base parameters with URDF values, reference values and relations."""
    values = base.values(robot)
    reference = robot.reference_values
    print(f"{robot.name}: {robot.n} joints, {base.count} base parameters of {10 * robot.n}")
    if reference:
        print(f"reference: {robot.reference_source}")
    width = max(len(name) for name in base.names)
    header = f"{'name':<{width}}  {'URDF':>10}" + (f"  {'reference':>10}" if reference else "")
    print(f"\n{header}  relation")
    for name, value, relation in zip(base.names, values, base.relations, strict=True):
        ref = f"  {reference[name]:>10.4f}" if name in reference else " " * 12 * bool(reference)
        print(f"{name:<{width}}  {value:>10.4f}{ref}  {relation}")


def print_trajectory(robot: Robot, traj: Trajectory) -> None:
    """Cond(W), duration, segments and the peak ratios to the limits."""
    result = traj.excitation
    if result is not None:
        whole = "the W of every segment" if result.rest_rows else "W of the points"
        runs = "optimisation" if result.attempts == 1 else "optimisations"
        print(
            f"exciting trajectory (sections 4-5): r = {result.rows}, Cond(W) = {result.cond:.2f}, "
            f"S = {result.scaling:.3g} ({whole}); {result.criterion} criterion "
            f"{min(result.start_costs):.4g}; {result.n_d} variables; {result.seconds:.2f} s in "
            f"{result.attempts} {runs}"
        )
    print(
        f"{traj.segments} segments ({traj.segments - 1} points and 2 rest points), duration "
        f"{traj.duration:.2f} s; peak ratios to the limits (1 = reached):"
    )
    print(traj.check_limits(robot.limits).table())
    torques = traj.peak_torques(robot)
    print("peak |tau| / tau_max: " + ", ".join(f"{r:.3f}" for r in torques.ratio))


def _base(args) -> int:
    robot = load_robot(args.robot)
    print_base(robot, base_parameters(robot))
    return 0


def _design(args) -> int:
    robot = load_robot(args.robot)
    base = base_parameters(robot)
    rows = args.rows if args.rows is not None else 2 * base.count
    traj = exciting_trajectory(
        robot, rows, base=base, seed=args.seed, starts=args.starts, progress=True
    )
    print_trajectory(robot, traj)
    traj.to_json(args.out)
    print(f"wrote {args.out}")
    return 0


def _export(args) -> int:
    traj = Trajectory.from_json(args.trajectory)
    if args.csv is None and args.html is None:
        raise _Usage("export: give --csv and/or --html")
    if args.csv is not None:
        traj.to_csv(args.csv, rate=args.rate)
        print(f"wrote {args.csv} ({args.rate:g} Hz, {traj.duration:.2f} s)")
    if args.html is not None:
        from .viz import export_html

        export_html(traj.load_robot(), traj, args.html, fps=args.fps)
        print(f"wrote {args.html}")
    return 0


def _identify(args) -> int:
    robot = load_robot(args.robot)
    base = base_parameters(robot)
    log = Measurements.from_csv(args.log)
    windows = Trajectory.from_json(args.windows) if args.windows is not None else None
    ident = identify(
        robot, base, log, windows, friction=args.friction, model=args.model, shift=args.shift
    )
    print(ident.table())
    return 0


class _Usage(Exception):
    pass


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="excite", description="Exciting trajectories and identification.")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    base = commands.add_parser("base", help="base parameters and their relations")
    base.add_argument("robot", help="robots/ name, example-robot-data name or URDF path")
    base.set_defaults(run=_base)
    design = commands.add_parser("design", help="optimise the points and interpolate them")
    design.add_argument("robot")
    design.add_argument("--rows", type=int, default=None, help="r (default 2b)")
    design.add_argument("--seed", type=int, default=0)
    design.add_argument("--starts", type=int, default=1)
    design.add_argument("--out", default="traj.json", help="trajectory JSON to write")
    design.set_defaults(run=_design)
    export = commands.add_parser("export", help="CSV samples or an HTML replay of a trajectory")
    export.add_argument("trajectory", help="a JSON written by 'excite design'")
    export.add_argument("--csv", default=None)
    export.add_argument("--rate", type=float, default=1000.0, help="CSV rate (Hz)")
    export.add_argument("--html", default=None)
    export.add_argument("--fps", type=float, default=30.0, help="HTML frames per second")
    export.set_defaults(run=_export)
    ident = commands.add_parser("identify", help="identify the base parameters from a log")
    ident.add_argument("robot")
    ident.add_argument("log", help="CSV: t, q1.., [qd1..,] tau1..")
    ident.add_argument("--windows", default=None, help="the trajectory JSON that was run")
    ident.add_argument("--shift", type=float, default=0.0, help="window times + shift")
    ident.add_argument("--friction", action="store_true")
    ident.add_argument("--model", choices=MODELS, default="energy")
    ident.set_defaults(run=_identify)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``excite`` command; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _warning
        try:
            return args.run(args)
        except (ExciteError, _Usage) as exc:
            print(f"excite: error: {exc}", file=sys.stderr)
            return 2
        except OSError as exc:
            print(f"excite: error: {exc}", file=sys.stderr)
            return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "robot_of": "excite.trajectory:Trajectory.load_robot",
    },
)

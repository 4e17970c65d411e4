"""The ``excite`` command.

    excite base ROBOT                                  base parameters and relations
    excite design ROBOT --rows N --out traj.json       optimise + interpolate (sections 4-5)
    excite check traj.json [--obstacle SPEC ...]       limits, torques and clearance (exit 1)
    excite export traj.json --csv out.csv --rate 1000  samples for a robot controller
    excite export traj.json --html replay.html         standalone replay page
    excite identify ROBOT log.csv --windows traj.json  estimates with σ (section 6.3)
    excite cross-validate ROBOT a.csv b.csv            fit on each, predict the others
    excite gains ROBOT unloaded.csv loaded.csv --payload-mass 2 --payload-link L --out g.json
    excite export traj.json --ros traj.yaml            a FollowJointTrajectory goal
    excite identify ROBOT BAG --topic /joint_states    a ROS bag's JointState log
    excite bag-info BAG                                topics, joints, time span

ROBOT is anything :func:`excite.load_robot` accepts. Bad arguments and bad input give
one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from ._hints import (
    UsageError,
    add_design_options,
    add_robot_options,
    add_surroundings_options,
    as_command_line,
    check_output,
    design_keywords,
    limit_values,
    number,
    robot_from,
    say,
    show_warning,
    surroundings_from,
)
from ._logs import (
    add_log_options,
    bag_info_command,
    fit_keywords,
    fit_log,
    gains_from,
    read_log,
    torque_filter,
    transmission_from,
)
from ._moved import forward
from ._report import print_base, print_trajectory, torque_peaks
from ._version import __version__
from .errors import ExciteError, ExciteWarning

if TYPE_CHECKING:
    from .identification.simulation import Payload
    from .model.robot import Robot
    from .motion.trajectory import Trajectory

# Each command imports the stages it needs when it runs: `excite --help` and argument
# errors answer without loading numpy, scipy or Pinocchio.

#: identify's models (excite.identification.MODELS; tests/test_cli.py holds them equal).
MODELS = ("energy", "dynamic")

__all__ = [
    "UsageError",
    "add_robot_options",
    "check_output",
    "main",
    "print_base",
    "print_trajectory",
    "robot_from",
    "say",
    "show_warning",
]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, status 2
        self.exit(2, f"{self.prog}: error: {message}\n")


def _base(args) -> int:
    from .model.base import base_parameters

    robot = robot_from(args)
    print_base(robot, base_parameters(robot))
    return 0


def _design(args) -> int:
    from .experiment.design import exciting_trajectory
    from .model.base import base_parameters

    check_output(args.out, "--out")
    keywords = design_keywords(args)  # before any work
    robot = robot_from(args)
    print(as_command_line(robot.summary()))  # the ranges the design keeps (continuous: ±π)
    base = base_parameters(robot)
    rows = args.rows if args.rows is not None else 2 * base.count
    traj = exciting_trajectory(robot, rows, base=base, seed=args.seed, starts=args.starts,
                               progress=True, **keywords)  # fmt: skip
    print_trajectory(robot, traj)
    if traj.excitation is not None and traj.excitation.collisions:
        print(as_command_line(f"collisions: {traj.excitation.collisions}"))
    traj.to_json(args.out)
    print(f"wrote {args.out}")
    return 0


def _check(args) -> int:
    from ._tolerances import LIMIT_RTOL
    from .experiment.precision import expected_dynamic_error, noise_model
    from .model.base import base_parameters
    from .motion.trajectory import Trajectory

    traj = Trajectory.from_json(args.trajectory)
    surroundings = surroundings_from(args, traj.environment)  # before any work
    noise = [number(v, "--noise", "positive numbers", finite=True)
             for v in ([] if args.noise is None else args.noise.split(","))]  # fmt: skip
    if args.noise is not None and (len(noise) not in (2, 3) or min(noise) <= 0):
        raise UsageError(f"--noise: expected SHARE,POSITION[,RATE] > 0, got {args.noise!r}")
    if args.srdf is not None:
        arguments = {**traj.robot_arguments, "srdf": args.srdf}
        traj = dataclasses.replace(traj, robot_arguments=arguments)
    robot = traj.load_robot()
    limits, torques = traj.check_limits(), traj.peak_torques(robot)
    print(f"{robot.name}: {traj.segments} segments, {traj.duration:.2f} s; peak ratios to the "
          "limits (1 = reached):")  # fmt: skip
    print(limits.table())
    print(torque_peaks(robot, torques))
    clear = True
    if robot.collision_model is None:
        print("clearance: not checked, the robot has no collision geometry")
    else:
        print(f"surroundings: {surroundings.describe()}")
        found = traj.clearance(robot, obstacles=list(surroundings.obstacles),
                               floor=surroundings.floor,
                               clearance=surroundings.clearance)  # fmt: skip
        print(found.summary())
        clear = found.ok
    if noise:  # torque noise: a share of each joint's peak along the path
        model = noise_model(robot, torque=noise[0] * torques.peak, position=noise[1],
                            rate=noise[2] if len(noise) == 3 else 1000.0, window=1.0)  # fmt: skip
        try:  # a motion the fit cannot identify from is said, and the verdict still given
            print(expected_dynamic_error(robot, base_parameters(robot), traj, model).summary())
        except ExciteError as exc:
            print(f"expected error: not computed: {as_command_line(str(exc))}")
    within_tau = bool((torques.ratio <= 1 + LIMIT_RTOL).all())
    verdicts = {"outside the limits": limits.ok, "above tau_max": within_tau, "not clear": clear}
    failed = [what for what, ok in verdicts.items() if not ok]
    print(f"not ok: {', '.join(failed)}" if failed else "ok: within the limits and clear")
    return 1 if failed else 0


def _export(args) -> int:
    from .motion.trajectory import Trajectory

    if args.csv is None and args.html is None and args.ros is None:
        raise UsageError("export: give --csv, --html and/or --ros")
    for flag in ("csv", "html", "ros"):
        check_output(getattr(args, flag), f"--{flag}")
    traj = Trajectory.from_json(args.trajectory)
    if args.csv is not None:
        traj.to_csv(args.csv, rate=args.rate)
        print(f"wrote {args.csv} ({args.rate:g} Hz, {traj.duration:.2f} s)")
    if args.joints is not None and args.ros is None:
        raise UsageError("--joints: the controller's joints are for --ros")
    if args.ros is not None:
        joints = None if args.joints is None else args.joints.split(",")
        traj.to_joint_trajectory(args.ros, joints=joints)
        print(f"wrote {args.ros} ({traj.segments + 1} points, {traj.duration:.2f} s; the first "
              "is the rest pose: bring the robot there before sending the goal)")  # fmt: skip
    if args.html is not None:
        from .view.viz import export_html

        robot = traj.load_robot()
        say(f"building the replay page of {robot.name} ({traj.duration:.1f} s at {args.fps:g} "
            "frames per second; meshes simplified when the page would pass 5 MB)")  # fmt: skip
        export_html(robot, traj, args.html, fps=args.fps)
        print(f"wrote {args.html}")
    return 0


def _cross_validate(args) -> int:
    from .identification.validation import cross_validate
    from .model.base import base_parameters

    robot = robot_from(args)
    base = base_parameters(robot)
    fitted = [fit_log(path, args, robot) for path in args.logs]
    keywords = fit_keywords(args)
    if args.model == "energy":
        keywords["windows"] = "auto"  # each log's own (the trajectory's belong to one log)
    result = cross_validate(robot, base, [log for _, log in fitted], folds=args.folds,
                            transmission=fitted[0][0], **keywords)  # fmt: skip
    print(result.table())
    return 0


def _identify(args) -> int:
    from .identification.identification import identify
    from .model.base import base_parameters
    from .model.physical import write_urdf
    from .motion.trajectory import Trajectory

    check_output(args.out, "--out")
    check_output(args.urdf, "--urdf")
    if args.urdf is not None and not (
        args.physical or (args.physical is None and args.model != "energy")
    ):
        raise UsageError("--urdf: a URDF needs a physically consistent estimate: add "
                         "--physical (the energy model's default is unconstrained)")  # fmt: skip
    robot = robot_from(args)
    base = base_parameters(robot)
    transmission, log = fit_log(args.log, args, robot)
    windows: Trajectory | float | str | None = None
    if args.windows is not None:
        if args.windows == "auto":
            windows = "auto"
        elif args.windows.endswith(".json"):
            windows = Trajectory.from_json(args.windows)
        else:
            windows = number(args.windows, "--windows")
    ident = identify(robot, base, log, windows, shift=args.shift, transmission=transmission,
                     **fit_keywords(args))  # fmt: skip
    print(ident.table())
    for name, into in ident.regrouped.items():
        print(f"{name} regrouped: " + ", ".join(f"{k} includes {c:g} {name}" for k, c in
                                               into.items()))  # fmt: skip
    residuals = ident.residuals(log)
    print(
        f"torque residual on this log {residuals.overall:.2%}; per joint "
        + ", ".join(f"{e:.2%}" for e in residuals.per_joint)
    )
    if args.out is not None:
        ident.to_json(args.out)
        print(f"wrote {args.out}")
    if args.urdf is not None:
        assert ident.standard is not None
        write_urdf(robot, ident.standard, args.urdf)
        print(f"wrote {args.urdf}")
    return 0


def _payload(text: str, robot: Robot) -> Payload:
    """A payload from 'LINK:MASS' or 'LINK:MASS:X,Y,Z' (its centre of mass in the link's
    frame, m; its inertia about it is taken as zero: a point mass). The link's name is
    what comes before the last one or two colons."""
    from .identification.gains import payload_joint
    from .identification.simulation import Payload

    parts = text.rsplit(":", 2)
    if len(parts) == 3 and "," not in parts[2]:  # LINK:MASS with a colon in LINK
        parts = [f"{parts[0]}:{parts[1]}", parts[2]]
    if len(parts) < 2 or not parts[0]:
        raise UsageError(f"--payload: expected LINK:MASS[:X,Y,Z], got {text!r}")
    mass = number(parts[1], "--payload")
    com = (0.0, 0.0, 0.0)
    if len(parts) == 3:
        values = [number(v, "--payload") for v in parts[2].split(",")]
        if len(values) != 3:
            raise UsageError(f"--payload: the centre of mass needs X,Y,Z, got {parts[2]!r}")
        com = (values[0], values[1], values[2])
    try:
        payload = Payload(parts[0], mass, com)
        payload_joint(robot, payload.link)
    except ExciteError as exc:  # the keywords' words, with the flag's name
        message = str(exc).split(": ", 1)[1]
        raise UsageError(f"--payload: {message}") from None
    return payload


def _simulate(args) -> int:
    from .identification.simulation import simulate
    from .motion.trajectory import Trajectory

    check_output(args.out, "--out")
    traj = Trajectory.from_json(args.trajectory)
    robot = traj.load_robot()
    friction: dict[str, float | list[float]] | None = None
    if args.friction is not None:
        friction = {}
        for item in args.friction.split(";"):
            key, _, values = item.partition("=")
            value = limit_values(values, "--friction")
            if value is None:
                raise UsageError(f"--friction: expected KEY=VALUES, got {item!r}")
            friction[key.strip()] = value
    gains = None if args.gains is None else gains_from(args.gains)
    payload = None if args.payload is None else _payload(args.payload, robot)
    log = simulate(robot, traj, rate=args.rate, friction=friction, gains=gains, payload=payload)
    if args.noise_tau:
        share = args.noise_tau
        noise = {"current": share} if gains is not None else {"tau": share}
        log = log.with_noise(**noise, relative=True, seed=args.seed)
    if args.noise_q:
        log = log.with_noise(q=args.noise_q, seed=args.seed + 1)
    log.to_csv(args.out, velocities=not args.no_velocities)
    holds = "motor currents" if gains is not None else "torques"
    print(f"wrote {args.out} ({log.samples} samples at {args.rate:g} Hz, {robot.name}, {holds})")
    return 0


def _drive_gains(args) -> int:
    from .identification.gains import drive_gains
    from .model.base import base_parameters

    check_output(args.out, "--out")
    robot = robot_from(args)
    base = base_parameters(robot)
    unloaded, loaded = (
        read_log(path, args, robot, "current") for path in (args.unloaded, args.loaded)
    )
    transmission, offsets = (None, None)
    if args.transmission is not None:  # motor-side logs: each motor's gain
        transmission, offsets = transmission_from(args.transmission)
    result = drive_gains(robot, base, unloaded, loaded, payload_mass=args.payload_mass,
                         payload_link=args.payload_link, filter=torque_filter(args),
                         transmission=transmission, offsets=offsets)  # fmt: skip
    print(result.table())
    if args.out is not None:
        document = {
            "format": "excite.gains/1",
            "joints": list(result.joint_names),
            "gains": result.gains.tolist(),
            "std": result.std.tolist(),
            "payload_link": args.payload_link,
            "payload_mass": args.payload_mass,
        }
        try:
            Path(args.out).write_text(json.dumps(document, indent=2) + "\n")
        except OSError as exc:
            raise UsageError(f"--out: cannot write {args.out}: {exc}") from None
        print(f"wrote {args.out}")
    return 0


def _fit_options(parser: argparse.ArgumentParser) -> None:
    """The fit's flags (identify, cross-validate)."""
    parser.add_argument("--friction", nargs="?", const="viscous,coulomb", default=None,
                        help="joint terms, comma-separated from viscous, coulomb, offset, "
                             "or 'none' (default: all three for the dynamic model, none for "
                             "the energy model; alone: viscous,coulomb)")  # fmt: skip
    parser.add_argument("--armature", action=argparse.BooleanOptionalAction, default=None,
                        help="rotor inertias (IAj; default: on for the dynamic model)")  # fmt: skip
    parser.add_argument("--weighted", action="store_true", help="weighted least squares")
    parser.add_argument("--gains", default=None,
                        help="the log holds currents: drive gains g1,g2,... or the JSON of "
                             "'excite gains --out'")  # fmt: skip
    parser.add_argument("--model", choices=MODELS, default=None,
                        help="dynamic (default) or energy (with --windows)")  # fmt: skip
    parser.add_argument("--physical", action=argparse.BooleanOptionalAction, default=None,
                        help="physically consistent estimate (default: on for the dynamic "
                             "model)")  # fmt: skip
    parser.add_argument("--transmission", default=None, metavar="FILE.json",
                        help="the log is motor-side: gear ratios, couplings and encoder "
                             "offsets; the joint terms then act on the motor axes")  # fmt: skip
    parser.add_argument("--coulomb-share", default="0.01",
                        help="Coulomb friction F_s tanh(u / v_c), v_c this share of each "
                             "axis's peak velocity (0: sign(u))")  # fmt: skip


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="excite", description="Exciting trajectories and identification.")
    parser.add_argument("--version", action="version", version=f"excite {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    base = commands.add_parser("base", help="base parameters and their relations")
    base.add_argument("robot", help="robots/ name, example-robot-data name or URDF path")
    add_robot_options(base)
    base.set_defaults(run=_base)
    design = commands.add_parser("design", help="optimise the points and interpolate them")
    design.add_argument("robot")
    add_robot_options(design)
    design.add_argument("--rows", type=int, default=None, help="r (default 2b)")
    design.add_argument("--seed", type=int, default=0)
    design.add_argument("--starts", type=int, default=1)
    design.add_argument("--out", default="traj.json", help="trajectory JSON to write")
    add_design_options(design)
    design.set_defaults(run=_design)
    check = commands.add_parser(
        "check", help="a trajectory's limits, torques and clearance (exit status 1: not ok)",
        description="The peak ratios of a trajectory to its position, velocity, acceleration "
        "and torque limits, and its least clearance to the robot itself, the floor and the "
        "obstacles (the design's own; flags given replace theirs). Exit status 0 when within "
        "every limit and clear (a robot without collision geometry: within the limits), 1 "
        "otherwise, 2 on bad input.")  # fmt: skip
    check.add_argument("trajectory", help="a JSON written by 'excite design'")
    add_surroundings_options(check, "the design's own", "the design's own")
    check.add_argument("--noise", default=None, metavar="SHARE,POSITION[,RATE]", help="also "
                       "identify's expected error on a log: torque noise a share of each joint's "
                       "peak, position noise (rad or m), rate (Hz, default 1000)")  # fmt: skip
    check.set_defaults(run=_check)
    export = commands.add_parser("export", help="CSV samples, a ROS goal or an HTML replay")
    export.add_argument("trajectory", help="a JSON written by 'excite design'")
    export.add_argument("--csv", default=None)
    export.add_argument("--ros", default=None, metavar="GOAL.yaml",
                        help="a FollowJointTrajectory goal (a ROS controller)")  # fmt: skip
    export.add_argument("--joints", default=None, metavar="J1,J2,..",
                        help="--ros: the controller's joints, in order")  # fmt: skip
    export.add_argument("--rate", type=float, default=1000.0, help="CSV rate (Hz)")
    export.add_argument("--html", default=None)
    export.add_argument("--fps", type=float, default=30.0, help="HTML frames per second")
    export.set_defaults(run=_export)
    sim = commands.add_parser("simulate", help="the log a perfect robot gives along a trajectory")
    sim.add_argument("trajectory", help="a JSON written by 'excite design' (names its robot)")
    sim.add_argument("--rate", type=float, default=1000.0, help="samples per second")
    sim.add_argument("--friction", default=None, metavar="FV=..;FS=..",
                     help="joint terms, e.g. 'FV=0.5,0.8,0.3;FS=0.2' (FV, FS, FO, IA)")  # fmt: skip
    sim.add_argument("--noise-tau", type=float, default=0.0,
                     help="torque noise (current noise with --gains), share of each joint's "
                          "peak")  # fmt: skip
    sim.add_argument("--gains", default=None,
                     help="log motor currents tau / g: drive gains g1,g2,... or the JSON of "
                          "'excite gains --out'")  # fmt: skip
    sim.add_argument("--payload", default=None, metavar="LINK:MASS[:X,Y,Z]",
                     help="a point mass (kg) fixed to a link, at X,Y,Z in its frame "
                          "(m)")  # fmt: skip
    sim.add_argument("--noise-q", type=float, default=0.0, help="position noise (rad or m)")
    sim.add_argument("--seed", type=int, default=0, help="seed of the noise")
    sim.add_argument("--no-velocities", action="store_true",
                     help="leave out qd (identify then estimates them)")  # fmt: skip
    sim.add_argument("--out", default="log.csv", help="log CSV to write")
    sim.set_defaults(run=_simulate)
    ident = commands.add_parser("identify", help="identify the base parameters from a log")
    ident.add_argument("robot")
    ident.add_argument("log", help="CSV: t, q1.., [qd1..,] tau1.. (or --columns), or a ROS bag")
    ident.add_argument("--windows", default=None,
                       help="energy model: the trajectory JSON that was run, a window "
                            "length in seconds, or 'auto'")  # fmt: skip
    ident.add_argument("--shift", type=float, default=0.0, help="window times + shift")
    _fit_options(ident)
    ident.add_argument("--out", default=None, help="estimate JSON to write")
    ident.add_argument("--urdf", default=None, help="identified URDF to write (with --physical)")
    add_robot_options(ident)
    add_log_options(ident)
    ident.set_defaults(run=_identify)
    cross = commands.add_parser("cross-validate",
                                help="fit on each log (or fold), predict the others")  # fmt: skip
    cross.add_argument("robot")
    cross.add_argument("logs", nargs="+", help="logs of different motions (CSV, as identify)")
    cross.add_argument("--folds", type=int, default=None,
                       help="cut one log into this many pieces in time instead")  # fmt: skip
    _fit_options(cross)
    add_robot_options(cross)
    add_log_options(cross)
    cross.set_defaults(run=_cross_validate)
    gains = commands.add_parser("gains", help="drive gains from two current logs")
    gains.add_argument("robot")
    gains.add_argument("unloaded", help="current log without the payload")
    gains.add_argument("loaded", help="current log with the payload")
    gains.add_argument("--payload-mass", type=float, required=True, help="kg")
    gains.add_argument("--payload-link", required=True, help="the link it is fixed to")
    gains.add_argument("--transmission", default=None, metavar="FILE.json",
                       help="motor-side logs (as identify's): each motor's gain")  # fmt: skip
    gains.add_argument("--out", default=None, help="gains JSON to write")
    add_robot_options(gains)
    add_log_options(gains)
    gains.set_defaults(run=_drive_gains)
    info = commands.add_parser("bag-info", help="a ROS bag's topics, joints and time span")
    info.add_argument("bag", help="a ROS 2 bag folder (or .db3, .mcap) or a ROS 1 .bag")
    info.set_defaults(run=bag_info_command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``excite`` command; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("default", ExciteWarning)  # each shown once, as one line
        warnings.showwarning = show_warning
        try:
            return args.run(args)
        except (ExciteError, UsageError) as exc:
            print(f"excite: error: {as_command_line(str(exc))}", file=sys.stderr)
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
        "robot_of": "excite.motion.trajectory:Trajectory.load_robot",
    },
)

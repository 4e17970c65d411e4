"""What the commands print (private): base parameters with their values and relations,
a designed trajectory's figures."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from ._hints import as_command_line

if TYPE_CHECKING:
    from .model.base import BaseParameters
    from .model.robot import Robot
    from .motion.trajectory import Trajectory

__all__ = ["print_base", "print_trajectory", "progress_bar", "torque_peaks"]


def print_base(robot: Robot, base: BaseParameters) -> None:
    """What was loaded (:meth:`Robot.summary`, in the command line's words), then the base
    parameters with URDF values, reference values and relations."""
    values = base.values(robot)
    reference = robot.reference_values
    print(f"{robot.name}: {robot.n} joints, {base.count} base parameters of {10 * robot.n}")
    print(as_command_line(robot.summary()))
    if reference:
        print(f"reference: {robot.reference_source}")
    width = max(len(name) for name in base.names)
    header = f"{'name':<{width}}  {'URDF':>10}" + (f"  {'reference':>10}" if reference else "")
    print(f"\n{header}  relation")
    for name, value, relation in zip(base.names, values, base.relations, strict=True):
        ref = f"  {reference[name]:>10.4f}" if name in reference else " " * 12 * bool(reference)
        print(f"{name:<{width}}  {value:>10.4f}{ref}  {relation}")


def _scaling(value: float) -> str:
    """S of eq. (19), said plainly when infinite (W has an entry that is exactly 0)."""
    return f"{value:.3g}" if math.isfinite(value) else "inf (an entry of W is 0)"


def print_trajectory(robot: Robot, traj: Trajectory) -> None:
    """Cond(W), duration, segments and the peak ratios to the limits."""
    result = traj.excitation
    if result is not None:
        whole = "the W of every segment" if result.rest_rows else "W of the points"
        runs = "optimisation" if result.attempts == 1 else "optimisations"
        print(
            f"exciting trajectory (sections 4-5): r = {result.rows}, Cond(W) = {result.cond:.2f}, "
            f"S = {_scaling(result.scaling)} ({whole}); torque regressor Cond "
            f"{result.torque_cond:.2f}; {result.criterion} criterion "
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


def torque_peaks(robot: Robot, torques: Any) -> str:
    """``excite check``'s line of each joint's peak |τ| along the path and its ratio to
    tau_max (where there is one)."""
    peaks = [f"{peak:.4g}" + (f" ({ratio:.3f})" if math.isfinite(top) else "")
             for peak, ratio, top in zip(torques.peak, torques.ratio, robot.limits.tau_max,
                                         strict=True)]  # fmt: skip
    return "peak |tau| (N·m or N; its ratio to tau_max): " + ", ".join(peaks)


def progress_bar(total: int | None, desc: str, unit: str) -> Any:
    """A tqdm bar on stderr (the one progress mechanism: optimisations' iterations)."""
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit=unit)

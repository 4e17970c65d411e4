"""Drive gains from motor currents: two logs, without and with a payload of known mass.

Arms that log motor currents i rather than joint torques need the drive gains g
(τ_j = g_j i_j, N m per unit of current, the reduction ratio included) before any
identification. Scaling all gains and all parameters together leaves the currents
unchanged, so one known quantity must fix the scale: the mass M of a payload rigidly
fixed to a link (Gautier & Briot, "Global identification of joint drive gains and
dynamic parameters of robots", 2014). The torque model of the two logs, stacked,

    unloaded:  Φ_u β + F_u f              - diag(i_u) g = 0
    loaded:    Φ_l (β + δ) + F_l f        - diag(i_l) g = - Φ_l k_M M

is linear in the unknowns (β, δ, f, g): β the robot's base parameters, f its friction
(viscous and Coulomb, the same in both logs), δ the payload's contribution to the base
parameters except its mass term, and k_M M its mass term (known). The payload's own
10 standard parameters add to those of the body of the joint that carries
``payload_link``, in that joint's frame: δ = K π_L with K the base matrix restricted to
that body's columns, so δ lies in the span of K's columns other than the mass's, and is
parametrised on an orthonormal basis of it (its first moments and inertia need not be
known). The rows are those of both logs, filtered and decimated
(:mod:`excite.identification.dynamic`).

Two steps. (1) Ordinary least squares of the stacked equations above, the currents
among the regressors: linear, but biased under current noise (errors in variables:
with 2 % white noise on the paper robot's currents the gains came out 5-10 % low).
(2) From there, the currents as the outputs, i = diag(1/g) (Θ θ + τ_M) with θ = (β,
f, c) and τ_M the payload's mass torques: min over g of min over θ of the residual
(variable projection, ``scipy.optimize.least_squares`` on the n gains, θ by linear
least squares inside), the maximum-likelihood estimate under white current noise (the
same case: 0.04-0.3 % off, within σ). σ of the gains from the Jacobian of the
projected residual, σ̂² (JᵀJ)⁻¹, σ̂ from the residual, widened for the correlation of
the filtered rows (:func:`~excite.identification.dynamic.correlation_factor`).

Assumptions: the two logs excite the robot well (each alone would identify β up to the
scale), the payload is rigid, friction does not change with the load, and the gains
are constant. A gain is fixed only through the payload's effect on its joint: a joint
whose axis passes near the payload's centre of mass (joint 1 of a vertical-axis arm,
with the payload on the axis) sees little of it, and its gain is poorly determined;
:func:`drive_gains` warns when a gain's σ exceeds ``GAIN_RTOL`` of its value.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike

from .._checks import positive
from ..errors import DataError, ExciteWarning, OptionError
from ..model.base import BaseParameters
from ..model.robot import Robot
from .dynamic import (
    TorqueFilter,
    armature_torques,
    check_width,
    correlation_factor,
    filtered_states,
    torque_rows,
    usable_rows,
)
from .fits import solve
from .measurements import Measurements
from .terms import TermAxes
from .transmission import Transmission, encoder_offsets, matrix_of

__all__ = ["GAIN_RTOL", "DriveGains", "drive_gains", "payload_joint"]

#: Above this relative σ, a gain is announced as poorly constrained by the payload.
GAIN_RTOL = 0.05


@dataclass(frozen=True, eq=False)
class DriveGains:
    """The drive gains identified by :func:`drive_gains`.

    Attributes
    ----------
    gains, std
        (n,) g_j (N m, or N, per unit of current) and σ of each.
    joint_names
        The robot's joints, in the order of ``gains``.
    parameters
        The robot's base parameters identified with them (b,), then FV1.., FS1...
    residual, cond
        ‖i - î‖ / ‖i‖ of the currents of both logs at the refined gains (step 2), and
        the 2-norm condition of the stacked linear model of step 1.
    payload_joint
        The joint whose body carries the payload.
    """

    gains: np.ndarray
    std: np.ndarray
    joint_names: tuple[str, ...]
    parameters: np.ndarray
    residual: float
    cond: float
    payload_joint: str

    def table(self) -> str:
        """One line per gain with its σ."""
        lines = [f"drive gains (payload on {self.payload_joint}), cond {self.cond:.4g}"]
        for name, g, s in zip(self.joint_names, self.gains, self.std, strict=True):
            lines.append(f"{name:<24} {g:>12.6g} ± {s:.3g}")
        return "\n".join(lines)


def payload_joint(robot: Robot, link: str) -> int:
    """The index (0-based, among the robot's joints) of the joint that carries ``link``.

    Raises
    ------
    OptionError
        No such link, or a link fixed to the base (a payload there moves no joint).
    """
    model = robot.model
    if not isinstance(link, str) or not model.existFrame(link):
        links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
        raise OptionError(
            f"payload_link: no link {link!r} in {robot.name}; links: {links}",
            argument="payload_link",
        )
    joint = int(model.frames[model.getFrameId(link)].parentJoint)
    if joint == 0:
        raise OptionError(
            f"payload_link: {link!r} is fixed to the base; a payload there moves no joint",
            argument="payload_link",
        )
    return joint - 1


def _rows(
    robot: Robot,
    base: BaseParameters,
    log: Measurements,
    label: str,
    filter: TorqueFilter | None,
    transmission: Transmission | None,
    offsets: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Filtered, decimated rows of the torque model (base columns, then friction), the
    currents and the known rotor inertias' torques (``Robot.armature``), sample-major.
    With a transmission the log is the motors' (angles and currents): the rows are made
    on the joint states and brought to the motor side, R⁻ᵀ per sample, with the friction
    on the motor axes, so that each current meets its own motor's torque."""
    check_width(robot, log)
    if log.current is None:
        raise DataError(f"{label}: the log holds no motor currents", column="current")
    if transmission is not None:
        q = transmission.joint_positions(log.q) + offsets
        log = Measurements(log.t, q, transmission.joint_positions(log.qd), None,
                           log.qd_estimated, current=log.current)  # fmt: skip
    q, qd, qdd, current, inner = filtered_states(log, log.current, filter)
    keep = usable_rows(log, inner, filter)
    axes = None if transmission is None else TermAxes(transmission.matrix)
    rows = torque_rows(robot, base, q[keep], qd[keep], qdd[keep], friction=True, axes=axes)
    known = armature_torques(robot, qdd[keep])
    if transmission is not None:  # τ_motor = R⁻ᵀ τ, block by block
        n = robot.n
        blocks = rows.reshape(-1, n, rows.shape[1])
        rows = np.linalg.solve(transmission.matrix.T, blocks).reshape(rows.shape)
        known = transmission.motor_torques(known)
    return rows, current[keep].ravel(), known.ravel()


def drive_gains(
    robot: Robot,
    base: BaseParameters,
    unloaded: Measurements,
    loaded: Measurements,
    *,
    payload_mass: float,
    payload_link: str,
    filter: TorqueFilter | None = None,
    transmission: Transmission | None = None,
    offsets: ArrayLike | None = None,
) -> DriveGains:
    """The drive gains from two current logs, the second with a payload of known mass
    rigidly fixed to ``payload_link`` (its centre of mass and inertia unknown).

    See the module docstring for the method and its assumptions; ``filter`` is the
    preprocessing of both logs (:class:`~excite.identification.dynamic.TorqueFilter`). Then
    ``log.to_torques(result.gains)`` is a torque log for :func:`~excite.identify`.

    With a ``transmission`` (:class:`~excite.identification.transmission.Transmission`),
    both logs are the motors' (encoder angles, motor currents; ``offsets`` the joint
    angles at the encoders' zeros, as :meth:`Measurements.to_joint_side`): each gain is
    its motor's (τ_motor = g ⊙ i), the friction acts on the motor axes, and
    ``log.to_torques(gains).to_joint_side(transmission, offsets)`` is then the joint-side
    torque log.

    Raises
    ------
    OptionError
        A payload mass not positive and finite, or a link that is not the robot's.
    DataError
        Logs without currents, or of another joint count than the robot's.
    """
    payload_mass = positive(payload_mass, "payload_mass", "a positive mass in kg")
    k = payload_joint(robot, payload_link)
    n, b = robot.n, base.count
    matrix_of(transmission, n, robot.name)
    if offsets is not None and transmission is None:
        raise OptionError("offsets: the encoders' zeros of motor-side logs, given with a "
                          "transmission", argument="offsets")  # fmt: skip
    shift = encoder_offsets(offsets, n)
    a_u, i_u, ia_u = _rows(robot, base, unloaded, "unloaded", filter, transmission, shift)
    a_l, i_l, ia_l = _rows(robot, base, loaded, "loaded", filter, transmission, shift)
    # the payload's base contribution K π_L: its mass column, and a basis of the others'
    body = base.matrix[:, 10 * k : 10 * k + 10]
    mass_column = body[:, 9]
    if np.linalg.norm(mass_column) <= 1e-10 * max(np.abs(base.matrix).max(), 1.0):
        raise OptionError(
            f"payload_link: the mass of a payload on {payload_link!r} moves no joint torque of "
            f"{robot.name} (its body's mass is in no base parameter): fix the payload to a "
            "link further from the base",
            argument="payload_link",
        )
    u, s, _ = scipy.linalg.svd(body[:, :9], full_matrices=False)
    basis = u[:, s > s[0] * 1e-10] if s.size and s[0] > 0 else np.zeros((b, 0))
    phi_l = a_l[:, :b]
    theta_u = np.hstack([a_u, np.zeros((a_u.shape[0], basis.shape[1]))])  # (β, f, c)
    theta_l = np.hstack([a_l, phi_l @ basis])
    mass_torque = phi_l @ mass_column * float(payload_mass)
    # 1. linear: the currents among the regressors (biased under current noise)
    rows_u = np.hstack([theta_u, -_diagonal(i_u, n)])
    rows_l = np.hstack([theta_l, -_diagonal(i_l, n)])
    known = np.concatenate([ia_u, mass_torque + ia_l])  # the payload's mass, rotor inertias
    y = -known
    first = solve(np.vstack([rows_u, rows_l]), y)
    # 2. the currents as the outputs: min_g min_θ ‖i - diag(1/g)(Θ θ + τ_M)‖ (variable
    # projection, from the linear estimate), consistent under white current noise
    theta = np.vstack([theta_u, theta_l])
    current = np.concatenate([i_u, i_l])
    joint = np.arange(current.size) % n

    def residual(g: np.ndarray) -> np.ndarray:
        scale = 1.0 / g[joint]
        x = scipy.linalg.lstsq(theta * scale[:, None], current - scale * known)[0]
        return current - scale * (theta @ x + known)

    start = first.x[-n:]
    refined = scipy.optimize.least_squares(residual, start, x_scale=np.abs(start), method="lm")
    gains = refined.x
    rho = refined.fun
    dof = max(current.size - theta.shape[1] - n, 1)
    sigma2 = float(rho @ rho) / dof
    jac = refined.jac
    std = np.sqrt(np.diag(sigma2 * np.linalg.pinv(jac.T @ jac)))
    std = std * max(correlation_factor(unloaded, filter), correlation_factor(loaded, filter))
    scale = 1.0 / gains[joint]
    x = scipy.linalg.lstsq(theta * scale[:, None], current - scale * known)[0]
    names = (
        robot.joint_names if transmission is None else tuple(f"motor {m + 1}" for m in range(n))
    )  # a transmission's gains are its motors'
    weak = [name for name, g, e in zip(names, gains, std, strict=True)
            if not e <= GAIN_RTOL * abs(g)]  # fmt: skip
    if weak:
        warnings.warn(
            f"drive_gains: the payload on {payload_link!r} barely constrains the gains of "
            f"{weak} (σ above {GAIN_RTOL:.0%} of the gain): move the payload off their axes "
            "or excite them more in the loaded log",
            ExciteWarning,
            stacklevel=2,
        )
    return DriveGains(
        gains=gains,
        std=std,
        joint_names=names,
        parameters=x[: b + 2 * n],
        residual=float(np.linalg.norm(rho) / np.linalg.norm(current)),
        cond=first.cond,
        payload_joint=robot.joint_names[k],
    )


def _diagonal(current: np.ndarray, n: int) -> np.ndarray:
    """Rows diag(i) for sample-major rows: row k n + j has i in column j."""
    out = np.zeros((current.size, n))
    out[np.arange(current.size), np.arange(current.size) % n] = current
    return out

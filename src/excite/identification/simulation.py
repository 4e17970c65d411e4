"""Simulation: the torques a perfect robot would log along a trajectory.

:func:`simulate` samples a :class:`~excite.motion.trajectory.Trajectory` and computes the
joint torques with Pinocchio's RNEA (:meth:`~excite.model.robot.Robot.inverse_dynamics`),
plus viscous and Coulomb friction when given.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .._checks import drive_gains_of, positive
from .._moved import forward
from ..errors import OptionError
from ..model.regressor import torque_regressor
from ..model.robot import PIN_TO_PAPER, Robot
from ..motion.trajectory import Trajectory
from .gains import payload_joint
from .measurements import Measurements
from .terms import term_torques
from .transmission import Transmission, matrix_of

__all__ = ["FRICTION_TERMS", "Payload", "friction_torques", "simulate"]

#: The joint terms simulate accepts (:mod:`excite.identification.terms`): viscous, Coulomb, offset,
#: armature.
FRICTION_TERMS = ("FV", "FS", "FO", "IA")

#: Samples at rest appended after the end of the trajectory (a log goes on a little).
REST_SAMPLES = 10


def _friction(friction: Mapping[str, ArrayLike] | None, n: int) -> dict[str, np.ndarray]:
    if friction is None:
        return {}
    if not isinstance(friction, Mapping) or set(friction) - set(FRICTION_TERMS):
        raise OptionError(
            f"friction: expected a mapping with keys among {FRICTION_TERMS}, got {friction!r}",
            argument="friction",
        )
    out = {}
    for key in friction:
        try:
            value = np.broadcast_to(np.asarray(friction.get(key, 0.0), dtype=float), (n,))
        except (TypeError, ValueError):
            raise OptionError(
                f"friction[{key!r}]: expected a scalar or {n} values", argument="friction"
            ) from None
        if not np.isfinite(value).all():
            raise OptionError(f"friction[{key!r}]: non-finite value", argument="friction")
        out[key] = np.array(value)
    return out


def friction_torques(qd: np.ndarray, fv: np.ndarray, fs: np.ndarray) -> np.ndarray:
    """Viscous and Coulomb friction, FV q̇ + FS sign(q̇) (Gautier & Khalil 1988b)."""
    return fv * qd + fs * np.sign(qd)


@dataclass(frozen=True)
class Payload:
    """A rigid payload fixed to a link, for :func:`simulate`.

    Attributes
    ----------
    link
        The URDF link it is fixed to.
    mass
        Its mass (kg).
    com
        Its centre of mass in the link's frame (m).
    inertia
        Its 3x3 inertia about its centre of mass, in the link's frame (kg m²).

    Raises
    ------
    OptionError
        A mass that is not a positive finite number, a centre of mass that is not three
        finite numbers, an inertia that is not a finite symmetric 3x3 matrix.
    """

    link: str
    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: tuple[tuple[float, ...], ...] = ((0.0,) * 3,) * 3

    def __post_init__(self) -> None:
        positive(self.mass, "payload", "a positive mass in kg")
        com = np.asarray(self.com, dtype=float) if _numeric(self.com) else None
        if com is None or com.shape != (3,) or not np.isfinite(com).all():
            raise OptionError(
                f"payload: expected a centre of mass of 3 finite numbers (m), got {self.com!r}",
                argument="payload",
            )
        inertia = np.asarray(self.inertia, dtype=float) if _numeric(self.inertia) else None
        if (inertia is None or inertia.shape != (3, 3) or not np.isfinite(inertia).all()
                or not np.allclose(inertia, inertia.T)):  # fmt: skip
            raise OptionError(
                f"payload: expected an inertia of 3x3 finite numbers, symmetric (kg m²), got "
                f"{self.inertia!r}",
                argument="payload",
            )

    def parameters(self, robot: Robot) -> tuple[int, np.ndarray]:
        """The joint (0-based) that carries it and its 10 standard parameters in that
        joint's frame, in the paper's order."""
        joint = payload_joint(robot, self.link)
        model = robot.model
        placement = model.frames[model.getFrameId(self.link)].placement
        inertia = pin.Inertia(float(self.mass), np.array(self.com, dtype=float),
                              np.array(self.inertia, dtype=float))  # fmt: skip
        return joint, np.asarray(placement.act(inertia).toDynamicParameters())[PIN_TO_PAPER]


def _numeric(value: object) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def simulate(
    robot: Robot,
    traj: Trajectory,
    rate: float = 1000.0,
    friction: Mapping[str, ArrayLike] | None = None,
    *,
    gains: ArrayLike | None = None,
    payload: Payload | None = None,
    transmission: Transmission | None = None,
) -> Measurements:
    """Measurements (t, q, q̇, τ) along a trajectory, as a perfect robot would log them.

    Parameters
    ----------
    robot
        The robot whose inertials produce the torques.
    traj
        The trajectory, sampled at ``rate`` Hz from t = 0; the log goes on for
        ``REST_SAMPLES`` samples at rest at the final point, as a real log would, so
        that every window of the trajectory lies inside it.
    rate
        Sampling rate (Hz).
    friction
        ``{"FV": [...], "FS": [...], "FO": [...], "IA": [...]}`` (any of them, scalars
        or one value per joint): τ gets FV q̇ + FS sign(q̇) + FO + IA q̈ added (viscous,
        Coulomb, offset, armature: :mod:`excite.identification.terms`).
    gains
        Drive gains (n,): the log then holds the motor currents τ / g instead of τ, as
        many arms log them (:func:`~excite.identification.gains.drive_gains` finds g again).
    payload
        A :class:`Payload` fixed to a link: its torques Φ_k π_L are added (Φ_k the
        torque regressor's columns of the body that carries it).
    transmission
        A :class:`~excite.identification.transmission.Transmission`: the log is then the
        **motor** side's (q_motor = R q, q̇_motor, τ_motor = R⁻ᵀ τ, or currents τ_motor / g),
        as an arm that logs its motors writes it, and ``friction`` holds one value per
        motor, acting on the motor axes (``identify(transmission=)``'s terms).

    Returns
    -------
    Measurements
    """
    rate = positive(rate, "rate", "a positive number of samples per second")
    if traj.joint_names != robot.joint_names:
        raise OptionError(
            f"traj: made for joints {list(traj.joint_names)}, the robot has "
            f"{list(robot.joint_names)}",
            argument="traj",
        )
    terms = _friction(friction, robot.n)
    moving = np.arange(0.0, traj.duration, 1.0 / rate)
    resting = moving[-1] + np.arange(1, REST_SAMPLES + 1) / rate
    q, qd, qdd = traj.sample(moving)
    q = np.vstack([q, np.repeat(traj.q[-1:], REST_SAMPLES, axis=0)])
    qd = np.vstack([qd, np.zeros((REST_SAMPLES, robot.n))])
    qdd = np.vstack([qdd, np.zeros((REST_SAMPLES, robot.n))])
    axes = matrix_of(transmission, robot.n, robot.name)
    tau = robot.inverse_dynamics(q, qd, qdd) + term_torques(terms, qd, qdd, axes)
    if payload is not None:
        if not isinstance(payload, Payload):
            raise OptionError(
                "payload: expected an excite.identification.simulation.Payload, got "
                f"{type(payload).__name__}",
                argument="payload",
            )
        joint, params = payload.parameters(robot)
        columns = torque_regressor(robot, q, qd, qdd)[:, 10 * joint : 10 * joint + 10]
        tau = tau + (columns @ params).reshape(-1, robot.n)
    if transmission is not None:  # what the motors' encoders and drives see
        q, qd = transmission.motor_positions(q), transmission.motor_positions(qd)
        tau = transmission.motor_torques(tau)
    t = np.concatenate([moving, resting])
    if gains is not None:
        return Measurements(t, q, qd, None, current=tau / drive_gains_of(gains, robot.n))
    return Measurements(t, q, qd, tau)


#: Names excite 0.1 had here (DeprecationWarning, then the object from its new home).
__getattr__ = forward(
    __name__,
    {
        "NoiseCase": "excite.benchmarks.studies:NoiseCase",
        "NoiseStudy": "excite.benchmarks.studies:NoiseStudy",
        "noise_study": "excite.benchmarks.studies:noise_study",
    },
)

"""The robot model: a URDF read into Pinocchio (limits, the structure checks, written
back), the energy regressors of eq. 4-6 and the torque regressor, the base parameters
(section 2), the observation matrix W of eq. 9 and its condition measures (eq. 14-22),
physical consistency, and the paper's published numbers. Imports no other stage."""

from .base import BaseParameters, base_parameters
from .criteria import condition_number, scaling
from .limits import Limits
from .observation import observation_matrix
from .physical import write_urdf
from .regressor import energy_regressor, torque_regressor
from .robot import Robot, load_robot

__all__ = [
    "BaseParameters",
    "Limits",
    "Robot",
    "base_parameters",
    "condition_number",
    "energy_regressor",
    "load_robot",
    "observation_matrix",
    "scaling",
    "torque_regressor",
    "write_urdf",
]

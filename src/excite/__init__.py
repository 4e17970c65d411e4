"""excite: exciting trajectories for the identification of robot base inertial parameters.

After Gautier & Khalil, "Exciting Trajectories for the Identification of Base Inertial
Parameters of Robots" (IJRR 1992), on Pinocchio. The pipeline runs one way::

    load_robot -> base_parameters -> optimize_excitation -> interpolate -> simulate
               -> identify          (exciting_trajectory: sections 4 and 5 together)

The top level holds the verbs and records a user needs; everything else is importable
from its module (see the README's "Layout"), e.g. ``excite.problem.build_problem`` or
``excite.quintic.segment_durations``. Names that used to be here still resolve, with a
``DeprecationWarning`` that gives their new import path.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

from ._moved import forward
from ._version import __version__
from .errors import (
    ConditionWarning,
    DataError,
    ExciteError,
    ExciteWarning,
    LimitError,
    OptionError,
    RobotError,
)

if TYPE_CHECKING:  # what the names below resolve to, for type checkers and readers
    from .base import BaseParameters, base_parameters
    from .criteria import condition_number, scaling
    from .design import exciting_trajectory
    from .excitation import ExcitationResult, optimize_excitation
    from .gains import DriveGains, drive_gains
    from .identification import Identification, identify
    from .interpolation import interpolate
    from .limits import Limits
    from .measurements import Measurements
    from .observation import observation_matrix
    from .physical import write_urdf
    from .plots import plot_condition_vs_rows, plot_identification, plot_trajectory
    from .regressor import energy_regressor
    from .robot import Robot, load_robot
    from .simulation import simulate
    from .studies import noise_study
    from .trajectory import Trajectory
    from .viz import export_html, replay

#: The face is lazy (PEP 562): ``import excite`` loads the errors and nothing heavy, and
#: each name below imports its module (numpy, scipy, Pinocchio, meshcat, matplotlib) on
#: first use, so that ``excite --help`` answers at once. Name -> the module that holds it.
_HOMES = {
    "BaseParameters": "base",
    "base_parameters": "base",
    "condition_number": "criteria",
    "scaling": "criteria",
    "exciting_trajectory": "design",
    "ExcitationResult": "excitation",
    "optimize_excitation": "excitation",
    "DriveGains": "gains",
    "drive_gains": "gains",
    "Identification": "identification",
    "identify": "identification",
    "interpolate": "interpolation",
    "Limits": "limits",
    "Measurements": "measurements",
    "observation_matrix": "observation",
    "write_urdf": "physical",
    "plot_condition_vs_rows": "plots",
    "plot_identification": "plots",
    "plot_trajectory": "plots",
    "energy_regressor": "regressor",
    "Robot": "robot",
    "load_robot": "robot",
    "simulate": "simulation",
    "noise_study": "studies",
    "Trajectory": "trajectory",
    "export_html": "viz",
    "replay": "viz",
}

#: Names that left the top level in 0.2: name -> the module that holds it now.
_MOVED = {
    "CONDITION_KINDS": "criteria",
    "CRITERIA": "criteria",
    "DEFAULT_TOLERANCE": "base",
    "METHODS": "excitation",
    "MODELS": "identification",
    "PARAMETER_KINDS": "robot",
    "ExcitationProblem": "problem",
    "LimitCheck": "trajectory",
    "NoiseCase": "studies",
    "NoiseStudy": "studies",
    "PeakTorques": "trajectory",
    "Prediction": "identification",
    "build_problem": "problem",
    "dynamic_observations": "identification",
    "energy_observations": "identification",
    "energy_regressor_jacobians": "regressor",
    "estimate_velocity": "measurements",
    "friction_torques": "simulation",
    "inert_joints": "problem",
    "orient_velocities": "interpolation",
    "pseudo_inertias": "physical",
    "random_points": "studies",
    "rest_position": "interpolation",
    "robots_dir": "robot",
    "segment_durations": "quintic",
    "shipped_robots": "robot",
    "torque_regressor": "regressor",
    "validate": "identification",
}

_forward = forward(__name__, {name: f"excite.{module}:{name}" for name, module in _MOVED.items()})


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
        globals()[name] = value  # the next access does not come here
        return value
    if name == "validate":  # the function itself warns, with its replacement
        return importlib.import_module(".identification", __name__).validate
    if name in _MOVED or name.startswith("__"):
        return _forward(name)
    try:  # a submodule: excite.precision, excite._urdf, ... (import excite loads none)
        found = importlib.util.find_spec(f"{__name__}.{name}") is not None
    except (ImportError, ValueError):  # a dotted or otherwise impossible name
        found = False
    return importlib.import_module(f".{name}", __name__) if found else _forward(name)


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "BaseParameters",
    "ConditionWarning",
    "DataError",
    "DriveGains",
    "ExcitationResult",
    "ExciteError",
    "ExciteWarning",
    "Identification",
    "LimitError",
    "Limits",
    "Measurements",
    "OptionError",
    "Robot",
    "RobotError",
    "Trajectory",
    "__version__",
    "base_parameters",
    "condition_number",
    "drive_gains",
    "energy_regressor",
    "exciting_trajectory",
    "export_html",
    "identify",
    "interpolate",
    "load_robot",
    "noise_study",
    "observation_matrix",
    "optimize_excitation",
    "plot_condition_vs_rows",
    "plot_identification",
    "plot_trajectory",
    "replay",
    "scaling",
    "simulate",
    "write_urdf",
]

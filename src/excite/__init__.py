"""excite: exciting trajectories for the identification of robot base inertial parameters.

After Gautier & Khalil, "Exciting Trajectories for the Identification of Base Inertial
Parameters of Robots" (IJRR 1992), on Pinocchio. The pipeline runs one way::

    load_robot -> base_parameters -> optimize_excitation -> interpolate -> simulate
               -> identify          (exciting_trajectory: sections 4 and 5 together)

The top level holds the verbs and records a user needs; everything else is importable
from its module (see the README's "Layout"), e.g. ``excite.experiment.problem.build_problem`` or
``excite.motion.quintic.segment_durations``. Names that used to be here still resolve, with a
``DeprecationWarning`` that gives their new import path.
"""

from __future__ import annotations

import importlib
import importlib.util
from typing import TYPE_CHECKING, Any

from ._moved import forward, install
from ._version import __version__
from .errors import (
    CollisionError,
    ConditionWarning,
    DataError,
    ExciteError,
    ExciteWarning,
    LimitError,
    OptionError,
    RobotError,
)

if TYPE_CHECKING:  # what the names below resolve to, for type checkers and readers
    from .benchmarks.studies import noise_study
    from .collision.clearance import Clearance, clearance
    from .collision.obstacles import Box, Cylinder, Sphere
    from .experiment.design import exciting_trajectory
    from .experiment.excitation import ExcitationResult, optimize_excitation
    from .experiment.interpolation import interpolate
    from .identification.gains import DriveGains, drive_gains
    from .identification.identification import Identification, identify
    from .identification.measurements import Measurements
    from .identification.simulation import simulate
    from .identification.transmission import Transmission
    from .identification.validation import cross_validate
    from .model.base import BaseParameters, base_parameters
    from .model.criteria import condition_number, scaling
    from .model.limits import Limits
    from .model.observation import observation_matrix
    from .model.physical import write_urdf
    from .model.regressor import energy_regressor
    from .model.robot import Robot, load_robot
    from .motion.trajectory import Trajectory
    from .view.plots import plot_condition_vs_rows, plot_identification, plot_trajectory
    from .view.viz import export_html, replay

#: The face is lazy (PEP 562): ``import excite`` loads the errors and nothing heavy, and
#: each name below imports its module (numpy, scipy, Pinocchio, meshcat, matplotlib) on
#: first use, so that ``excite --help`` answers at once. Name -> the module that holds it.
_HOMES = {
    "BaseParameters": "model.base",
    "Box": "collision.obstacles",
    "Clearance": "collision.clearance",
    "Cylinder": "collision.obstacles",
    "Sphere": "collision.obstacles",
    "clearance": "collision.clearance",
    "base_parameters": "model.base",
    "condition_number": "model.criteria",
    "scaling": "model.criteria",
    "exciting_trajectory": "experiment.design",
    "ExcitationResult": "experiment.excitation",
    "optimize_excitation": "experiment.excitation",
    "DriveGains": "identification.gains",
    "drive_gains": "identification.gains",
    "Identification": "identification.identification",
    "identify": "identification.identification",
    "interpolate": "experiment.interpolation",
    "Limits": "model.limits",
    "Measurements": "identification.measurements",
    "observation_matrix": "model.observation",
    "write_urdf": "model.physical",
    "plot_condition_vs_rows": "view.plots",
    "plot_identification": "view.plots",
    "plot_trajectory": "view.plots",
    "energy_regressor": "model.regressor",
    "Robot": "model.robot",
    "load_robot": "model.robot",
    "simulate": "identification.simulation",
    "Transmission": "identification.transmission",
    "cross_validate": "identification.validation",
    "noise_study": "benchmarks.studies",
    "Trajectory": "motion.trajectory",
    "export_html": "view.viz",
    "replay": "view.viz",
}

#: Names that left the top level in 0.2: name -> the module that holds it now.
_MOVED = {
    "CONDITION_KINDS": "model.criteria",
    "CRITERIA": "model.criteria",
    "DEFAULT_TOLERANCE": "model.base",
    "METHODS": "experiment.excitation",
    "MODELS": "identification.identification",
    "PARAMETER_KINDS": "model.robot",
    "ExcitationProblem": "experiment.problem",
    "LimitCheck": "motion.trajectory",
    "NoiseCase": "benchmarks.studies",
    "NoiseStudy": "benchmarks.studies",
    "PeakTorques": "motion.trajectory",
    "Prediction": "identification.identification",
    "build_problem": "experiment.problem",
    "dynamic_observations": "identification.identification",
    "energy_observations": "identification.identification",
    "energy_regressor_jacobians": "model.regressor",
    "estimate_velocity": "identification.measurements",
    "friction_torques": "identification.simulation",
    "inert_joints": "experiment.problem",
    "orient_velocities": "experiment.interpolation",
    "pseudo_inertias": "model.physical",
    "random_points": "benchmarks.studies",
    "rest_position": "experiment.interpolation",
    "robots_dir": "model.robot",
    "segment_durations": "motion.quintic",
    "shipped_robots": "model.robot",
    "torque_regressor": "model.regressor",
    "validate": "identification.identification",
}

_forward = forward(__name__, {name: f"excite.{module}:{name}" for name, module in _MOVED.items()})
install()  # excite.model.robot, excite.motion.trajectory, ...: the 0.2 module paths, with a warning


def __getattr__(name: str) -> Any:
    if name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
        globals()[name] = value  # the next access does not come here
        return value
    if name == "validate":  # the function itself warns, with its replacement
        return importlib.import_module(".identification.identification", __name__).validate
    if name in _MOVED or name.startswith("__"):
        return _forward(name)
    try:  # a submodule: excite.model, excite.model._urdf, ... (import excite loads none)
        found = importlib.util.find_spec(f"{__name__}.{name}") is not None
    except (ImportError, ValueError):  # a dotted or otherwise impossible name
        found = False
    return importlib.import_module(f".{name}", __name__) if found else _forward(name)


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = [
    "BaseParameters",
    "Box",
    "Clearance",
    "CollisionError",
    "ConditionWarning",
    "Cylinder",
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
    "Sphere",
    "Trajectory",
    "Transmission",
    "__version__",
    "base_parameters",
    "clearance",
    "condition_number",
    "cross_validate",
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

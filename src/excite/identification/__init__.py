"""Identification (section 6) from logs, simulated or real: the logs and their readers
(:mod:`.measurements`, CSV layouts), the torque and energy models, joint terms beyond the
rigid bodies, transmissions (motor-side logs, coupled motors), drive gains, least squares
with σ and physical fits, cross-validation on other logs, the estimate written down, and
the simulation that makes logs with known answers."""

from .._moved import forward
from .dynamic import TorqueFilter
from .gains import DriveGains, drive_gains
from .identification import (
    MODELS,
    Identification,
    Prediction,
    TorqueResiduals,
    dynamic_observations,
    energy_observations,
    identify,
    validate,
)
from .measurements import Measurements
from .simulation import Payload, simulate
from .transmission import Transmission
from .validation import CrossValidation, cross_validate

__all__ = [
    "MODELS",
    "CrossValidation",
    "DriveGains",
    "Identification",
    "Measurements",
    "Payload",
    "Prediction",
    "TorqueFilter",
    "TorqueResiduals",
    "Transmission",
    "cross_validate",
    "drive_gains",
    "dynamic_observations",
    "energy_observations",
    "identify",
    "simulate",
    "validate",
]

#: Names excite 0.1 had in the module excite.identification.
__getattr__ = forward(
    __name__,
    {
        "pseudo_inertias": "excite.model.physical:pseudo_inertias",
        "write_urdf": "excite.model.physical:write_urdf",
    },
)

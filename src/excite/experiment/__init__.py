"""The design of the identification experiment (sections 4 and 5): the problem of
section 4.2, its optimiser, the noise-aware criterion, the feasibility of the quintics,
the collision and torque penalties on them and the path with its durations held
(``avoidance``, ``safety``, ``held``, ``torques``, ``effort``), the interpolation of
section 5 and ``exciting_trajectory``, both together. It designs for the identification,
so it may read the identification's models (the noise criterion uses the log
differentiator's constants; ``expected_dynamic_error`` predicts the error of the dynamic
model's fit of a design's log through identify's own preprocessing)."""

from .design import exciting_trajectory
from .excitation import ExcitationResult, optimize_excitation, solve
from .interpolation import interpolate
from .precision import DynamicError, expected_dynamic_error
from .problem import ExcitationProblem, build_problem

__all__ = [
    "DynamicError",
    "ExcitationProblem",
    "ExcitationResult",
    "build_problem",
    "exciting_trajectory",
    "expected_dynamic_error",
    "interpolate",
    "optimize_excitation",
    "solve",
]

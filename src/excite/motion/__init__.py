"""The motion itself: one time-optimal quintic segment (eq. 24-28), the Trajectory that
chains them (sampling, exact limit checks, CSV and JSON) and the record it keeps of
section 4. Below both the design that makes trajectories and the identification that
reads logs along them."""

from .quintic import segment_durations
from .record import ExcitationRecord
from .trajectory import Trajectory

__all__ = ["ExcitationRecord", "Trajectory", "segment_durations"]

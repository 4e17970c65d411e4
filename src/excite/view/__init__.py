"""What a person looks at: the meshcat replay and standalone page (:mod:`.viz`), the
matplotlib figures (:mod:`.plots`). meshcat and matplotlib are imported only when a
function that needs them runs."""

from .plots import plot_condition_vs_rows, plot_identification, plot_trajectory
from .viz import export_html, replay

__all__ = [
    "export_html",
    "plot_condition_vs_rows",
    "plot_identification",
    "plot_trajectory",
    "replay",
]

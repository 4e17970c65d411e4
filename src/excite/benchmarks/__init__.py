"""Studies and benchmarks: the paper's experiments (random sequences and Table 2, the
noise study of Tables 3-12: :mod:`.studies`), the benchmarks (``python -m
excite.benchmarks``: :mod:`.run`), the README's measured figures (:mod:`._measured`) and
the real-data harness (:mod:`._realdata`)."""

from .._moved import forward
from .run import main
from .studies import noise_study

__all__ = ["main", "noise_study"]

#: Names excite 0.1 had in the module excite.benchmarks.
__getattr__ = forward(
    __name__,
    {
        "PAPER_TABLE_2": "excite.model.paper:TABLE_2",
        "PAPER_COND": "excite.model.paper:COND",
        "PAPER_DX": "excite.model.paper:DX",
    },
)

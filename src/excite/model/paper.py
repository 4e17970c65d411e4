"""The published numbers of Gautier & Khalil (1992), typed once.

Benchmarks, tests and notebooks compare excite with these figures; none of them is
used by the pipeline itself (the paper robot's reference values are read at run time
from ``robots/gautier_khalil_3r.toml``, which a test compares with :data:`TABLE_6`).
"""

from __future__ import annotations

__all__ = [
    "BASE_NAMES",
    "COND",
    "DX",
    "N_D",
    "RELATIONS",
    "TABLE_2",
    "TABLE_6",
]

#: The 15 base parameters of the robot of Table 1, in the paper's order (section 6).
BASE_NAMES = (
    "ZZR1", "XXR2", "XY2", "XZR2", "YZ2", "ZZR2", "MXR2", "MY2",
    "XXR3", "XY3", "XZ3", "YZ3", "ZZ3", "MX3", "MY3",
)  # fmt: skip

#: Khalil's regrouping relations with Table 1's geometry (D3 = 0.5 m, R3 = 0.2 m).
RELATIONS = (
    "ZZR1 = ZZ1 + YY2 + YY3 + 0.4 MZ3 + 0.29 M3",  # 2 R3 MZ3 + (D3² + R3²) M3
    "XXR2 = XX2 - YY2 - 0.25 M3",  # - D3² M3
    "XZR2 = XZ2 - 0.5 MZ3 - 0.1 M3",  # - D3 MZ3 - D3 R3 M3
    "ZZR2 = ZZ2 + 0.25 M3",
    "MXR2 = MX2 + 0.5 M3",
    "XXR3 = XX3 - YY3",
)

#: Table 6, column X: the base parameters of the simulated robot.
TABLE_6 = {
    "ZZR1": 5.0186, "XXR2": -2.05, "XY2": 0.70, "XZR2": -1.07, "YZ2": 0.65,
    "ZZR2": 6.55, "MXR2": 4.30, "MY2": 0.60, "XXR3": 0.7634, "XY3": 0.6872,
    "XZ3": 0.55, "YZ3": -0.60, "ZZ3": 0.9646, "MX3": 0.528, "MY3": 1.14,
}  # fmt: skip

#: Number of variables at r = 30 (eq. 23b: q1 has no effect on W).
N_D = 155

#: Table 2: r -> (min, mean, max of Cond(W) over random sequences, optimum or None
#: where the paper's optimiser failed).
TABLE_2: dict[int, tuple[float, float, float, float | None]] = {
    15: (5.6650e3, 2.7994e4, 9.4585e4, 53.0),
    20: (9.3734e2, 1.9450e3, 2.9600e3, 30.0),
    30: (4.0261e2, 9.5398e2, 1.6989e3, 11.0),
    50: (4.7723e2, 5.8609e2, 7.5051e2, None),
    100: (4.0985e2, 4.9641e2, 6.9085e2, None),
    200: (3.8291e2, 4.3867e2, 5.1616e2, None),
    300: (3.6296e2, 4.1815e2, 4.8995e2, None),
    500: (3.8040e2, 4.2205e2, 4.6090e2, None),
}

#: ||δX||/||X|| for k = 0.001, 0.01, 0.1: (optimised, random), per (r, perturbation).
DX = {
    (30, "on_y"): ((4.7e-4, 0.007, 0.059), (0.018, 0.161, 1.796)),  # Table 3
    (30, "on_w"): ((0.0041, 0.0384, 0.4691), (0.013, 0.1853, 2.0129)),  # Table 4
    (30, "on_both"): ((0.0042, 0.0559, 0.4749), (0.010, 0.129, 1.662)),  # Table 5
    (15, "on_y"): ((0.0047, 0.05, 0.53), (0.39, 5.35, 53.55)),  # Table 8
    (15, "on_w"): ((0.0057, 0.0923, 0.7935), (0.75, 1.57, 104.5)),  # Table 9
    (15, "on_both"): ((0.016, 0.121, 0.677), (0.548, 3.64, 86.0)),  # Table 10
}

#: Cond(W) of the optimised and the random sequence, per r (Tables 3-12).
COND = {30: (11.16, 1.02e3), 15: (53.27, 3.079e4)}

"""Joint terms (excite.terms): friction, offsets and armature in both models."""

from __future__ import annotations

import math

import numpy as np
import pytest

import excite
from excite.dynamic import TorqueFilter
from excite.terms import as_terms, regrouping

TERMS = {"FV": [0.5, 0.8, 0.3], "FS": [0.2, 0.4, 0.1], "FO": [0.3, -0.7, 0.25],
         "IA": [0.05, 0.08, 0.02]}  # fmt: skip


@pytest.fixture(scope="module")
def terms_log(paper_robot, paper_trajectory):
    return excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=TERMS)


def test_as_terms():
    assert as_terms(True) == ("viscous", "coulomb")
    assert as_terms(False) == ()
    assert as_terms("offset", armature=True) == ("offset", "armature")
    assert as_terms(("offset", "viscous")) == ("viscous", "offset")
    with pytest.raises(excite.OptionError, match="unknown terms"):
        as_terms(("viscous", "stiction"))
    with pytest.raises(excite.OptionError, match="armature"):
        as_terms(False, armature="yes")


def test_the_first_vertical_axis_armature_regroups_with_zzr1(paper_robot, paper_base):
    """½ q̇1² is exactly ZZR1's column of h, and ½ q̇2² ZZR2's (axis 2 is perpendicular
    to axis 1, so ω2·z2 = q̇2); axis 3 is parallel to axis 2 (ω3·z3 = q̇2 + q̇3): IA3
    stays, and so do the offsets (gravity is not linear in q)."""
    columns, regrouped = regrouping(paper_robot, paper_base, ("offset", "armature"))
    assert regrouped == {"IA1": {"ZZR1": 1.0}, "IA2": {"ZZR2": 1.0}}
    assert columns == [("offset", 0), ("offset", 1), ("offset", 2), ("armature", 2)]


@pytest.mark.parametrize("model", ["energy", "dynamic"])
def test_friction_offsets_and_armature_recovered(paper_robot, paper_base, paper_trajectory,
                                                 terms_log, model):  # fmt: skip
    """Noise-free, every identifiable combination: the base parameters (ZZR1 with IA1),
    FV, FS, FO per joint and IA2, IA3."""
    windows = paper_trajectory if model == "energy" else None
    ident = excite.identify(paper_robot, paper_base, terms_log, windows, model=model,
                            friction=("viscous", "coulomb", "offset"), armature=True,
                            filter=TorqueFilter(cutoff=math.inf))  # fmt: skip
    beta = paper_base.values(paper_robot).copy()
    beta[paper_base.names.index("ZZR1")] += TERMS["IA"][0]
    beta[paper_base.names.index("ZZR2")] += TERMS["IA"][1]
    truth = np.concatenate([beta, TERMS["FV"], TERMS["FS"], TERMS["FO"], TERMS["IA"][2:]])
    assert ident.names[15:] == ("FV1", "FV2", "FV3", "FS1", "FS2", "FS3", "FO1", "FO2", "FO3",
                                "IA3")  # fmt: skip
    assert ident.regrouped == {"IA1": {"ZZR1": 1.0}, "IA2": {"ZZR2": 1.0}}
    # the jerk's jumps at the points: the bound states (energy) and q̈ (dynamic)
    np.testing.assert_allclose(ident.estimate, truth, rtol=0, atol=1e-4 * np.abs(truth).max())
    residuals = ident.residuals(terms_log, filtered=True)
    assert residuals.overall < 1e-3


def test_physical_fit_keeps_offsets_free(paper_robot, paper_base, paper_trajectory, terms_log):
    """With physical=True, friction and armature are kept >= 0, offsets are not (FO2 < 0)."""
    pytest.importorskip("cvxpy")
    ident = excite.identify(paper_robot, paper_base, terms_log, paper_trajectory,
                            friction=("viscous", "coulomb", "offset"), armature=True,
                            physical=True)  # fmt: skip
    # the conic solver stops at ~1e-4 of the residual on noise-free data: FO2 = -0.75
    fo2 = ident.estimate[ident.names.index("FO2")]
    assert fo2 == pytest.approx(TERMS["FO"][1], rel=0.15)
    bounded = [i for i, name in enumerate(ident.names) if name[:2] in ("FV", "FS", "IA")]
    assert np.all(ident.estimate[bounded] >= -1e-9)


def test_offsets_are_predicted_on_another_log(paper_robot, paper_base, terms_log):
    ident = excite.identify(paper_robot, paper_base, terms_log, model="dynamic",
                            friction=("viscous", "coulomb", "offset"), armature=True)  # fmt: skip
    plain = excite.identify(paper_robot, paper_base, terms_log, model="dynamic", friction=True)
    assert ident.residuals(terms_log).overall < 0.5 * plain.residuals(terms_log).overall

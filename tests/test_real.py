"""Predicted torques on any log, and the real Panda log (skipped when the data is absent)."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import excite
from excite.benchmarks._realdata import PANDA_LOG, PANDA_PERIOD, data_folder, split, time_slice
from excite.identification.dynamic import DYNAMIC_EDGE
from excite.model.base import base_parameters


@pytest.mark.parametrize("model", ["energy", "dynamic"])
def test_predicted_torques_on_a_simulated_log(paper_robot, paper_base, paper_trajectory, model):
    """Noise-free: the estimate's torques are the simulated ones away from the edges,
    the edges are NaN, and the residuals say so per joint."""
    log = excite.simulate(paper_robot, paper_trajectory, rate=500.0)
    windows = paper_trajectory if model == "energy" else None
    ident = excite.identify(paper_robot, paper_base, log, windows, model=model)
    tau = ident.torques(log)
    assert tau.shape == log.tau.shape
    edges = (log.t < log.t[0] + DYNAMIC_EDGE) | (log.t > log.t[-1] - DYNAMIC_EDGE)
    assert np.isnan(tau[edges]).all() and not np.isnan(tau[~edges]).any()
    residuals = ident.residuals(log)
    assert residuals.samples == int((~edges).sum())
    assert residuals.per_joint.shape == (paper_robot.n,)
    # against the filtered torques, the estimate's own error (1e-5 noise-free); against
    # the raw ones, also what the 20 Hz low-pass takes out of them (1.3e-3 here)
    assert ident.residuals(log, filtered=True).overall < 3e-5
    assert residuals.overall < 3e-3 and residuals.per_joint.max() < 5e-3
    # pointwise, the low-pass rounds the jerk's jumps at the points off (4 % of the peak
    # at one sample in 50 000 with the automatic cutoff)
    np.testing.assert_allclose(tau[~edges], log.tau[~edges], atol=5e-2 * np.abs(log.tau).max())


def test_residuals_see_a_wrong_estimate(paper_robot, paper_base, paper_trajectory):
    log = excite.simulate(paper_robot, paper_trajectory, rate=500.0)
    ident = excite.identify(paper_robot, paper_base, log, model="dynamic")
    wrong = dataclasses.replace(ident, estimate=1.1 * ident.estimate)
    assert wrong.residuals(log).overall == pytest.approx(0.1, rel=0.05)


@pytest.fixture(scope="module")
def panda_log():
    folder = data_folder()
    if folder is None or not (folder / PANDA_LOG).is_file():
        pytest.skip("the real Panda log (../shared/data/panda_gaz2019) is absent")
    return excite.Measurements.from_csv(folder / PANDA_LOG)


@pytest.fixture(scope="module")
def panda_locked():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)  # no acceleration limits
        return excite.load_robot(
            "panda", locked_joints=["panda_finger_joint1", "panda_finger_joint2"]
        )


def test_real_panda_log_held_out(panda_log, panda_locked):
    """On a 6 s slice of the real log: the dynamic model with friction, fitted on the
    first 60 %, predicts the held-out 40 % within 6 % (4.5 % on the whole log's split,
    the published model 5.34 %)."""
    base = base_parameters(panda_locked)
    fit, held = split(time_slice(panda_log, 0.0, 13.4))
    ident = excite.identify(panda_locked, base, fit, model="dynamic", friction=True)
    residuals = ident.residuals(held)
    assert residuals.overall < 0.06, residuals.per_joint


@pytest.mark.parametrize("first", [True, False], ids=["last 40 %", "first 40 %"])
def test_real_panda_log_defaults_meet_the_target(panda_log, panda_locked, first):
    """Issue 20's target on the whole log: the defaults, fitted on 60 %, predict the
    other 40 % within 3.4 % (measured 2.85 % both ways; the published model 5.34 % /
    4.78 %)."""
    fit, held = split(panda_log, first=first)
    ident = excite.identify(panda_locked, base_parameters(panda_locked), fit)
    residuals = ident.residuals(held)
    assert residuals.overall < 0.034, residuals.per_joint


def test_real_panda_halves_predict_each_other(panda_log, panda_locked):
    """Cross-motion on the real log: the two halves of one period of its motion, each
    fitted and the other predicted, with the defaults within 3.3 % (measured 3.04 %,
    3.00 %) where 0.2's fit is above 4.5 % (4.96 %, 6.09 %)."""
    base = base_parameters(panda_locked)
    one = time_slice(panda_log, 0.0, PANDA_PERIOD)
    defaults = excite.cross_validate(panda_locked, base, one, folds=2)
    assert max(pair.residuals.overall for pair in defaults.pairs) < 0.033
    rigid = excite.cross_validate(panda_locked, base, one, folds=2, friction=False,
                                  armature=False, physical=False)  # fmt: skip
    assert min(pair.residuals.overall for pair in rigid.pairs) > 0.045

"""Cross-validation (excite.cross_validate): fits judged on the logs they did not see."""

from __future__ import annotations

import numpy as np
import pytest

import excite
from excite.cli import main

FRICTION = {"FV": [0.5, 0.8, 0.3], "FS": [0.2, 0.4, 0.1]}


@pytest.fixture(scope="module")
def two_motions(paper_robot, paper_base, paper_trajectory):
    """The paper robot's design and another one (seed 3, 20 points): two motions, with
    friction, simulated at 500 Hz."""
    other = excite.exciting_trajectory(paper_robot, 20, base=paper_base, seed=3, model="energy")
    return [excite.simulate(paper_robot, traj, rate=500.0, friction=FRICTION)
            for traj in (paper_trajectory, other)]  # fmt: skip


def test_each_fit_predicts_the_other_motion(paper_robot, paper_base, two_motions):
    """Noise-free, the defaults' model is the robot's own: each motion predicts the other
    within 1 % (what is left: the smooth Coulomb term against the simulated sign(q̇),
    and the filter), and the figures are each pair's own residuals."""
    result = excite.cross_validate(paper_robot, paper_base, two_motions)
    assert result.labels == ("log 1", "log 2")
    assert [(p.fitted, p.predicted) for p in result.pairs] == [(0, 1), (1, 0)]
    for pair in result.pairs:
        expected = result.fits[pair.fitted].residuals(two_motions[pair.predicted])
        assert pair.residuals.overall == pytest.approx(expected.overall, rel=1e-12)
        assert pair.residuals.overall < 0.01
        rmse = pair.residuals.rmse
        assert pair.residuals.overall_rmse == pytest.approx(np.sqrt(np.mean(rmse**2)), rel=1e-12)
    assert result.overall == pytest.approx(np.mean([p.residuals.overall for p in result.pairs]))
    assert result.worst == max(p.residuals.overall for p in result.pairs)
    table = result.table()
    assert table.splitlines()[1].startswith("log 1  log 2") and "RMSE" in table
    # without the joint terms the other motion is predicted far worse
    rigid = excite.cross_validate(paper_robot, paper_base, two_motions, friction=False,
                                  armature=False, physical=False)  # fmt: skip
    assert rigid.overall > 5 * result.overall


def test_folds_of_one_log(paper_robot, paper_base, two_motions):
    result = excite.cross_validate(paper_robot, paper_base, two_motions[0], folds=3)
    assert len(result.labels) == 3 and result.labels[0].startswith("fold 1 (0.0-")
    assert len(result.pairs) == 6 and result.worst < 0.05


@pytest.mark.parametrize(
    ("logs", "keywords", "error", "match"),
    [
        ("one", {}, excite.OptionError, "at least two logs, got 1; or cut one"),
        ("one", {"folds": 1}, excite.OptionError, "folds: expected an integer >= 2"),
        ("two", {"folds": 2}, excite.OptionError, "folds: cuts one log; 2 logs"),
        ("two", {"windows": [0.0, 1.0]}, excite.OptionError, "not the windows of one log"),
        ("still", {}, excite.DataError, "log 2: every joint is still"),
        ("none", {}, excite.OptionError, "logs: expected excite.Measurements"),
    ],
)
def test_bad_cross_validations(paper_robot, paper_base, two_motions, logs, keywords, error,
                               match):  # fmt: skip
    log = two_motions[0]
    still = excite.Measurements(log.t, np.tile(log.q[0], (log.samples, 1)), None, log.torques)
    chosen = {"one": [log], "two": two_motions, "still": [log, still], "none": [log, "log.csv"]}
    with pytest.raises(error, match=match):
        excite.cross_validate(paper_robot, paper_base, chosen[logs], **keywords)
    if logs == "still":  # and identify itself says so, before any least squares
        with pytest.raises(excite.DataError, match="the log: every joint is still"):
            excite.identify(paper_robot, paper_base, still)


def test_the_command_line_cross_validates(tmp_path, capsys, two_motions):
    paths = [str(log.to_csv(tmp_path / f"log{k}.csv")) for k, log in enumerate(two_motions)]
    assert main(["cross-validate", "gautier_khalil_3r", *paths]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[1].startswith("log 1  log 2")
    assert "mean of the held-out errors" in out
    assert main(["cross-validate", "gautier_khalil_3r", paths[0], "--folds", "2",
                 "--no-physical"]) == 0  # fmt: skip
    assert "fold 2 (" in capsys.readouterr().out
    assert main(["cross-validate", "gautier_khalil_3r", paths[0]]) == 2
    assert "at least two logs" in capsys.readouterr().err

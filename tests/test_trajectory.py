"""The Trajectory record: JSON format 2 reloads its robot from anywhere; format 1 reads."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import excite
from excite.cli import main as cli
from excite.motion.trajectory import FORMAT, ExcitationRecord

from conftest import PANDA_FINGERS


@pytest.fixture(scope="module")
def panda_trajectory(panda):
    """A short Panda trajectory (fingers locked at 0.02 m) through three points."""
    robot = excite.load_robot(
        "panda", locked_joints={name: 0.02 for name in PANDA_FINGERS}, qdd_max=10.0
    )
    q = robot.limits.middle + 0.2 * np.array([[1, -1, 1, -1, 1, -1, 1], [-1, 1, 0, 1, 0, 1, 0]])
    qd = np.full((2, robot.n), 0.1)
    return robot, excite.interpolate(robot, q, qd)


# fingers open 2 cm touch link 5 at the Panda's rest pose (announced)
@pytest.mark.filterwarnings("ignore:.*in contact at the rest pose:excite.ExciteWarning")
def test_locked_panda_reloads_from_another_folder(tmp_path, monkeypatch, panda_trajectory):
    robot, traj = panda_trajectory
    path = tmp_path / "panda.json"
    traj.to_json(path)
    document = json.loads(path.read_text())
    assert document["format"] == FORMAT == "excite.trajectory/2"
    assert document["robot"]["locked_joints"] == {name: 0.02 for name in PANDA_FINGERS}
    assert document["robot"]["qdd_max"] == dict.fromkeys(robot.joint_names, 10.0)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    back = excite.Trajectory.from_json(path)
    again = back.load_robot()
    assert again.joint_names == robot.joint_names
    assert again.locked_joints == robot.locked_joints
    np.testing.assert_array_equal(again.standard_parameters, robot.standard_parameters)
    for name in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
        np.testing.assert_array_equal(getattr(again.limits, name), getattr(robot.limits, name))
    # the CLI's export of it, which loads the robot, failed in excite 0.1 (mimic joints)
    assert cli(["export", str(path), "--html", "panda.html", "--fps", "2"]) == 0
    assert (elsewhere / "panda.html").stat().st_size > 100_000


# fingers open 2 cm touch link 5 at the Panda's rest pose (announced)
@pytest.mark.filterwarnings("ignore:.*in contact at the rest pose:excite.ExciteWarning")
def test_found_mesh_folders_are_not_recorded(tmp_path, paper_robot, panda_trajectory):
    """Only the folders given to load_robot go into the JSON: the ones found beside a
    URDF or in a registry are found again where the trajectory is reloaded."""
    _, traj = panda_trajectory
    assert json.loads(traj.to_json())["robot"]["package_dirs"] == []
    given = excite.load_robot("gautier_khalil_3r", package_dirs=[tmp_path])
    moved = excite.interpolate(given, [[0.1, 0.2, 0.3]], [[0.0, 0.1, 0.0]])
    assert json.loads(moved.to_json())["robot"]["package_dirs"] == [str(tmp_path.resolve())]


def test_urdf_path_is_recorded_absolute(tmp_path, monkeypatch, paper_robot):
    import shutil

    shutil.copy(paper_robot.urdf_path, tmp_path / "arm.urdf")
    monkeypatch.chdir(tmp_path)
    robot = excite.load_robot("arm.urdf", qdd_max=5.0)
    traj = excite.interpolate(robot, [[0.1, 0.2, 0.3]], [[0.0, 0.1, 0.0]])
    text = traj.to_json()
    monkeypatch.chdir(tmp_path.parent)
    back = excite.Trajectory.from_json(text)
    assert back.robot_source == str(tmp_path / "arm.urdf")
    assert back.load_robot().joint_names == robot.joint_names


def test_excitation_record_round_trips(paper_trajectory):
    record = paper_trajectory.excitation
    assert isinstance(record, ExcitationRecord)
    back = excite.Trajectory.from_json(paper_trajectory.to_json()).excitation
    assert isinstance(back, ExcitationRecord)
    assert back.as_dict() == record.as_dict()
    assert (back.rows, back.criterion, back.method, back.seed) == (30, "frobenius", "lbfgs", 0)
    np.testing.assert_array_equal(back.q, paper_trajectory.q[1:-1])


def test_a_result_given_to_interpolate_is_kept_as_its_record(paper_robot, paper_base):
    design = paper_robot.with_limits(scale=0.3)  # points that no segment carries outside
    result = excite.optimize_excitation(design, 15, base=paper_base, maxiter=5)
    traj = excite.interpolate(paper_robot, result.q, result.qd, excitation=result)
    assert isinstance(traj.excitation, ExcitationRecord)
    assert traj.excitation.cond == result.cond
    assert not hasattr(traj.excitation, "problem")


def test_format_1_files_still_read(paper_robot):
    """tests/data/trajectory_v1.json was written by excite 0.1 (commit 9c73da8)."""
    path = Path(__file__).parent / "data" / "trajectory_v1.json"
    assert json.loads(path.read_text())["format"] == "excite.trajectory/1"
    back = excite.Trajectory.from_json(path)
    assert back.excitation is None  # format 1 kept a summary only
    assert back.segments == 17 and back.robot_source == "gautier_khalil_3r"
    assert back.check_limits().ok
    robot = back.load_robot()
    assert robot.joint_names == paper_robot.joint_names
    again = excite.interpolate(robot, back.q[1:-1], back.qd[1:-1])
    np.testing.assert_allclose(again.times, back.times, rtol=1e-12)


def test_unknown_format_is_refused(paper_trajectory):
    document = json.loads(paper_trajectory.to_json())
    document["format"] = "excite.trajectory/9"
    with pytest.raises(excite.DataError, match=r"format 'excite\.trajectory/9'"):
        excite.Trajectory.from_json(json.dumps(document))


def test_writing_into_a_missing_folder_is_an_option_error(tmp_path, paper_robot, paper_trajectory):
    missing = tmp_path / "missing"
    with pytest.raises(excite.OptionError, match="cannot write the trajectory") as error:
        paper_trajectory.to_json(missing / "t.json")
    assert error.value.argument == "path"
    with pytest.raises(excite.OptionError, match="cannot write the samples"):
        paper_trajectory.to_csv(missing / "t.csv")
    log = excite.simulate(paper_robot, paper_trajectory, rate=100.0)
    with pytest.raises(excite.OptionError, match="cannot write the log"):
        log.to_csv(missing / "log.csv")
    with pytest.raises(excite.OptionError, match="cannot write the URDF"):
        excite.write_urdf(paper_robot, paper_robot.standard_parameters, missing / "x.urdf")
    (tmp_path / "latin1.json").write_bytes('{ "é": 1 }'.encode("latin-1"))
    with pytest.raises(excite.DataError, match="cannot read the trajectory"):
        excite.Trajectory.from_json(tmp_path / "latin1.json")


def test_methods_given_another_robot_say_so(ur5, paper_trajectory):
    with pytest.raises(excite.OptionError, match=r"limits: joints .* was made for"):
        paper_trajectory.check_limits(ur5.limits)
    with pytest.raises(excite.OptionError, match=r"robot: joints .* was made for"):
        paper_trajectory.peak_torques(ur5)

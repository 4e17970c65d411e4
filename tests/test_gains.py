"""Drive gains from current logs with and without a payload of known mass
(excite.identification.gains)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import excite
from excite.identification.dynamic import TorqueFilter
from excite.identification.gains import drive_gains, payload_joint
from excite.identification.simulation import Payload
from excite.model.regressor import torque_regressor

GAINS = np.array([40.0, 25.0, 12.0])
FRICTION = {"FV": [0.5, 0.8, 0.3], "FS": [0.2, 0.4, 0.1]}
PAYLOAD = Payload("link3", 2.0, (0.05, 0.02, 0.1), ((0.01, 0, 0), (0, 0.02, 0), (0, 0, 0.015)))
# noise-free logs: no low-pass, and a short differentiator for the jerk's jumps
NO_FILTER = TorqueFilter(cutoff=math.inf, derivative=0.005)


@pytest.fixture(scope="module")
def current_logs(paper_robot, paper_trajectory):
    unloaded = excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=FRICTION,
                               gains=GAINS)  # fmt: skip
    loaded = excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=FRICTION,
                             gains=GAINS, payload=PAYLOAD)  # fmt: skip
    return unloaded, loaded


def test_simulated_currents_are_torques_over_gains(paper_robot, paper_trajectory, current_logs):
    unloaded, _ = current_logs
    torques = excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=FRICTION)
    assert unloaded.tau is None
    np.testing.assert_allclose(unloaded.current * GAINS, torques.tau, rtol=1e-12, atol=1e-12)


def test_payload_torques_are_those_of_a_heavier_last_body(paper_robot, paper_trajectory):
    """The payload adds its rigid-body torques: a point mass on link3's origin is the
    same as adding its mass to the last body's M3 (nothing else moves)."""
    point = Payload("link3", 1.5)
    loaded = excite.simulate(paper_robot, paper_trajectory, rate=200.0, payload=point)
    plain = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    x = paper_robot.standard_parameters.copy()
    x[paper_robot.parameter_names.index("M3")] += 1.5
    q, qd, qdd = paper_trajectory.sample(plain.t[:400])
    expected = (torque_regressor(paper_robot, q, qd, qdd) @ x).reshape(-1, paper_robot.n)
    np.testing.assert_allclose(loaded.tau[:400], expected, atol=1e-9 * np.abs(expected).max())


@pytest.mark.parametrize("filter", [None, NO_FILTER])
def test_drive_gains_recovered(paper_robot, paper_base, current_logs, filter):
    """Noise-free: gains, base parameters and friction to 1e-6 without a low-pass (and a
    5 ms differentiator for q̈ across the points' jerk jumps), the gains to 5e-4 with
    the default low-pass (the Coulomb steps it smooths)."""
    unloaded, loaded = current_logs
    result = drive_gains(paper_robot, paper_base, unloaded, loaded, payload_mass=2.0,
                         payload_link="link3", filter=filter)  # fmt: skip
    tol = 1e-6 if filter is NO_FILTER else 5e-4
    np.testing.assert_allclose(result.gains, GAINS, rtol=tol)
    if filter is NO_FILTER:  # the 20 Hz low-pass smooths the Coulomb steps: 3 % in FS
        truth = np.concatenate([paper_base.values(paper_robot), FRICTION["FV"], FRICTION["FS"]])
        np.testing.assert_allclose(result.parameters, truth, rtol=0,
                                   atol=tol * np.abs(truth).max())  # fmt: skip
    assert result.payload_joint == paper_robot.joint_names[2]
    assert np.all(result.std < 1e-2 * GAINS)
    torque_log = loaded.to_torques(result.gains)
    assert torque_log.tau is not None and "joint1" in result.table()


def _noisy(logs, level, seed=0):
    rng = np.random.default_rng(seed)
    return [
        excite.Measurements(log.t, log.q, log.qd, None, current=log.current
                            + level * np.abs(log.current).max(axis=0) * rng.normal(
                                size=log.current.shape))
        for log in logs
    ]  # fmt: skip


def test_drive_gains_under_current_noise(paper_robot, paper_base, current_logs):
    """2 % white noise on the currents: the refined gains are within 4 σ of the truth,
    σ below 1 % (the linear first step alone is biased 5-10 % low here)."""
    unloaded, loaded = _noisy(current_logs, 0.02)
    result = drive_gains(paper_robot, paper_base, unloaded, loaded, payload_mass=2.0,
                         payload_link="link3")  # fmt: skip
    assert np.all(np.abs(result.gains - GAINS) < 4 * result.std), (result.gains, result.std)
    assert np.all(result.std < 0.01 * GAINS)


def test_a_light_payload_leaves_the_gains_loose(paper_robot, paper_base, paper_trajectory):
    light = Payload("link3", 0.01, (0.05, 0.02, 0.1))
    logs = [excite.simulate(paper_robot, paper_trajectory, rate=200.0, gains=GAINS, payload=p)
            for p in (None, light)]  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match="barely constrains the gains of"):
        drive_gains(paper_robot, paper_base, *_noisy(logs, 0.02), payload_mass=0.01,
                    payload_link="link3")  # fmt: skip


def test_a_payload_whose_mass_moves_no_torque_is_refused(paper_robot, paper_base, current_logs):
    """Link 1 turns about a vertical axis: a mass fixed to it is in no base parameter."""
    with pytest.raises(excite.OptionError, match="moves no joint torque"):
        drive_gains(paper_robot, paper_base, *current_logs, payload_mass=2.0,
                    payload_link="link1")  # fmt: skip


@pytest.mark.parametrize(
    ("keywords", "error", "match"),
    [
        ({"payload_mass": 0.0, "payload_link": "link3"}, excite.OptionError, "payload_mass"),
        ({"payload_mass": 1.0, "payload_link": "gripper"}, excite.OptionError, "no link 'gripper'"),
        (
            {"payload_mass": 1.0, "payload_link": "base_link"},
            excite.OptionError,
            "fixed to the base",
        ),
    ],
)
def test_drive_gains_bad_input(paper_robot, paper_base, current_logs, keywords, error, match):
    with pytest.raises(error, match=match):
        drive_gains(paper_robot, paper_base, *current_logs, **keywords)


def test_drive_gains_needs_current_logs_of_the_robot(paper_robot, paper_base, paper_trajectory,
                                                     current_logs):  # fmt: skip
    torques = excite.simulate(paper_robot, paper_trajectory, rate=500.0)
    with pytest.raises(excite.DataError, match="unloaded: the log holds no motor currents"):
        drive_gains(paper_robot, paper_base, torques, current_logs[1], payload_mass=2.0,
                    payload_link="link3")  # fmt: skip
    narrow = current_logs[0]
    two = excite.Measurements(narrow.t, narrow.q[:, :2], narrow.qd[:, :2], None,
                              current=narrow.current[:, :2])  # fmt: skip
    with pytest.raises(excite.DataError, match="the log has 2 joints, the robot 3"):
        drive_gains(paper_robot, paper_base, two, current_logs[1], payload_mass=2.0,
                    payload_link="link3")  # fmt: skip


def test_identify_refuses_currents_without_gains(paper_robot, paper_base, current_logs):
    with pytest.raises(excite.DataError, match="motor currents, not torques"):
        excite.identify(paper_robot, paper_base, current_logs[0], model="dynamic")


def test_payload_joint(paper_robot):
    assert payload_joint(paper_robot, "link2") == 1


def test_drive_gains_of_a_motor_side_log(paper_robot, paper_base, paper_trajectory):
    """A coupled transmission (motor 3 turns with joints 2 and 3), motor-side angles and
    currents, friction on the motor axes: each motor's gain back to 1e-6 noise-free, and
    the converted log is the joint-side torque log."""
    tx = excite.Transmission.from_ratios([10.0, -20.0, 15.0], {(2, 1): 15.0})
    gains = np.array([0.4, 0.25, 0.12])  # N m of the motor per unit of current
    friction = {"FV": [0.005, 0.002, 0.001], "FS": [0.02, 0.03, 0.01]}
    logs = [excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=friction,
                            gains=gains, transmission=tx, **extra)
            for extra in ({}, {"payload": PAYLOAD})]  # fmt: skip
    result = drive_gains(paper_robot, paper_base, *logs, payload_mass=2.0, payload_link="link3",
                         filter=NO_FILTER, transmission=tx)  # fmt: skip
    np.testing.assert_allclose(result.gains, gains, rtol=1e-6)
    joint = logs[0].to_torques(result.gains).to_joint_side(tx)
    plain = excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=friction,
                            transmission=tx).to_joint_side(tx)  # fmt: skip
    np.testing.assert_allclose(joint.torques, plain.torques, rtol=0,
                               atol=1e-5 * np.abs(plain.torques).max())  # fmt: skip
    with pytest.raises(excite.OptionError, match="offsets: expected 3"):
        drive_gains(paper_robot, paper_base, *logs, payload_mass=2.0, payload_link="link3",
                    transmission=tx, offsets=[0.0])  # fmt: skip

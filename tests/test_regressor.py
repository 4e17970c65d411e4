"""Pinocchio identities of the energy model (eq. 4-9)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import excite
from excite.model.regressor import energy_regressor_jacobians, torque_regressor

from conftest import random_states

ROBOTS = ["paper_robot", "ur5", "panda", "pendulum"]


def pinocchio_energy(robot: excite.Robot, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    out = []
    for config, velocity in zip(robot.configuration(q), qd, strict=True):
        kinetic = pin.computeKineticEnergy(robot.model, data, config, velocity)
        potential = pin.computePotentialEnergy(robot.model, data, config)
        out.append(kinetic + potential)
    return np.array(out)


@pytest.mark.parametrize("name", ROBOTS)
def test_regressor_times_parameters_is_pinocchio_energy(name, request):
    robot = request.getfixturevalue(name)
    q, qd = random_states(robot, 50, seed=1)
    h = excite.energy_regressor(robot, q, qd)
    assert h.shape == (50, 10 * robot.n)
    energy = pinocchio_energy(robot, q, qd)
    np.testing.assert_allclose(
        h @ robot.standard_parameters, energy, rtol=0, atol=1e-10 * np.abs(energy).max()
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_observation_matrix_times_base_values_is_energy_difference(name, request):
    robot = request.getfixturevalue(name)
    base = excite.base_parameters(robot)
    q, qd = random_states(robot, 31, seed=2)
    w = excite.observation_matrix(robot, base, q, qd)
    assert w.shape == (30, base.count)
    delta = np.diff(pinocchio_energy(robot, q, qd))
    np.testing.assert_allclose(
        w @ base.values(robot), delta, rtol=0, atol=1e-9 * np.abs(delta).max()
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_standard_columns_equal_base_columns_times_k_for_any_parameters(name, request):
    """W_std X = W (K X) for a random X: K captures every regrouping (eq. 5)."""
    robot = request.getfixturevalue(name)
    base = excite.base_parameters(robot)
    q, qd = random_states(robot, 41, seed=3)
    w_std = excite.observation_matrix(robot, None, q, qd)
    w = excite.observation_matrix(robot, base, q, qd)
    x = np.random.default_rng(4).normal(size=10 * robot.n)
    lhs = w_std @ x
    np.testing.assert_allclose(lhs, w @ base.project(x), rtol=0, atol=1e-9 * np.abs(lhs).max())


def test_single_point_gives_one_row(paper_robot):
    h = excite.energy_regressor(paper_robot, [0.1, 0.2, 0.3], [0.0, 1.0, -1.0])
    assert h.shape == (30,)
    stacked = excite.energy_regressor(paper_robot, [[0.1, 0.2, 0.3]], [[0.0, 1.0, -1.0]])
    np.testing.assert_array_equal(stacked[0], h)


def test_torque_regressor_times_parameters_is_rnea(ur5):
    q, qd = random_states(ur5, 5, seed=5)
    qdd = np.random.default_rng(6).normal(size=q.shape)
    rows = torque_regressor(ur5, q, qd, qdd)
    data = ur5.model.createData()
    tau = np.concatenate(
        [
            pin.rnea(ur5.model, data, c, v, a)
            for c, v, a in zip(ur5.configuration(q), qd, qdd, strict=True)
        ]
    )
    np.testing.assert_allclose(rows @ ur5.standard_parameters, tau, atol=1e-9 * np.abs(tau).max())


@pytest.mark.parametrize(
    ("q", "qd", "match"),
    [
        (np.zeros((4, 2)), np.zeros((4, 2)), r"q: expected shape \(3,\) or \(N, 3\)"),
        (np.zeros((4, 3)), np.zeros((5, 3)), "q and qd: shapes differ"),
        (
            [[0, 0, np.nan]],
            [[0, 0, 0]],
            "q: non-finite value nan at sample 0 \\(0-based\\), joint3",
        ),
        ("abc", [0, 0, 0], "q: expected numbers"),
    ],
)
def test_bad_points_raise_option_error(paper_robot, q, qd, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.energy_regressor(paper_robot, q, qd)


def test_observation_matrix_needs_two_points(paper_robot, paper_base):
    with pytest.raises(excite.OptionError, match="at least 2 points"):
        excite.observation_matrix(paper_robot, paper_base, [[0, 0, 0]], [[0, 0, 0]])


@pytest.mark.parametrize("name", ["paper_robot", "ur5", "pendulum"])
def test_jacobians_match_finite_differences(name, request):
    """∂h/∂q̇ (momentum regressor) and ∂h/∂q (gravity + kinetic differences)."""
    robot = request.getfixturevalue(name)
    q, qd = random_states(robot, 4, seed=9)
    h, dh_dq, dh_dqd = energy_regressor_jacobians(robot, q, qd)
    np.testing.assert_allclose(h, excite.energy_regressor(robot, q, qd), rtol=0, atol=1e-14)
    scale = np.abs(h).max()
    step = 1e-6
    for j in range(robot.n):
        e = np.zeros(robot.n)
        e[j] = step
        numeric_q = (
            excite.energy_regressor(robot, q + e, qd) - excite.energy_regressor(robot, q - e, qd)
        ) / (2 * step)
        numeric_qd = (
            excite.energy_regressor(robot, q, qd + e) - excite.energy_regressor(robot, q, qd - e)
        ) / (2 * step)
        np.testing.assert_allclose(dh_dq[:, j], numeric_q, rtol=0, atol=1e-7 * scale)
        np.testing.assert_allclose(dh_dqd[:, j], numeric_qd, rtol=0, atol=1e-7 * scale)
    _, partial, _ = energy_regressor_jacobians(robot, q, qd, free=[0])
    np.testing.assert_array_equal(partial[:, 1:], 0.0)
    np.testing.assert_allclose(partial[:, 0], dh_dq[:, 0], rtol=0, atol=1e-14 * scale)

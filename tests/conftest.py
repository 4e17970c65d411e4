"""Shared fixtures: small robots loaded once per session."""

from __future__ import annotations

import numpy as np
import pytest

import excite
from excite.model import _sampling

PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]


@pytest.fixture(scope="session")
def paper_robot() -> excite.Robot:
    """The robot of Table 1, shipped in robots/."""
    return excite.load_robot("gautier_khalil_3r")


@pytest.fixture(scope="session")
def paper_base(paper_robot) -> excite.BaseParameters:
    return excite.base_parameters(paper_robot)


@pytest.fixture(scope="session")
def ur5() -> excite.Robot:
    """example-robot-data's UR5 (acceleration limits given, so no warning)."""
    return excite.load_robot("ur5", qdd_max=10.0)


@pytest.fixture(scope="session")
def panda() -> excite.Robot:
    """example-robot-data's Panda with its two (mimic) fingers locked."""
    return excite.load_robot("panda", locked_joints=PANDA_FINGERS, qdd_max=10.0)


@pytest.fixture(scope="session")
def pendulum() -> excite.Robot:
    """A double pendulum with continuous joints (its URDF limits are zero placeholders)."""
    return excite.load_robot("double_pendulum_continuous", qd_max=3.0, qdd_max=10.0, tau_max=5.0)


@pytest.fixture(scope="session")
def paper_trajectory(paper_robot, paper_base) -> excite.Trajectory:
    """The paper robot's exciting trajectory, r = 30 (sections 4 and 5)."""
    return excite.exciting_trajectory(paper_robot, 30, base=paper_base, seed=0, model="energy")


@pytest.fixture(scope="session")
def ur5_trajectory(ur5) -> excite.Trajectory:
    """A UR5 exciting trajectory with r = b = 36 rows (small settings for speed), without
    collision constraints (its default rest pose, q = 0, is below the floor): the stages
    after section 4 are tested on it; designs that keep clear, in test_collision."""
    return excite.exciting_trajectory(
        ur5, 36, seed=0, maxiter=400, collisions=False, model="energy"
    )


def random_states(robot: excite.Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions within the limits and velocities within ±qd_max (the package's own
    sampler, excite.model._sampling)."""
    return _sampling.random_states(robot.limits, count, np.random.default_rng(seed))

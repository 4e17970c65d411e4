"""Base parameters: the paper's names and relations, determinism, and rank robustness."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import excite
from excite.model import paper
from excite.model.base import _KIND_GROUP, DEFAULT_TOLERANCE
from excite.model.regressor import torque_regressor
from excite.model.robot import robots_dir

from conftest import random_states


def test_paper_names(paper_base):
    assert paper_base.count == 15
    assert paper_base.names == paper.BASE_NAMES
    assert paper_base.rank == 15


@pytest.mark.parametrize("relation", [*paper.RELATIONS, "XY2 = XY2", "MY3 = MY3"])
def test_paper_relations(paper_base, relation):
    assert relation in paper_base.relations


def test_paper_unidentifiable(paper_base):
    assert set(paper_base.unidentifiable) == {
        "XX1",
        "XY1",
        "XZ1",
        "YY1",
        "YZ1",
        "MX1",
        "MY1",
        "MZ1",
        "M1",
        "MZ2",
        "M2",
    }


def test_regrouping_matrix_structure(paper_base):
    k = paper_base.matrix
    assert k.shape == (15, 30)
    np.testing.assert_array_equal(k[:, list(paper_base.indices)], np.eye(15))
    assert not k.flags.writeable


def test_paper_base_values_deviate_from_table_6_as_documented(paper_robot, paper_base):
    """The URDF is the closest consistent robot; robots/README.md documents by how much."""
    readme = (robots_dir() / "README.md").read_text()
    documented = float(re.search(r"\|\| / \|\|X\|\| = ([\d.]+)\.", readme).group(1))
    reference = np.array([paper_robot.reference_values[name] for name in paper_base.names])
    values = paper_base.values(paper_robot)
    deviation = np.linalg.norm(values - reference) / np.linalg.norm(reference)
    assert deviation == pytest.approx(documented, abs=5e-5)  # printed to 4 decimals
    assert (
        abs(reference[paper_base.names.index("XY3")]) > reference[paper_base.names.index("ZZ3")] / 2
    )  # why Table 6 cannot be matched: |XY3| > ZZ3/2 is no rigid body


@pytest.mark.parametrize("seed", [1, 2, 3, 17])
def test_deterministic_whatever_the_samples(paper_robot, paper_base, seed):
    other = excite.base_parameters(paper_robot, seed=seed, samples=400)
    assert other.names == paper_base.names
    assert other.indices == paper_base.indices
    np.testing.assert_allclose(other.matrix, paper_base.matrix, rtol=0, atol=1e-10)


def torque_rank(robot: excite.Robot, tolerance: float) -> int:
    """Rank of Pinocchio's stacked torque regressor, unit columns, the same tolerance."""
    q, qd = random_states(robot, 300, seed=11)
    qdd = np.random.default_rng(12).uniform(-3, 3, size=q.shape)
    rows = torque_regressor(robot, q, qd, qdd)
    norms = np.linalg.norm(rows, axis=0)
    group = np.tile(_KIND_GROUP, robot.n)
    reference = np.array([norms[group == g].max() for g in range(3)])
    active = norms > tolerance * reference[group]
    sigma = np.linalg.svd(rows[:, active] / norms[active], compute_uv=False)
    return int(np.count_nonzero(sigma > tolerance * sigma[0]))


@pytest.mark.parametrize(
    ("name", "locked", "expected"),
    [
        ("ur5", (), 36),
        ("ur10", (), 36),
        ("xarm7", (), 43),
        ("panda", ("panda_finger_joint1", "panda_finger_joint2"), 43),
        ("kinova", (), 36),  # rounded rpy: near-dependencies at 1.2e-8 and 7e-10
        ("talos_arm", (), 45),
    ],
)
def test_base_count_equals_torque_regressor_rank(name, locked, expected):
    robot = excite.load_robot(name, locked_joints=locked, qdd_max=10.0)
    base = excite.base_parameters(robot)
    assert base.count == base.rank == expected
    assert torque_rank(robot, DEFAULT_TOLERANCE) == expected


def test_rank_decision_is_robust_on_rounded_urdf():
    """kinova's near-dependencies sit around 1e-8: the default is far from them."""
    robot = excite.load_robot("kinova", qdd_max=10.0)
    base = excite.base_parameters(robot)
    sigma = base.singular_values / base.singular_values[0]
    assert sigma[base.count - 1] > 1e4 * DEFAULT_TOLERANCE  # genuine ones
    assert 1e-11 < sigma[base.count] < 1e-2 * DEFAULT_TOLERANCE  # rounding residue
    for seed in range(4):
        assert excite.base_parameters(robot, seed=seed).names == base.names
    with pytest.warns(excite.ExciteWarning, match="near-dependency lies at the tolerance"):
        excite.base_parameters(robot, tolerance=1e-8)


def test_continuous_joint_robot(pendulum):
    base = excite.base_parameters(pendulum)
    assert base.count == base.rank == torque_rank(pendulum, DEFAULT_TOLERANCE)


def test_table(paper_base):
    text = paper_base.table()
    assert text.splitlines()[0] == "15 base parameters (of 30 standard)"
    assert "ZZR1  ZZ1 + YY2 + YY3 + 0.4 MZ3 + 0.29 M3" in text


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tolerance": 0.0}, r"tolerance: expected a number in \(0, 1\)"),
        ({"tolerance": "small"}, "tolerance"),
        ({"samples": 5}, "samples: expected an integer >= 10n = 30"),
    ],
)
def test_bad_options(paper_robot, kwargs, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.base_parameters(paper_robot, **kwargs)


def test_project_checks_width(paper_base):
    with pytest.raises(excite.OptionError, match="expected 30 values"):
        paper_base.project(np.zeros(29))


def test_no_warning_on_clean_robots(paper_robot):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        excite.base_parameters(paper_robot)

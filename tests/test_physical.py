"""Physical consistency: the pseudo-inertia map against Pinocchio's, bodies, the SDP."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import excite
from excite.model.physical import (
    PSEUDO_TO_STANDARD,
    bodies,
    consistent_fit,
    inconsistent_link,
    pseudo_inertias,
)

ROBOTS = ["paper_robot", "ur5", "panda"]


@pytest.mark.parametrize("name", ROBOTS)
def test_pseudo_inertias_are_pinocchios(name, request):
    """Against pinocchio.PseudoInertia.FromInertia, an independent implementation."""
    robot = request.getfixturevalue(name)
    ours = pseudo_inertias(robot.standard_parameters)
    for j in range(robot.n):
        theirs = pin.PseudoInertia.FromInertia(robot.model.inertias[j + 1]).toMatrix()
        np.testing.assert_allclose(ours[j], theirs, rtol=0, atol=1e-12 * np.abs(theirs).max())


@pytest.mark.parametrize("order", ["C", "F"])
def test_pseudo_to_standard_inverts_the_map(ur5, order):
    x = ur5.standard_parameters.reshape(-1, 10)
    for link, pseudo in zip(x, pseudo_inertias(x.ravel()), strict=True):
        np.testing.assert_allclose(PSEUDO_TO_STANDARD @ pseudo.ravel(order=order), link,
                                   rtol=0, atol=1e-14)  # fmt: skip


def test_bodies_are_pinocchios_inertias(ur5):
    """Mass, centre of mass and inertia about it, as Pinocchio holds them."""
    for j, (mass, com, inertia) in enumerate(bodies(ur5.standard_parameters)):
        reference = ur5.model.inertias[j + 1]
        assert mass == pytest.approx(reference.mass, rel=1e-14)
        np.testing.assert_allclose(com, reference.lever, rtol=0, atol=1e-14)
        np.testing.assert_allclose(inertia, reference.inertia, rtol=0, atol=1e-14)


def test_inconsistent_links_are_named(paper_robot):
    x = paper_robot.standard_parameters.copy()
    assert inconsistent_link(x) is None
    x[10 + 5] = -1.0  # ZZ2 < 0: not a rigid body
    assert inconsistent_link(x) == 1
    x = paper_robot.standard_parameters.copy()
    x[20 + 9] = 0.0  # M3 = 0
    assert inconsistent_link(x) == 2


def test_consistent_fit_projects_table_6(paper_robot, paper_base):
    """Table 6 is no rigid body (|XY3| > ZZ3/2); its projection onto rigid bodies is."""
    target = np.array([paper_robot.reference_values[name] for name in paper_base.names])
    fit = consistent_fit(paper_base.matrix, target, paper_robot.n, ridge=1e-6, margin=1e-3)
    assert inconsistent_link(fit.standard) is None
    eigen = np.linalg.eigvalsh(pseudo_inertias(fit.standard))
    assert eigen.min() >= 1e-3 - 1e-6  # the margin holds
    achieved = paper_base.matrix @ fit.standard
    # the shipped URDF is this very fit (robots/make_gautier_khalil_3r.py)
    np.testing.assert_allclose(achieved, paper_base.values(paper_robot), rtol=1e-5, atol=1e-6)
    gap = np.linalg.norm(achieved - target)
    assert fit.objective == pytest.approx(gap**2 + 1e-6 * fit.standard @ fit.standard, rel=1e-5)


def test_write_urdf_refuses_inconsistent_links(tmp_path, paper_robot):
    x = paper_robot.standard_parameters.copy()
    x[10 + 5] = -1.0
    with pytest.raises(excite.OptionError, match="joint 'joint2': the inertia about the centre"):
        excite.write_urdf(paper_robot, x, tmp_path / "bad.urdf")

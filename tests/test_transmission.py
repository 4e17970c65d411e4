"""Transmissions (excite.identification.transmission): motor-side logs, coupled motors."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings

import numpy as np
import pytest

import excite
from excite.identification.dynamic import TorqueFilter
from excite.identification.estimates import armature

#: Motor 3 of the paper robot coupled to joint 2 as the TX40's motor 6 is to joint 5;
#: motor 2 reversed.
RATIOS, COUPLING = [10.0, -20.0, 15.0], {(2, 1): 15.0}
#: Motor-side terms: viscous, Coulomb, offset (N m of the motor) and rotor inertias.
MOTOR_TERMS = {"FV": [0.05, 0.02, 0.01], "FS": [0.02, 0.03, 0.01], "FO": [0.03, -0.07, 0.025],
               "IA": [5e-4, 3e-4, 2e-4]}  # fmt: skip
ALL_TERMS = ("viscous", "coulomb", "offset")
EXACT = TorqueFilter(cutoff=math.inf, derivative=0.005)
#: The simulated robot's Coulomb friction is sign(u): fitted with the same model.
SIGN = {"filter": EXACT, "coulomb_share": 0, "physical": False}


@pytest.fixture(scope="module")
def coupled() -> excite.Transmission:
    return excite.Transmission.from_ratios(RATIOS, COUPLING)


@pytest.fixture(scope="module")
def paper_log(paper_robot, paper_trajectory) -> excite.Measurements:
    return excite.simulate(paper_robot, paper_trajectory, rate=200.0)


def test_the_matrix_of_ratios_and_couplings(coupled):
    assert coupled.matrix.tolist() == [[10.0, 0.0, 0.0], [0.0, -20.0, 0.0], [0.0, 15.0, 15.0]]
    assert coupled.coupled == (2,)
    assert not coupled.matrix.flags.writeable


def test_the_two_sides_balance_power(coupled):
    """q = R⁻¹ (R q), τ = Rᵀ (R⁻ᵀ τ), and τᵀ q̇ = τ_motorᵀ q̇_motor on every sample."""
    rng = np.random.default_rng(0)
    q, qd, tau = rng.normal(size=(3, 50, 3))
    np.testing.assert_allclose(coupled.joint_positions(coupled.motor_positions(q)), q,
                               rtol=0, atol=1e-13)  # fmt: skip
    np.testing.assert_allclose(coupled.joint_torques(coupled.motor_torques(tau)), tau,
                               rtol=0, atol=1e-13)  # fmt: skip
    power = np.sum(tau * qd, axis=1)
    motor = np.sum(coupled.motor_torques(tau) * coupled.motor_positions(qd), axis=1)
    np.testing.assert_allclose(motor, power, rtol=1e-12, atol=1e-12)
    ia = np.array(MOTOR_TERMS["IA"])
    reflected = coupled.reflected_inertia(ia)
    np.testing.assert_allclose(reflected, coupled.matrix.T @ np.diag(ia) @ coupled.matrix)
    assert reflected[1, 2] == pytest.approx(15.0 * 15.0 * ia[2])


@pytest.mark.parametrize(
    ("matrix", "match"),
    [
        ([[1.0, 2.0], [2.0, 4.0]], "singular"),
        ([[1.0, 0.0], [0.0, 0.0]], r"row 1 \(motor 2\) is zero"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "square"),
        ([[1.0, np.nan], [0.0, 1.0]], r"entry \[0, 1\]"),
        ("gears", "array of numbers"),
    ],
)
def test_a_bad_matrix_is_refused(matrix, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.Transmission(matrix)


@pytest.mark.parametrize(
    ("ratios", "coupling", "match"),
    [
        ([10.0, 0.0], None, "joint 2's ratio"),
        ([10.0, 20.0], {(1, 1): 3.0}, "not an off-diagonal"),
        ([10.0, 20.0], {(2, 0): 3.0}, "not an off-diagonal"),
        ([10.0, 20.0], {"wrist": 3.0}, "pairs of 0-based"),
        ([10.0, 20.0], {(1, 0): "a"}, "pairs of 0-based integer indices and numbers"),
        ([10.0, 20.0], {(1, 0.7): 3.0}, "pairs of 0-based integer indices"),
        ([10.0, 20.0], [[1, 0, 3.0]], r"expected \{\(motor, joint\): value\}"),
        ([[10.0]], None, "one ratio per joint"),
    ],
)
def test_bad_ratios_or_couplings_are_refused(ratios, coupling, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.Transmission.from_ratios(ratios, coupling)


def test_a_transmission_file_round_trips(tmp_path, coupled):
    path = tmp_path / "tx.json"
    path.write_text(json.dumps(coupled.to_dict()))
    assert excite.Transmission.from_json(path).matrix.tolist() == coupled.matrix.tolist()
    path.write_text(json.dumps({"ratios": RATIOS, "coupling": [[2, 1, 15.0]]}))
    assert excite.Transmission.from_json(path).matrix.tolist() == coupled.matrix.tolist()
    path.write_text(json.dumps({"ratios": [1.0, 2.0], "coupling": [[1, 1, 2.0]]}))
    with pytest.raises(excite.OptionError, match=r"tx.json: coupling"):
        excite.Transmission.from_json(path)
    path.write_text("{")
    with pytest.raises(excite.OptionError, match="cannot read the transmission"):
        excite.Transmission.from_json(path)


def _truth(base, robot, ident) -> np.ndarray:
    """The identifiable combinations: β with the regrouped rotor inertias (a motor whose
    kinetic energy moves as a link's ZZ: ½ Ia_m (R q̇)_m²), then the motor terms."""
    beta = base.values(robot).copy()
    for name, into in ident.regrouped.items():
        for parameter, c in into.items():
            beta[base.names.index(parameter)] += c * MOTOR_TERMS["IA"][int(name[3:]) - 1]
    extra = [MOTOR_TERMS[name[:2]][int(name[3:]) - 1] for name in ident.names[base.count :]]
    return np.concatenate([beta, extra])


@pytest.mark.parametrize(("model", "rate"), [("energy", 4000.0), ("dynamic", 1000.0)])
def test_a_motor_side_log_gives_the_motor_terms_back(paper_robot, paper_base, paper_trajectory,
                                                     coupled, model, rate):  # fmt: skip
    """Noise-free, simulated on the motor side and brought to the joint side: every
    identifiable combination to 1e-6 of the largest, with the coupled motor's own terms
    (IAm3 regroups with ZZ3: motor 3 turns at 15 (q̇2 + q̇3) = 15 ω3·z3)."""
    log = excite.simulate(paper_robot, paper_trajectory, rate=rate, friction=MOTOR_TERMS,
                          transmission=coupled)  # fmt: skip
    joint = log.to_joint_side(coupled)
    moving = joint.t <= paper_trajectory.duration
    np.testing.assert_allclose(joint.q[moving], paper_trajectory.sample(joint.t[moving])[0],
                               atol=1e-12)  # fmt: skip
    windows = paper_trajectory if model == "energy" else None
    ident = excite.identify(paper_robot, paper_base, joint, windows, model=model,
                            friction=ALL_TERMS, armature=True, transmission=coupled,
                            **SIGN)  # fmt: skip
    assert ident.names[paper_base.count :] == tuple(
        f"{p}m{m}" for p in ("FV", "FS", "FO") for m in (1, 2, 3)
    )
    assert ident.regrouped == {"IAm1": {"ZZR1": 100.0}, "IAm2": {"ZZR2": 400.0},
                               "IAm3": {"ZZ3": 225.0}}  # fmt: skip
    truth = _truth(paper_base, paper_robot, ident)
    assert np.max(np.abs(ident.estimate - truth)) < 1e-6 * np.max(np.abs(truth))
    # the same log read with the joints' own terms cannot hold the coupled motor's (the
    # misfit may drive a joint's IA below zero, which identify announces)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", excite.ExciteWarning)
        plain = excite.identify(paper_robot, paper_base, joint, windows, model=model,
                                friction=ALL_TERMS, armature=True, **SIGN)  # fmt: skip
    assert plain.residual > 1e3 * max(ident.residual, 1e-9)
    # and the fit predicts the log it came from through the same terms (all but the
    # samples where a velocity changes sign between two samples: Coulomb's step)
    assert ident.residuals(joint).overall < 1e-4


def test_motor_currents_go_through_the_drive_gains_first(paper_robot, paper_trajectory, coupled):
    gains = [2.0, 3.0, 4.0]
    log = excite.simulate(paper_robot, paper_trajectory, rate=500.0, gains=gains,
                          transmission=coupled)  # fmt: skip
    with pytest.raises(excite.DataError, match=r"to_torques\(gains\)"):
        log.to_joint_side(coupled)
    joint = log.to_torques(gains).to_joint_side(coupled)
    plain = excite.simulate(paper_robot, paper_trajectory, rate=500.0)
    np.testing.assert_allclose(joint.torques, plain.torques, rtol=0,
                               atol=1e-10 * np.abs(plain.torques).max())  # fmt: skip


def test_offsets_shift_the_joint_angles(paper_robot, paper_trajectory, coupled):
    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0, transmission=coupled)
    shifted = log.to_joint_side(coupled, offsets=[0.0, -math.pi / 2, math.pi / 2])
    offsets = np.tile([0.0, -math.pi / 2, math.pi / 2], (log.samples, 1))
    np.testing.assert_allclose(shifted.q - log.to_joint_side(coupled).q, offsets)
    with pytest.raises(excite.OptionError, match="offsets: expected 3"):
        log.to_joint_side(coupled, offsets=[0.0, 1.0])
    with pytest.raises(excite.OptionError, match="2 motors for the log's 3 joints"):
        log.to_joint_side(excite.Transmission.from_ratios([1.0, 2.0]))
    with pytest.raises(excite.OptionError, match=r"expected an excite\.Transmission"):
        log.to_joint_side(np.eye(3))  # type: ignore[arg-type]


def test_identify_refuses_a_transmission_of_another_size(paper_robot, paper_base, paper_log):
    with pytest.raises(excite.OptionError, match="2 motors for gautier_khalil_3r's 3 joints"):
        excite.identify(paper_robot, paper_base, paper_log, friction=True,
                        transmission=excite.Transmission.from_ratios([1.0, 2.0]))  # fmt: skip


def test_the_estimate_records_its_transmission(tmp_path, paper_robot, paper_base,
                                               paper_trajectory, coupled):  # fmt: skip
    """The JSON keeps the matrix and names the terms' motors; the [armature] table holds
    the diagonal of Rᵀ diag(Ia) R and announces the coupled motor's off-diagonal term."""
    log = excite.simulate(paper_robot, paper_trajectory, rate=1000.0, friction=MOTOR_TERMS,
                          transmission=coupled).to_joint_side(coupled)  # fmt: skip
    ident = excite.identify(paper_robot, paper_base, log, friction=True, transmission=coupled,
                            **SIGN)  # fmt: skip
    document = json.loads(ident.to_json(tmp_path / "e.json").read_text())
    assert document["transmission"] == coupled.to_dict()
    # the terms act on the motors' axes: the matrix, and no Coulomb terms to scale
    np.testing.assert_array_equal(ident.axes.matrix, coupled.matrix)
    assert ident.axes.coulomb is None
    assert document["terms"][:3] == [["viscous", "motor 1"], ["viscous", "motor 2"],
                                     ["viscous", "motor 3"]]  # fmt: skip
    # on the paper robot every IAm regroups (test above): an identification that holds
    # motor 3's rotor inertia on its own, as a robot whose wrist does not regroup would
    b = paper_base.count
    held = dataclasses.replace(ident, terms=(("armature", 2),), names=(*paper_base.names, "IAm3"),
                               estimate=np.r_[ident.estimate[:b], 2e-4])  # fmt: skip
    with pytest.warns(excite.ExciteWarning, match=r"off-diagonal terms \[joint2, joint3\]"):
        table = armature(held)
    names = paper_robot.joint_names
    assert table == pytest.approx({names[1]: 225.0 * 2e-4, names[2]: 225.0 * 2e-4})


def test_a_log_without_a_time_column(tmp_path, paper_log):
    """rate= gives the clock t = k / rate; a time column as well is refused."""
    path = tmp_path / "motor.csv"
    lines = ["a,b,c,x,y,z"] + [
        ",".join(repr(float(v)) for v in np.r_[q, tau])
        for q, tau in zip(paper_log.q[:40], paper_log.torques[:40], strict=True)
    ]
    path.write_text("\n".join(lines) + "\n")
    log = excite.Measurements.from_csv(
        path, columns={"q": ["a", "b", "c"], "tau": ["x", "y", "z"]}, rate=5000.0
    )
    np.testing.assert_allclose(log.t, np.arange(40) / 5000.0)
    np.testing.assert_array_equal(log.q, paper_log.q[:40])
    with pytest.raises(excite.OptionError, match=r"rate: given with columns\['t'\]"):
        excite.Measurements.from_csv(path, columns={"t": "a", "q": ["b"], "tau": ["x"]},
                                     rate=5000.0)  # fmt: skip
    own = tmp_path / "own.csv"
    paper_log.to_csv(own)
    with pytest.raises(excite.OptionError, match="has a 't' column"):
        excite.Measurements.from_csv(own, rate=1000.0)
    with pytest.raises(excite.OptionError, match="rate: expected a positive"):
        excite.Measurements.from_csv(path, columns={"q": ["a"], "tau": ["x"]}, rate=0.0)


def test_a_motor_side_log_given_as_joint_side_is_announced(paper_robot, paper_base,
                                                            paper_trajectory, coupled):  # fmt: skip
    """Motor angles 10-20 times the joints' lie ranges away from the joints' limits."""
    motor = excite.simulate(paper_robot, paper_trajectory, rate=200.0, transmission=coupled)
    with pytest.warns(excite.ExciteWarning, match=r"a motor-side log\? convert it"):
        excite.identify(paper_robot, paper_base, motor)
    with warnings.catch_warnings():
        warnings.simplefilter("error", excite.ExciteWarning)
        excite.identify(paper_robot, paper_base, motor.to_joint_side(coupled))


def test_review_cases_are_clear_errors(paper_robot, paper_base, paper_trajectory, coupled):
    """A log of another width with a transmission (the width is named, not numpy's
    matmul), offsets that are no numbers, gains' offsets without a transmission."""
    from excite.identification.gains import drive_gains

    log = excite.simulate(paper_robot, paper_trajectory, rate=200.0)
    narrow = excite.Measurements(log.t, log.q[:, :2], log.qd[:, :2], log.torques[:, :2])
    with pytest.raises(excite.DataError, match="the log has 2 joints, the robot 3"):
        excite.identify(paper_robot, paper_base, narrow, transmission=coupled)
    with pytest.raises(excite.OptionError, match="offsets: expected 3 finite"):
        log.to_joint_side(coupled, offsets=["a", "b", "c"])
    with pytest.raises(excite.OptionError, match="offsets: the encoders' zeros"):
        drive_gains(paper_robot, paper_base, log, log, payload_mass=1.0, payload_link="link3",
                    offsets=[0.0, 0.0, 0.0])  # fmt: skip


def test_a_regrouped_rotor_inertia_keeps_a_rigid_robot_consistent(paper_robot, paper_base,
                                                                   paper_trajectory):  # fmt: skip
    """Rotor inertias inside ZZR1, ZZR2 (regrouped): the unconstrained estimate is still
    that of rigid bodies plus rotors, so ``consistent`` holds."""
    log = excite.simulate(paper_robot, paper_trajectory, rate=1000.0,
                          friction={"IA": [0.05, 0.08, 0.02]})  # fmt: skip
    ident = excite.identify(paper_robot, paper_base, log, filter=EXACT)
    assert set(ident.regrouped) == {"IA1", "IA2"}
    assert ident.consistent

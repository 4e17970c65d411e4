"""Section 6.3 and beyond: the energy theorem, identification, friction, physical fit."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import excite
from excite.benchmarks.studies import random_points
from excite.identification import energy_observations
from excite.identification.identification import RIGID_FIT
from excite.model.physical import pseudo_inertias

FRICTION = {"FV": [0.5, 0.8, 0.3], "FS": [0.2, 0.4, 0.1]}


@pytest.fixture(scope="module")
def paper_log(paper_robot, paper_trajectory):
    return excite.simulate(paper_robot, paper_trajectory)


def relative_error(estimate, truth):
    return np.linalg.norm(np.asarray(estimate) - truth) / np.linalg.norm(truth)


def test_energy_theorem(paper_robot, paper_base, paper_trajectory, paper_log):
    """∫ τᵀ q̇ over each window equals ΔH from Pinocchio (eq. 1-3)."""
    _, y = energy_observations(paper_robot, paper_base, paper_log, paper_trajectory)
    data = paper_robot.model.createData()
    energies = []
    for t in paper_trajectory.times:
        q, qd, _ = paper_trajectory.sample(t)
        config = paper_robot.configuration(q)
        energies.append(
            pin.computeKineticEnergy(paper_robot.model, data, config, qd)
            + pin.computePotentialEnergy(paper_robot.model, data, config)
        )
    np.testing.assert_allclose(y, np.diff(energies), rtol=0, atol=1e-8 * np.abs(y).max())


def test_noise_free_recovery_paper_robot(paper_robot, paper_base, paper_trajectory, paper_log):
    ident = excite.identify(
        paper_robot, paper_base, paper_log, paper_trajectory, model="energy", **RIGID_FIT
    )
    assert ident.names == paper_base.names
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-6
    # the states at the bounds are interpolated across the points, where the quintics'
    # jerk jumps: 4.1e-7 (1e-9 when extrapolated from one side, at 2x the noise)
    assert ident.residual < 1e-6
    assert ident.W.shape == (paper_trajectory.segments, 15)
    assert ident.cond == pytest.approx(excite.condition_number(ident.W))


def test_noise_free_recovery_ur5(ur5, ur5_trajectory):
    base = excite.base_parameters(ur5)
    log = excite.simulate(ur5, ur5_trajectory)
    ident = excite.identify(ur5, base, log, ur5_trajectory, model="energy", **RIGID_FIT)
    assert relative_error(ident.estimate, base.values(ur5)) < 1e-6


def test_csv_round_trip(tmp_path, paper_robot, paper_base, paper_trajectory, paper_log):
    log = excite.Measurements.from_csv(paper_log.to_csv(tmp_path / "log.csv"))
    assert not log.qd_estimated
    np.testing.assert_array_equal(log.tau, paper_log.tau)
    ident = excite.identify(
        paper_robot, paper_base, log, paper_trajectory, model="energy", **RIGID_FIT
    )
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-6


def test_without_velocity_columns(tmp_path, paper_robot, paper_base, paper_trajectory, paper_log):
    """q̇ estimated by Savitzky-Golay (order 4, 11 ms): documented tolerance 1e-5."""
    path = paper_log.to_csv(tmp_path / "log.csv", velocities=False)
    assert "qd1" not in path.read_text().splitlines()[0]
    log = excite.Measurements.from_csv(path)
    assert log.qd_estimated
    ident = excite.identify(
        paper_robot, paper_base, log, paper_trajectory, model="energy", **RIGID_FIT
    )
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-5


def test_shifted_log_clock(paper_robot, paper_base, paper_trajectory, paper_log):
    """A real log starts at its own time: windows are shifted into its clock."""
    late = excite.Measurements(paper_log.t + 12.5, paper_log.q, paper_log.qd, paper_log.tau)
    ident = excite.identify(paper_robot, paper_base, late, paper_trajectory, shift=12.5,
                            model="energy", **RIGID_FIT)  # fmt: skip
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-6
    with pytest.raises(excite.DataError, match="outside the log"):
        excite.identify(paper_robot, paper_base, late, paper_trajectory, model="energy")


def test_friction_recovered(paper_robot, paper_base, paper_trajectory):
    log = excite.simulate(paper_robot, paper_trajectory, friction=FRICTION)
    # the simulated robot's Coulomb friction is sign(q̇): fitted with the same model
    ident = excite.identify(paper_robot, paper_base, log, paper_trajectory, friction=True,
                            armature=False, physical=False, model="energy",
                            coulomb_share=0)  # fmt: skip
    assert ident.names[15:] == ("FV1", "FV2", "FV3", "FS1", "FS2", "FS3")
    truth = np.concatenate([paper_base.values(paper_robot), FRICTION["FV"], FRICTION["FS"]])
    # the bound states are interpolated across the jerk's jumps: a bias of some 1e-6 of
    # ‖truth‖ per parameter, whose share of a small one depends on the design (FS3 off by
    # 2e-5 of its 0.1 with other BLAS kernels), so each is held to 1e-5 of ‖truth‖
    np.testing.assert_allclose(ident.estimate, truth, rtol=0, atol=1e-5 * np.linalg.norm(truth))
    plain = excite.identify(paper_robot, paper_base, log, paper_trajectory, model="energy",
                            **RIGID_FIT)  # fmt: skip
    assert plain.residual > 1e3 * ident.residual  # friction ignored shows in the residual


def test_dynamic_model(paper_robot, paper_base, paper_log):
    """Filtered and decimated torque rows (documented tolerance 1e-5 noise-free)."""
    ident = excite.identify(paper_robot, paper_base, paper_log, model="dynamic", **RIGID_FIT)
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-5
    prediction = ident.predict(paper_log)
    assert prediction.residual < 1e-4


def test_a_jittery_clock_does_not_reach_the_acceleration(paper_robot, paper_base, paper_log):
    """Stamps jittered by up to 30 % of a step about the true sample times (as a real
    log's clock, e.g. the Panda's): the central differences on that clock are noise the
    second pass of the low-pass removes (measured: residual 1.7 %, 9.1 % without it)."""
    rng = np.random.default_rng(0)
    step = float(np.mean(np.diff(paper_log.t)))
    stamps = paper_log.t + rng.uniform(-0.3, 0.3, paper_log.samples) * step
    jittery = excite.Measurements(stamps, paper_log.q, paper_log.qd, paper_log.tau)
    ident = excite.identify(paper_robot, paper_base, jittery, model="dynamic", **RIGID_FIT)
    assert ident.residuals(jittery).overall < 0.03
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 0.11


def test_validation_on_another_trajectory(paper_robot, paper_base, paper_trajectory, paper_log):
    ident = excite.identify(
        paper_robot, paper_base, paper_log, paper_trajectory, model="energy", **RIGID_FIT
    )
    other = excite.exciting_trajectory(paper_robot, 20, base=paper_base, seed=5, model="energy")
    log = excite.simulate(paper_robot, other)
    prediction = ident.predict(log, other)
    assert prediction.predicted.shape == prediction.measured.shape == (other.segments,)
    assert prediction.residual < 1e-6  # bound states interpolated across the jerk's jumps
    wrong = excite.identify(
        paper_robot,
        paper_base,
        log.with_noise(tau=0.05, relative=True, seed=1),
        other,
        model="energy",
        **RIGID_FIT,
    )
    assert wrong.predict(paper_log, paper_trajectory).residual > 1e-4


def test_torque_noise_and_sigma(paper_robot, paper_base, paper_trajectory, paper_log):
    """Estimates under torque noise stay within a few σ_X of the truth (section 6.3)."""
    noisy = paper_log.with_noise(tau=0.01, relative=True, seed=2)
    ident = excite.identify(
        paper_robot, paper_base, noisy, paper_trajectory, model="energy", **RIGID_FIT
    )
    error = ident.estimate - paper_base.values(paper_robot)
    assert np.all(np.abs(error) < 5 * ident.std)
    assert np.all(ident.std > 0)


def test_optimised_beats_random_under_noise(paper_robot, paper_base, paper_trajectory):
    """Table 6 against Table 7: same r, the optimised W's error is far smaller."""
    randoms = [random_points(paper_robot, 30, np.random.default_rng(s)) for s in range(3)]
    ratios = []
    for seed in range(4):
        study = excite.noise_study(
            paper_robot, paper_base, [paper_trajectory, *randoms], k=(0.01,), seed=seed
        )
        optimised = study.cases[0].on_y[0, 2]
        random = np.mean([case.on_y[0, 2] for case in study.cases[1:]])
        ratios.append(optimised / random)
    assert np.mean(ratios) < 0.5


def test_physical_estimate_is_consistent(paper_robot, paper_base, paper_trajectory, paper_log):
    noisy = paper_log.with_noise(tau=0.02, relative=True, seed=3)
    rigid = {**RIGID_FIT, "physical": True}
    ident = excite.identify(paper_robot, paper_base, noisy, paper_trajectory, model="energy",
                            **rigid)  # fmt: skip
    eigen = np.linalg.eigvalsh(pseudo_inertias(ident.standard))
    assert eigen.min() >= -1e-9 * np.abs(eigen).max()
    np.testing.assert_allclose(ident.estimate, paper_base.project(ident.standard), atol=1e-12)
    assert ident.unconstrained is not None and isinstance(ident.consistent, bool)
    clean = excite.identify(paper_robot, paper_base, paper_log, paper_trajectory,
                            model="energy", **rigid)  # fmt: skip
    assert clean.consistent  # the URDF's own inertials are rigid bodies
    assert relative_error(clean.estimate, paper_base.values(paper_robot)) < 1e-3


def test_the_defaults_on_a_noise_free_log(paper_robot, paper_base, paper_trajectory, paper_log):
    """The dynamic model's defaults on a log without friction: viscous, Coulomb and offset
    terms per joint and the rotor inertia that does not regroup (IA3; IA1 and IA2 move
    with ZZR1 and ZZR2), all estimated near zero; β back to 1e-4 (4e-5 measured: the
    semidefinite program's solver tolerance, against 1e-6 for the plain fit); rigid
    bodies. The energy model's defaults are 0.2's: its windows are too few for the terms."""
    ident = excite.identify(paper_robot, paper_base, paper_log)
    assert ident.model == "dynamic"
    terms = (*(f"{p}{j}" for p in ("FV", "FS", "FO") for j in (1, 2, 3)), "IA3")
    assert ident.names == (*paper_base.names, *terms)
    assert ident.regrouped == {"IA1": {"ZZR1": 1.0}, "IA2": {"ZZR2": 1.0}}
    assert relative_error(ident.estimate[:15], paper_base.values(paper_robot)) < 1e-4
    scale = np.abs(paper_log.torques).max()
    assert np.all(np.abs(ident.estimate[15:24]) < 1e-4 * scale)
    assert ident.standard is not None
    eigen = np.linalg.eigvalsh(pseudo_inertias(ident.standard))
    assert eigen.min() >= -1e-9 * np.abs(eigen).max()
    energy = excite.identify(paper_robot, paper_base, paper_log, paper_trajectory, model="energy")
    plain = excite.identify(paper_robot, paper_base, paper_log, paper_trajectory, model="energy",
                            **RIGID_FIT)  # fmt: skip
    assert energy.names == paper_base.names and energy.standard is None
    np.testing.assert_array_equal(energy.estimate, plain.estimate)


def test_write_urdf_round_trip(tmp_path, paper_robot, ur5):
    x = paper_robot.standard_parameters * 1.1
    path = excite.write_urdf(paper_robot, x, tmp_path / "identified.urdf")
    again = excite.load_robot(path, qdd_max=5.0)
    np.testing.assert_allclose(again.standard_parameters, x, rtol=1e-12, atol=1e-14)
    y = ur5.standard_parameters * 0.9
    again = excite.load_robot(excite.write_urdf(ur5, y, tmp_path / "ur5.urdf"), qdd_max=10.0)
    np.testing.assert_allclose(again.standard_parameters, y, rtol=1e-12, atol=1e-14)
    bad = x.copy()
    bad[9] = -1.0
    with pytest.raises(excite.OptionError, match=r"mass -1\.0 <= 0"):
        excite.write_urdf(paper_robot, bad, tmp_path / "bad.urdf")
    with pytest.raises(excite.OptionError, match="expected 30 finite values"):
        excite.write_urdf(paper_robot, x[:5], tmp_path / "bad.urdf")


@pytest.mark.parametrize(
    ("windows", "match"),
    [
        ([0.0], "at least 2 increasing times"),
        ([0.0, 2.0, 1.0], "not increasing at window 1"),
        ([0.0, 1e6], "outside the log"),
        ([0.0, 0.002], "holds 1 samples; it needs at least 4"),
    ],
)
def test_bad_windows(paper_robot, paper_base, paper_log, windows, match):
    with pytest.raises(excite.DataError, match=match):
        excite.identify(paper_robot, paper_base, paper_log, windows, model="energy")


def test_bad_options(paper_robot, paper_base, paper_log, paper_trajectory):
    with pytest.raises(excite.OptionError, match="model: unknown 'kalman'"):
        excite.identify(paper_robot, paper_base, paper_log, [0, 1], model="kalman")
    with pytest.raises(excite.OptionError, match="the energy model needs the window"):
        excite.identify(paper_robot, paper_base, paper_log, model="energy")
    with pytest.raises(excite.OptionError, match="windows: given without model; the default"):
        excite.identify(paper_robot, paper_base, paper_log, paper_trajectory)
    with pytest.raises(excite.OptionError, match="friction: expected a mapping"):
        excite.simulate(paper_robot, paper_trajectory, friction={"FC": 1})


def test_log_of_another_robot(ur5, paper_base, paper_log):
    with pytest.raises(excite.DataError, match="the log has 3 joints, the robot 6"):
        excite.identify(ur5, paper_base, paper_log, [0.0, 1.0], model="energy")


def test_noise_study_sigma_uses_the_known_noise_at_r_equal_b(paper_robot, paper_base):
    """Tables 11-12 (r = b = 15) report σ_X: from σ_ρ = k/4 max|Y|, not a residual."""
    points = random_points(paper_robot, 15, np.random.default_rng(0))
    study = excite.noise_study(paper_robot, paper_base, [points], k=(0.01,), parameter_k=0.001)
    w = excite.observation_matrix(paper_robot, paper_base, *points)
    y = w @ study.reference
    expected = 0.001 / 4 * np.abs(y).max() * np.sqrt(np.diag(np.linalg.inv(w.T @ w)))
    np.testing.assert_allclose(study.cases[0].parameters[:, 4], expected, rtol=1e-8)
    assert "optimised" not in study.format() and "W1: r = 15" in study.format()


def test_noise_study_on_a_robot_without_reference_values(ur5, ur5_trajectory):
    """X = the URDF's base values, 19 of which are exactly zero on a UR5: their relative
    errors are NaN, said so in the table, and nothing divides by zero."""
    import warnings

    base = excite.base_parameters(ur5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from a division by zero
        study = excite.noise_study(ur5, base, [ur5_trajectory], k=(0.01,), parameter_k=0.01)
    x = base.values(ur5)
    np.testing.assert_array_equal(study.reference, x)
    negligible = np.abs(x) <= 1e-9 * np.abs(x).max()
    assert np.count_nonzero(negligible) == 19
    np.testing.assert_array_equal(study.negligible, negligible)
    table = study.cases[0].parameters
    assert np.isnan(table[negligible, 3]).all()
    kept = ~negligible
    np.testing.assert_allclose(table[kept, 3], (x[kept] - table[kept, 1]) / x[kept], rtol=1e-12)
    assert np.isfinite(table[:, [0, 1, 2, 4]]).all()
    text = study.format()
    assert "n/a: 19 of 36 parameters have |X| below 1e-09 max|X|" in text


def test_noise_study_on_an_executor_is_the_serial_one(paper_robot, paper_base, paper_trajectory):
    import concurrent.futures

    randoms = [random_points(paper_robot, 30, np.random.default_rng(s)) for s in range(2)]
    items = [paper_trajectory, *randoms]
    serial = excite.noise_study(paper_robot, paper_base, items, k=(0.01, 0.1), seed=3)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        parallel = excite.noise_study(paper_robot, paper_base, items, k=(0.01, 0.1), seed=3,
                                      executor=pool)  # fmt: skip
    for a, b in zip(serial.cases, parallel.cases, strict=True):
        assert a.label == b.label
        for name in ("on_y", "on_w", "on_both", "parameters"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    with pytest.raises(excite.OptionError, match="executor: expected"):
        excite.noise_study(paper_robot, paper_base, items, executor="pool")


def test_windows_of_a_given_length(paper_robot, paper_base, paper_trajectory, paper_log):
    """A window length builds the windows from the log's own clock; any windows that
    cover the log identify the parameters of a noise-free log."""
    ident = excite.identify(paper_robot, paper_base, paper_log, 0.5, model="energy", **RIGID_FIT)
    span = paper_log.t[-1] - paper_log.t[0]
    assert ident.W.shape[0] == int(np.floor(span / 0.5))
    # bounds between the points: no jerk jump inside the interpolation but on the way
    assert relative_error(ident.estimate, paper_base.values(paper_robot)) < 1e-5
    for bad in (0.0, -1.0, float("nan"), span):
        with pytest.raises(excite.OptionError, match="window length") as error:
            excite.identify(paper_robot, paper_base, paper_log, bad, model="energy", **RIGID_FIT)
        assert error.value.argument == "windows"


def test_automatic_windows(paper_robot, paper_base, paper_log):
    """windows="auto": four rows per unknown, from the log alone."""
    ident = excite.identify(paper_robot, paper_base, paper_log, "auto", friction=True,
                            armature=False, physical=False, model="energy")  # fmt: skip
    unknowns = paper_base.count + 2 * paper_robot.n
    assert 4 * unknowns - 1 <= ident.W.shape[0] <= 4 * unknowns
    assert relative_error(ident.estimate[:15], paper_base.values(paper_robot)) < 1e-5
    with pytest.raises(excite.OptionError, match="'auto'"):
        excite.identify(paper_robot, paper_base, paper_log, "every second", model="energy")

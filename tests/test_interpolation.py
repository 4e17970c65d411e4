"""Section 5: time-optimal quintic segments, the Trajectory, and the retry loop."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import excite
from excite.experiment.interpolation import orient_velocities, rest_position
from excite.identification.identification import RIGID_FIT
from excite.motion.quintic import coefficients, segment_durations

DENSE = 4001  # samples per segment for the dense checks


def dense_times(traj: excite.Trajectory) -> np.ndarray:
    return np.unique(
        np.concatenate(
            [np.linspace(a, b, DENSE) for a, b in zip(traj.times[:-1], traj.times[1:], strict=True)]
        )
    )


def segment_peaks(traj: excite.Trajectory, limits: excite.Limits) -> np.ndarray:
    """Per segment: the largest dense-sampled ratio to a velocity or acceleration limit."""
    out = []
    for a, b in zip(traj.times[:-1], traj.times[1:], strict=True):
        _, qd, qdd = traj.sample(np.linspace(a, b, 20001))
        out.append(max((np.abs(qd) / limits.qd_max).max(), (np.abs(qdd) / limits.qdd_max).max()))
    return np.array(out)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,  # the same examples on every run and platform (CI is reproducible)
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(
    seed=st.integers(0, 2**32 - 1),
    points=st.integers(1, 6),
    speed=st.floats(0.2, 5.0),
    accel=st.floats(0.2, 20.0),
    span=st.floats(0.5, 6.0),
)
def test_time_optimal_segments_within_limits(paper_robot, seed, points, speed, accel, span):
    rng = np.random.default_rng(seed)
    lower = -rng.uniform(0.1, 1.0, 3) * span
    robot = paper_robot.with_limits(
        q_min=lower,
        q_max=lower + span,
        qd_max=speed * rng.uniform(0.5, 1.5, 3),
        qdd_max=accel * rng.uniform(0.5, 1.5, 3),
    )
    limits = robot.limits
    middle, half = 0.5 * (limits.q_min + limits.q_max), 0.5 * limits.q_range
    q = middle + rng.uniform(-0.6, 0.6, size=(points, 3)) * half
    qd = rng.uniform(-0.5, 0.5, size=(points, 3)) * limits.qd_max
    qd[rng.random(qd.shape) < 0.2] = 0.0
    at_limit = rng.random(qd.shape) < 0.1
    qd[at_limit] = np.sign(qd[at_limit] + 0.5) * np.broadcast_to(limits.qd_max, qd.shape)[at_limit]
    try:
        traj = excite.interpolate(robot, q, qd)
    except excite.LimitError as exc:
        # a rightful refusal: a segment's position leaves the limits (read off the fields)
        positions = {*limits.q_min.tolist(), *limits.q_max.tolist()}
        assume(not (exc.segment is not None and exc.bound in positions))
        raise
    _, vel, acc = traj.sample(dense_times(traj))
    assert np.all(np.abs(vel) <= limits.qd_max * (1 + 1e-9))
    assert np.all(np.abs(acc) <= limits.qdd_max * (1 + 1e-9))
    pq, pqd, pqdd = traj.sample(traj.times)
    np.testing.assert_allclose(pq[1:-1], q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(pqd[1:-1], qd, rtol=0, atol=1e-9 * limits.qd_max.max())
    np.testing.assert_allclose(pqdd, 0.0, atol=1e-9 * limits.qdd_max.max())
    assert np.all(segment_peaks(traj, limits) >= 1 - 1e-6)  # some limit is reached


def test_coefficients_are_equation_28():
    """Against the linear system of the boundary conditions (27)."""
    rng = np.random.default_rng(1)
    qa, qb, va, vb = (rng.normal(size=(5, 2)) for _ in range(4))
    uf = rng.uniform(0.5, 3.0, size=5)
    c = coefficients(qa, qb, va, vb, uf)
    for i in range(5):
        t = uf[i]
        m = np.array(
            [
                [1, 0, 0, 0, 0, 0],
                [1, t, t**2, t**3, t**4, t**5],
                [0, 1, 0, 0, 0, 0],
                [0, 1, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4],
                [0, 0, 2, 0, 0, 0],
                [0, 0, 2, 6 * t, 12 * t**2, 20 * t**3],
            ]
        )
        for j in range(2):
            rhs = [qa[i, j], qb[i, j], va[i, j], vb[i, j], 0.0, 0.0]
            np.testing.assert_allclose(c[i, j], np.linalg.solve(m, rhs), rtol=1e-10, atol=1e-12)


def test_rest_to_rest_closed_form():
    """q̇ peaks at 15 A / (8 u_f); |q̈| peaks at 10 A / (sqrt(3) u_f²)."""
    a = np.array([[0.7, -2.0]])
    v, acc = np.array([1.5, 0.8]), np.array([3.0, 9.0])
    uf = segment_durations(np.zeros((1, 2)), a, np.zeros((1, 2)), np.zeros((1, 2)), v, acc)
    expected = max(
        np.max(1.875 * np.abs(a) / v), np.max(np.sqrt(10 / np.sqrt(3) * np.abs(a) / acc))
    )
    assert uf[0] == pytest.approx(expected, rel=1e-10)


def test_repeated_durations_are_the_same_fresh_array():
    """The last call's durations come back for the same segments and limits (an
    evaluation's terms ask for them in turn): equal to a computation from scratch, a
    new array each time, and never for other segments or limits."""
    from excite.motion import quintic

    def fresh(*args: np.ndarray) -> np.ndarray:
        quintic._LAST.clear()
        return segment_durations(*args)

    rng = np.random.default_rng(3)
    qa, qb = rng.uniform(-1, 1, (2, 4, 3))
    va, vb = rng.uniform(-0.5, 0.5, (2, 4, 3))
    vmax, amax = np.full(3, 1.0), np.full(3, 2.0)
    reference = fresh(qa, qb, va, vb, vmax, amax)
    first = segment_durations(qa, qb, va, vb, vmax, amax)
    np.testing.assert_array_equal(first, reference)
    first[:] = -1.0  # the caller's array is its own
    again = segment_durations(qa, qb, va, vb, vmax, amax)
    np.testing.assert_array_equal(again, reference)
    moved = qb.copy()
    moved[2, 1] += 1e-9
    computed = segment_durations(qa, moved, va, vb, vmax, amax)
    np.testing.assert_array_equal(computed, fresh(qa, moved, va, vb, vmax, amax))
    slower = segment_durations(qa, qb, va, vb, vmax, 0.5 * amax)
    np.testing.assert_array_equal(slower, fresh(qa, qb, va, vb, vmax, 0.5 * amax))
    assert (slower >= again).all() and (slower > again).any()


def test_non_monotone_acceleration_example():
    """Section 5.2's bisection would miss it: feasible on [1, 1.28] and [4.5, inf)."""
    one = np.ones((1, 1))
    uf = segment_durations(0 * one, one, one, one, np.ones(1), np.ones(1))
    assert uf[0] == pytest.approx(1.0, rel=1e-9)


def test_sample_and_points(paper_robot):
    q = np.array([[0.5, 0.2, -0.3], [-0.4, 0.6, 0.9]])
    qd = np.array([[0.5, -0.5, 0.0], [0.0, 0.3, -0.2]])
    traj = excite.interpolate(paper_robot, q, qd)
    assert traj.segments == 3 and traj.coefficients.shape == (3, 3, 6)
    np.testing.assert_allclose(traj.q[0], 0.0)  # rest points at q = 0 (inside every range)
    np.testing.assert_allclose(traj.durations.sum(), traj.duration)
    q0, qd0, _ = traj.sample(0.0)
    assert q0.shape == (3,)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-15)
    with pytest.raises(excite.OptionError, match="outside the trajectory"):
        traj.sample(traj.duration + 1.0)


def test_check_limits_is_exact(paper_robot):
    rng = np.random.default_rng(3)
    limits = paper_robot.limits
    q = rng.uniform(limits.q_min, limits.q_max, size=(4, 3)) * 0.5
    qd = rng.uniform(-0.3, 0.3, size=(4, 3))
    traj = excite.interpolate(paper_robot, q, qd)
    check = traj.check_limits()
    pos, vel, acc = traj.sample(dense_times(traj))
    middle, half = 0.5 * (limits.q_min + limits.q_max), 0.5 * limits.q_range
    sampled_q = np.abs(pos - middle).max(axis=0) / half
    sampled_qd = np.abs(vel).max(axis=0) / limits.qd_max
    sampled_qdd = np.abs(acc).max(axis=0) / limits.qdd_max
    for exact, sampled in ((check.q, sampled_q), (check.qd, sampled_qd), (check.qdd, sampled_qdd)):
        assert np.all(exact >= sampled - 1e-12)
        assert np.all(exact - sampled < 1e-5)
    assert check.ok
    assert "joint1" in check.table()


def test_rest_position_when_zero_is_outside(paper_robot):
    robot = paper_robot.with_limits(q_min=[0.5, -1, -1], q_max=[1.5, 1, 1])
    np.testing.assert_allclose(rest_position(robot.limits), [1.0, 0.0, 0.0])


def test_constructed_overshoot_is_refused(paper_robot):
    q_max = paper_robot.limits.q_max[2]
    with pytest.raises(
        excite.LimitError, match=r"segment 1 .*joint 'joint3'.*overshoots q_max by"
    ) as error:
        excite.interpolate(paper_robot, [[0.0, 0.0, q_max - 0.01]], [[0.0, 0.0, 2.0]])
    assert (error.value.segment, error.value.joint, error.value.bound) == (1, "joint3", q_max)
    assert error.value.value > q_max
    by = float(str(error.value).split("overshoots q_max by ")[1].split(";")[0])
    assert error.value.value - q_max == pytest.approx(by, rel=1e-5)


@pytest.mark.parametrize(
    ("q", "qd", "error", "match"),
    [
        ([[0, 0, np.nan]], [[0, 0, 0]], excite.OptionError, "q: non-finite value"),
        ([[0, 0, 0]], [[0, 0]], excite.OptionError, r"qd: expected shape \(3,\)"),
        ([[0, 0, 0], [0, 3.0, 0]], [[0, 0, 0.1]] * 2, excite.LimitError, "row 1, joint 'joint2'"),
        ([[0, 0, 0.2]], [[0, 2.5, 0]], excite.LimitError, "beyond qd_max"),
        ([[0, 0, 0], [0, 0, 0]], [[0, 0, 0]] * 2, excite.OptionError, "are equal and both at rest"),
    ],
)
def test_bad_points(paper_robot, q, qd, error, match):
    with pytest.raises(error, match=match):
        excite.interpolate(paper_robot, q, qd)


def test_infinite_limits_are_refused(pendulum):
    with pytest.raises(excite.LimitError, match="no finite qd_max"):
        excite.interpolate(pendulum.with_limits(qd_max=np.inf), [[0.1, 0.2]], [[0, 0]])


def test_paper_exciting_trajectory_within_limits(paper_robot, paper_base, paper_trajectory):
    traj = paper_trajectory
    assert traj.segments == 32  # 31 points and the two rest points
    assert traj.check_limits(paper_robot.limits).ok
    _, vel, acc = traj.sample(dense_times(traj))
    assert np.all(np.abs(vel) <= paper_robot.limits.qd_max * (1 + 1e-9))
    assert np.all(np.abs(acc) <= paper_robot.limits.qdd_max * (1 + 1e-9))
    result = traj.excitation
    np.testing.assert_array_equal(traj.q[1:-1], result.q)
    np.testing.assert_allclose(np.abs(traj.qd[1:-1]), np.abs(result.qd))  # orientation only
    w = excite.observation_matrix(paper_robot, paper_base, traj.q[1:-1], traj.qd[1:-1])
    optimised = excite.observation_matrix(paper_robot, paper_base, result.q, result.qd)
    np.testing.assert_allclose(w, optimised, rtol=0, atol=1e-12 * np.abs(w).max())
    # the optimised W is the identification's: rows to and from the rest points included
    assert result.rest_rows and result.attempts >= 1
    whole = excite.observation_matrix(paper_robot, paper_base, traj.q, traj.qd)
    assert whole.shape == (traj.segments, paper_base.count)
    assert result.cond == pytest.approx(excite.condition_number(whole), rel=1e-12)
    log = excite.simulate(paper_robot, traj, rate=500.0)
    ident = excite.identify(paper_robot, paper_base, log, traj, model="energy", **RIGID_FIT)
    # 1.4e-6 at 500 Hz: identify interpolates the bound states across the points, where
    # the quintics' jerk jumps (the error falls as the sample step squared)
    assert ident.cond == pytest.approx(result.cond, rel=1e-5)
    assert traj.design_limits is not None
    assert np.all(traj.design_limits.qd_max <= paper_robot.limits.qd_max)


def test_ur5_exciting_trajectory_within_limits(ur5, ur5_trajectory):
    traj = ur5_trajectory
    assert traj.check_limits(ur5.limits).ok
    _, vel, acc = traj.sample(dense_times(traj))
    assert np.all(np.abs(vel) <= ur5.limits.qd_max * (1 + 1e-9))
    assert np.all(np.abs(acc) <= ur5.limits.qdd_max * (1 + 1e-9))


def test_orientation_keeps_w_and_shortens(paper_robot, paper_base):
    result = excite.optimize_excitation(paper_robot, 20, base=paper_base, seed=2)
    signs = orient_velocities(paper_robot, result.q, result.qd)
    assert set(np.unique(signs)) <= {-1.0, 1.0}
    qd = signs[:, None] * result.qd
    np.testing.assert_allclose(
        excite.observation_matrix(paper_robot, paper_base, result.q, qd), result.W, atol=1e-12
    )
    plain = segment_durations(
        *_segments(paper_robot, result.q, result.qd), *_rates(paper_robot)
    ).sum()
    oriented = segment_durations(*_segments(paper_robot, result.q, qd), *_rates(paper_robot))
    assert oriented.sum() <= plain * (1 + 1e-12)


def _segments(robot, q, qd):
    rest = rest_position(robot.limits)
    p = np.vstack([rest, q, rest])
    v = np.vstack([np.zeros(robot.n), qd, np.zeros(robot.n)])
    return p[:-1], p[1:], v[:-1], v[1:]


def _rates(robot):
    return robot.limits.qd_max, robot.limits.qdd_max


def test_json_round_trip_is_exact(tmp_path, paper_trajectory):
    path = tmp_path / "traj.json"
    paper_trajectory.to_json(path)
    back = excite.Trajectory.from_json(path)
    for name in ("q", "qd", "times", "coefficients"):
        np.testing.assert_array_equal(getattr(back, name), getattr(paper_trajectory, name))
    assert back.robot_source == "gautier_khalil_3r"
    for name in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
        np.testing.assert_array_equal(
            getattr(back.limits, name), getattr(paper_trajectory.limits, name)
        )
        np.testing.assert_array_equal(
            getattr(back.design_limits, name), getattr(paper_trajectory.design_limits, name)
        )
    document = json.loads(path.read_text())
    assert document["excitation"]["cond"] == paper_trajectory.excitation.cond
    assert excite.Trajectory.from_json(back.to_json()).duration == paper_trajectory.duration


def test_from_json_errors(tmp_path):
    with pytest.raises(excite.DataError, match="cannot read"):
        excite.Trajectory.from_json(tmp_path / "missing.json")
    with pytest.raises(excite.DataError, match="not an excite trajectory"):
        excite.Trajectory.from_json('{"q": []}')


def test_csv_for_a_controller(tmp_path, paper_trajectory):
    path = paper_trajectory.to_csv(tmp_path / "traj.csv", rate=100.0)
    header = path.read_text().splitlines()[0].split(",")
    assert header == ["t", "q1", "q2", "q3", "qd1", "qd2", "qd3", "qdd1", "qdd2", "qdd3"]
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table[0, 0] == 0.0 and table[-1, 0] == paper_trajectory.duration
    np.testing.assert_allclose(np.diff(table[:-1, 0]), 0.01, atol=1e-9)
    q, qd, qdd = paper_trajectory.sample(table[:, 0])
    np.testing.assert_array_equal(table[:, 1:], np.hstack([q, qd, qdd]))
    with pytest.raises(excite.OptionError, match="rate"):
        paper_trajectory.to_csv(tmp_path / "x.csv", rate=0)


def test_peak_torques(paper_robot, paper_trajectory):
    import pinocchio as pin

    peaks = paper_trajectory.peak_torques(paper_robot, rate=200.0)
    assert peaks.peak.shape == (3,)
    np.testing.assert_allclose(peaks.ratio, peaks.peak / paper_robot.limits.tau_max)
    q, qd, qdd = paper_trajectory.sample(peaks.times)
    data = paper_robot.model.createData()
    tau = [pin.rnea(paper_robot.model, data, c, v, a)
           for c, v, a in zip(paper_robot.configuration(q), qd, qdd, strict=True)]  # fmt: skip
    np.testing.assert_allclose(peaks.peak, np.abs(tau).max(axis=0), rtol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"shrink": 1.0}, r"shrink: expected a number in \(0, 1\)"),
        ({"retries": -1}, "retries: expected an integer >= 0"),
        ({"initial": ([0], [0])}, "initial, rest: not accepted here"),
        ({"rest": [[0, 0, 0]] * 2}, "initial, rest: not accepted here"),
    ],
)
def test_exciting_trajectory_options(paper_robot, kwargs, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.exciting_trajectory(paper_robot, 30, **kwargs, model="energy")

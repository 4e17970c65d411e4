"""Overshoot of the quintics and its gradient; trajectories within the robot's limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import excite
from excite.experiment.design import exciting_trajectory
from excite.experiment.feasibility import overshoot_penalty
from excite.experiment.interpolation import orient_velocities
from excite.experiment.problem import build_problem
from excite.motion.quintic import duration_gradient, segment_durations


def assert_within(traj, limits, per_segment):
    """The exact check, and dense sampling (an independent check) of q, q̇, q̈."""
    assert traj.check_limits(limits).ok
    bounds = zip(traj.times[:-1], traj.times[1:], strict=True)
    dense = np.concatenate([np.linspace(a, b, per_segment) for a, b in bounds])
    q, qd, qdd = traj.sample(dense)
    slack = 1e-9 * limits.q_range
    assert np.all(q >= limits.q_min - slack) and np.all(q <= limits.q_max + slack)
    assert np.all(np.abs(qd) <= limits.qd_max * (1 + 1e-9))
    assert np.all(np.abs(qdd) <= limits.qdd_max * (1 + 1e-9))


def central(function, x, step):
    """Central differences of a scalar function, one coordinate at a time."""
    x = np.asarray(x, dtype=float)
    out = np.zeros(x.size)
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = step
        e = e.reshape(x.shape)
        out[i] = (function(x + e) - function(x - e)) / (2 * step)
    return out.reshape(x.shape)


def smooth_here(function, x):
    """Finite differences at two steps agree: no kink (switch of the active joint or limit)
    lies within them, so the comparison with the exact gradient is meaningful."""
    a, b = central(function, x, 1e-6), central(function, x, 1e-7)
    return bool(np.allclose(a, b, rtol=1e-4, atol=1e-6 * max(1.0, np.abs(a).max())))


@pytest.mark.parametrize("seed", range(2))
def test_duration_gradient_is_the_derivative_of_the_time_optimal_duration(seed):
    rng = np.random.default_rng(seed)
    m, n = 5, 3
    qa, qb = rng.normal(size=(m, n)), rng.normal(size=(m, n))
    va, vb = rng.uniform(-0.5, 0.5, (m, n)), rng.uniform(-0.5, 0.5, (m, n))
    vmax, amax = np.array([1.0, 1.5, 2.0]), np.array([2.0, 3.0, 4.0])
    durations = segment_durations(qa, qb, va, vb, vmax, amax)
    exact = duration_gradient(qa, qb, va, vb, durations, vmax, amax)
    for k, name in enumerate(["qa", "qb", "va", "vb"]):

        def total(x, k=k):
            args = [qa, qb, va, vb]
            args[k] = x.reshape(m, n)
            return segment_durations(*args, vmax, amax).sum()

        x = [qa, qb, va, vb][k].ravel()
        assert smooth_here(total, x), f"a kink within the steps ({name}, seed {seed})"
        numeric = central(total, x, 1e-6).reshape(m, n)
        np.testing.assert_allclose(exact[k], numeric, rtol=0, atol=1e-5 * np.abs(numeric).max())


def test_overshoot_penalty_and_its_gradient(paper_robot):
    limits = paper_robot.limits
    rng = np.random.default_rng(3)
    q = rng.uniform(limits.q_min, limits.q_max, (8, 3)) * 0.9
    qd = rng.uniform(-limits.qd_max, limits.qd_max, (8, 3))
    value, g_q, g_qd = overshoot_penalty(q, qd, limits)
    traj = excite.interpolate(paper_robot.with_limits(q_min=-10.0, q_max=10.0), q[1:-1], qd[1:-1],
                              start=q[0], end=q[-1])  # fmt: skip
    lo = np.array([traj.sample(np.linspace(a, b, 4001))[0].min(0)
                   for a, b in zip(traj.times[:-1], traj.times[1:], strict=True)])  # fmt: skip
    hi = np.array([traj.sample(np.linspace(a, b, 4001))[0].max(0)
                   for a, b in zip(traj.times[:-1], traj.times[1:], strict=True)])  # fmt: skip
    sampled = np.sum(np.maximum((hi - limits.q_max) / limits.q_range, 0) ** 2) + np.sum(
        np.maximum((limits.q_min - lo) / limits.q_range, 0) ** 2
    )
    assert value > 1e-4 and value == pytest.approx(sampled, rel=1e-4)
    assert smooth_here(lambda x: overshoot_penalty(x.reshape(q.shape), qd, limits)[0], q.ravel())
    numeric_q = central(lambda x: overshoot_penalty(x.reshape(q.shape), qd, limits)[0], q, 1e-6)
    numeric_qd = central(lambda x: overshoot_penalty(q, x.reshape(q.shape), limits)[0], qd, 1e-6)
    np.testing.assert_allclose(g_q, numeric_q, rtol=0, atol=1e-6 * np.abs(numeric_q).max())
    np.testing.assert_allclose(g_qd, numeric_qd, rtol=0, atol=1e-6 * np.abs(numeric_qd).max())
    inside = overshoot_penalty(0.1 * q, 0.1 * qd, limits)
    assert inside[0] == 0.0 and not inside[1].any() and not inside[2].any()
    banded = overshoot_penalty(0.1 * q, 0.1 * qd, limits, band=0.49)[0]
    assert banded > 0.0  # the band moves the bounds inwards


def test_penalised_problem_gradient_matches_finite_differences(paper_robot, paper_base):
    """f + μ P with rest points and fixed orientation, through the change of variables
    (margin included) and the inert joint, which P sees though W does not."""
    problem = build_problem(paper_robot, 15, base=paper_base, rest=np.zeros((2, 3)))
    x = problem.initial(np.random.default_rng(2)) * 2
    q, qd = problem.points(x)
    signs = orient_velocities(paper_robot, q, qd)
    penalised = dataclasses.replace(problem, overshoot_weight=1.0, signs=signs)
    assert penalised.overshoot(x)[0] > 0
    gradient = penalised.cost_and_gradient(x)[1] - problem.cost_and_gradient(x)[1]
    penalty = lambda y: penalised.overshoot(y)[0]  # noqa: E731
    numeric = central(penalty, x, 1e-6)
    np.testing.assert_allclose(gradient, numeric, rtol=0, atol=1e-6 * np.abs(numeric).max())
    assert np.abs(gradient[2::5]).max() > 0  # the inert joint's velocity moves P
    assert penalised.cost(x) == pytest.approx(problem.cost(x) + penalty(x), rel=1e-12)


def test_penalty_feasibility_brings_an_optimum_within_limits(paper_robot, paper_base, monkeypatch):
    """Seed 0, r = 15: the optimum overshoots; one penalty round, warm-started from it,
    brings it inside the robot's own limits without shrinking them."""
    from excite.experiment import design

    monkeypatch.setattr(design, "PENALTY_ITERATIONS", 120)
    plain = excite.optimize_excitation(paper_robot, 15, base=paper_base, seed=0, maxiter=150,
                                       rest=np.zeros((2, 3)))  # fmt: skip
    assert design._within(paper_robot, plain, None, None) is None  # it overshoots
    traj = exciting_trajectory(
        paper_robot, 15, base=paper_base, seed=0, maxiter=150, feasibility="penalty", model="energy"
    )
    assert traj.check_limits(paper_robot.limits).ok
    # the optimisation, then one penalty round or both (which one suffices moves with the
    # optimiser's path); the limits were never shrunk
    assert 2 <= traj.excitation.attempts <= 1 + len(design.PENALTY_WEIGHTS)
    np.testing.assert_array_equal(traj.design_limits.q_max, paper_robot.limits.q_max)
    with pytest.raises(excite.OptionError, match="feasibility: unknown 'magic'"):
        exciting_trajectory(paper_robot, 20, feasibility="magic", model="energy")


@pytest.mark.filterwarnings("ignore::excite.ConditionWarning")  # limits are checked here
@settings(
    max_examples=3,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(seed=st.integers(0, 2**16), share=st.floats(0.3, 1.0), speed=st.floats(0.3, 1.0))
def test_ur5_designs_stay_within_random_limits(ur5, seed, share, speed):
    """The same on a 6-DOF arm: random shares of its ranges and speeds."""
    rng = np.random.default_rng(seed)
    limits = ur5.limits
    half = 0.5 * limits.q_range * share * rng.uniform(0.5, 1.0, 6)
    robot = ur5.with_limits(q_min=limits.middle - half, q_max=limits.middle + half,
                            qd_max=limits.qd_max * speed)  # fmt: skip
    base = excite.base_parameters(robot)
    traj = exciting_trajectory(
        robot, base.count, base=base, seed=seed, maxiter=30, collisions=False, model="energy"
    )  # the limits only: q = 0 is below the floor
    assert_within(traj, robot.limits, 200)


@pytest.mark.filterwarnings("ignore::excite.ConditionWarning")  # limits are checked here
@settings(
    max_examples=6,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(
    seed=st.integers(0, 2**16),
    span=st.floats(1.0, 4.0),
    speed=st.floats(0.5, 3.0),
    accel=st.floats(1.0, 10.0),
)
def test_designs_stay_within_random_limits(paper_robot, paper_base, seed, span, speed, accel):
    """Whatever the limits, the returned trajectory is within the robot's own q, q̇, q̈."""
    rng = np.random.default_rng(seed)
    lower = -rng.uniform(0.2, 0.8, 3) * span
    robot = paper_robot.with_limits(
        q_min=lower, q_max=lower + span, qd_max=speed * rng.uniform(0.5, 1.5, 3),
        qdd_max=accel * rng.uniform(0.5, 1.5, 3),
    )  # fmt: skip
    traj = exciting_trajectory(robot, 15, base=paper_base, seed=seed, maxiter=60, model="energy")
    assert_within(traj, robot.limits, 400)


def test_a_poorly_conditioned_design_says_which_parameters_it_misses(paper_robot, paper_base):
    with pytest.warns(excite.ConditionWarning, match=r"Cond\(W\) = [\d.e+]+ is above 50") as seen:
        traj = exciting_trajectory(
            paper_robot, 15, base=paper_base, seed=0, maxiter=1, model="energy"
        )
    from excite.model.criteria import weak_parameters

    w = excite.observation_matrix(paper_robot, paper_base, traj.q, traj.qd)
    weak = weak_parameters(w, paper_base.names)
    assert ", ".join(weak) in str(seen[0].message)
    _, _, vt = np.linalg.svd(w)
    assert weak[0] == paper_base.names[int(np.argmax(np.abs(vt[-1])))]
    assert traj.excitation.cond == pytest.approx(excite.condition_number(w), rel=1e-9)


def test_the_best_start_within_the_limits_is_kept(paper_robot, paper_base):
    """Within 70 % ranges, seed 3: the lowest-criterion start overshoots the robot's
    limits, start 0 does not; the design keeps start 0 (more starts are never worse
    among feasible designs)."""
    from excite.experiment import design
    from excite.experiment.interpolation import rest_points

    limits = paper_robot.limits
    shrunk = paper_robot.with_limits(q_min=limits.middle - 0.35 * limits.q_range,
                                     q_max=limits.middle + 0.35 * limits.q_range)  # fmt: skip
    result = excite.optimize_excitation(shrunk, 15, base=paper_base, seed=3, starts=3,
                                        maxiter=100, rest=rest_points(paper_robot))  # fmt: skip
    best = int(np.argmin(result.start_costs))
    feasible = [design._within(paper_robot, result.start(i), None, None) is not None
                for i in range(3)]  # fmt: skip
    assert not feasible[best] and feasible[0]
    chosen, trajectory = design._best_within(paper_robot, result, None, None)
    assert trajectory is not None
    np.testing.assert_array_equal(chosen.q, result.start(0).q)
    assert chosen.cond == pytest.approx(excite.condition_number(chosen.W), rel=1e-12)
    assert chosen.start(best).start_costs == result.start_costs
    np.testing.assert_array_equal(result.start(best).q, result.q)
    with pytest.raises(excite.OptionError, match=r"index: expected a start in \[0, 3\)"):
        result.start(3)


@pytest.mark.filterwarnings("ignore::excite.ConditionWarning")  # slower points excite less
def test_finite_torque_limits_are_enforced_along_the_path(paper_robot, paper_base, monkeypatch):
    """Torque limits below the design's peaks. Slowing alone (no torque rounds): the same
    path, run slower, within them at every sample (1 kHz) and point, positions and
    points unchanged. With the torque rounds (the default): within them too, and no
    better conditioned than slowing alone (a round is kept only when it excites more;
    measured 14.79 against 32.01)."""
    import excite.experiment.effort as effort
    from excite.experiment.design import TORQUE_RATE

    free = exciting_trajectory(paper_robot, 20, base=paper_base, seed=1, model="energy")
    peaks = free.peak_torques(paper_robot).peak
    tight = paper_robot.with_limits(tau_max=0.8 * peaks)
    moved = exciting_trajectory(tight, 20, base=paper_base, seed=1, model="energy")
    with monkeypatch.context() as patch:
        patch.setattr(effort, "TORQUE_WEIGHTS", ())
        slow = exciting_trajectory(tight, 20, base=paper_base, seed=1, model="energy")
    ratio = slow.peak_torques(tight, rate=TORQUE_RATE).ratio
    assert ratio.max() <= 1 + 1e-9 and ratio.max() > 0.99  # as fast as the limits allow
    np.testing.assert_array_equal(slow.q, free.q)
    k = slow.duration / free.duration
    assert k > 1
    np.testing.assert_allclose(slow.qd, free.qd / k, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(slow.times, free.times * k, rtol=1e-9)
    w = excite.observation_matrix(tight, paper_base, slow.q, slow.qd)
    assert slow.excitation.cond == pytest.approx(excite.condition_number(w), rel=1e-9)
    assert moved.peak_torques(tight, rate=TORQUE_RATE).ratio.max() <= 1 + 1e-9
    assert moved.excitation.cond < slow.excitation.cond  # a round was kept: it excites more
    assert moved.excitation.attempts > slow.excitation.attempts  # the rounds are counted
    w = excite.observation_matrix(tight, paper_base, moved.q, moved.qd)
    assert moved.excitation.cond == pytest.approx(excite.condition_number(w), rel=1e-9)
    with pytest.raises(excite.LimitError, match="joint 'joint2': gravity alone needs") as error:
        exciting_trajectory(paper_robot.with_limits(tau_max={"joint2": 1.0}), 20,
                            base=paper_base, seed=1, model="energy")  # fmt: skip
    assert error.value.joint == "joint2" and error.value.bound == 1.0


def test_duration_penalty_and_its_gradient(paper_robot):
    from excite.experiment.feasibility import duration_penalty

    limits = paper_robot.limits
    rng = np.random.default_rng(1)
    q = rng.uniform(limits.q_min, limits.q_max, (6, 3)) * 0.5
    qd = rng.uniform(-1, 1, (6, 3)) * 0.5
    value, total, g_q, g_qd = duration_penalty(q, qd, limits, 5.0)
    durations = segment_durations(q[:-1], q[1:], qd[:-1], qd[1:], limits.qd_max, limits.qdd_max)
    assert total == pytest.approx(durations.sum(), rel=1e-15)
    assert value == pytest.approx(((total - 5.0) / 5.0) ** 2, rel=1e-12)
    numeric_q = central(lambda x: duration_penalty(x, qd, limits, 5.0)[0], q, 1e-6)
    numeric_qd = central(lambda x: duration_penalty(q, x, limits, 5.0)[0], qd, 1e-6)
    np.testing.assert_allclose(g_q, numeric_q, rtol=0, atol=1e-6 * np.abs(numeric_q).max())
    np.testing.assert_allclose(g_qd, numeric_qd, rtol=0, atol=1e-6 * np.abs(numeric_qd).max())
    assert duration_penalty(q, qd, limits, 2 * total)[0] == 0.0


@pytest.mark.filterwarnings("ignore::excite.ConditionWarning")
def test_max_duration_shortens_the_design_and_says_when_it_falls_short(paper_robot, paper_base):
    """A budget of a fifth of the free design's duration: far below what the excitation
    allows (0.7 was already out of reach on every path seen), so the design is shortened,
    stays within the limits, and the warning says it still lasts longer."""
    free = exciting_trajectory(
        paper_robot, 15, base=paper_base, seed=0, maxiter=150, model="energy"
    )
    budget = 0.2 * free.duration
    with pytest.warns(excite.ExciteWarning, match=r"lasts [\d.]+ s, beyond max_duration"):
        short = exciting_trajectory(paper_robot, 15, base=paper_base, seed=0, maxiter=150,
                                    max_duration=budget, model="energy")  # fmt: skip
    assert budget < short.duration < free.duration
    assert short.check_limits(paper_robot.limits).ok
    assert short.excitation.attempts > free.excitation.attempts
    for bad in (0.0, -1.0, np.inf, np.nan, True, "60"):
        with pytest.raises(excite.OptionError, match="max_duration: expected a positive number"):
            exciting_trajectory(paper_robot, 15, max_duration=bad, model="energy")


@pytest.mark.filterwarnings("ignore::excite.ConditionWarning")
@pytest.mark.parametrize("criterion", ["frobenius", "noise"])
def test_the_same_seed_gives_the_same_design(paper_robot, paper_base, criterion):
    """Deterministic: two designs with the same seed and options are equal bit for bit,
    within the robot's limits, and another seed gives other points."""
    options = {"base": paper_base, "criterion": criterion, "maxiter": 150, "starts": 2}
    first = excite.exciting_trajectory(paper_robot, 18, seed=3, **options, model="energy")
    again = excite.exciting_trajectory(paper_robot, 18, seed=3, **options, model="energy")
    other = excite.exciting_trajectory(paper_robot, 18, seed=4, **options, model="energy")
    np.testing.assert_array_equal(first.q, again.q)
    np.testing.assert_array_equal(first.qd, again.qd)
    np.testing.assert_array_equal(first.durations, again.durations)
    assert first.excitation.criterion == criterion
    assert first.check_limits().ok
    assert not np.array_equal(first.q, other.q)


@pytest.mark.parametrize("armature", [False, True], ids=["plain", "armature"])
def test_the_torque_penalty_samples_the_quintics_and_its_gradient_is_exact(ur5, armature):
    """TorqueLimit's states are the sampled quintics of excite.motion (durations held),
    its torques Robot.inverse_dynamics there (rotor inertias too), and its gradient in
    the points' q and q̇ the finite difference (the torque limits a third of the peaks,
    so most samples exceed)."""
    from excite.experiment.effort import TorqueLimit
    from excite.experiment.interpolation import make_trajectory, segments

    rng = np.random.default_rng(5)
    arm = (
        dataclasses.replace(ur5, armature=dict.fromkeys(ur5.joint_names, 0.3)) if armature else ur5
    )
    limits = arm.limits
    q = limits.middle + rng.uniform(-0.3, 0.3, (5, arm.n)) * limits.q_range
    qd = rng.uniform(-0.5, 0.5, (5, arm.n)) * limits.qd_max
    qd[[0, -1]] = 0.0
    durations, coefficients, _, _ = segments(arm, q, qd)
    shares = (0.0, 0.2, 0.45, 0.7, 0.9)
    traj = make_trajectory(arm, q, qd, durations, coefficients, None, None)
    peak = np.abs(traj.peak_torques(arm).peak)
    robot = arm.with_limits(tau_max=peak / 3)
    term = TorqueLimit(robot=robot, durations=durations, weight=2.0, shares=shares, band=0.01)
    tau, pos, vel, acc = term.samples(q, qd)
    times = (traj.times[:-1, None] + np.outer(durations, shares)).ravel()
    expected = traj.sample(times)
    for got, want in zip((pos, vel, acc), expected, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(tau, arm.inverse_dynamics(*expected), rtol=1e-10, atol=1e-9)
    value, g_q, g_qd = term(q, qd, robot.limits)
    assert value > 0
    x = np.concatenate([q.ravel(), qd.ravel()])

    def cost(y):
        return term(y[: q.size].reshape(q.shape), y[q.size :].reshape(qd.shape), robot.limits)[0]

    numeric = central(cost, x, 1e-6)
    exact = np.concatenate([g_q.ravel(), g_qd.ravel()])
    np.testing.assert_allclose(exact, numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max())


def test_the_held_limit_penalty_is_the_excess_of_the_sampled_quintics(ur5):
    """PathLimits: its value is the squared excess of the quintics' own samples (durations
    held) beyond each limit, recomputed here from Trajectory.sample; zero for a path well
    within; and its gradient in the points' q and q̇ is the finite difference."""
    from excite.experiment.held import PathLimits
    from excite.experiment.interpolation import make_trajectory, segments

    rng = np.random.default_rng(7)
    limits = ur5.limits
    q = limits.middle + rng.uniform(-0.3, 0.3, (5, ur5.n)) * limits.q_range
    qd = rng.uniform(-0.6, 0.6, (5, ur5.n)) * limits.qd_max
    qd[[0, -1]] = 0.0
    durations, coefficients, _, _ = segments(ur5, q, qd)
    traj = make_trajectory(ur5, q, qd, durations, coefficients, None, None)
    shares, band = (0.15, 0.4, 0.65, 0.9), 0.01
    # narrow limits about the path's middle, so positions, velocities and accelerations
    # all exceed at some samples
    narrow = limits.replace(q_min=limits.middle - 0.2 * limits.q_range,
                            q_max=limits.middle + 0.2 * limits.q_range,
                            qd_max=0.5 * limits.qd_max, qdd_max=0.1 * limits.qdd_max)  # fmt: skip
    wide = limits.replace(q_min=limits.middle - 2 * limits.q_range,
                          q_max=limits.middle + 2 * limits.q_range,
                          qd_max=2 * limits.qd_max, qdd_max=2 * limits.qdd_max)  # fmt: skip
    term = PathLimits(limits=narrow, durations=durations, weight=3.0, shares=shares, band=band)
    times = (traj.times[:-1, None] + np.outer(durations, shares)).ravel()
    pos, vel, acc = traj.sample(times)
    expected = 0.0
    for x, bound in ((pos - narrow.middle, 0.5 * narrow.q_range), (vel, narrow.qd_max),
                     (acc, narrow.qdd_max)):  # fmt: skip
        excess = np.maximum(np.abs(x) / bound - (1 - band), 0.0)
        assert excess.any()
        expected += float(np.sum(excess**2))
    value, g_q, g_qd = term(q, qd, limits)
    assert value == pytest.approx(3.0 * expected, rel=1e-10)
    assert dataclasses.replace(term, limits=wide)(q, qd, limits)[0] == 0.0
    x = np.concatenate([q.ravel(), qd.ravel()])

    def cost(y):
        return term(y[: q.size].reshape(q.shape), y[q.size :].reshape(qd.shape), limits)[0]

    numeric = central(cost, x, 1e-6)
    exact = np.concatenate([g_q.ravel(), g_qd.ravel()])
    np.testing.assert_allclose(exact, numeric, rtol=1e-5, atol=1e-6 * np.abs(numeric).max())


def test_a_held_chain_keeps_its_poses_and_is_slowed_only_as_far_as_needed(ur5):
    """held_chain: durations too short for the limits are stretched by one factor k, the
    smallest that brings velocities and accelerations within (the exact extrema then touch
    a limit), and the poses stay those of the held path; beyond the position limits: None."""
    from excite.experiment.held import held_chain
    from excite.experiment.interpolation import make_trajectory, segments
    from excite.experiment.safety import chain_path
    from excite.motion.quintic import coefficients as quintic_coefficients

    rng = np.random.default_rng(11)
    limits = ur5.limits
    q = limits.middle + rng.uniform(-0.2, 0.2, (6, ur5.n)) * limits.q_range
    qd = rng.uniform(-0.5, 0.5, (6, ur5.n)) * limits.qd_max
    qd[[0, -1]] = 0.0
    durations = 0.7 * segments(ur5, q, qd)[0]  # too short: some limit exceeded
    chain = held_chain(ur5, q, qd, durations)
    assert chain is not None
    p, v, stretched, _ = chain
    k = stretched / durations
    np.testing.assert_allclose(k, k[0], rtol=1e-12)
    assert k[0] > 1
    np.testing.assert_array_equal(p, q)
    np.testing.assert_allclose(v, qd / k[0], rtol=1e-12)
    ratios = chain_path(ur5, chain).check_limits(ur5.limits)
    assert ratios.ok
    assert max(ratios.qd.max(), np.sqrt(ratios.qdd.max())) == pytest.approx(1.0, rel=1e-9)
    coefficients = quintic_coefficients(q[:-1], q[1:], qd[:-1], qd[1:], durations)
    fast = make_trajectory(ur5, q, qd, durations, coefficients, None, None)
    s = np.linspace(0.0, fast.duration, 97)
    np.testing.assert_allclose(chain_path(ur5, chain).sample(s * k[0])[0], fast.sample(s)[0],
                               rtol=1e-9, atol=1e-9)  # fmt: skip
    # limits about the points only: the path swings past them between the points
    tight = ur5.with_limits(q_min=q.min(axis=0) - 1e-3, q_max=q.max(axis=0) + 1e-3)
    assert fast.check_limits(tight.limits).q.max() > 1 + 1e-3
    assert held_chain(tight, q, qd, durations) is None


def test_a_retry_orients_its_velocities_within_the_robots_own_limits(paper_robot, paper_trajectory):
    """The paper robot's design (r = 30, seed 0) retries within shrunk limits; its
    velocities are still oriented for the robot's own limits, as section 5 checks them."""
    from excite.experiment.interpolation import orient_velocities

    record = paper_trajectory.excitation
    assert record.attempts > 1 and paper_trajectory.design_limits != paper_robot.limits
    signs = orient_velocities(paper_robot, record.q, record.qd, start=paper_trajectory.q[0],
                              end=paper_trajectory.q[-1])  # fmt: skip
    np.testing.assert_array_equal(paper_trajectory.qd[1:-1], signs[:, None] * record.qd)

"""The optimisation of section 4: variables, exact gradients, starts, executors."""

from __future__ import annotations

import concurrent.futures

import numpy as np
import pytest

import excite
from excite.benchmarks.studies import random_points
from excite.experiment.excitation import optimize_excitation
from excite.experiment.problem import build_problem, inert_joints


@pytest.fixture(scope="module")
def problem(paper_robot, paper_base):
    return build_problem(paper_robot, 30, base=paper_base)


def test_paper_variable_count_and_inert_joint(problem):
    """n_d = (r + 1)(2n - 1) = 155 (eq. 23b): q1 has no effect on W."""
    assert problem.inert == (0,)
    assert problem.free == (1, 2)
    assert problem.n_d == 155


def test_inert_joints_kept_as_variables_move_the_points_not_w(paper_robot, paper_base):
    """``leave_inert=False`` (a design among obstacles): q1 is a variable, n_d = 186; it
    moves the points, W stays the same and f's gradient in it is zero."""
    kept = build_problem(paper_robot, 30, base=paper_base, leave_inert=False)
    assert kept.inert == () and kept.free == (0, 1, 2) and kept.n_d == 31 * 6
    x = kept.initial(np.random.default_rng(3))
    moved = x.reshape(31, 6).copy()
    moved[:, 0] += 0.4
    q, _ = kept.points(x)
    q_moved, _ = kept.points(moved.ravel())
    assert np.abs(q_moved[:, 0] - q[:, 0]).min() > 1e-3
    np.testing.assert_array_equal(q_moved[:, 1:], q[:, 1:])
    np.testing.assert_allclose(kept.matrix(moved.ravel()), kept.matrix(x), rtol=1e-10,
                               atol=1e-12 * np.abs(kept.matrix(x)).max())  # fmt: skip
    _, grad = kept.cost_and_gradient(x)
    assert np.abs(grad.reshape(31, 6)[:, 0]).max() <= 1e-9 * np.abs(grad).max()


def test_inert_joints_of_a_ur5(ur5):
    base = excite.base_parameters(ur5)
    assert inert_joints(ur5, base) == (0,)  # shoulder_pan: vertical first axis


def test_points_are_within_limits_with_stopping_margin(problem, paper_robot):
    x = problem.initial(np.random.default_rng(3)) * 3
    q, qd = problem.points(x)
    limits = paper_robot.limits
    assert q.shape == qd.shape == (31, 3)
    assert np.all(np.abs(qd) <= limits.qd_max)
    stop = np.minimum(qd**2 / (2 * limits.qdd_max), 0.45 * limits.q_range)
    assert np.all(q <= limits.q_max - stop + 1e-12)
    assert np.all(q >= limits.q_min + stop - 1e-12)


def test_reversed_velocities_give_the_same_matrix(problem, paper_robot, paper_base):
    """h(q, -q̇) = h(q, q̇): the interpolation may reverse any point's velocity."""
    q, qd = problem.points(problem.initial(np.random.default_rng(9)))
    signs = np.where(np.random.default_rng(10).random(len(q)) < 0.5, -1.0, 1.0)[:, None]
    np.testing.assert_allclose(
        excite.observation_matrix(paper_robot, paper_base, q, signs * qd),
        excite.observation_matrix(paper_robot, paper_base, q, qd),
        rtol=0,
        atol=1e-12,
    )


def test_variables_invert_points(problem):
    x = problem.initial(np.random.default_rng(4))
    q, qd = problem.points(x)
    q2, qd2 = problem.points(problem.variables(q, qd))
    np.testing.assert_allclose(q2, q, atol=1e-12)
    np.testing.assert_allclose(qd2, qd, atol=1e-12)


def test_matrix_is_the_observation_matrix(problem, paper_robot, paper_base):
    x = problem.initial(np.random.default_rng(5))
    q, qd = problem.points(x)
    np.testing.assert_array_equal(
        problem.matrix(x), excite.observation_matrix(paper_robot, paper_base, q, qd)
    )


@pytest.mark.parametrize(
    ("criterion", "weights"),
    [("frobenius", (1.0, 0.0)), ("svd", (1.0, 0.0)), ("frobenius", (1.0, 0.01)),
     ("svd", (0.0, 1.0))],
)  # fmt: skip
@pytest.mark.parametrize("margin", [True, False])
def test_gradient_matches_finite_differences(paper_robot, paper_base, criterion, weights, margin):
    problem = build_problem(
        paper_robot, 20, base=paper_base, criterion=criterion, weights=weights, margin=margin
    )
    x = problem.initial(np.random.default_rng(6))
    value, grad = problem.cost_and_gradient(x)
    assert value == pytest.approx(problem.cost(x, smooth=True), rel=1e-12)
    step = 1e-6
    numeric = np.array(
        [
            (problem.cost(x + e, smooth=True) - problem.cost(x - e, smooth=True)) / (2 * step)
            for e in np.eye(x.size) * step
        ]
    )
    np.testing.assert_allclose(grad, numeric, rtol=0, atol=1e-6 * np.abs(numeric).max())


def test_rest_rows_are_part_of_w_and_of_its_gradient(paper_robot, paper_base):
    """With rest points, W has the rows to and from them (r + 2) and the gradient sees
    them (the rest points themselves are fixed)."""
    rest = np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.1]])
    problem = build_problem(paper_robot, 20, base=paper_base, rest=rest)
    x = problem.initial(np.random.default_rng(11))
    q, qd = problem.points(x)
    whole = excite.observation_matrix(
        paper_robot, paper_base, np.vstack([rest[:1], q, rest[1:]]),
        np.vstack([np.zeros((1, 3)), qd, np.zeros((1, 3))]),
    )  # fmt: skip
    np.testing.assert_array_equal(problem.matrix(x), whole)
    assert whole.shape == (22, 15)
    value, grad = problem.cost_and_gradient(x)
    assert value == pytest.approx(excite.condition_number(whole, "frobenius"), rel=1e-12)
    step = 1e-6
    numeric = np.array(
        [(problem.cost(x + e) - problem.cost(x - e)) / (2 * step) for e in np.eye(x.size) * step]
    )
    np.testing.assert_allclose(grad, numeric, rtol=0, atol=1e-6 * np.abs(numeric).max())
    with pytest.raises(excite.OptionError, match=r"rest: expected the 2 rest positions"):
        build_problem(paper_robot, 20, base=paper_base, rest=rest[:1])


def test_gradient_on_a_ur5(ur5):
    problem = build_problem(ur5, 40)
    x = problem.initial(np.random.default_rng(7))
    _, grad = problem.cost_and_gradient(x)
    step = 1e-6
    picks = np.random.default_rng(8).choice(x.size, 25, replace=False)
    for i in picks:
        e = np.zeros_like(x)
        e[i] = step
        numeric = (problem.cost(x + e) - problem.cost(x - e)) / (2 * step)
        assert grad[i] == pytest.approx(numeric, rel=1e-5, abs=1e-6 * np.abs(grad).max())


def test_optimisation_beats_random_points(paper_robot, paper_base):
    result = optimize_excitation(paper_robot, 30, base=paper_base, seed=0)
    assert result.q.shape == result.qd.shape == (31, 3)
    assert result.W.shape == (30, 15)
    assert result.n_d == 155 and result.inert_joints == ("joint1",)
    assert result.cond == pytest.approx(excite.condition_number(result.W), rel=1e-12)
    assert result.scaling == excite.scaling(result.W)
    start = result.history[0, 2]
    assert result.cond < 15  # the paper reached 11 at r = 30 ...
    assert start > 5 * result.cond  # ... from random points near 1e2-1e3 (Table 2)
    assert np.all(np.diff(result.history[:, 0]) == 1)
    limits = paper_robot.limits
    assert np.all(result.q >= limits.q_min) and np.all(result.q <= limits.q_max)
    assert np.all(np.abs(result.qd) <= limits.qd_max)


def test_same_seed_same_result_and_best_of_starts(paper_robot, paper_base):
    a = optimize_excitation(paper_robot, 20, base=paper_base, seed=3, starts=2, maxiter=60)
    b = optimize_excitation(paper_robot, 20, base=paper_base, seed=3, starts=2, maxiter=60)
    np.testing.assert_array_equal(a.q, b.q)
    assert len(a.start_conds) == len(a.start_costs) == 2
    best = int(np.argmin(a.start_costs))
    assert a.cond == a.start_conds[best]
    assert a.problem.cost(a.problem.variables(a.q, a.qd)) == pytest.approx(a.start_costs[best])
    assert (a.seed, a.starts) == (3, 2)


def test_process_pool_gives_the_serial_result(paper_robot, paper_base):
    serial = optimize_excitation(paper_robot, 20, base=paper_base, seed=5, starts=2, maxiter=80)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as pool:
        parallel = optimize_excitation(
            paper_robot, 20, base=paper_base, seed=5, starts=2, maxiter=80, executor=pool
        )
    np.testing.assert_allclose(parallel.q, serial.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(parallel.qd, serial.qd, rtol=0, atol=1e-9)
    assert parallel.start_conds == pytest.approx(serial.start_conds, rel=1e-9)


def test_a_dask_cluster_gives_the_serial_result_bit_for_bit(paper_robot, paper_base, ur5):
    """A dask.distributed.Client is taken as the executor (its get_executor()); a UR5
    too, whose meshes (177 MB pickled) stay behind."""
    distributed = pytest.importorskip("dask.distributed")
    cases = [(paper_robot, paper_base, 20, 80), (ur5, excite.base_parameters(ur5), 40, 3)]
    serial = [
        optimize_excitation(robot, rows, base=base, seed=5, starts=2, maxiter=maxiter)
        for robot, base, rows, maxiter in cases
    ]
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        parallel = []
        for robot, base, rows, maxiter in cases:
            parallel.append(optimize_excitation(robot, rows, base=base, seed=5, starts=2,
                                                maxiter=maxiter, executor=client))  # fmt: skip
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(b.q, a.q)
        np.testing.assert_array_equal(b.qd, a.qd)
        assert b.start_costs == a.start_costs


@pytest.mark.parametrize(
    ("method", "criterion", "maxiter"),
    [("powell", "frobenius", 1), ("nelder-mead", "svd", 40), ("bfgs-fd", "frobenius", 2),
     ("powell", "qr", 1)],
)  # fmt: skip
def test_paper_methods_minimise_the_true_cost(paper_robot, paper_base, method, criterion, maxiter):
    """The paper's methods minimise f with the true S (eq. 19), not the smooth S_τ of the
    gradient method, and honour maxiter; the result is what the problem says it is."""
    weights = (1.0, 0.05)
    result = optimize_excitation(paper_robot, 15, base=paper_base, method=method, seed=1,
                                 criterion=criterion, weights=weights, maxiter=maxiter)  # fmt: skip
    assert (result.method, result.criterion) == (method, criterion)
    w = excite.observation_matrix(paper_robot, paper_base, result.q, result.qd)
    true = excite.condition_number(w, criterion) + 0.05 * excite.scaling(w)
    assert result.start_costs[0] == pytest.approx(true, rel=1e-12)
    problem = build_problem(paper_robot, 15, base=paper_base, criterion=criterion,
                            weights=weights, seed=1)  # fmt: skip
    assert problem.cost(problem.variables(result.q, result.qd)) == pytest.approx(true, rel=1e-9)
    assert problem.cost(problem.variables(result.q, result.qd), smooth=True) > true  # S_τ > S
    assert len(result.history) - 1 <= maxiter + 1  # the start, then at most maxiter steps
    assert result.history[-1, 1] < result.history[0, 1]


def test_progress_bar(paper_robot, paper_base, capsys):
    optimize_excitation(paper_robot, 15, base=paper_base, maxiter=5, progress=True)
    assert "cond=" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rows": 14}, r"rows: expected an integer r >= b = 15"),
        ({"method": "sgd"}, "method: unknown 'sgd'"),
        ({"criterion": "cond"}, "criterion: unknown 'cond'"),
        ({"weights": (-1.0, 0.0)}, r"weights: expected λ1, λ2 >= 0"),
        ({"weights": (0.0, 0.0)}, "not both zero"),
        ({"starts": 0}, "starts: expected an integer >= 1"),
        ({"executor": "pool"}, "executor: expected a concurrent.futures.Executor"),
        ({"criterion": "qr"}, "criterion='qr' has no gradient"),
        ({"maxiter": 0}, "maxiter: expected a positive integer"),
    ],
)
def test_bad_options(paper_robot, paper_base, kwargs, match):
    options = {"rows": 30, **kwargs}
    with pytest.raises(excite.OptionError, match=match):
        optimize_excitation(paper_robot, base=paper_base, **options)


def test_infinite_velocity_limit_is_refused(pendulum):
    robot = pendulum.with_limits(qd_max=np.inf)
    with pytest.raises(excite.LimitError, match="joint 'joint1' has no finite qd_max"):
        build_problem(robot, 30)


def test_large_r_does_not_fail(paper_robot, paper_base):
    """The paper's optimiser failed for r >= 50 (Table 2); this one improves on random."""
    result = optimize_excitation(paper_robot, 100, base=paper_base, seed=0)
    random = [
        excite.condition_number(
            excite.observation_matrix(
                paper_robot, paper_base, *random_points(paper_robot, 100, rng)
            )
        )
        for rng in (np.random.default_rng(s) for s in range(5))
    ]
    assert result.n_d == 101 * 5
    assert result.cond < 0.3 * min(random)


def test_initial_points_start_the_first_start(paper_robot, paper_base):
    first = optimize_excitation(paper_robot, 20, base=paper_base, seed=4, maxiter=30)
    again = optimize_excitation(
        paper_robot, 20, base=paper_base, seed=4, maxiter=30, initial=(first.q, first.qd)
    )
    assert again.history[0, 1] == pytest.approx(first.history[-1, 1], rel=1e-9)
    with pytest.raises(excite.OptionError, match=r"initial: expected \(q, qd\) of shape \(21, 3\)"):
        optimize_excitation(paper_robot, 20, base=paper_base, initial=(first.q[:5], first.qd))


def test_workers_get_the_problem_without_meshes(paper_robot, paper_base):
    seen = []

    class Recording(concurrent.futures.ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):
            seen.append(args[0])
            return super().submit(fn, *args, **kwargs)

    assert paper_robot.visual_model is not None
    with Recording(max_workers=1) as pool:
        optimize_excitation(paper_robot, 15, base=paper_base, maxiter=2, executor=pool)
    assert seen and all(problem.robot.visual_model is None for problem in seen)
    assert seen[0].robot.model is paper_robot.model


def test_solve_checks_its_starts_and_method(paper_robot, paper_base):
    from excite.experiment.excitation import solve

    problem = build_problem(paper_robot, 15, base=paper_base)
    with pytest.raises(excite.OptionError, match="x0: expected one or more starts of 80"):
        solve(problem, [])
    with pytest.raises(excite.OptionError, match="x0: expected one or more starts"):
        solve(problem, [np.zeros(3)])
    with pytest.raises(excite.OptionError, match="method: unknown 'bogus'"):
        solve(problem, [problem.initial(np.random.default_rng(0))], method="bogus")
    result = solve(problem, [problem.initial(np.random.default_rng(0))], maxiter=3)
    assert result.starts == 1 and result.problem is problem


def test_rest_points_outside_the_limits_are_refused_before_any_work(paper_robot, paper_base):
    with pytest.raises(excite.LimitError, match="the end rest point, joint 'joint3'") as error:
        excite.exciting_trajectory(
            paper_robot, 15, base=paper_base, end=[0, 0, 50.0], model="energy"
        )
    assert (error.value.joint, error.value.value) == ("joint3", 50.0)


def test_variables_inside_keep_points_at_a_bound_movable(paper_robot, paper_base):
    """Velocities at full speed sit where sin is stationary: the gradient in their
    variables vanishes. ``inside`` starts each variable that far off, so it has one, and
    moves the points by no more than that (there q̇ = q̇_M cos(inside))."""
    problem = build_problem(paper_robot, 20, base=paper_base, seed=0)
    rng = np.random.default_rng(3)
    limits = paper_robot.limits
    q = limits.middle + 0.3 * limits.q_range * rng.uniform(-1, 1, (21, paper_robot.n))
    qd = limits.qd_max * rng.uniform(-0.8, 0.8, (21, paper_robot.n))
    full = rng.random(qd.shape) < 0.3
    qd[full] = (np.sign(qd) * limits.qd_max)[full]
    at_bound, inside = problem.variables(q, qd), problem.variables(q, qd, inside=0.1)
    assert np.abs(inside - at_bound).max() <= 0.1 + 1e-12
    moved = np.abs(problem.points(inside)[1])
    np.testing.assert_allclose(moved[full], (limits.qd_max * np.cos(0.1) + 0 * qd)[full],
                               rtol=1e-12)  # fmt: skip
    speed = slice(-paper_robot.n, None)  # each point's velocity variables, last in its row
    stuck = problem.cost_and_gradient(at_bound)[1].reshape(21, -1)[:, speed][full]
    freed = problem.cost_and_gradient(inside)[1].reshape(21, -1)[:, speed][full]
    assert np.all(np.isfinite(freed)) and np.abs(stuck).max() < 1e-9 * np.abs(freed).max()
    assert np.count_nonzero(np.abs(freed) > 1e-6 * np.abs(freed).max()) > freed.size // 2

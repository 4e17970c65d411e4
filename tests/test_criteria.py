"""Condition numbers and scaling (eq. 14-22, the Appendix, Table 2)."""

from __future__ import annotations

import numpy as np
import pytest

import excite
from excite.benchmarks.studies import random_points


def test_appendix_example_1():
    a = np.array([[4.1, 2.8], [9.7, 6.6]])
    assert excite.condition_number(a, "1") == pytest.approx(2249.4, abs=0.05)  # 13.8 * 163
    x = np.linalg.solve(a, [4.1 + 0.01, 9.7])  # the perturbed solution (A6)
    np.testing.assert_allclose(x, [0.34, 0.97], atol=1e-10)


def test_appendix_example_2():
    a = np.diag([1.0, 1e-6])
    assert excite.condition_number(a, "svd") == pytest.approx(1e6, rel=1e-12)
    assert excite.condition_number(a, "qr") == pytest.approx(1e6, rel=1e-12)


def test_measures_on_a_random_matrix():
    w = np.random.default_rng(0).normal(size=(30, 6)) @ np.diag([1, 2, 5, 10, 50, 100])
    sigma = np.linalg.svd(w, compute_uv=False)
    assert excite.condition_number(w) == pytest.approx(sigma[0] / sigma[-1], rel=1e-12)
    a = w.T @ w
    explicit = np.linalg.norm(a, "fro") * np.linalg.norm(np.linalg.inv(a), "fro")
    assert excite.condition_number(w, "frobenius") == pytest.approx(explicit, rel=1e-8)
    qr = excite.condition_number(w, "qr")
    # |r11| <= sigma1 <= sqrt(b) |r11| and |rbb| >= sigma_b ... so the estimate is within
    assert sigma[0] / sigma[-1] / np.sqrt(6) / 10 < qr < sigma[0] / sigma[-1] * np.sqrt(6) * 10


def test_orthogonal_matrix_is_perfectly_conditioned():
    q = np.linalg.qr(np.random.default_rng(1).normal(size=(20, 5)))[0]
    assert excite.condition_number(q) == pytest.approx(1.0)
    assert excite.condition_number(q, "qr") == pytest.approx(1.0)
    assert excite.condition_number(q, "frobenius") == pytest.approx(5.0)  # sqrt(b) sqrt(b)


def test_rank_deficient_is_infinite():
    w = np.ones((5, 2))
    for kind in ("svd", "qr", "frobenius"):
        assert excite.condition_number(w, kind) == np.inf


def test_scaling():
    w = np.array([[1.0, -200.0], [0.5, 3.0]])
    assert excite.scaling(w) == pytest.approx(400.0)
    assert excite.scaling(np.array([[1.0, 0.0], [2.0, 3.0]])) == np.inf


@pytest.mark.parametrize(
    ("w", "kind", "match"),
    [
        (np.eye(2), "spectral", "kind: unknown condition measure 'spectral'"),
        (np.ones(3), "svd", "W: expected a non-empty 2-D matrix"),
        (np.ones((2, 3)), "svd", "at least as many rows as columns"),
        (np.ones((3, 2)), "1", "kind='1' needs a square matrix"),
        (np.array([[1.0, np.nan], [0, 1]]), "svd", "W: non-finite value at row 0, column 1"),
    ],
)
def test_bad_input(w, kind, match):
    with pytest.raises(excite.OptionError, match=match):
        excite.condition_number(w, kind)


def test_table_2_random_sequences(paper_robot, paper_base):
    """Cond(W) of random sequences falls with r and levels off beyond r = 50 (Table 2)."""
    mean = {}
    for rows in (15, 20, 30, 50, 500):
        conds = []
        for seed in range(10):
            q, qd = random_points(paper_robot, rows, np.random.default_rng(seed))
            w = excite.observation_matrix(paper_robot, paper_base, q, qd)
            conds.append(excite.condition_number(w))
        mean[rows] = np.mean(conds)
    assert mean[15] > mean[20] > mean[30] > mean[50]
    assert mean[50] / mean[15] < 0.1  # a steep fall up to r = 50 ...
    assert mean[500] / mean[50] > 0.4  # ... then it levels off

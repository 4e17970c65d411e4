"""Measurements: validation, CSV logs, velocity estimation, noise."""

from __future__ import annotations

import numpy as np
import pytest

import excite
from excite.measurements import estimate_velocity


def log(samples=50, n=2):
    t = np.arange(samples) * 1e-3
    q = np.column_stack([np.sin(t * (j + 1)) for j in range(n)])
    qd = np.column_stack([(j + 1) * np.cos(t * (j + 1)) for j in range(n)])
    return excite.Measurements(t, q, qd, q * 2.0)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (
            {"t": np.r_[0.0, 0.002, 0.001, np.arange(3, 50) * 1e-3]},
            r"not strictly increasing at sample 2 \(0-based\)",
        ),
        ({"t": np.arange(5) * 1e-3}, "5 samples; a log needs at least 8"),
        ({"q": np.full((50, 2), np.nan)}, r"q1: non-finite value nan at sample 0 \(0-based\)"),
        ({"tau": np.zeros((50, 3))}, "widths differ"),
        ({"qd": np.zeros((49, 2))}, "qd: expected 50 rows"),
        ({"t": "abc"}, "t: expected numbers"),
    ],
)
def test_validation(change, match):
    good = log()
    fields = {"t": good.t, "q": good.q, "qd": good.qd, "tau": good.tau, **change}
    with pytest.raises(excite.DataError, match=match):
        excite.Measurements(**fields)


def test_read_only(tmp_path):
    with pytest.raises(ValueError, match="read-only"):
        log().q[0, 0] = 1.0


def test_csv_round_trip_is_exact(tmp_path):
    original = log()
    back = excite.Measurements.from_csv(original.to_csv(tmp_path / "log.csv"))
    for name in ("t", "q", "qd", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(original, name))


def test_columns_in_any_order(tmp_path):
    path = tmp_path / "log.csv"
    rows = ["tau1,q1,t"] + [f"{2 * np.sin(i / 100)},{np.sin(i / 100)},{i / 100}" for i in range(20)]
    path.write_text("\n".join(rows))
    meas = excite.Measurements.from_csv(path)
    assert meas.n == 1 and meas.qd_estimated
    np.testing.assert_allclose(meas.qd[:, 0], np.cos(meas.t), atol=1e-6)


def test_velocity_estimate_is_exact_on_polynomials():
    t = np.linspace(0.0, 1.0, 1001)
    q = np.column_stack([t**4 - 2 * t**2, 3 * t**3])
    qd = estimate_velocity(t, q)
    np.testing.assert_allclose(qd, np.column_stack([4 * t**3 - 4 * t, 9 * t**2]), atol=1e-9)
    uneven = np.sort(np.random.default_rng(0).uniform(0, 1, 400))
    rough = estimate_velocity(uneven, uneven[:, None] ** 2)
    np.testing.assert_allclose(rough[:, 0], 2 * uneven, atol=1e-9)  # central differences


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty file"),
        ("1,2,3\n4,5,6\n", "no header with a 't' column"),
        ("t,q1\n0,1\n", r"no \['tau1'\]"),
        ("t,q1,tau1\n0,1\n", "line 2 has 2 values for 3 columns"),
        ("t,q1,tau1\n0,x,1\n", "line 2, column 'q1': not a number: 'x'"),
        ("t,q1,q2,qd1,tau1,tau2\n", "1 velocity columns for 2 positions"),
        ("t,tau1\n0,1\n", "no position columns"),
        (
            "t,q1,tau1\n" + "\n".join(f"{i % 3},{i},{i}" for i in range(10)),
            "not strictly increasing",
        ),
    ],
)
def test_bad_csv(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(excite.DataError, match=match):
        excite.Measurements.from_csv(path)


def test_rows_are_sample_indices_in_arrays_and_lines_in_files(tmp_path):
    """DataError.row: 0-based sample index for arrays, the file's line number for CSV."""
    good = log()
    q = good.q.copy()
    q[7, 1] = np.inf
    with pytest.raises(excite.DataError) as array_error:
        excite.Measurements(good.t, q, good.qd, good.tau)
    assert (array_error.value.row, array_error.value.column) == (7, "q2")
    assert "sample 7 (0-based)" in str(array_error.value)
    path = tmp_path / "log.csv"
    lines = ["t,q1,tau1", "", *(f"{i / 100},{i},{i}" for i in range(12))]
    lines[2 + 7] = "0.07,inf,1"  # the 8th data row, on line 10 (a blank line counts)
    path.write_text("\n".join(lines))
    with pytest.raises(excite.DataError) as file_error:
        excite.Measurements.from_csv(path)
    assert (file_error.value.row, file_error.value.column) == (10, "q1")
    assert "at line 10" in str(file_error.value) and "0-based" not in str(file_error.value)
    assert path.read_text().splitlines()[9] == "0.07,inf,1"


def test_missing_csv(tmp_path):
    with pytest.raises(excite.DataError, match="cannot read the log"):
        excite.Measurements.from_csv(tmp_path / "none.csv")


def test_noise():
    clean = log(2000)
    noisy = clean.with_noise(tau=[0.1, 0.2], seed=1)
    np.testing.assert_allclose((noisy.tau - clean.tau).std(axis=0), [0.1, 0.2], rtol=0.1)
    np.testing.assert_array_equal(noisy.q, clean.q)
    again = clean.with_noise(tau=[0.1, 0.2], seed=1)
    np.testing.assert_array_equal(again.tau, noisy.tau)
    relative = clean.with_noise(q=0.01, relative=True, seed=2)
    expected = 0.01 * np.abs(clean.q).max(axis=0)
    np.testing.assert_allclose((relative.q - clean.q).std(axis=0), expected, rtol=0.1)
    with pytest.raises(
        excite.OptionError, match="tau: standard deviations must be finite and >= 0"
    ):
        clean.with_noise(tau=-1.0)
    with pytest.raises(excite.OptionError, match="expected a standard deviation or 2"):
        clean.with_noise(tau=[1.0, 2.0, 3.0])

"""Measurements: validation, CSV logs, velocity estimation, noise."""

from __future__ import annotations

import numpy as np
import pytest

import excite
from excite.identification.measurements import estimate_velocity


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
        ("1,2,3\n4,5,6\n", "no header; pass columns="),
        ("t,q1\n0,1\n", "no tau1.. or current1.. columns"),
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


def test_noise_on_currents():
    """A current log takes noise on its currents (relative to each joint's peak), and
    refuses noise on torques it does not hold."""
    clean = log(2000)
    currents = excite.Measurements(clean.t, clean.q, clean.qd, current=clean.tau / [2.0, 4.0])
    noisy = currents.with_noise(current=0.05, relative=True, seed=3)
    expected = 0.05 * np.abs(currents.current).max(axis=0)
    np.testing.assert_allclose((noisy.current - currents.current).std(axis=0), expected,
                               rtol=0.1)  # fmt: skip
    assert noisy.tau is None
    np.testing.assert_array_equal(noisy.q, currents.q)
    with pytest.raises(excite.OptionError, match="tau: this log has no tau to add noise to"):
        currents.with_noise(tau=0.1)


def _write(path, rows):
    path.write_text("\n".join(",".join(str(c) for c in row) for row in rows) + "\n")
    return path


def test_column_map_by_name_with_extra_columns(tmp_path):
    """A real logger's layout: its own names, currents, text columns excite ignores."""
    t = np.arange(12) * 0.01
    rows = [["timestamp", "mode", "actual_q_0", "actual_q_1", "actual_current_0",
             "actual_current_1"]]  # fmt: skip
    rows += [[ti, "RUNNING", np.sin(ti), np.cos(ti), 2 * ti, -ti] for ti in t]
    path = _write(tmp_path / "ur.csv", rows)
    columns = {"t": "timestamp", "q": ["actual_q_0", "actual_q_1"],
               "current": ["actual_current_0", "actual_current_1"]}  # fmt: skip
    log = excite.Measurements.from_csv(path, columns=columns)
    assert log.tau is None and log.qd_estimated
    np.testing.assert_allclose(log.current[:, 0], 2 * t)
    np.testing.assert_allclose(log.q[:, 1], np.cos(t))
    torque = log.to_torques([3.0, 0.5])
    np.testing.assert_allclose(torque.tau, log.current * [3.0, 0.5])
    with pytest.raises(excite.DataError, match="motor currents, not torques"):
        _ = log.torques


def test_column_map_by_index_without_header(tmp_path):
    t = np.arange(10) * 0.1
    path = _write(tmp_path / "raw.csv", [[ti, 0.5 * ti, 9.0, ti**2] for ti in t])
    log = excite.Measurements.from_csv(path, columns={"t": 0, "q": [1], "tau": [3]})
    np.testing.assert_allclose(log.tau[:, 0], t**2)
    assert log.n == 1


@pytest.mark.parametrize(
    ("columns", "error", "match"),
    [
        ({"t": "time", "q": ["q_0"], "tau": ["tau_0"]}, excite.DataError, "'time', not in"),
        ({"t": "t", "q": ["q_0"], "tau": [7]}, excite.DataError, "names column 7"),
        ({"t": "t", "q": ["q_0"]}, excite.OptionError, "'tau' or 'current'"),
        ({"t": "t", "q": ["q_0"], "torque": ["tau_0"]}, excite.OptionError, "unknown"),
        ({"t": "t", "q": ["q_0", "q_0"], "tau": ["tau_0"]}, excite.OptionError, "per joint"),
        (["t", "q_0"], excite.OptionError, "mapping"),
    ],
)
def test_column_map_errors(tmp_path, columns, error, match):
    path = _write(tmp_path / "log.csv", [["t", "q_0", "tau_0"], *[[i, i, i] for i in range(9)]])
    with pytest.raises(error, match=match):
        excite.Measurements.from_csv(path, columns=columns)


def test_velocities_estimated_when_not_given():
    t = np.linspace(0, 1, 101)
    log = excite.Measurements(t, np.sin(t)[:, None], tau=np.ones((101, 1)))
    assert log.qd_estimated
    np.testing.assert_allclose(log.qd[5:-5, 0], np.cos(t[5:-5]), atol=1e-8)
    with pytest.raises(excite.DataError, match="torques or motor currents"):
        excite.Measurements(t, np.sin(t)[:, None])


def test_resample_a_jittery_clock_with_repeated_samples():
    """Stale repeats are dropped (and counted), the clock made uniform, values kept."""
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.choice([0.0007, 0.001, 0.0013], size=400))
    q = np.column_stack([np.sin(3 * t), t**3])
    tau = np.column_stack([np.cos(3 * t), t])
    q[50], tau[50] = q[49], tau[49]  # a stale sample at a new time
    q[51], tau[51] = q[50], tau[50]
    log = excite.Measurements(t, q, np.zeros_like(q), tau)
    assert log.repeated().sum() == 2
    with pytest.warns(excite.ExciteWarning, match="dropped 2 of 400"):
        uniform = log.resample(800.0)
    np.testing.assert_allclose(np.diff(uniform.t), 1 / 800.0, rtol=1e-9)
    np.testing.assert_allclose(uniform.q[:, 0], np.sin(3 * uniform.t), atol=1e-6)
    np.testing.assert_allclose(uniform.tau[:, 1], uniform.t, atol=1e-9)
    with pytest.warns(excite.ExciteWarning), pytest.raises(excite.OptionError, match="median"):
        log.resample(5000.0)


def test_messages_show_plain_numbers():
    """numpy values in messages read as plain numbers (0.101, not np.float64(0.101))."""
    t = np.linspace(0, 1, 20)
    log = excite.Measurements(t, t[:, None], tau=t[:, None])
    with pytest.raises(excite.OptionError) as error:
        log.resample(np.float64(1e6))
    assert "1000000.0" in str(error.value) and "np.float64" not in str(error.value)
    currents = excite.Measurements(t, t[:, None], current=t[:, None])
    with pytest.raises(excite.OptionError) as error:
        currents.to_torques(np.array([0.0]))
    assert "got [0.0]" in str(error.value)


def test_stale_samples_are_found_when_velocities_are_estimated():
    """No qd column: stale q and τ still repeat, the estimated q̇ does not; resampling
    drops them and estimates q̇ again on the uniform clock."""
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.choice([0.0008, 0.001, 0.0012], size=2000))
    q, tau = np.sin(6.0 * t)[:, None], np.cos(6.0 * t)[:, None]
    q[9::10], tau[9::10] = q[8::10], tau[8::10]  # every tenth sample stale
    log = excite.Measurements(t, q, tau=tau)
    assert log.qd_estimated and log.repeated().sum() == 200
    with pytest.warns(excite.ExciteWarning, match="dropped 200 of 2000"):
        uniform = log.resample(900.0)
    assert uniform.qd_estimated
    inner = slice(20, -20)
    np.testing.assert_allclose(uniform.qd[inner, 0], 6.0 * np.cos(6.0 * uniform.t[inner]),
                               atol=1e-3)  # fmt: skip
    with pytest.raises(excite.OptionError, match="keep: expected a mask of 2000"):
        log.select(np.ones(5, dtype=bool))

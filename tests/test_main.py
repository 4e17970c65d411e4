"""The README's main job: ``python -m excite`` prints the paper robot's base parameters,
designs its exciting trajectory and writes the replay page (one run, one start)."""

from __future__ import annotations

import re

import numpy as np

from excite.__main__ import main


def test_main_job(capsys, tmp_path):
    page = tmp_path / "replay.html"
    assert main(["--starts", "1", "--html", str(page)]) == 0
    out = capsys.readouterr().out
    assert "gautier_khalil_3r: 3 joints, 15 base parameters of 30" in out
    assert "Table 6" in out
    line = next(row for row in out.splitlines() if row.startswith("ZZR1 "))
    assert re.match(
        r"ZZR1\s+-?\d+\.\d{4}\s+5\.0186\s+ZZR1 = ZZ1 \+ YY2 \+ YY3 \+ 0\.4 MZ3 \+ 0\.29 M3", line
    )
    assert re.search(r"r = 30, Cond\(W\) = [\d.]+, S = ", out)
    assert re.search(r"32 segments \(31 points and 2 rest points\), duration [\d.]+ s", out)
    rows = [line.split() for line in out.splitlines() if line.startswith("joint")][1:]
    assert len(rows) == 3
    ratios = np.array([[float(v) for v in row[1:]] for row in rows])
    assert np.all(ratios <= 1.0) and ratios[:, 1:].max() == 1.0  # time-optimal segments
    assert page.stat().st_size > 100_000 and f"open {page}" in out


def test_main_reports_bad_robot_in_one_line(capsys):
    assert main(["no_such_robot"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("excite: error: unknown robot 'no_such_robot'")
    assert len(err.strip().splitlines()) == 1


def test_main_checks_the_page_path_before_any_work(capsys, tmp_path):
    """A missing folder for --html fails at once (it used to fail after the pipeline)."""
    assert main(["--html", str(tmp_path / "missing" / "r.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("excite: error: --html: cannot write") and "no folder" in err
    assert capsys.readouterr().out == ""  # nothing computed, nothing printed


def test_main_prints_warnings_as_the_command_does(capsys, tmp_path):
    """python -m excite prints warnings as 'excite: warning: ...', with the flags' names
    (finger_edu's URDF has no acceleration limits, and implausible velocity limits)."""
    assert main(["finger_edu", "--starts", "1", "--html", "", "--no-collisions"]) == 0
    err = capsys.readouterr().err
    assert "excite: warning: " in err and "Pass --qdd-max" in err
    assert "ExciteWarning" not in err and "warnings.warn" not in err

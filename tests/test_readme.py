"""The README's measured table is what the code computes (its fast rows).

Exactly, in the environment the table names (the lock's versions, the same BLAS kernels
and CPU); elsewhere within each row's measured spread, discrete figures exact, and the
test says what differs."""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from excite.benchmarks import _measured

README = Path(__file__).resolve().parents[1] / "README.md"
CHECKED = [row for row in _measured.ROWS if row.checked]


@functools.cache
def _computed(what: str) -> str:
    row = next(row for row in _measured.ROWS if row.what == what)
    return row.compute(False)[0]


def test_the_table_has_every_row_and_names_its_environment():
    text = README.read_text()
    figures = _measured.readme_figures(text)
    assert list(figures) == [row.what for row in _measured.ROWS], (
        "README.md's table is stale: run python -m excite.benchmarks readme --readme"
    )
    assert set(_measured.readme_environment(text)) == set(_measured.environment())


def test_figures_are_what_the_code_computes_in_the_readmes_environment():
    text = README.read_text()
    differences = _measured.environment_differences(
        _measured.readme_environment(text), _measured.environment()
    )
    if differences:
        pytest.skip(
            "exact figures hold in the README's environment only; here "
            + "; ".join(differences)
            + " (the figures are checked within their spread instead)"
        )
    figures = _measured.readme_figures(text)
    for row in CHECKED:
        assert figures[row.what] == _computed(row.what), (
            f"README.md says {figures[row.what]!r} for {row.what!r}, the code "
            f"{_computed(row.what)!r} in the same environment: run .ci/refresh"
        )


@pytest.mark.parametrize("row", CHECKED, ids=lambda row: row.what[:40])
def test_figures_hold_within_their_spread(row):
    figures = _measured.readme_figures(README.read_text())
    problems = row.differences(figures[row.what], _computed(row.what), exact=False)
    assert not problems, f"{row.what}: " + "; ".join(problems)


@pytest.mark.parametrize(
    ("readme", "here", "exact", "problems"),
    [
        ("Cond 6.28, 32 segments, 36.82 s", "Cond 5.81, 32 segments, 37.49 s", False, 0),
        ("Cond 6.28, 32 segments, 36.82 s", "Cond 5.81, 32 segments, 37.49 s", True, 1),
        ("Cond 6.28, 32 segments, 36.82 s", "Cond 6.28, 33 segments, 36.82 s", False, 1),
        ("Cond 6.28, 32 segments, 36.82 s", "Cond 14.1, 32 segments, 36.82 s", False, 1),
        ("Cond 6.28, 32 segments, 36.82 s", "Cond 6.28, 32 segments", False, 1),
    ],
)
def test_a_figure_is_compared_number_by_number(readme, here, exact, problems):
    row = _measured.Row("trajectory", lambda timed: ("", "", ""), True, (2.2, 1.0, 1.45))
    assert len(row.differences(readme, here, exact=exact)) == problems


def test_environments_are_compared_part_by_part():
    here = _measured.environment()
    line = _measured.environment_line(here)
    assert _measured.parse_environment(line) == here
    other = dict(here, numpy="0.0.0")
    (difference,) = _measured.environment_differences(other, here)
    assert difference == f"numpy: README 0.0.0, here {here['numpy']}"

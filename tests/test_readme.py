"""The README's measured table is what the code computes (its fast, deterministic rows)."""

from __future__ import annotations

from pathlib import Path

import pytest

from excite import _measured

README = Path(__file__).resolve().parents[1] / "README.md"


def test_the_table_has_every_row():
    figures = _measured.readme_figures(README.read_text())
    assert list(figures) == [row.what for row in _measured.ROWS], (
        "README.md's table is stale: run python -m excite.benchmarks readme"
    )


@pytest.mark.parametrize(
    "row", [row for row in _measured.ROWS if row.checked], ids=lambda row: row.what[:40]
)
def test_figures_are_what_the_code_computes(row):
    figures = _measured.readme_figures(README.read_text())
    figure, _, _ = row.compute(False)
    assert figures.get(row.what) == figure, (
        f"README.md says {figures.get(row.what)!r} for {row.what!r}, the code {figure!r}: "
        "run python -m excite.benchmarks readme"
    )

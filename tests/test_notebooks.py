"""The notebooks run from top to bottom (stored without outputs)."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from excite.benchmarks._realdata import PANDA_LOG, data_folder

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def test_notebooks_are_found_and_stored_without_outputs():
    assert len(NOTEBOOKS) == 5
    for path in NOTEBOOKS:
        notebook = nbformat.read(path, as_version=4)
        assert all(not cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path, monkeypatch):
    if "real" in path.stem:  # reads a real robot's log that excite does not ship
        folder = data_folder()
        if folder is None or not (folder / PANDA_LOG).is_file():
            pytest.skip("the real Panda log (../shared/data/panda_gaz2019) is absent")
        monkeypatch.setenv("EXCITE_DATA", str(folder.resolve()))
    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(
        notebook,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()
    errors = [
        output
        for cell in notebook.cells
        for output in cell.get("outputs", [])
        if output.get("output_type") == "error"
    ]
    assert not errors


def test_the_notebooks_extra_runs_every_notebook():
    """pip install ".[notebooks]" brings what the notebooks use, and a front end."""
    import re

    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib

    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    extra = tomllib.loads(pyproject.read_text())["project"]["optional-dependencies"]["notebooks"]
    names = {re.split(r"[<>=\[; ]", requirement)[0] for requirement in extra}
    code = "\n".join(
        cell.source for path in NOTEBOOKS for cell in nbformat.read(path, as_version=4).cells
        if cell.cell_type == "code"
    )  # fmt: skip
    needs = {"ipykernel", "nbclient", "nbformat"}  # cvxpy is a dependency of excite itself
    if "plot_" in code or "matplotlib" in code:
        needs.add("matplotlib")
    if "rosbags" in code or "from_bag" in code or "to_joint_trajectory" in code:
        needs |= {"rosbags", "pyyaml"}  # the extra ros
    assert needs <= names, f"missing from the extra: {sorted(needs - names)}"
    assert names & {"jupyterlab", "notebook"}, "no notebook front end in the extra"

"""The lock (.ci/lock.txt) holds every package pyproject.toml asks for the tests."""

from __future__ import annotations

import re
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def _name(requirement: str) -> str:
    """A requirement's distribution name, normalised (PEP 503)."""
    name = re.split(r"[\s\[<>=!~;]", requirement.strip(), maxsplit=1)[0]
    return re.sub(r"[-_.]+", "-", name).lower()


def test_the_lock_pins_every_requirement_of_the_tests():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = {_name(r) for r in project["dependencies"] + project["optional-dependencies"]["test"]}
    pinned = {
        _name(line.split("==")[0])
        for line in (ROOT / ".ci" / "lock.txt").read_text().splitlines()
        if "==" in line and not line.startswith(("#", " "))
    }
    assert len(pinned) > 100, "the lock lost its pins"
    missing = sorted(wanted - pinned)
    assert not missing, f"{missing} are not in .ci/lock.txt: run .ci/lock"

"""One set of versions: pyproject pins == environment.yml == constraints.txt."""

from __future__ import annotations

import re
import tomllib

import yaml

from tests.conftest import REPO


def pins(lines):
    found = {}
    for line in lines:
        match = re.fullmatch(r"\s*([A-Za-z0-9_.\-]+)==([^\s;#]+)\s*", line)
        if match:
            found[match[1].lower().replace("_", "-")] = match[2]
    return found


def test_pyproject_pins_every_direct_dependency_exactly():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    for requirement in project["dependencies"] + project["optional-dependencies"]["dev"]:
        assert "==" in requirement, requirement


def test_environment_yml_and_constraints_mirror_pyproject():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    declared = pins(project["dependencies"] + project["optional-dependencies"]["dev"])
    environment = yaml.safe_load((REPO / "environment.yml").read_text())
    pip_section = next(d["pip"] for d in environment["dependencies"] if isinstance(d, dict))
    assert pins(pip_section) == declared
    constraints = pins((REPO / "constraints.txt").read_text().splitlines())
    for name, version in declared.items():
        assert constraints.get(name) == version, f"{name}: constraints.txt has {constraints.get(name)}, pyproject {version}"

"""CI installs and tests every extra the README offers: `[test]` pulls in each optional dependency group, and each is
importable where the suite runs (a missing one would turn its tests into silent skips: the python-control export in
test_identification.py, the Dask backend in test_campaign.py, the parquet table of a campaign)."""

from __future__ import annotations

import importlib
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
EXTRAS = PROJECT["optional-dependencies"]
IMPORT_NAME = {"dask[distributed]": "distributed", "pyarrow": "pyarrow", "control": "control"}


def _name(requirement: str) -> str:
    return re.split(r"[<>=!~ ;]", requirement, maxsplit=1)[0]


def test_test_extra_holds_every_other_extra():
    test = {_name(r) for r in EXTRAS["test"]}
    for extra, reqs in EXTRAS.items():
        for r in reqs:
            assert _name(r) in test, f"extra [{extra}] needs {r!r}, which [test] does not install"


def test_readme_offers_only_extras_that_exist():
    readme = (ROOT / "README.md").read_text()
    offered = set(re.findall(r'pip install -e "\.\[([a-z,]+)\]"', readme))
    for group in offered:
        for extra in group.split(","):
            assert extra in EXTRAS, f"README offers .[{extra}], pyproject has no such extra"


@pytest.mark.parametrize("requirement", sorted({_name(r) for reqs in EXTRAS.values() for r in reqs
                                                if _name(r) in IMPORT_NAME}))
def test_extra_is_installed(requirement):
    importlib.import_module(IMPORT_NAME[requirement])


def test_ci_runs_the_readme_test_command():
    ci = (ROOT / ".ci" / "run").read_text()
    readme = (ROOT / "README.md").read_text()
    cmd = '.venv/bin/pip install -e ".[test]" && .venv/bin/python -m pytest'
    assert cmd in readme and cmd in ci

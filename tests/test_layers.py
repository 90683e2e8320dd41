"""The layers hold (docs/architecture.md §2): import-linter's contract in pyproject.toml,
checked by ``lint-imports`` on the installed package, passes, and fails on an import that
points up the stack.

lint-imports reads the package from the folders an import finds.  The repository's
folders are mapped into the package (pyproject's package-dir), so the check runs on the
built wheel, installed whole in a fresh environment (tests/conftest.py), with that
environment's site-packages first on the path.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.helpers import ROOT

LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def lint_imports(site: Path, cwd: Path) -> subprocess.CompletedProcess:
    """lint-imports with the project's contract on the package installed in ``site``."""
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run([LINT_IMPORTS, ROOT / "pyproject.toml", "--no-cache"],
                          cwd=cwd, capture_output=True, text=True, timeout=300, env=env)


def test_the_import_contract_holds(wheel_env, tmp_path):
    _, site = wheel_env
    r = lint_imports(site, tmp_path)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "1 kept, 0 broken" in r.stdout


@pytest.mark.parametrize("layer, line, target", [
    ("sim", "from proactive.planner.world import MultiWorld", "proactive.planner.world"),
    ("inference", "import proactive.config", "proactive.config"),
    ("planner", "def f():\n    from proactive.runs.assemble import run_scenario\n",
     "proactive.runs.assemble"),
])
def test_an_upward_import_breaks_the_contract(wheel_env, tmp_path, layer, line, target):
    _, site = wheel_env
    copy = tmp_path / "site"
    shutil.copytree(site / "proactive", copy / "proactive",
                    ignore=shutil.ignore_patterns("__pycache__", "*.xml", "*.toml"))
    (copy / "proactive" / layer / "upward.py").write_text(f'"""An upward import."""\n{line}\n')
    r = lint_imports(copy, tmp_path)
    assert r.returncode != 0, r.stdout[-4000:]
    assert "0 kept, 1 broken" in r.stdout
    assert f"proactive.{layer}.upward -> {target}" in r.stdout, r.stdout[-4000:]

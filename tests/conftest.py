"""Shared fixtures: small floors, the thesis's ch2 world, and the built wheel installed in a
fresh virtual environment."""

from __future__ import annotations

import shutil
import site
import subprocess
import sys
import venv
from pathlib import Path

import numpy as np
import pytest

from proactive.sim.grid import Grid
from proactive.sim.motion import Floor
from tests.helpers import ROOT


@pytest.fixture(scope="session")
def ch2_floor() -> Floor:
    return Floor(Grid(5, 5), (13, 14, 20), (), 0.2)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


@pytest.fixture
def quiet_mujoco():
    """MuJoCo's own warning text (printed, and appended to MUJOCO_LOG.TXT) muted."""
    import mujoco

    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda text: None)
    yield
    mujoco.set_mju_user_warning(previous)


@pytest.fixture(scope="session")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the working tree (setuptools would reuse whatever an
    earlier build left in the tree's build/ folder, modules since removed included)."""
    out = tmp_path_factory.mktemp("wheel")
    src = tmp_path_factory.mktemp("source") / "proactive"
    top = {".git", ".venv", "build", "runs", "docs", "experiments", ".pytest_cache",
           ".ruff_cache", ".hypothesis"}

    def skip(folder: str, names: list[str]) -> set[str]:
        return {n for n in names if (Path(folder) == ROOT and n in top)
                or n == "__pycache__" or n.endswith(".egg-info")}

    shutil.copytree(ROOT, src, ignore=skip)
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(out), str(src)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    (whl,) = out.glob("proactive-*.whl")
    return whl


@pytest.fixture(scope="session")
def wheel_env(wheel, tmp_path_factory) -> tuple[Path, Path]:
    """A fresh virtual environment with the wheel installed: (its python, its
    site-packages).  The dependencies (numpy, mujoco, ...) come from this interpreter's
    site-packages, which a .pth line adds after the fresh one's own; this interpreter's
    editable install is not seen there (a folder a .pth line adds has its own .pth files
    left unread)."""
    env_dir = tmp_path_factory.mktemp("wheel-env") / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    py = env_dir / "bin" / "python"
    where = "import sysconfig; print(sysconfig.get_path('purelib'))"
    purelib = Path(subprocess.run([py, "-c", where], capture_output=True, text=True,
                                  check=True).stdout.strip())
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q",
                        "--no-deps", "--no-index", str(wheel)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    deps = [p for p in site.getsitepackages() if Path(p).is_dir()]
    (purelib / "deps.pth").write_text("\n".join(deps) + "\n")
    return py, purelib

"""The built wheel, installed into a fresh virtual environment, runs physics from outside the
repository, and imports whole from its root: one import package (``proactive``), its MJCF and
scenarios as package data."""

from __future__ import annotations

import os
import subprocess
import zipfile
from pathlib import Path

from tests.helpers import ROOT

SCRIPT = """
import json, sys
import proactive
assert "site-packages" in proactive.__file__, proactive.__file__
sc = proactive.load_scenario("ch4-multi", overrides={
    "floor.rows": 2, "floor.cols": 3, "robot1.start": 5, "robot1.goal": 0, "robot2.start": 3,
    "robot2.goal": 2, "inference.kernels": [0, 5], "loop.batches": 1,
    "loop.trajectories": 1, "loop.length": 2, "loop.backend": "physics",
    "physics.calibration_samples": 5, "physics.cache": "", "physics.threads": 1})
run = proactive.run(sc, out="run")
print(json.dumps({"steps": run.summary["batches"][0]["steps"],
                  "poses": list(run.trajectories["poses"].shape),
                  "replay": run.replay_path is not None,
                  "scenarios": len(proactive.builtin_scenarios())}))
"""


def test_the_wheel_holds_one_package_with_its_models_and_scenarios(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if ".dist-info" not in n}
    assert tops == {"proactive"}
    for f in ("proactive/models/robot.xml", "proactive/models/scene.xml",
              "proactive/scenarios/ch4-multi.toml", "proactive/sim/physics.py",
              "proactive/inference/laplace.py", "proactive/planner/em.py", "proactive/cli.py"):
        assert f in names, f


def test_the_installed_wheel_runs_physics_outside_the_repository(wheel_env, tmp_path):
    py, _ = wheel_env
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([py, "-I", "-c", SCRIPT], cwd=work, capture_output=True, text=True,
                       timeout=300, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    import json

    got = json.loads(r.stdout.strip().splitlines()[-1])
    assert got["steps"] == 2 and got["poses"][0] == 1 and got["replay"]
    assert got["scenarios"] >= 10
    assert (work / "run" / "summary.json").is_file()
    r = subprocess.run([py.parent / "proactive", "plan", "ch3-plan", "--out", "plan",
                        "--quiet"], cwd=work, capture_output=True, text=True, timeout=300,
                       env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (work / "plan" / "plan.npz").is_file()


def test_the_repository_root_does_not_shadow_the_installed_wheel(wheel_env):
    """Python started at the repository root (which comes first on sys.path) imports the
    installed package whole: no folder there is named proactive."""
    py, purelib = wheel_env
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([py, "-c", "import proactive.sim, proactive.planner.loops, proactive.cli; "
                        "print(proactive.sim.__file__); print(proactive.planner.__file__)"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    for line in r.stdout.split():
        assert Path(line).is_relative_to(purelib), line

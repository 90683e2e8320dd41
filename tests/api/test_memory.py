"""Every size key is guarded: a run, plan, calibration or sweep whose estimated memory
(app/runs/footprint.py) exceeds the limit is refused in one line before it allocates."""

from __future__ import annotations

import time

import numpy as np
import pytest

import proactive
from proactive.runs.footprint import footprint
from tests.helpers import proactive as cli

SMALL = {"floor": {"rows": 4, "cols": 4}, "loop": {"trajectories": 20, "length": 5}}


def refusal(call) -> proactive.ScenarioError:
    t0 = time.perf_counter()
    with pytest.raises(proactive.ScenarioError) as info:
        call()
    assert time.perf_counter() - t0 < 5 and "\n" not in str(info.value)
    assert "GiB" in str(info.value) and "PROACTIVE_MEMORY_LIMIT" in str(info.value)
    return info.value


def test_a_billion_trajectories_on_a_4x4_floor_are_refused_in_one_line(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text("[floor]\nrows = 4\ncols = 4\n[loop]\nbatches = 1000000000\n"
                    "trajectories = 1000000000\n")
    r = cli("run", path, "--out", tmp_path / "run", timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert f"{path}: loop.trajectories: 1000000000 trajectories x 10 steps need about" \
        in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("overrides, key, words", [
    ({"loop.algorithm": "single", "loop.batches": 10**6, "loop.trajectories": 10**5},
     "loop.trajectories", "1000000 batches x 100000 trajectories x 5 steps"),
    ({"loop.length": 10**12}, "loop.trajectories", "20 trajectories x 1000000000000 steps"),
    ({"loop.algorithm": "single", "loop.batches": 10**9, "loop.trajectories": 1},
     "loop.batches", "1000000000 batches need"),
    ({"loop.backend": "physics", "physics.calibration_samples": 10**10},
     "physics.calibration_samples", "10000000000 calibration samples"),
    ({"loop.backend": "physics", "loop.trajectories": 10**8},
     "loop.trajectories", "(poses "),
])
def test_each_size_key_is_named_when_it_is_too_big(overrides, key, words):
    err = refusal(lambda: proactive.run(proactive.load_scenario(SMALL, overrides), out="x"))
    assert err.key == key and words in err.problem, str(err)


def test_a_plan_needs_no_trajectories_but_a_sweep_needs_its_trials(tmp_path):
    sc = proactive.load_scenario({**SMALL, "robot1": {"planner": "vi"}},
                                 {"loop.trajectories": 10**12})
    assert proactive.plan(sc).value > 0  # plan rolls nothing out
    ok = proactive.load_scenario(SMALL)
    err = refusal(lambda: proactive.sweep(ok, tmp_path / "s", trials=10**12))
    assert err.key == "trials" and "1000000000000 trials x 2 arms x 1 batches" in err.problem
    assert not (tmp_path / "s").exists()
    r = cli("calibrate", "ch2", "--set", "physics.calibration_samples=10000000000",
            "--out", tmp_path / "cal", timeout=60)
    assert r.returncode == 2 and "physics.calibration_samples" in r.stderr
    assert not (tmp_path / "cal").exists()


def test_workers_multiply_a_sweeps_runs():
    sc = proactive.load_scenario(SMALL)
    one = footprint(sc, trials=4, arms=2, workers=1)
    two = footprint(sc, trials=4, arms=2, workers=2)
    assert two["trajectories"] == 2 * one["trajectories"]
    assert two["sweep records"] == one["sweep records"] > 0


@pytest.mark.parametrize("robot1", [None, {"planner": "vi"}])
def test_the_trajectory_estimate_covers_what_a_run_keeps(tmp_path, robot1):
    raw = {**SMALL, "loop": {"algorithm": "multi" if robot1 else "single", "batches": 3,
                             "trajectories": 7, "length": 6}}
    if robot1:
        raw["robot1"] = robot1
    sc = proactive.load_scenario(raw)
    run = proactive.run(sc, out=tmp_path / "run")
    kept = sum(a.nbytes for a in run.trajectories.values() if isinstance(a, np.ndarray))
    assert 0 < kept <= footprint(sc)["trajectories"]

"""The Python API of scenario scripts: loading, building in code, running, and the
examples/ scripts, run as a user runs them."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import proactive
from tests.helpers import ROOT, SCENARIOS

TINY = {"loop.batches": 2, "loop.trajectories": 3, "loop.length": 4}


def test_bundled_names_and_paths_give_the_same_scenario():
    assert "ch4-multi" in proactive.builtin_scenarios()
    by_name = proactive.load_scenario("ch4-multi")
    by_path = proactive.load_scenario(SCENARIOS / "ch4-multi.toml")
    assert by_name == by_path


def test_overrides_as_python_values_or_set_strings():
    a = proactive.load_scenario("ch2", overrides={"floor.obstacles": [12], "loop.batches": 3})
    b = proactive.load_scenario("ch2", overrides=["floor.obstacles=[12]", "loop.batches=3"])
    assert a == b and a.floor.obstacles == (12,) and a.loop.batches == 3
    assert proactive.load_scenario("ch2", seed=9).seed == 9


@pytest.mark.parametrize("build, key", [
    (lambda: proactive.Scenario(floor=proactive.Floor(rows=3, cols=3),
                                robot2=proactive.Robot2(goal=99)), "robot2.goal"),
    (lambda: proactive.Robot2(goal=1, policy="nonsense"), "robot2.policy"),
    (lambda: proactive.Loop(trajectories=-5), "loop.trajectories"),
    (lambda: proactive.Floor(rows=3, cols=3, shelves=[4, 4]), "floor.shelves"),
    (lambda: proactive.Scenario(floor=proactive.Floor(rows=3, cols=3, shelves=[2])),
     "robot2.goal"),  # the default goal (cols - 1) is a shelf
    (lambda: proactive.load_scenario("no-such-scenario"), "-"),
    (lambda: proactive.load_scenario("ch2", overrides={"loop.nope": 1}), "loop.nope"),
])
def test_mistakes_in_code_are_scenario_errors_with_one_line(build, key):
    with pytest.raises(proactive.ScenarioError) as err:
        build()
    assert err.value.key == key and "\n" not in str(err.value)


def test_a_scenario_built_in_code_equals_its_toml(tmp_path):
    from proactive.config import scenario_to_toml

    sc = proactive.Scenario(floor=proactive.Floor(rows=3, cols=4, obstacles=(5,)),
                            robot1=proactive.Robot1(goal=0), seed=np.int64(4))
    assert sc.robot2.goal == 3 and sc.robot1.start == 11 and type(sc.seed) is int
    (tmp_path / "s.toml").write_text(scenario_to_toml(sc))
    assert proactive.load_scenario(tmp_path / "s.toml") == sc


def test_run_returns_a_run_with_its_folder(tmp_path):
    sc = proactive.load_scenario("ch4-multi", overrides=TINY)
    run = proactive.run(sc, out=tmp_path / "r")
    assert run.path == tmp_path / "r" and (run.path / "summary.json").is_file()
    assert len(run.summary["batches"]) == 2 and run.summary["goal_reach_rate"] is not None
    assert run.trajectories["states"].shape == (6, 5, 2)
    assert run.posterior["pi_hat"].shape == (625, 5)  # n * n joint states, no sink row
    assert run.scenario == sc and len(run.metrics) == 2 and (run.plots / "l1.png").is_file()
    assert run.replay_path is None  # a discrete run has no poses to replay
    again = proactive.open_run(run.path)
    assert again.summary == run.summary
    with pytest.raises(proactive.ScenarioError, match="already exists"):
        proactive.run(sc, out=run.path)


def test_infer_plan_and_sweep(tmp_path):
    sc = proactive.load_scenario("ch2", overrides={"loop.trajectories": 50})
    data = proactive.run(sc, out=tmp_path / "data").trajectories["states"]
    fit = proactive.infer(sc, data, tmp_path / "fit")
    assert fit.summary["final_l1"] == pytest.approx(
        proactive.open_run(tmp_path / "data").summary["final_l1"])
    p = proactive.plan("ch3-plan")
    assert p.pi1.shape == (626, 5) and 0 < p.value < 10 and p.path is None
    doc = proactive.sweep(proactive.load_scenario("ch4-multi", overrides=TINY),
                          tmp_path / "sweep", trials=2)
    assert doc["trials"] == 2 and set(doc["aggregates"]) == {"active", "passive"}
    assert (tmp_path / "sweep" / "plots" / "l1.png").is_file()


@pytest.mark.parametrize("script, args, expect", [
    ("custom_floor.py", ["--batches", "2", "--trajectories", "3"], "custom-floor: 2 batches"),
    ("parameter_study.py", ["--nu0", "1", "3", "--seeds", "1", "--batches", "2"], "nu0"),
])
def test_examples_run(tmp_path, script, args, expect):
    r = subprocess.run([sys.executable, ROOT / "examples" / script, "--out", tmp_path / "o",
                        *args], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert expect in r.stdout


def test_a_floor_too_big_for_memory_is_refused_before_it_is_built(monkeypatch):
    import time

    t0 = time.perf_counter()
    with pytest.raises(proactive.ScenarioError) as err:
        proactive.run(proactive.load_scenario("ch2", overrides={
            "floor.rows": 100_000, "floor.cols": 100_000, "floor.obstacles": []}), out="x")
    assert err.value.key == "floor" and "GiB" in str(err.value) and "limit" in str(err.value)
    assert time.perf_counter() - t0 < 5
    monkeypatch.setenv("PROACTIVE_MEMORY_LIMIT", "0.0001")  # 100 kB: even ch4-multi is too big
    with pytest.raises(proactive.ScenarioError, match="joint model"):
        proactive.plan("ch4-multi")
    monkeypatch.setenv("PROACTIVE_MEMORY_LIMIT", "1")
    assert proactive.plan("ch4-multi").value > 0


def test_the_cli_refuses_a_huge_floor_with_one_line(tmp_path):
    from tests.helpers import proactive as cli

    r = cli("run", "ch2", "--set", "floor.rows=300", "--set", "floor.cols=300",
            "--set", "floor.obstacles=[]", "--out", tmp_path / "big", timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "needs about" in r.stderr and not (tmp_path / "big").exists()

"""The real ``proactive`` command in a subprocess, on tiny budgets."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers import ROOT, proactive

CH2 = ROOT / "scenarios" / "ch2.toml"
SMALL = ["--set", "loop.trajectories=300", "--quiet"]



def numbers(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in ("timings", "versions", "batches")} | {
        "batches": [{k: v for k, v in b.items() if k not in ("inference_seconds", "voi_seconds")}
                    for b in summary["batches"]]}


def test_help_lists_the_subcommands():
    r = proactive("--help")
    assert r.returncode == 0
    for cmd in ("run", "infer"):
        assert cmd in r.stdout


def test_run_writes_the_run_folder(tmp_path):
    out = tmp_path / "run"
    r = proactive("run", CH2, "--out", out, *SMALL)
    assert r.returncode == 0, r.stderr
    for f in ("summary.json", "metrics.csv", "trajectories.npz", "posterior.npz", "scenario.toml",
              "plots/policy.png", "plots/visits.png", "plots/fit.png", "plots/nu.png"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "seed", "final_l1", "final_error_fraction", "batches", "timings",
                "versions"):
        assert key in s
    assert s["timings"]["inference"] > 0 and s["timings"]["total"] >= s["timings"]["inference"]
    assert 0 <= s["final_error_fraction"] <= 1
    with np.load(out / "posterior.npz") as p:
        assert p["pi_hat"].shape == (25, 5) and p["mu"].shape == p["nu"].shape == (125,)
        assert np.allclose(p["pi_hat"].sum(axis=1), 1)
    with np.load(out / "trajectories.npz") as t:
        assert t["states"].shape == (300, 11)
    # no temporary folders left beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_same_seed_same_numbers_and_seed_changes_them(tmp_path):
    runs = {}
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        r = proactive("run", CH2, "--out", tmp_path / name, "--seed", seed, *SMALL)
        assert r.returncode == 0, r.stderr
        runs[name] = numbers(json.loads((tmp_path / name / "summary.json").read_text()))
    assert runs["a"] == runs["b"]
    assert runs["a"]["seed"] == 3 and runs["a"]["final_l1"] != runs["c"]["final_l1"]
    a = np.load(tmp_path / "a" / "posterior.npz")["mu"]
    assert np.array_equal(a, np.load(tmp_path / "b" / "posterior.npz")["mu"])


def test_pgpe_outcome_is_selectable(tmp_path):
    r = proactive("run", CH2, "--out", tmp_path / "p", *SMALL, "--set", "inference.estimator=pgpe",
                  "--set", "inference.likelihood=outcome", "--set", "inference.samples=200",
                  "--set", "inference.step=auto")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert s["estimator"] == "pgpe" and s["likelihood"] == "outcome" and s["iterations"] >= 120


def test_infer_fits_given_trajectories(tmp_path):
    r = proactive("run", CH2, "--out", tmp_path / "run", *SMALL)
    assert r.returncode == 0, r.stderr
    r = proactive("infer", CH2, "--data", tmp_path / "run" / "trajectories.npz",
                  "--out", tmp_path / "inf", "--quiet")
    assert r.returncode == 0, r.stderr
    a = json.loads((tmp_path / "run" / "summary.json").read_text())
    b = json.loads((tmp_path / "inf" / "summary.json").read_text())
    assert a["final_l1"] == pytest.approx(b["final_l1"])


def test_existing_output_needs_force(tmp_path):
    out = tmp_path / "run"
    assert proactive("run", CH2, "--out", out, *SMALL).returncode == 0
    r = proactive("run", CH2, "--out", out, *SMALL)
    assert r.returncode == 2 and "--force" in r.stderr
    assert proactive("run", CH2, "--out", out, *SMALL, "--force").returncode == 0


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = "[floor]\nrows = 3\ncols = 3\n[loop]\ntrajectories = 50\n"


@pytest.mark.parametrize("text, key", [
    ("[floor\nrows = 3", "-"),                                          # malformed TOML
    (GOOD + "[inference]\nfoo = 1\n", "inference.foo"),                 # unknown key
    (GOOD.replace("rows = 3", 'rows = "3"'), "floor.rows"),             # wrong type
    (GOOD + "[robot2]\ngoal = 9\n", "robot2.goal"),                     # cell off the floor
    (GOOD.replace("cols = 3", "cols = 3\nobstacles = [2]"), "robot2.goal"),  # goal in a sink
    (GOOD + "[inference]\ntemperature = 0.0\n", "inference.temperature"),
    (GOOD.replace("cols = 3", "cols = 3\nslip = 1.5"), "floor.slip"),
])
def test_bad_scenarios_exit_2_with_one_line(tmp_path, text, key):
    bad = _write(tmp_path, text)
    out = tmp_path / "out"
    r = proactive("run", bad, "--out", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert str(bad) in lines[0] and key in lines[0] and "Traceback" not in r.stderr
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_non_toml_file_and_bad_override(tmp_path):
    png = tmp_path / "x.toml"
    png.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    r = proactive("run", png, "--out", tmp_path / "o")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and str(png) in r.stderr
    r = proactive("run", CH2, "--out", tmp_path / "o", "--set", "inference.nope=1")
    assert r.returncode == 2 and "inference.nope" in r.stderr
    r = proactive("run", CH2, "--out", tmp_path / "o", "--set", "flor.rows=3")
    assert r.returncode == 2 and r.stderr.startswith("proactive: error: --set: flor.rows: ")
    assert not (tmp_path / "o").exists()


def test_library_names_arguments_and_the_cli_names_flags(tmp_path):
    """The API's errors speak of its arguments (out, force=True, overrides); the CLI's of
    the flags that set them (--out, --force, --set)."""
    import proactive as api
    from proactive.cli import in_flags

    out = tmp_path / "run"
    sc = api.load_scenario(CH2, {"loop.trajectories": 50})
    api.run(sc, out)
    with pytest.raises(api.ScenarioError) as err:
        api.run(sc, out)
    assert str(err.value) == f"{out}: out: already exists (pass force=True to replace it)"
    assert in_flags(err.value) == f"{out}: --out: already exists (pass --force to replace it)"
    with pytest.raises(api.ScenarioError) as err:
        api.load_scenario(CH2, ["flor.rows=3"])
    assert str(err.value).startswith("overrides: flor.rows: unknown section")
    assert in_flags(err.value).startswith("--set: flor.rows: unknown section")
    r = proactive("run", CH2, "--out", out, *SMALL)
    assert r.returncode == 2 and f"{out}: --out: already exists (pass --force" in r.stderr


@pytest.mark.parametrize("arrays, key, problem", [
    ({"states": np.zeros((4, 3, 2), dtype=np.int64)}, "states", "shape"),
    ({"states": np.array([[0, 1, 99]])}, "states", "off the floor"),
    ({"states": np.array([[0.0, 1.0]])}, "states", "integer"),
    ({"cells": np.array([[0, 1]])}, "states", "missing"),
    ({"states": np.array([[0, 24]])}, "states", "not a possible move"),
])
def test_bad_trajectory_files_exit_2(tmp_path, arrays, key, problem):
    data = tmp_path / "d.npz"
    np.savez(data, **arrays)
    out = tmp_path / "out"
    r = proactive("infer", CH2, "--data", data, "--out", out)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and problem in lines[0] and str(data) in lines[0]
    assert not out.exists()


def test_not_an_npz_file(tmp_path):
    data = tmp_path / "d.npz"
    data.write_text("hello")
    r = proactive("infer", CH2, "--data", data, "--out", tmp_path / "out")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_diverging_pgpe_is_one_line_and_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    r = proactive("run", CH2, "--out", out, *SMALL, "--set", "inference.estimator=pgpe",
                  "--set", "inference.likelihood=outcome", "--set", "inference.step=1000.0",
                  "--set", "inference.samples=20")
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "diverged" in r.stderr
    assert not out.exists()


TWO = ("[floor]\nrows = 3\ncols = 3\nslip = 0.0\nobstacles = [4]\n"
       "[robot2]\npolicy = \"repulsive\"\ngoal = 2\nstart = 6\n"
       "[robot1]\nstart = 8\ngoal = 0\nplanner = \"vi\"\n"
       "[inference]\nkernels = [0, 2, 6, 8]\nsigma = 2.0\nmobile_kernel = true\n"
       "[loop]\nalgorithm = \"multi\"\nbatches = 3\ntrajectories = 3\nlength = 5\n")


@pytest.mark.parametrize("old, new, key", [
    ("goal = 0\nplanner", "goal = 4\nplanner", "robot1.goal"),          # goal in a sink
    ("[robot1]\nstart = 8", "[robot1]\nstart = 6", "robot1.start"),    # on robot2's start
    ('planner = "vi"', 'planner = "astar"', "robot1.planner"),         # unknown planner
])
def test_bad_two_robot_scenarios_exit_2(tmp_path, old, new, key):
    assert old in TWO
    bad = _write(tmp_path, TWO.replace(old, new))
    r = proactive("run", bad, "--out", tmp_path / "out")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and str(bad) in lines[0]
    assert not (tmp_path / "out").exists()


def test_two_robot_run_and_plan(tmp_path):
    sc = _write(tmp_path, TWO, "two.toml")
    r = proactive("run", sc, "--out", tmp_path / "run", "--quiet")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert len(s["batches"]) == 3 and 0 <= s["goal_reach_rate"] <= 1
    assert 0 <= s["collision_rate"] <= 1
    for f in ("l1.png", "goals.png", "policy_robot1_at_start.png", "omega.png", "error.png"):
        assert (tmp_path / "run" / "plots" / f).is_file()
    with np.load(tmp_path / "run" / "trajectories.npz") as t:
        assert t["states"].shape == (9, 6, 2) and t["actions1"].shape == (9, 5)
    r = proactive("plan", sc, "--out", tmp_path / "plan", "--quiet")
    assert r.returncode == 0, r.stderr
    with np.load(tmp_path / "plan" / "plan.npz") as p:
        assert p["V"].shape == (82,) and p["pi1"].shape == (82, 5)
        assert np.allclose(p["pi1"].sum(axis=1), 1)
    assert (tmp_path / "plan" / "plan.png").is_file()  # the plan drawn, robot2 at its start


def test_schema_prints_or_writes_the_scenario_schema(tmp_path):
    from proactive.config import scenario_schema

    r = proactive("schema")
    assert r.returncode == 0 and json.loads(r.stdout) == scenario_schema()
    assert proactive("schema", "--out", tmp_path / "s.json").returncode == 0
    assert json.loads((tmp_path / "s.json").read_text()) == scenario_schema()
    r = proactive("schema", "--out", tmp_path / "no" / "s.json")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "cannot write" in r.stderr


def test_a_two_robot_run_prints_its_regret_and_least_exact_goal_chance(tmp_path):
    out = tmp_path / "cb"
    r = proactive("run", ROOT / "scenarios" / "corridor-bay.toml", "--out", out,
                  "--set", "loop.batches=2")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    low = min(b["goal_probability"] for b in s["batches"])
    assert 0.0 <= low <= 1.0
    assert f"goal reach       {s['goal_reach_rate']:.3f} (least exact chance in a batch " \
           f"{low:.3f})" in r.stdout
    assert f"cum. regret      {s['cumulative_regret']:.3f}" in r.stdout

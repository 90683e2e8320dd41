"""Sweeps over trials (planner/sweep.py, ``proactive sweep``) on tiny budgets."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from proactive import api as proactive_api
from proactive import cli
from proactive.config import ScenarioError, load_scenario
from proactive.runs.sweep import (
    ARMS,
    KNOWN_ARMS,
    LocalExecutor,
    SerialExecutor,
    aggregate,
    arm_overrides,
    arm_scenario,
    batches_to_reach,
    check_arms,
    fingerprint,
    mean_ci,
    run_sweep,
    run_trial,
    trial_seeds,
)
from tests.helpers import ROOT, proactive

TWO = """\
name = "tiny2"
seed = 3
[floor]
rows = 3
cols = 3
slip = 0.1
[robot2]
policy = "repulsive"
goal = 2
temperature = 1.0
start = 6
[robot1]
start = 8
goal = 0
planner = "vi"
[inference]
kernels = [0, 4, 8]
mobile_kernel = true
temperature = 0.5
estimator = "laplace"
known_threshold = 0.8
nu_min = 0.4
[loop]
algorithm = "multi"
batches = 3
trajectories = 2
length = 5
"""

ONE = """\
name = "tiny1"
seed = 5
[floor]
rows = 3
cols = 3
slip = 0.1
[robot2]
policy = "goal"
goal = 2
[inference]
kernels = [0, 4, 8]
estimator = "laplace"
known_threshold = 0.5
[loop]
algorithm = "single"
batches = 3
trajectories = 2
length = 5
"""


def scenario_file(tmp_path: Path, text: str = TWO) -> Path:
    p = tmp_path / "scenario.toml"
    p.write_text(text)
    return p


TIMINGS = ("inference_seconds", "voi_seconds")
"""A batch record's timings, which differ from run to run."""


def numbers(doc: dict) -> dict:
    """sweep.json without timings, run bookkeeping and versions."""
    def summ(s):
        return {k: v for k, v in s.items() if k != "timings"} | {
            "batches": [{k: v for k, v in b.items() if k not in TIMINGS}
                        for b in s["batches"]]}
    return {"entries": [e | {"summary": summ(e["summary"])} for e in doc["entries"]],
            "aggregates": doc["aggregates"], "batches_to_reach": doc["batches_to_reach"],
            "seed": doc["seed"], "trials": doc["trials"]}



def test_trial_seeds_are_stable_when_trials_grow():
    s3, s10 = trial_seeds(7, 3), trial_seeds(7, 10)
    assert s10[:3] == s3
    assert len(set(s10)) == 10 and all(isinstance(s, int) and s >= 0 for s in s10)
    assert trial_seeds(8, 3) != s3


def test_mean_ci_and_batches_to_reach():
    assert mean_ci([0.5]) == {"mean": 0.5, "ci": 0.0}
    d = mean_ci([[1.0, 2.0], [3.0, 2.0]])
    assert d["mean"] == [2.0, 2.0] and d["ci"][1] == 0.0
    assert d["ci"][0] == pytest.approx(1.96 * np.std([1, 3], ddof=1) / np.sqrt(2))
    assert d["lo"][0] == pytest.approx(2 - d["ci"][0])
    assert d["hi"][0] == pytest.approx(2 + d["ci"][0])
    agg = {"active": {"batch": [1, 2, 3], "error_fraction": {"mean": [0.5, 0.3, 0.1]}},
           "passive": {"final": {"error_fraction": {"mean": 0.3}}}}
    assert batches_to_reach(agg) == 2
    agg["passive"]["final"]["error_fraction"]["mean"] = 0.05
    assert batches_to_reach(agg) is None


def test_run_trial_arrays(tmp_path):
    sc = load_scenario(scenario_file(tmp_path))
    r = run_trial(sc, 0, 11, "passive")
    assert (r["trial"], r["seed"], r["arm"]) == (0, 11, "passive")
    s = r["summary"]
    assert s["seed"] == 11 and s["active"] is False and "versions" not in s
    a = r["arrays"]
    assert a["omega_map"].shape == a["error_map"].shape == (9,)
    assert a["pi_hat"].shape == (81, 5) and "start_distribution" not in a
    assert np.all(a["omega_map"] >= 0) and np.all(a["error_map"][np.isfinite(a["error_map"])] >= 0)
    assert "pi_hat" not in run_trial(sc, 1, 11, "active")["arrays"]


def test_serial_and_pool_agree_and_arms_share_seeds(tmp_path):
    sc = load_scenario(scenario_file(tmp_path))
    a = proactive_api.sweep(sc, tmp_path / "serial", 3)  # in this process, plus the plots
    b = run_sweep(sc, 3, tmp_path / "pool", executor=LocalExecutor(2), progress=False)
    assert numbers(a) == numbers(b)
    assert numbers(run_sweep(sc, 3, tmp_path / "serial", executor=SerialExecutor(),
                             progress=False)) == numbers(a)
    assert numbers(json.loads((tmp_path / "pool" / "sweep.json").read_text())) == numbers(a)
    seeds = trial_seeds(sc.seed, 3)
    assert [(e["trial"], e["arm"]) for e in a["entries"]] == [(t, arm) for t in range(3)
                                                             for arm in ARMS]
    for e in a["entries"]:
        assert e["seed"] == seeds[e["trial"]] == e["summary"]["seed"]
        assert e["summary"]["active"] is (e["arm"] == "active")
    for arm in ARMS:
        agg = a["aggregates"][arm]
        assert agg["runs"] == 3 and agg["batch"] == [1, 2, 3]
        efs = [e["summary"]["final_error_fraction"] for e in a["entries"] if e["arm"] == arm]
        assert agg["final"]["error_fraction"]["mean"] == pytest.approx(np.mean(efs))
        assert all(0 <= g <= 1 for g in agg["goal_fraction"]["mean"])
        assert agg["final"]["goal_reach_rate"] is not None
    assert "batches_to_reach" in a
    out = tmp_path / "serial"
    for f in ("scenario.toml", "plots/l1.png", "plots/error_fraction.png", "plots/goals.png",
              "plots/omega.png", "plots/error_map_active.png", "plots/error_map_passive.png",
              "plots/policy.png", "trials/002-passive.json", "trials/002-passive.npz"):
        assert (out / f).is_file(), f
    assert not (out / "plots" / "start_distribution.png").exists()
    assert not list((out / "trials").glob(".*"))  # no temporary files left


def test_single_robot_sweep(tmp_path):
    sc = load_scenario(scenario_file(tmp_path, ONE))
    d = proactive_api.sweep(sc, tmp_path / "one", 2)
    assert d["aggregates"]["active"]["goal_fraction"] is None
    assert d["aggregates"]["passive"]["final"]["goal_reach_rate"] is None
    for arm in ARMS:
        agg = d["aggregates"][arm]
        for key in ("regret", "value", "decision_error", "cumulative_regret"):
            assert agg[key] is None and agg["final"][key] is None
        assert agg["final"]["excess_regret"] is None
        assert agg["final"]["excess_regret_fraction"] is None
    assert d["arms"] == ["active", "passive"]
    for f in ("l1.png", "error_fraction.png", "omega.png", "start_distribution.png",
              "error_map_active.png", "policy.png"):
        assert (tmp_path / "one" / "plots" / f).is_file(), f
    for f in ("goals.png", "regret.png", "cumulative_regret.png", "decision_error.png"):
        assert not (tmp_path / "one" / "plots" / f).exists(), f
    with np.load(tmp_path / "one" / "trials" / "001-active.npz") as z:
        assert z["start_distribution"].shape == (9,)
        assert z["start_distribution"].sum() == pytest.approx(1.0)


def test_resume_reuses_finished_runs_and_recomputes_missing(tmp_path):
    sc = load_scenario(scenario_file(tmp_path))
    out = tmp_path / "sw"
    first = run_sweep(sc, 2, out, progress=False)
    t = out / "trials"
    for ext in ("json", "npz"):
        (t / f"001-passive.{ext}").unlink()
    doc = json.loads((t / "000-active.json").read_text())
    doc["summary"]["final_l1"] = 12345.0
    (t / "000-active.json").write_text(json.dumps(doc))
    kept = [t / f"{s}.{ext}" for s in ("000-active", "000-passive", "001-active")
            for ext in ("json", "npz")]
    mtimes = {p: p.stat().st_mtime_ns for p in kept}
    time.sleep(0.02)
    again = run_sweep(sc, 2, out, progress=False)
    assert again["reused"] == 3
    by = {(e["trial"], e["arm"]): e for e in again["entries"]}
    assert by[(0, "active")]["summary"]["final_l1"] == 12345.0  # reused, not recomputed
    assert {p: p.stat().st_mtime_ns for p in kept} == mtimes
    old = {(e["trial"], e["arm"]): e for e in numbers(first)["entries"]}
    assert numbers(again)["entries"][3] == old[(1, "passive")]  # recomputed identically
    # growing the sweep keeps the finished trials
    grown = run_sweep(sc, 3, out, progress=False)
    assert grown["reused"] == 4 and len(grown["entries"]) == 6
    assert grown["entries"][0]["summary"]["final_l1"] == 12345.0


def test_another_scenario_or_seed_in_the_folder_is_refused(tmp_path, capsys):
    f = scenario_file(tmp_path)
    out = tmp_path / "sw"
    assert cli.main(["sweep", str(f), "--trials", "1", "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    rc = cli.main(["sweep", str(f), "--trials", "1", "--out", str(out), "--quiet",
                   "--set", "loop.length=4"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert f"{out}: --out: holds a sweep of another scenario" in err
    rc = cli.main(["sweep", str(f), "--trials", "1", "--out", str(out), "--quiet", "--seed", "9"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--out" in err and "seed 3" in err
    with pytest.raises(ScenarioError, match="another scenario"):
        run_sweep(load_scenario(f, ["loop.length=4"]), 1, out, progress=False)
    d = run_sweep(load_scenario(f, ["loop.length=4"]), 1, out, progress=False, force=True)
    assert d["reused"] == 0 and "length = 4" in (out / "scenario.toml").read_text()
    assert len(list((out / "trials").glob("[0-9]*-*.json"))) == 2
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "summary.json").write_text("{}")
    assert cli.main(["sweep", str(f), "--trials", "1", "--out", str(tmp_path / "other"),
                     "--quiet"]) == 2
    assert "not a sweep folder" in capsys.readouterr().err


def kill_after_first_trial(out: Path, *sweep_args, timeout: float = 60.0) -> int:
    """Run ``proactive sweep ... --out out`` in a subprocess, kill its whole process group
    (workers, a Ray instance) once the first trial file appears; returns how many runs
    finished.  Trial files only: a temporary one being written (".000-passive.XXXX.tmp.json",
    which pathlib's "*.json" also matches) is not a finished run."""
    args = [sys.executable, "-m", "proactive.cli", "sweep", *map(str, sweep_args),
            "--out", str(out), "--quiet"]
    proc = subprocess.Popen(args, cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + timeout
        while not list((out / "trials").glob("[0-9]*-*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, "the sweep ended before writing a trial"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / "sweep.json").exists()
    return len(list((out / "trials").glob("[0-9]*-*.json")))


def test_interrupted_sweep_completes_with_the_same_numbers(tmp_path):
    f = scenario_file(tmp_path, TWO.replace("length = 5", "length = 8"))
    out = tmp_path / "killed"
    finished = kill_after_first_trial(out, f, "--trials", 5)
    assert 1 <= finished < 10
    r = proactive("sweep", f, "--trials", 5, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    resumed = json.loads((out / "sweep.json").read_text())
    assert resumed["reused"] >= finished
    whole = run_sweep(load_scenario(f), 5, tmp_path / "whole", progress=False)
    assert numbers(resumed) == numbers(whole)


def test_cli_smoke(tmp_path):
    f = scenario_file(tmp_path)
    out = tmp_path / "sw"
    r = proactive("sweep", f, "--trials", 2, "--out", out, "--workers", 2)
    assert r.returncode == 0, r.stderr
    assert f"sweep:   {out / 'sweep.json'}" in r.stdout and str(out / "plots") in r.stdout
    lines = {ln.split()[0]: ln for ln in r.stdout.splitlines() if ln.startswith("  ")}
    assert "batches to reach" in r.stdout
    assert "±" in lines["active"] and "goal reach" in lines["passive"]
    d = json.loads((out / "sweep.json").read_text())
    assert d["trials"] == 2 and len(d["entries"]) == 4 and d["scenario"] == "tiny2"
    r = proactive("sweep", f, "--trials", 2, "--out", out, "--executor", "dask")
    assert r.returncode == 2 and "--executor" in r.stderr and r.stderr.count("\n") == 1


def test_arm_overrides_and_arm_checks(tmp_path):
    assert arm_overrides("passive") == {"active": False}
    assert arm_overrides("active") == {"active": True}
    assert arm_overrides("thompson") == {"active": True, "exploration": "thompson"}
    assert arm_overrides("voi") == {"active": True, "exploration": "voi"}
    for kind in ("thesis", "info", "variance"):
        assert arm_overrides(f"bonus-{kind}") == {"active": True, "exploration": "bonus",
                                                 "bonus": kind}
    assert set(KNOWN_ARMS) == {"passive", "active", "thompson", "voi", "bonus-thesis",
                               "bonus-info", "bonus-variance"}
    for bad in ("bogus", "bonus", "bonus-", "bonus-voi", "Active", ""):
        with pytest.raises(ValueError, match="unknown arm"):
            arm_overrides(bad)
    assert check_arms(["passive", "voi"]) == ("passive", "voi")
    for bad in ((), ("active", "active"), ("active", "bogus")):
        with pytest.raises(ValueError):
            check_arms(bad)
    sc = load_scenario(scenario_file(tmp_path))
    th = arm_scenario(sc, 9, "bonus-thesis")
    assert (th.seed, th.loop.active, th.loop.exploration, th.loop.bonus) == (
        9, True, "bonus", "thesis")
    assert arm_scenario(sc, 9, "passive").loop.exploration == sc.loop.exploration
    # every arm of one sweep has the sweep's fingerprint; another scenario does not
    fp = fingerprint(sc)
    assert all(fingerprint(arm_scenario(sc, 4, a)) == fp for a in KNOWN_ARMS)
    assert fingerprint(load_scenario(scenario_file(tmp_path), ["loop.length=4"])) != fp
    with pytest.raises(ValueError, match="unknown arm 'bogus'"):
        run_sweep(sc, 1, tmp_path / "bad", arms=("passive", "bogus"), progress=False)
    with pytest.raises(ScenarioError, match="arms: unknown arm 'bogus'"):
        proactive_api.sweep(sc, tmp_path / "bad", 1, arms=["bogus"])


MULTI_ARMS = ("passive", "active", "bonus-thesis")


def test_multi_arm_sweep_regret_aggregates_and_plots(tmp_path):
    sc = load_scenario(scenario_file(tmp_path))
    out = tmp_path / "arms"
    d = proactive_api.sweep(sc, out, 3, arms=MULTI_ARMS)
    assert d["arms"] == list(MULTI_ARMS) and d["reused"] == 0
    assert [(e["trial"], e["arm"]) for e in d["entries"]] == [(t, a) for t in range(3)
                                                             for a in MULTI_ARMS]
    seeds = trial_seeds(sc.seed, 3)
    for e in d["entries"]:
        assert e["seed"] == seeds[e["trial"]] == e["summary"]["seed"]
        assert e["summary"]["active"] is (e["arm"] != "passive")
        stored = json.loads((out / "trials" / f"{e['trial']:03d}-{e['arm']}.json").read_text())
        want = {"active": e["arm"] != "passive",
                "exploration": "bonus" if e["arm"] == "bonus-thesis" else sc.loop.exploration,
                "bonus": "thesis" if e["arm"] == "bonus-thesis" else sc.loop.bonus}
        assert stored["settings"] == want
    aggs = d["aggregates"]
    assert list(aggs) == list(MULTI_ARMS)
    for arm in MULTI_ARMS:
        agg = aggs[arm]
        rows = [e["summary"] for e in d["entries"] if e["arm"] == arm]
        assert agg["runs"] == 3
        for key in ("regret", "value", "decision_error", "cumulative_regret",
                    "goal_probability"):
            assert len(agg[key]["mean"]) == len(agg[key]["ci"]) == 3, key
            assert agg["final"][key]["mean"] == pytest.approx(agg[key]["mean"][-1]), key
        probs = np.array([[b["goal_probability"] for b in s["batches"]] for s in rows])
        assert agg["goal_probability"]["mean"] == pytest.approx(probs.mean(axis=0).tolist())
        assert agg["final"]["lowest_goal_probability"] == probs.min()
        regret = np.array([[b["regret"] for b in s["batches"]] for s in rows])
        assert np.all(regret >= -1e-9)
        assert agg["regret"]["mean"] == pytest.approx(regret.mean(axis=0).tolist())
        assert agg["cumulative_regret"]["mean"] == pytest.approx(
            np.cumsum(regret, axis=1).mean(axis=0).tolist())
        assert agg["value"]["mean"] == pytest.approx(
            np.mean([[b["value"] for b in s["batches"]] for s in rows], axis=0).tolist())
        assert all(0 <= m <= 1 for m in agg["decision_error"]["mean"])
        fin = agg["final"]
        assert fin["cumulative_regret"]["mean"] == pytest.approx(
            np.mean([s["cumulative_regret"] for s in rows]))
        assert fin["decision_error"]["mean"] == pytest.approx(
            np.mean([s["final_decision_error"] for s in rows]))
    by = {(e["trial"], e["arm"]): e["summary"] for e in d["entries"]}
    oracle = np.mean([sum(b["oracle_value"] for b in by[(t, "passive")]["batches"])
                      for t in range(3)])
    for arm in MULTI_ARMS:
        diff = [by[(t, arm)]["cumulative_regret"] - by[(t, "passive")]["cumulative_regret"]
                for t in range(3)]
        ex = aggs[arm]["final"]["excess_regret"]
        assert ex["mean"] == pytest.approx(np.mean(diff))
        assert ex["ci"] == pytest.approx(mean_ci(diff)["ci"])
        assert aggs[arm]["final"]["excess_regret_fraction"] == pytest.approx(
            np.mean(diff) / oracle)
    assert aggs["passive"]["final"]["excess_regret"] == {"mean": 0.0, "ci": 0.0}
    assert aggs["passive"]["final"]["excess_regret_fraction"] == 0.0
    assert d["batches_to_reach"] == batches_to_reach(aggs)
    # without a passive arm there is nothing to compare against
    no_passive = aggregate([e for e in d["entries"] if e["arm"] != "passive"])
    assert list(no_passive) == ["active", "bonus-thesis"]
    assert no_passive["active"]["final"]["excess_regret"] is None
    assert batches_to_reach(no_passive) is None
    # a trial file from before goal_probability leaves its arm without the exact measure
    import copy

    old = copy.deepcopy(d["entries"])
    first = next(e for e in old if e["arm"] == "active")
    del first["summary"]["batches"][1]["goal_probability"]
    mixed = aggregate(old)
    assert mixed["active"]["goal_probability"] is None
    assert mixed["active"]["final"]["lowest_goal_probability"] is None
    assert mixed["passive"]["goal_probability"] == aggs["passive"]["goal_probability"]
    for f in ("regret.png", "cumulative_regret.png", "decision_error.png", "goals.png",
              "l1.png", "error_fraction.png", "omega.png", "policy.png",
              *(f"error_map_{a}.png" for a in MULTI_ARMS)):
        assert (out / "plots" / f).is_file(), f


def test_rerun_with_more_arms_reuses_finished_runs(tmp_path):
    sc = load_scenario(scenario_file(tmp_path))
    out = tmp_path / "arms"
    first = run_sweep(sc, 3, out, arms=MULTI_ARMS, progress=False)
    t = out / "trials"
    mtimes = {p: p.stat().st_mtime_ns for p in t.iterdir()}
    assert len(mtimes) == 18
    time.sleep(0.02)
    more = run_sweep(sc, 3, out, arms=(*MULTI_ARMS, "voi"), progress=False)
    assert more["reused"] == 9 and len(more["entries"]) == 12
    assert more["arms"] == [*MULTI_ARMS, "voi"]
    assert {p: p.stat().st_mtime_ns for p in mtimes} == mtimes  # not rewritten
    assert more["entries"][3]["arm"] == "voi"
    assert {k: v for k, v in more["aggregates"].items() if k != "voi"} == first["aggregates"]
    # the default arms, in their order, from the same folder
    two = run_sweep(sc, 3, out, progress=False)
    assert two["reused"] == 6 and two["arms"] == list(ARMS)
    assert [e["arm"] for e in two["entries"][:2]] == list(ARMS)
    assert two["aggregates"]["passive"] == {
        k: v for k, v in first["aggregates"]["passive"].items()}
    # the same scenario with another exploration of its own: the fingerprint is the same,
    # but runs made with other loop settings are recomputed, bonus-thesis's are not
    th = load_scenario(scenario_file(tmp_path), ['loop.exploration="thompson"'])
    assert fingerprint(th) == fingerprint(sc)
    again = run_sweep(th, 3, out, arms=MULTI_ARMS, progress=False)
    assert again["reused"] == 3
    stored = json.loads((t / "000-active.json").read_text())
    assert stored["settings"]["exploration"] == "thompson"


def test_cli_arms(tmp_path, capsys):
    f = scenario_file(tmp_path)
    out = tmp_path / "sw"
    rc = cli.main(["sweep", str(f), "--trials", "2", "--out", str(out), "--arms", "bogus"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert err.startswith("proactive: error: --arms: bogus: unknown arm 'bogus'")
    assert not out.exists()
    rc = cli.main(["sweep", str(f), "--trials", "2", "--out", str(out), "--arms",
                   "active,active"])
    assert rc == 2 and "more than once" in capsys.readouterr().err
    rc = cli.main(["sweep", str(f), "--trials", "2", "--out", str(out), "--arms",
                   "passive, active,bonus-thesis"])
    o = capsys.readouterr().out
    assert rc == 0
    assert "2 trials x 3 arms" in o and "batches to reach" in o
    lines = {ln.split()[0]: ln for ln in o.splitlines() if ln.startswith("  ")}
    assert list(lines) == ["passive", "active", "bonus-thesis"]
    for ln in lines.values():
        assert "final error fraction" in ln and "goal reach" in ln
        assert "cumulative regret" in ln and ln.count("±") == 3
    assert "of oracle vs passive" in lines["active"]
    d = json.loads((out / "sweep.json").read_text())
    for arm, ln in lines.items():
        low = d["aggregates"][arm]["final"]["lowest_goal_probability"]
        assert f"(least exact chance {low:.3f})" in ln
    assert d["arms"] == ["passive", "active", "bonus-thesis"] and len(d["entries"]) == 6
    rc = cli.main(["sweep", str(f), "--trials", "2", "--out", str(out), "--arms",
                   "bonus-thesis"])
    o = capsys.readouterr().out
    assert rc == 0 and "1 arms, 2 runs reused" in o and "batches to reach" not in o

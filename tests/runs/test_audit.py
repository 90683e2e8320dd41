"""The defaults audit: on open and shelved floors written with only floor, robot2 and
robot1 keys, robot1's default plan reaches its goal as the oracle does."""

from __future__ import annotations

import numpy as np
import pytest

import proactive
from proactive.runs.audit import audit, audit_floor


@pytest.mark.parametrize("N", [3, 4, 6, 8, 12])
@pytest.mark.parametrize("shelved", [False, True], ids=["open", "shelved"])
def test_the_default_plan_is_within_two_percent_of_the_oracle(N, shelved):
    doc = audit_floor(N, shelved)
    assert set(doc) == {"floor", "robot2", "robot1"}  # only the keys a user writes first
    assert bool(doc["floor"].get("shelves")) == (shelved and N >= 5)
    a = audit(doc)
    assert a.value >= 0.98 * a.oracle_value
    assert a.goal_reach >= 0.98 * a.oracle_goal_reach and a.oracle_goal_reach > 0.85


@pytest.mark.parametrize("N", [6, 12])
def test_em_on_its_default_horizon_is_within_two_percent_on_a_dry_floor(N):
    doc = audit_floor(N, shelved=True, slip=0.0)
    doc["robot1"]["planner"] = "em"
    a = audit(doc)
    assert a.value >= 0.98 * a.oracle_value and a.goal_reach >= 0.98 * a.oracle_goal_reach


def test_a_run_with_the_defaults_completes_and_reports_its_timings(tmp_path):
    sc = proactive.scenario_from_dict(audit_floor(4, shelved=False), "<audit>")
    run = proactive.run(sc, tmp_path / "run")
    t = run.summary["timings"]
    assert t["total"] > 0 and t["inference"] >= 0
    assert np.isfinite(run.summary["final_l1"])


def test_the_twelve_by_twelve_floor_with_the_defaults_reaches_its_goal():
    # robot2 heads for the north-east corner, robot1 goes corner to corner, 22 moves; the
    # defaults plan by value iteration; 40 steps leave room for the slips (slip 0.2)
    from proactive.runs.assemble import run_scenario

    sc = proactive.scenario_from_dict({
        "floor": {"rows": 12, "cols": 12}, "robot2": {"goal": 11, "start": 11},
        "robot1": {"start": 143, "goal": 0},
        "inference": {"kernels": [0, 11, 132, 143]},
        "loop": {"algorithm": "multi", "batches": 3, "trajectories": 5, "length": 40}},
        "<12x12>")
    assert sc.robot1.planner == "vi"
    out = run_scenario(sc)
    summed = sum(b["oracle_value"] for b in out.batches)
    assert sum(b["regret"] for b in out.batches) <= 0.02 * summed
    assert np.mean([b["goal_probability"] for b in out.batches]) >= 0.95

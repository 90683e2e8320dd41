"""Smoke tests: every shipped scenario loads, and the factory-floor ones run on physics."""

from __future__ import annotations

import json

import pytest

from proactive.config import load_scenario
from tests.helpers import ROOT, proactive

FACTORY = ["warehouse", "narrow-crossing", "chaser", "blocked-corridor"]


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads_and_says_what_it_shows(path):
    sc = load_scenario(path)
    assert sc.name == path.stem
    assert path.read_text().startswith("#"), "each scenario opens with a comment block"


@pytest.mark.parametrize("name", FACTORY)
def test_factory_scenario_runs_on_physics(tmp_path, name):
    out = tmp_path / name
    r = proactive("run", ROOT / "scenarios" / f"{name}.toml", "--out", out, "--quiet",
                  "--set", 'loop.backend="physics"', "--set", "loop.batches=2",
                  "--set", "loop.trajectories=2", "--set", "physics.calibration_samples=20",
                  "--set", 'physics.cache=""')
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["backend"] == "physics" and len(s["batches"]) == 2
    assert 0 <= s["goal_reach_rate"] <= 1 and 0 <= s["final_error_fraction"] <= 1
    assert (out / "replay.html").is_file()

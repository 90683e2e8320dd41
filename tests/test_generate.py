"""The floor generator: deterministic, valid, every family reachable, robot2 on the
chokepoint of robot1's short way."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

import proactive
from proactive.config import ScenarioError, scenario_from_dict
from proactive.generate import (
    FAMILIES,
    REACTIONS,
    TEST_SEEDS,
    generate_floor,
    reaction_direction,
)
from proactive.inference.features import reaction_unit
from proactive.runs.assemble import multi_world
from proactive.sim.grid import EAST, NORTH, SOUTH, STAY, WEST
from tests.helpers import proactive as cli


def test_the_same_seed_gives_the_same_floor():
    a, b = generate_floor(17), generate_floor(17)
    assert a.toml == b.toml and a.scenario == b.scenario
    assert generate_floor(18).toml != a.toml


def test_every_floor_validates_from_its_own_text_and_sets_no_prior_key():
    for seed in range(40):
        g = generate_floor(seed)
        raw = tomllib.loads(g.toml)
        assert scenario_from_dict(raw, "<text>") == g.scenario
        assert set(raw["inference"]) == {"kernels"}  # no prior key, nothing but the centres
        assert set(raw) == {"name", "seed", "floor", "robot2", "robot1", "inference", "loop"}
        sc = g.scenario
        assert sc.robot2.start == sc.robot2.goal == g.chokepoint
        assert sc.inference.mobile_kernel  # the default where there is a robot1
        assert g.long_way >= g.short_way + 3


def test_every_family_and_reaction_is_reachable_and_the_splits_are_apart():
    seen = {generate_floor(s).family for s in range(40)}
    assert seen == set(FAMILIES)
    assert {generate_floor(s).reaction for s in range(60)} == set(REACTIONS)
    for family in FAMILIES:
        assert generate_floor(5, family).family == family
    assert generate_floor(3).split == "dev" and generate_floor(TEST_SEEDS.start).split == "test"


def test_robot2_parks_on_the_chokepoint_and_robot1_must_pass_it_or_go_around():
    g = generate_floor(2)
    world = multi_world(g.scenario)
    d = world.floor.geodesic
    sc = g.scenario
    assert d[sc.robot1.start, sc.robot1.goal] == g.short_way
    # the chokepoint lies on every short way: through it the distance is the same
    assert d[sc.robot1.start, g.chokepoint] + d[g.chokepoint, sc.robot1.goal] == g.short_way
    assert d[g.chokepoint, g.side] == 1
    # robot2's own policy keeps it on the chokepoint while robot1 is far away
    far = [c for c in range(world.floor.n) if d[c, g.chokepoint] >= 4 and not world.floor.shelf[c]]
    s = far[0] * world.floor.n + g.chokepoint
    assert world.pi2[s, STAY] > 0.5


def test_a_reactions_strength_is_the_shift_in_logits_it_makes_next_to_robot1():
    d = reaction_direction("repulsive", side=SOUTH, axis=(EAST, WEST))
    assert np.all(d == -1)
    y = reaction_direction("yields", side=SOUTH, axis=(EAST, WEST))
    assert y[SOUTH] == 0 and np.all(y[[STAY, NORTH, EAST, WEST]] == -1)
    f = reaction_direction("flees", side=SOUTH, axis=(EAST, WEST))
    assert f[EAST] == f[WEST] == f[STAY] == -1 and f[NORTH] == f[SOUTH] == -2
    assert np.all(reaction_direction("ignores", SOUTH, (EAST, WEST)) == 0)
    for seed in range(30):  # theta = strength * temperature / reaction_unit * direction
        g = generate_floor(seed)
        r2 = g.scenario.robot2
        theta = np.asarray(r2.mobile_theta)
        if g.strength == 0:
            assert np.all(theta == 0) and g.reaction == "ignores"
            continue
        scale = np.abs(theta).min() if g.reaction != "yields" else np.abs(theta).max()
        assert scale == pytest.approx(g.strength * r2.temperature / reaction_unit(r2.mobile_sigma),
                                      rel=1e-3)


def test_bad_arguments_are_refused_in_one_line():
    with pytest.raises(ScenarioError, match="unknown family"):
        generate_floor(0, "kitchen")
    with pytest.raises(ScenarioError, match="must be >= 0"):
        generate_floor(-1)


def test_the_cli_writes_the_floors_a_user_can_run(tmp_path):
    out = tmp_path / "floors"
    r = cli("generate", "--out", out, "--seed", "3", "--count", "2")
    assert r.returncode == 0, r.stderr
    files = sorted(p.name for p in out.iterdir())
    assert files == sorted(f"{generate_floor(s).scenario.name}.toml" for s in (3, 4))
    sc = proactive.load_scenario(out / files[0])
    assert sc.floor == generate_floor(int(files[0].split("-")[1][:-5])).scenario.floor
    bad = cli("generate", "--out", tmp_path / "x", "--count", "0")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--count" in bad.stderr
    assert not (tmp_path / "x").exists()

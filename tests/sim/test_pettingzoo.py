"""The PettingZoo ParallelEnv over the physics floor: PettingZoo's API, seed and
max_cycles tests for every robot, seeded episodes, collisions and sinks terminate,
rewards, truncation, scenarios, rgb_array frames."""

import importlib.util
import os
import subprocess
import sys
import types

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import proactive.sim.pettingzoo_env as pz_env  # noqa: E402
from proactive import parallel_env  # noqa: E402
from proactive.config import scenario_from_dict  # noqa: E402
from proactive.sim.grid import EAST, NORTH, SOUTH, STAY, WEST, Grid  # noqa: E402
from proactive.sim.motion import Floor  # noqa: E402
from proactive.sim.pettingzoo_env import FloorParallelEnv  # noqa: E402
from proactive.sim.physics import PhysicsParams  # noqa: E402
from tests.helpers import ROOT, offscreen_problem  # noqa: E402

HAVE_PETTINGZOO = all(importlib.util.find_spec(m) for m in ("pettingzoo", "gymnasium"))
needs_pettingzoo = pytest.mark.skipif(
    not HAVE_PETTINGZOO, reason="pettingzoo/gymnasium not installed (pip install .[pettingzoo])")

# 4 x 4:  0  1  2  3      shelf 5, hazard 10
#         4 [5] 6  7
#         8  9 (10) 11
#        12 13 14 15
SMALL = Floor(Grid(4, 4, 0.5), obstacles=(10,), shelves=(5,), slip=0.0)
SLIPPY = Floor(Grid(4, 4, 0.5), obstacles=(10,), shelves=(5,), slip=0.3)
OPEN = Floor(Grid(3, 3, 0.5), slip=0.2)
FAST = PhysicsParams(threads=1)


ROBOTS = {"gantry": FAST, "wheeled": PhysicsParams(threads=1, robot="wheeled", move_time=2.0),
          "diffdrive": PhysicsParams(threads=1, robot="diffdrive", move_time=3.0)}
"""Each robot with the least move time it allows on 0.5 m cells."""


@needs_pettingzoo
@pytest.mark.parametrize("robot", list(ROBOTS))
@pytest.mark.parametrize("floor, max_steps", [
    (SLIPPY, 40),                               # shelf, hazard, slip 0.3
    (Floor(Grid(4, 4), slip=0.2), 20),          # Grid's 1 m cells: slips by walls everywhere
])
def test_passes_pettingzoos_parallel_api_and_seed_tests(robot, floor, max_steps):
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    env = FloorParallelEnv(floor, ROBOTS[robot], max_steps=max_steps, seed=0)
    assert env.metadata["name"] == "proactive_floor_v0"
    assert env.possible_agents == ["robot1", "robot2"]
    assert env.observation_space("robot1").nvec.tolist() == [floor.n, floor.n]
    assert env.action_space("robot2").n == 5
    parallel_api_test(env, num_cycles=max_steps)
    parallel_seed_test(lambda: FloorParallelEnv(floor, ROBOTS[robot], max_steps=max_steps),
                       num_cycles=max_steps)
    assert env.physics.counts.faults == 0 and env.physics.counts.moves > 0


@needs_pettingzoo
@pytest.mark.parametrize("robot", list(ROBOTS))
def test_pettingzoos_max_cycles_test_truncates_at_max_steps(robot):
    from pettingzoo.test.max_cycles_test import max_cycles_test
    from pettingzoo.utils.conversions import parallel_to_aec

    floor = Floor(Grid(5, 5, 0.5), slip=0.2)

    def parallel_env(max_cycles):  # robots 8 cells apart cannot meet in its 4 cycles
        return FloorParallelEnv(floor, ROBOTS[robot], starts=(0, 24), max_steps=max_cycles,
                                seed=3)

    max_cycles_test(types.SimpleNamespace(
        parallel_env=parallel_env,
        env=lambda max_cycles: parallel_to_aec(parallel_env(max_cycles))))


_RENDER = """
import numpy as np
from proactive.sim.grid import Grid
from proactive.sim.motion import Floor
from proactive.sim.pettingzoo_env import FloorParallelEnv
from proactive.sim.physics import PhysicsParams

env = FloorParallelEnv(Floor(Grid(3, 4, 0.5), slip=0.0), PhysicsParams(threads=1),
                       starts=(4, 7), render_mode="rgb_array", render_size=(96, 128), seed=0)
env.reset(seed=0)
first = env.render()
env.step({"robot1": 1, "robot2": 2})  # robot1 North, robot2 South
second = env.render()
env.close()
orange = ((second[..., 0] > 200) & (second[..., 1] > 100) & (second[..., 2] < 80))
rows, cols = np.nonzero(orange)
print(first.shape, first.dtype, int((first != second).any(axis=-1).sum()),
      round(rows.mean() / 96, 2), round(cols.mean() / 128, 2))
"""


@needs_pettingzoo
def test_rgb_array_frames_show_the_floor_as_it_is_now():
    """In a process of its own: MUJOCO_GL must be egl before mujoco is first imported."""
    why = offscreen_problem()
    if why is not None:
        pytest.skip(f"no offscreen OpenGL here: {why}")
    r = subprocess.run([sys.executable, "-c", _RENDER], capture_output=True, text=True,
                       cwd=ROOT, env={**os.environ, "MUJOCO_GL": "egl"}, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    *_, changed, row, col = r.stdout.split()
    assert r.stdout.startswith("(96, 128, 3) uint8")
    assert int(changed) > 50  # both robots moved a cell
    # robot2 (orange) went from cell 7 (row 1, east) to 11 (row 2, east): lower right
    assert float(row) > 0.55 and float(col) > 0.6


@needs_pettingzoo
def test_same_seed_same_episode():
    env = FloorParallelEnv(SLIPPY, FAST, goals=(0, 15), max_steps=12)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        trace = [obs["robot1"].tolist()]
        while env.agents:
            acts = {a: env.action_space(a).sample() for a in env.agents}
            obs, rew, term, trunc, _ = env.step(acts)
            trace.append((sorted(acts.items()), {a: o.tolist() for a, o in obs.items()},
                          rew, term, trunc))
        return trace, env.poses

    (t1, p1), (t2, p2) = episode(11), episode(11)
    assert t1 == t2
    np.testing.assert_array_equal(p1, p2)
    others = [episode(s) for s in (12, 13, 14)]
    assert any(t != t1 or not np.array_equal(p, p1) for t, p in others)
    # the constructor's seed seeds the first unseeded reset the same way
    a = FloorParallelEnv(SLIPPY, FAST, seed=4)
    b = FloorParallelEnv(SLIPPY, FAST, seed=4)
    assert a.reset()[0]["robot1"].tolist() == b.reset()[0]["robot1"].tolist()


@needs_pettingzoo
@pytest.mark.parametrize("starts, actions", [((12, 14), (EAST, WEST)),   # into the same cell
                                             ((13, 14), (EAST, WEST))])  # swap
def test_a_collision_terminates_both_robots(starts, actions):
    env = FloorParallelEnv(SMALL, FAST, starts=starts, seed=0)
    env.reset()
    obs, rew, term, trunc, info = env.step(dict(zip(env.possible_agents, actions, strict=True)))
    assert term == {"robot1": True, "robot2": True}
    assert trunc == {"robot1": False, "robot2": False}
    assert info["robot1"]["collided"] and info["robot2"]["collided"]
    assert env.agents == []
    assert env.step({}) == ({}, {}, {}, {}, {})


@needs_pettingzoo
def test_a_sunk_robot_terminates_and_the_other_plays_on():
    env = FloorParallelEnv(SMALL, FAST, starts=(6, 15), seed=0)
    env.reset()
    obs, _, term, _, info = env.step({"robot1": SOUTH, "robot2": NORTH})  # robot1 into 10
    assert obs["robot1"].tolist() == [10, 11] and term == {"robot1": True, "robot2": False}
    assert info["robot1"]["sunk"] and info["robot2"]["nominal"] == NORTH
    assert env.agents == ["robot2"]
    obs, _, term, _, _ = env.step({"robot2": NORTH, "robot1": EAST})  # robot1's is ignored
    assert set(obs) == {"robot2"} and obs["robot2"].tolist() == [10, 7]
    with pytest.raises(KeyError, match="robot2"):
        env.step({"robot1": STAY})


@needs_pettingzoo
def test_reward_for_stay_on_the_goal_and_truncation():
    env = FloorParallelEnv(SMALL, FAST, goals=(0, 3), starts=(4, 3), max_steps=3, seed=0)
    env.reset()
    _, rew, _, trunc, _ = env.step({"robot1": NORTH, "robot2": STAY})   # robot1 reaches 0
    assert rew == {"robot1": 0.0, "robot2": 1.0} and not any(trunc.values())
    _, rew, _, _, _ = env.step({"robot1": STAY, "robot2": WEST})
    assert rew == {"robot1": 1.0, "robot2": 0.0}  # robot2 moved off its goal: no reward
    _, rew, term, trunc, _ = env.step({"robot1": STAY, "robot2": STAY})
    assert rew == {"robot1": 1.0, "robot2": 0.0}
    assert trunc == {"robot1": True, "robot2": True} and not any(term.values())
    assert env.agents == []


@needs_pettingzoo
def test_the_scenario_env_uses_goals_starts_and_draws_uniform_starts():
    sc = scenario_from_dict({
        "floor": {"rows": 3, "cols": 3, "obstacles": [4], "slip": 0.0},
        "robot2": {"goal": 2, "start": "uniform"},
        "robot1": {"start": 8, "goal": 0},
        "physics": {"threads": 0},
        "seed": 5,
    })
    env = parallel_env(sc, max_steps=7)
    assert env.goals == (0, 2) and env.max_steps == 7 and env.physics.nthread == 1
    seen = set()
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        r1, r2 = obs["robot2"].tolist()
        assert r1 == 8 and r2 not in (4, 8)  # uniform over free cells, not robot1's
        seen.add(r2)
    assert len(seen) > 2
    with pytest.raises(ValueError, match="robot1"):
        parallel_env(scenario_from_dict({"floor": {"rows": 2, "cols": 2}}))


@needs_pettingzoo
def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="render_mode"):
        FloorParallelEnv(SMALL, FAST, render_mode="human")
    with pytest.raises(ValueError, match="render_size"):
        FloorParallelEnv(SMALL, FAST, render_mode="rgb_array", render_size=(4000, 64))
    assert FloorParallelEnv(SMALL, FAST).render() is None
    with pytest.raises(ValueError, match="shelf"):
        FloorParallelEnv(SMALL, FAST, goals=(5, 0))
    with pytest.raises(ValueError, match="same cell"):
        FloorParallelEnv(SMALL, FAST, starts=(3, 3))
    env = FloorParallelEnv(SMALL, FAST, starts=(0, 15))
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step({"robot1": 5, "robot2": 0})


def test_without_pettingzoo_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setattr(pz_env, "_MISSING", ImportError("No module named 'pettingzoo'"))
    with pytest.raises(ImportError, match=r"pip install \.\[pettingzoo\]"):
        FloorParallelEnv(SMALL, FAST)


@needs_pettingzoo
@pytest.mark.parametrize("robot, move_time", [("wheeled", 2.0), ("diffdrive", 3.0)])
def test_the_robots_on_wheels_play_too(robot, move_time):
    from proactive.sim.wheeled import WheeledFloor

    params = PhysicsParams(threads=1, robot=robot, move_time=move_time)
    env = FloorParallelEnv(OPEN, params, starts=(6, 2), max_steps=4)
    assert isinstance(env.physics, WheeledFloor) and env.physics.ROBOT == robot
    nb = OPEN.neighbours

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        cells = [obs["robot1"].tolist()]
        for a1, a2 in ((EAST, WEST), (NORTH, SOUTH)):
            obs, *_ = env.step({"robot1": a1, "robot2": a2})
            cells.append(obs["robot1"].tolist())
        return cells, env.poses

    (c1, p1), (c2, p2) = episode(3), episode(3)
    assert c1 == c2
    np.testing.assert_array_equal(p1, p2)
    assert c1[1] == [nb[6, EAST], nb[2, WEST]]  # a dry floor: both moves arrive
    assert c1[2] == [nb[c1[1][0], NORTH], nb[c1[1][1], SOUTH]]
    assert np.isfinite(p1).all() and len(p1) > 1

"""Defaults that come from the floor and the robot: EM's horizon and iterations
(app/config/reach.py) and the physics timing of each robot."""

from __future__ import annotations

import pytest

from proactive.config import (
    Floor,
    ScenarioError,
    load_scenario,
    scenario_from_dict,
    scenario_to_toml,
)
from proactive.config.reach import farthest_start, moves_from
from proactive.sim.timing import least_move_time
from tests.helpers import SCENARIOS


def two_robots(rows: int, cols: int, slip: float = 0.0, **robot1):
    return scenario_from_dict({"floor": {"rows": rows, "cols": cols, "slip": slip},
                               "robot1": robot1})


def test_moves_go_around_shelves_and_obstacles():
    # 3x3, the middle column blocked but for its bottom cell: 0 -> 2 takes 3 + 3 moves
    dist = moves_from(3, 3, {1, 4}, 0)
    assert dist[2] == 6 and dist[7] == 3 and 1 not in dist and 4 not in dist
    assert moves_from(3, 3, {1, 4, 7}, 0).get(2) is None  # walled off


def test_farthest_start_of_a_uniform_start_skips_sinks_and_cut_off_cells():
    floor = Floor(rows=3, cols=4, obstacles=(3,), shelves=(6, 11))
    # cell 7 is cut off by the obstacle 3 and the shelves 6 and 11; 10 is 4 moves from 0
    assert farthest_start(floor, "uniform", 0) == (4, 10)
    assert farthest_start(floor, 7, 0) is None


@pytest.mark.parametrize("side, slip, horizon", [(5, 0.0, 11), (5, 0.2, 15), (12, 0.0, 25),
                                                 (12, 0.1, 30), (32, 0.0, 65)])
def test_the_default_horizon_covers_the_way_with_a_margin_for_slips(side, slip, horizon):
    sc = two_robots(side, side, slip)  # robot1 from the south-east corner to cell 0
    moves = 2 * (side - 1)
    assert sc.robot1.horizon == horizon
    assert sc.robot1.horizon >= moves + 3
    assert sc.robot1.em_iterations == max(100, 2 * horizon)


def test_a_horizon_shorter_than_the_way_is_refused_in_one_line(tmp_path):
    path = tmp_path / "far.toml"
    path.write_text("[floor]\nrows = 12\ncols = 12\nslip = 0.0\n[robot1]\nplanner = \"em\"\n"
                    "horizon = 15\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    err = info.value
    assert err.key == "robot1.horizon" and "\n" not in str(err)
    assert str(err).startswith(f"{path}: robot1.horizon: must be at least 23 (robot1's 22 "
                               "moves from cell 143 to its goal 0")
    assert load_scenario(path, {"robot1.horizon": 23}).robot1.horizon == 23
    # value iteration has no horizon: the key is not held against it
    assert load_scenario(path, {"robot1.planner": "vi"}).robot1.horizon == 15


def test_the_way_counts_shelves_and_the_start_set():
    sc = scenario_from_dict({"floor": {"rows": 3, "cols": 3, "slip": 0.0, "shelves": [1, 4]},
                             "robot2": {"goal": 6, "start": 6},
                             "robot1": {"start": 2, "goal": 0, "planner": "em"}})
    assert sc.robot1.horizon == 6 + 3
    with pytest.raises(ScenarioError, match="must be at least 7 .*6 moves from cell 2"):
        scenario_from_dict({"floor": {"rows": 3, "cols": 3, "shelves": [1, 4]},
                            "robot2": {"goal": 6, "start": 6},
                            "robot1": {"start": 2, "goal": 0, "planner": "em", "horizon": 6}})


def test_filled_defaults_are_written_and_read_back():
    sc = two_robots(6, 6, 0.1)
    text = scenario_to_toml(sc)
    assert f"horizon = {sc.robot1.horizon}\n" in text
    assert f"em_iterations = {sc.robot1.em_iterations}\n" in text


@pytest.mark.parametrize("name", ["ch3", "ch3-plan", "ch4-multi", "ch4-single", "ch4-long",
                                  "ch4-update", "ch4-attracted", "ch4-stuck"])
def test_the_thesis_files_keep_their_em_settings(name):
    sc = load_scenario(SCENARIOS / f"{name}.toml")
    if sc.robot1 is not None:
        assert (sc.robot1.planner, sc.robot1.horizon, sc.robot1.em_iterations) == ("em", 15, 100)


@pytest.mark.parametrize("robot, cell_size, move_time", [
    ("gantry", 0.5, 1.0), ("gantry", 2.0, 1.0), ("wheeled", 0.5, 2.0), ("wheeled", 1.0, 3.0),
    ("wheeled", 0.25, 1.5), ("diffdrive", 0.5, 3.0), ("diffdrive", 1.0, 4.5)])
def test_the_move_time_defaults_to_the_robots_own(robot, cell_size, move_time):
    sc = scenario_from_dict({"floor": {"rows": 3, "cols": 3, "cell_size": cell_size},
                             "physics": {"robot": robot}})
    assert sc.physics.move_time == move_time and sc.physics.timestep == 0.005
    if robot != "gantry":  # its least move time, rounded up to a half second
        assert 0 <= move_time - least_move_time(robot, cell_size) < 0.5


def test_a_move_time_below_the_robots_least_is_still_refused():
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict({"floor": {"rows": 3, "cols": 3},
                            "physics": {"robot": "wheeled", "move_time": 1.8}})
    assert str(info.value) == ("<dict>: physics.move_time: the wheeled robot needs at least "
                               "1.85 s per move on cells of 0.5 m (its wheels' peak "
                               "acceleration is at most 2 m/s^2), got 1.8")


def test_the_timestep_follows_a_short_move_time():
    sc = scenario_from_dict({"floor": {"rows": 3, "cols": 3}, "physics": {"move_time": 0.05}})
    assert sc.physics.timestep == 0.0025  # a move still takes 20 steps
    with pytest.raises(ScenarioError, match="physics.timestep: must be at most move_time / 20"):
        scenario_from_dict({"floor": {"rows": 3, "cols": 3},
                            "physics": {"move_time": 0.05, "timestep": 0.005}})


def test_a_floor_too_big_to_search_still_loads_at_once():
    import time

    t0 = time.perf_counter()
    sc = two_robots(100_000, 100_000)
    assert sc.robot1.horizon == 2 * 99_999 + 3 and time.perf_counter() - t0 < 1
    big = Floor(rows=1000, cols=1000)
    assert farthest_start(big, "uniform", 0) == (1998, 999_999)

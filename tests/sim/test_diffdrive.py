"""The differential-drive robot (sim/diffdrive.py): it turns on the spot to go North or
South, so on oil those moves fail more often than East and West, which never turn."""

from __future__ import annotations

import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from proactive.config import ScenarioError, scenario_from_dict  # noqa: E402
from proactive.planner.world import make_floor  # noqa: E402
from proactive.sim.calibration import cache_key, wilson  # noqa: E402
from proactive.sim.diffdrive import DiffDriveFloor  # noqa: E402
from proactive.sim.grid import EAST, NORTH, SOUTH, WEST  # noqa: E402
from tests.helpers import OIL, end_cells, oil_floor, wheeled_scenario  # noqa: E402


def scenario(**floor):
    return wheeled_scenario("diffdrive", **floor)


@pytest.fixture(scope="module")
def oily():
    return oil_floor("diffdrive")


moves = end_cells


def test_the_floor_is_a_differential_drive_that_moves_along_its_heading(oily):
    assert isinstance(oily, DiffDriveFloor) and oily.drive.shape == (1, 2)
    m = oily.model
    steer = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)]
    assert steer == ["robot2/drive_left", "robot2/drive_right"]
    assert oily.half_track == pytest.approx(0.09) and oily.radius == pytest.approx(0.035)


def test_dry_moves_arrive_and_face_east_again(oily):
    nb = oily.floor.neighbours
    for a in (NORTH, SOUTH, EAST, WEST):
        cells = np.full((30, 1), 6)
        out = oily.moves(oily.initial_state(cells), cells, np.full((30, 1), a),
                         np.random.default_rng(a))
        assert (out["cells"][:, 0] == nb[6, a]).mean() >= 0.99
        assert np.abs(out["frames"][:, -1, 0, 2]).max() < 0.05  # heading East again
        if a in (NORTH, SOUTH):  # it turned on the spot on the way
            assert np.abs(out["frames"][:, :, 0, 2]).max() > 1.4


def test_on_oil_north_and_south_fail_more_often_than_east_and_west(oily):
    nb = oily.floor.neighbours
    arrive = {a: moves(oily, OIL, a, 150, seed=a) == nb[OIL, a]
              for a in (NORTH, SOUTH, EAST, WEST)}
    turn = np.concatenate([arrive[NORTH], arrive[SOUTH]])
    ahead = np.concatenate([arrive[EAST], arrive[WEST]])
    _, hi_turn = wilson(turn.sum(), len(turn))
    lo_ahead, _ = wilson(ahead.sum(), len(ahead))
    assert hi_turn < lo_ahead, (turn.mean(), ahead.mean())
    assert ahead.mean() < 0.95  # and oil lowers even those


def test_same_seed_same_cells_with_one_or_two_threads(oily):
    sc = scenario(patches=[{"cells": [OIL], "friction": 0.05}])
    two = DiffDriveFloor(make_floor(sc.floor), replace(sc.physics, threads=2), n_robots=1)
    a = moves(oily, OIL, NORTH, 40, seed=3)
    np.testing.assert_array_equal(a, moves(two, OIL, NORTH, 40, seed=3))
    assert len(set(a.tolist())) > 1


def test_its_moves_are_slow_enough_for_its_turns():
    with pytest.raises(ScenarioError, match="physics.move_time: the diffdrive robot needs at "
                                            "least 2.9 s per move on cells of 0.5 m"):
        scenario_from_dict({"floor": {"rows": 3, "cols": 3},
                            "physics": {"robot": "diffdrive", "move_time": 2.0}})
    scenario_from_dict({"floor": {"rows": 3, "cols": 3, "cell_size": 0.25},
                        "physics": {"robot": "diffdrive", "move_time": 2.1}})


def test_its_calibrations_are_its_own():
    sc = scenario()
    floor = make_floor(sc.floor)
    wheeled = replace(sc.physics, robot="wheeled")
    assert cache_key(floor, sc.physics, 10) != cache_key(floor, wheeled, 10)


def test_a_two_robot_run_on_the_differential_drive(tmp_path):
    import proactive
    from proactive.viz.replay import load_run

    sc = proactive.load_scenario({
        "floor": {"rows": 3, "cols": 3, "slip": 0.0},
        "robot2": {"policy": "goal", "goal": 2, "start": 6, "temperature": 0.5},
        "robot1": {"start": 8, "goal": 0, "planner": "vi"},
        "inference": {"kernels": [0, 2, 6, 8], "mobile_kernel": True},
        "loop": {"algorithm": "multi", "batches": 1, "trajectories": 2, "length": 2,
                 "backend": "physics"},
        "physics": {"robot": "diffdrive", "move_time": 3.0, "calibration_samples": 3,
                    "cache": "", "threads": 1}})
    run = proactive.run(sc, tmp_path / "run")
    poses = run.trajectories["poses"]
    assert poses.shape[0] == 2 and np.isfinite(poses).all()
    pf = load_run(tmp_path / "run").physics
    assert isinstance(pf, DiffDriveFloor)
    data = mujoco.MjData(pf.model)
    pf.pose_qpos(data.qpos, poses[1, -1])
    mujoco.mj_forward(pf.model, data)
    np.testing.assert_allclose(data.xpos[pf.base][:, :2], poses[1, -1, :, :2], atol=1e-9)

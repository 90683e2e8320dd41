"""The wheeled robot (sim/wheeled.py): slips come from the floor's friction, not a draw."""

from __future__ import annotations

import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from proactive.config import ScenarioError, scenario_from_dict  # noqa: E402
from proactive.sim.calibration import calibrate, categorise, fold_to_slots, wilson  # noqa: E402
from proactive.sim.grid import EAST, NORTH, SOUTH  # noqa: E402
from proactive.sim.motion import make_floor  # noqa: E402
from proactive.sim.wheeled import WheeledFloor  # noqa: E402
from tests.helpers import OIL, end_cells, oil_floor, wheeled_scenario  # noqa: E402


def scenario(**floor):
    return wheeled_scenario("wheeled", **floor)


@pytest.fixture(scope="module")
def oily():
    return oil_floor("wheeled")


moves = end_cells


def test_dry_moves_arrive_and_oil_lowers_that(oily):
    nb = oily.floor.neighbours
    dry = [moves(oily, 6, a) == nb[6, a] for a in (EAST, NORTH)]  # 6 -> 7 and 6 -> 1: dry
    assert all(d.mean() >= 0.99 for d in dry)
    oil = moves(oily, OIL, EAST) == nb[OIL, EAST]
    lo_dry, _ = wilson(sum(d.sum() for d in dry), 2 * len(dry[0]))
    _, hi_oil = wilson(oil.sum(), len(oil))
    assert hi_oil < lo_dry, (oil.mean(), [d.mean() for d in dry])


@pytest.mark.parametrize("robot", ["wheeled", "diffdrive"])
def test_same_seed_same_cells_with_one_or_two_threads(robot):
    from proactive.sim.wheeled import physics_floor

    one = oil_floor(robot)
    sc = wheeled_scenario(robot, patches=[{"cells": [OIL], "friction": 0.05}])
    two = physics_floor(make_floor(sc.floor), replace(sc.physics, threads=2), n_robots=1)
    assert type(two) is type(one) and two.params.threads == 2
    a = moves(one, OIL, NORTH, 40, seed=3)
    np.testing.assert_array_equal(a, moves(two, OIL, NORTH, 40, seed=3))
    np.testing.assert_array_equal(a, moves(one, OIL, NORTH, 40, seed=3))
    assert len(set(a.tolist())) > 1  # the oil does scatter them


def test_floor_slip_is_not_used():
    kw = {"patches": [{"cells": [OIL], "friction": 0.05}]}
    a, b = (calibrate(make_floor(scenario(slip=s, **kw).floor), scenario(**kw).physics,
                      samples=4) for s in (0.0, 0.3))
    np.testing.assert_array_equal(a[1], b[1])
    np.testing.assert_array_equal(a[0], b[0])


def test_the_wheels_roll_on_flush_tiles_with_the_floors_friction(oily):
    """One tile per run of equal friction along a row, tops at z = 0, the only floor geoms
    a wheel touches (the plane and the drawn patches do not): no ledge at a patch's edge."""
    import mujoco

    from proactive.sim.composition import WHEEL_CONTACT

    m = oily.models[0]

    def gid(name):
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)

    tiles = [i for i in range(m.ngeom)
             if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or "").startswith("tile_")]
    assert len(tiles) == 7  # 5 rows, the oil's row in three runs
    assert all(m.geom_conaffinity[i] == WHEEL_CONTACT for i in tiles)
    tops = m.geom_pos[tiles, 2] + m.geom_size[tiles, 2]
    np.testing.assert_allclose(tops, 0.0, atol=1e-12)
    assert m.geom_conaffinity[gid("floor")] == 0 and m.geom_conaffinity[gid(f"patch_0_{OIL}")] == 0
    oil, dry = gid("tile_2_2"), gid("tile_2_0")
    np.testing.assert_allclose(m.geom_pos[oil, :2], oily.grid.to_xy(OIL))
    assert m.geom_priority[oil] > 0  # the tile's friction wins over the wheel's
    ratio = m.geom_friction[oil, 0] / m.geom_friction[dry, 0]
    assert ratio == pytest.approx(0.05)  # the variant's tyre scales both alike
    tyres = [mm.geom_friction[dry, 0] for mm in oily.models]
    assert min(tyres) == pytest.approx(0.8) and max(tyres) == pytest.approx(1.2)


def test_outcomes_off_the_slots_fold_to_the_nearest_one():
    floor = make_floor(scenario().floor)
    counts = np.zeros((25, 5, 25), dtype=np.int64)
    counts[12, EAST, 14] = 3  # an overshoot: two cells east
    counts[12, EAST, 8] = 2  # a diagonal end: north-east
    counts[12, EAST, 13] = 5
    out = fold_to_slots(floor, counts)
    assert out.sum() == counts.sum() and out[12, EAST, 13] == 10  # both nearest the target
    s, a, s2 = np.nonzero(out)
    assert (categorise(floor, s, a, s2) < 4).all()


def test_the_wheeled_robot_needs_moves_slow_enough_for_2_m_s2():
    with pytest.raises(ScenarioError, match="physics.move_time: the wheeled robot needs at "
                                            "least 1.85 s"):
        scenario_from_dict({"floor": {"rows": 3, "cols": 3},
                            "physics": {"robot": "wheeled", "move_time": 1.8}})
    scenario_from_dict({"floor": {"rows": 3, "cols": 3, "cell_size": 0.25},
                        "physics": {"robot": "wheeled", "move_time": 1.4}})
    for integrator in ("implicitfast", "rk4"):
        with pytest.raises(ScenarioError, match="physics.timestep: the wheeled robot needs "
                                                "at most 0.005 s"):
            scenario_from_dict({"floor": {"rows": 3, "cols": 3},
                                "physics": {"robot": "wheeled", "move_time": 2.0,
                                            "timestep": 0.01, "integrator": integrator}})
    with pytest.raises(ScenarioError, match="physics.integrator: must be one of"):
        scenario_from_dict({"floor": {"rows": 3, "cols": 3}, "physics": {"integrator": "rk45"}})


def test_the_integrator_reaches_the_model_and_the_cache_key():
    import mujoco

    from proactive.sim.calibration import cache_key
    from proactive.sim.composition import compose

    base = {"floor": {"rows": 3, "cols": 3}}
    floor = make_floor(scenario_from_dict(base).floor)
    keys = set()
    for name, flag in (("implicitfast", mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
                       ("euler", mujoco.mjtIntegrator.mjINT_EULER),
                       ("rk4", mujoco.mjtIntegrator.mjINT_RK4)):
        ph = scenario_from_dict({**base, "physics": {"integrator": name}}).physics
        spec, _ = compose(floor, ph, n_robots=1)
        assert spec.compile().opt.integrator == flag
        keys.add(cache_key(floor, ph, 10))
    assert len(keys) == 3


@pytest.mark.parametrize("robot, move_time", [("wheeled", 2.0), ("diffdrive", 3.0)])
def test_a_two_robot_run_on_a_robot_on_wheels(tmp_path, robot, move_time):
    """A loop runs on the robots on wheels: poses recorded, replay written, a video pose
    puts each chassis where its recorded pose says."""
    import json

    import mujoco

    import proactive

    sc = proactive.load_scenario({
        "floor": {"rows": 3, "cols": 3, "slip": 0.0,
                  "patches": [{"cells": [4], "friction": 0.05, "label": "oil"}]},
        "robot2": {"policy": "goal", "goal": 2, "start": 6, "temperature": 0.5},
        "robot1": {"start": 8, "goal": 0, "planner": "vi"},
        "inference": {"kernels": [0, 2, 6, 8], "mobile_kernel": True},
        "loop": {"algorithm": "multi", "batches": 1, "trajectories": 2, "length": 2,
                 "backend": "physics"},
        "physics": {"robot": robot, "move_time": move_time, "calibration_samples": 3,
                    "cache": "", "threads": 1}})
    run = proactive.run(sc, tmp_path / "run")
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert s["backend"] == "physics" and s["timings"]["calibration"] > 0
    poses = run.trajectories["poses"]
    assert poses.shape[0] == 2 and poses.shape[2:] == (2, 3) and np.isfinite(poses).all()
    assert (tmp_path / "run" / "replay.html").is_file()
    from proactive.viz.replay import load_run

    pf = load_run(tmp_path / "run").physics
    from proactive.sim.diffdrive import DiffDriveFloor

    assert isinstance(pf, WheeledFloor) and isinstance(pf, DiffDriveFloor) == (robot == "diffdrive")
    data = mujoco.MjData(pf.model)
    pf.pose_qpos(data.qpos, poses[1, -1])
    mujoco.mj_forward(pf.model, data)
    np.testing.assert_allclose(data.xpos[pf.base][:, :2], poses[1, -1, :, :2], atol=1e-9)


def test_a_sloped_floor_leans_gravity_and_oil_shows_it():
    import mujoco  # noqa: F401

    from proactive.sim.calibration import cache_key
    from proactive.sim.wheeled import physics_floor

    with pytest.raises(ScenarioError, match=r"floor.slope: must be two grades \(rise over "
                                            r"run\) within \+-0.25, got array \[0.0, 0.3\]"):
        scenario(slope=[0.0, 0.3])
    with pytest.raises(ScenarioError, match="floor.slope: must be an array of 2"):
        scenario(slope=0.1)
    level = scenario(patches=[{"cells": [OIL], "friction": 0.05}])
    sc = scenario(patches=[{"cells": [OIL], "friction": 0.05}], slope=[0.0, 0.05])
    pf = physics_floor(make_floor(sc.floor), sc.physics, n_robots=1)
    g = pf.model.opt.gravity
    assert np.linalg.norm(g) == pytest.approx(9.81) and g[1] < 0 and g[0] == 0
    assert g[1] / g[2] == pytest.approx(0.05)  # the grade
    nb = pf.floor.neighbours
    up = end_cells(pf, OIL, NORTH, 60, seed=1) == nb[OIL, NORTH]
    down = end_cells(pf, OIL, SOUTH, 60, seed=2) == nb[OIL, SOUTH]
    assert up.mean() < 0.3 < 0.8 < down.mean(), (up.mean(), down.mean())
    assert (end_cells(pf, 6, NORTH, 30) == nb[6, NORTH]).all()  # dry floor holds uphill
    floor, level_floor = make_floor(sc.floor), make_floor(level.floor)
    assert cache_key(floor, sc.physics, 10) != cache_key(level_floor, level.physics, 10)

"""The differential-drive robot (sim/diffdrive.py): it turns on the spot to go North or
South, so on oil those moves fail more often than East and West, which never turn.  Its
thread determinism and a two-robot run are tested with the wheeled robot's
(tests/sim/test_wheeled.py)."""

from __future__ import annotations

import os
from dataclasses import replace

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from proactive.config import ScenarioError, scenario_from_dict  # noqa: E402
from proactive.sim.calibration import cache_key, wilson  # noqa: E402
from proactive.sim.diffdrive import DiffDriveFloor  # noqa: E402
from proactive.sim.grid import EAST, NORTH, SOUTH, WEST  # noqa: E402
from proactive.sim.motion import make_floor  # noqa: E402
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

"""Random actions on every robot, on every fuzz floor (slips 0, 0.2 and 0.4, shelves and a
hazard, one-cell corridors, friction patches, a slope, 1 m cells), in every mode
(uniform, into and along the walls, into each other): no move aborts, every move ends on
a slot of its move, and the gantry always settles on a cell centre."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from proactive.sim.fuzz import MODES, fuzz, fuzz_floors, mode_policies  # noqa: E402
from proactive.sim.grid import Grid  # noqa: E402
from proactive.sim.motion import Floor  # noqa: E402
from proactive.sim.physics import PhysicsParams  # noqa: E402
from proactive.sim.wheeled import physics_floor  # noqa: E402

JOINT_MOVES = 2000
"""Joint moves per robot kind, over all its floors."""
MOVE_TIME = {"gantry": 1.0, "wheeled": 2.0, "diffdrive": 3.0}
"""The least move time of each robot on 0.5 m cells (the 1 m floor asks more of it)."""


def floors_for(robot: str) -> dict[str, Floor]:
    """The fuzz floors; the robots on wheels draw no slips, so one open floor serves."""
    floors = fuzz_floors()
    if robot != "gantry":
        floors = {k: v for k, v in floors.items() if k not in ("open, slip 0", "open, slip 0.4")}
    return floors


@pytest.mark.parametrize("robot", list(MOVE_TIME))
def test_random_actions_never_abort(robot):
    params = PhysicsParams(threads=2, robot=robot, move_time=MOVE_TIME[robot])
    floors = floors_for(robot)
    rng = np.random.default_rng(32)
    total = None
    for name, floor in floors.items():
        pf = physics_floor(floor, params, n_robots=2)
        r = fuzz(pf, -(-JOINT_MOVES // len(floors)), rng, trajectories=8, length=12)
        assert r.aborts == 0 and r.off_slot == 0, (name, r)
        if robot == "gantry":  # it settles on a centre whatever happened (no friction)
            assert r.off_centre == 0 and r.folded == 0, (name, r)
            slipped = r.outcomes[1:3].sum()
            assert (slipped == 0) == (floor.slip == 0), (name, r)
        total = r if total is None else total + r
    assert total.joint_moves >= JOINT_MOVES
    assert total.collisions > 0 and total.outcomes[0] > 0 and total.outcomes[3] > 0


def test_the_modes_ask_for_what_they_say():
    floor = Floor(Grid(5, 5, 0.5), shelves=(11,))
    n, u = floor.n, 0.25 / 5  # UNIFORM_SHARE spread over the five actions

    def weights(row: np.ndarray) -> list[float]:
        return np.round((row - u) / 0.75, 6).tolist()

    third = round(1 / 3, 6)

    walls1, walls2 = mode_policies(floor, "walls")
    # cell 0, the north-west corner: North and West hit a wall, South and East run along one
    assert weights(walls1[0 * n + 24]) == [0, 0.25, 0.25, 0.25, 0.25]
    # cell 12, east of the shelf 11: West hits it, North and South run along it
    assert weights(walls2[24 * n + 12]) == [0, third, third, 0, third]
    # cell 7, one row below the north wall and nothing beside it: it heads North
    assert weights(walls1[7 * n + 24]) == [0, 1, 0, 0, 0]
    each1, each2 = mode_policies(floor, "each other")
    assert weights(each1[0 * n + 24]) == [0, 0, 0.5, 0.5, 0]  # robot1 at 0 heads for 24
    assert weights(each2[0 * n + 24]) == [0, 0.5, 0, 0, 0.5]  # and robot2 for robot1
    assert weights(each2[2 * n + 22]) == [0, 1, 0, 0, 0]      # the same column: North only
    for mode in MODES:
        pi1, pi2 = mode_policies(floor, mode)
        assert pi1.shape == (n * n + 1, 5) and pi2.shape == (n * n, 5)
        np.testing.assert_allclose(pi1.sum(axis=1), 1.0)
        np.testing.assert_allclose(pi2.sum(axis=1), 1.0)
        assert (pi1 >= u).all() and (pi2 >= u).all()  # every action stays possible
    with pytest.raises(ValueError, match="mode"):
        mode_policies(floor, "sideways")

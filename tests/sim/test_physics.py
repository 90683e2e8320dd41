"""The MuJoCo floor: models compile and step cleanly, grid moves land where the discrete
model says, slips on cells of any size land in the neighbour, robot contacts are
collisions, runs are deterministic, numerical failures are reset and counted."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import dataclasses  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from proactive.config import Physics, scenario_from_dict  # noqa: E402
from proactive.sim.abstraction import move_slots, nearest_slot, read_poses  # noqa: E402
from proactive.sim.grid import EAST, NORTH, SOUTH, STAY, WEST, Grid  # noqa: E402
from proactive.sim.joint import JointFloor, joint_rollout  # noqa: E402
from proactive.sim.motion import Floor  # noqa: E402
from proactive.sim.physics import (  # noqa: E402
    LEFT,
    MODELS,
    RIGHT,
    PhysicsBlowUp,
    PhysicsFloor,
    PhysicsModelError,
    PhysicsParams,
    home_cells,
)

FAST = PhysicsParams(threads=1)
# 4 x 4:  0  1  2  3      shelf 5, hazard 10
#         4 [5] 6  7
#         8  9 (10) 11
#        12 13 14 15
SMALL = Floor(Grid(4, 4, 0.5), obstacles=(10,), shelves=(5,), slip=0.0)


def warnings(data: mujoco.MjData) -> list[int]:
    return [w.number for w in data.warning]


def random_ctrl_steps(model: mujoco.MjModel, data: mujoco.MjData, steps: int, seed: int):
    """Menagerie's model test: step with controls drawn across each actuator's range."""
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange.T
    for i in range(steps):
        if i % 20 == 0:
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)


@pytest.mark.parametrize("name", ["robot.xml", "scene.xml"])
def test_robot_model_compiles_and_steps_without_warnings(name):
    model = mujoco.MjModel.from_xml_path(str(MODELS / name))
    data = mujoco.MjData(model)
    random_ctrl_steps(model, data, 400, seed=0)
    assert warnings(data) == [0] * len(data.warning)
    assert np.isfinite(data.qpos).all()


def test_composed_floor_compiles_and_steps_without_warnings():
    floor = Floor(Grid(3, 3, 0.5), obstacles=(4,), shelves=(2,), slip=0.2)
    pf = PhysicsFloor(floor, FAST, seed=0, goals=(0,))
    m = pf.model
    names = {m.body(i).name for i in range(m.nbody)}
    assert {"robot1/base", "robot2/base"} <= names
    geoms = {m.geom(i).name: i for i in range(m.ngeom)}
    assert {"floor", "wall_north", "wall_south", "wall_east", "wall_west", "shelf_2",
            "hazard_4", "goal_0_0"} <= set(geoms)
    assert m.geom_contype[geoms["hazard_4"]] == 0 and m.geom_conaffinity[geoms["hazard_4"]] == 0
    assert m.geom_contype[geoms["shelf_2"]] == 1
    data = mujoco.MjData(m)
    mujoco.mj_setState(m, data, pf.initial_state([0, 8]), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    random_ctrl_steps(m, data, 400, seed=1)
    assert warnings(data) == [0] * len(data.warning)


def test_home_poses_follow_the_grid_convention():
    pf = PhysicsFloor(SMALL, FAST)
    np.testing.assert_allclose(pf.home, SMALL.grid.to_xy(np.array(home_cells(SMALL, 2))))
    pf.reset([0, 15])
    np.testing.assert_allclose(pf.poses[0, :, :2], SMALL.grid.to_xy(np.array([0, 15])))


def test_the_simulations_physics_settings_are_the_sections_keys():
    """sim's PhysicsParams has the [physics] section's keys with its defaults, so that the
    simulation defaults as a scenario does; a scenario's section is taken as it is."""
    from proactive.sim.physics import physics_params

    assert vars(PhysicsParams()) == vars(Physics())
    assert [f.name for f in dataclasses.fields(PhysicsParams)] == \
        [f.name for f in dataclasses.fields(Physics)]
    assert vars(physics_params(None, 0.5)) == vars(Physics(move_time=1.0, timestep=0.005))
    sc = scenario_from_dict({"floor": {"rows": 2, "cols": 2}, "physics": {"move_time": 2}})
    assert physics_params(sc.physics, 0.5) is sc.physics and sc.physics.move_time == 2.0


# ----------------------------------------------------------------------------- moves


def test_every_action_from_every_cell_class_lands_on_the_nominal_cell():
    pf = PhysicsFloor(SMALL, FAST, n_robots=1)
    cells = np.repeat(np.flatnonzero(~SMALL.shelf), 5)
    actions = np.tile(np.arange(5), len(cells) // 5)
    end, contact = pf.sample_moves(cells[:, None], actions[:, None], np.random.default_rng(0))
    expected = np.where(SMALL.sink[cells], cells, SMALL.neighbours[cells, actions])
    np.testing.assert_array_equal(end[:, 0], expected)
    assert not contact.any()


def test_step_reports_cells_nominal_actions_and_sinks():
    pf = PhysicsFloor(SMALL, FAST, seed=0, n_robots=1)
    pf.reset([6])
    r = pf.step([SOUTH])  # into the hazard
    assert r.cells.tolist() == [10] and r.sunk.tolist() == [True] and r.nominal.tolist() == [SOUTH]
    r = pf.step([EAST])  # a sunk robot stays put
    assert r.cells.tolist() == [10] and r.nominal.tolist() == [STAY]
    pf.reset([4])
    assert pf.step([NORTH]).cells.tolist() == [0]
    assert pf.step([NORTH]).cells.tolist() == [0]  # into the wall: Stay
    pf.reset([1])
    assert pf.step([SOUTH]).cells.tolist() == [1]  # into the shelf: Stay
    assert pf.poses.shape == (1 + 20, 1, 3) and pf.frame_rate == 20.0  # since the reset


@pytest.mark.parametrize("cell, action, side, expected", [
    (9, NORTH, +1, 8),    # shoved to the left (west) into open floor
    (9, NORTH, -1, 10),   # shoved to the right (east) into the hazard: a sink
    (1, EAST, +1, 1),     # shoved north into the wall: Stay
    (4, NORTH, -1, 4),    # shoved east into the shelf: Stay
    (13, WEST, -1, 9),    # shoved north (right of West) into open floor
])
def test_a_slip_shove_ends_in_the_perpendicular_cell_or_is_stopped(cell, action, side, expected):
    pf = PhysicsFloor(SMALL, FAST, seed=1, n_robots=1)
    pf.reset([cell])
    assert (LEFT[action] if side > 0 else RIGHT[action]) in range(1, 5)
    r = pf.step([action], slip=[side])
    assert r.cells.tolist() == [expected]


@pytest.mark.parametrize("cell_size", [0.3, 0.5, 1.0, 1.5])
def test_a_slip_shove_comes_to_rest_in_the_neighbour_on_cells_of_any_size(cell_size):
    """The shove is sized to stop the robot in the neighbour cell: one sized on where
    the robot is at the end of the departure window carried it past the neighbour on
    cells of 1 m (its braking distance grows with the square of the speed left)."""
    floor = Floor(Grid(3, 3, cell_size), slip=0.2)
    pf = PhysicsFloor(floor, FAST, n_robots=1)
    B = 60
    for action, side, expected in ((EAST, +1, 1), (EAST, -1, 7), (NORTH, +1, 3),
                                   (NORTH, -1, 5), (SOUTH, +1, 5)):
        res = pf.moves(pf.initial_state(np.full((B, 1), 4)), np.full((B, 1), 4),
                       np.full((B, 1), action), np.random.default_rng(0),
                       side=np.full((B, 1), side))
        assert (res["cells"] == expected).all() and res["aborted"].all()
        off = np.linalg.norm(res["frames"][:, -1, 0, :2] - floor.grid.to_xy(expected), axis=-1)
        assert (off < 0.1 * cell_size).all()
    assert pf.counts.off_centre == 0 and pf.counts.folded == 0 and pf.counts.faults == 0


def test_slip_rate_comes_from_the_floor():
    floor = dataclasses.replace(SMALL, slip=0.5)
    pf = PhysicsFloor(floor, FAST, n_robots=1)
    B = 200
    end, _ = pf.sample_moves(np.full((B, 1), 13), np.full((B, 1), NORTH),
                             np.random.default_rng(2))
    frac = (end[:, 0] != 9).mean()  # 12 (left) or 14 (right)
    assert set(end[:, 0].tolist()) <= {9, 12, 14}
    assert abs(frac - 0.5) < 4 * np.sqrt(0.25 / B)


# ----------------------------------------------------------------------------- collisions


@pytest.mark.parametrize("starts, actions, collide", [
    ((12, 14), (EAST, WEST), True),    # head-on into the same cell
    ((13, 14), (EAST, WEST), True),    # swap
    ((12, 9), (EAST, SOUTH), True),    # from two sides into 13
    ((12, 8), (EAST, EAST), False),    # side by side
    ((12, 13), (EAST, EAST), False),   # one behind the other
    ((13, 8), (EAST, SOUTH), False),   # robot2 takes the cell robot1 leaves
])
def test_robot_contact_is_a_collision(starts, actions, collide):
    pf = PhysicsFloor(SMALL, FAST, seed=0)
    pf.reset(starts)
    r = pf.step(actions)
    assert r.collided == collide
    if collide:
        assert pf.step([STAY, STAY]).collided  # frozen until reset
        assert pf.cells.tolist() == r.cells.tolist()
    else:
        assert r.cells.tolist() == SMALL.neighbours[list(starts), list(actions)].tolist()


# ----------------------------------------------------------------------------- rollouts


@pytest.fixture(scope="module")
def joint_run():
    floor = Floor(Grid(4, 4, 0.5), obstacles=(10,), shelves=(5,), slip=0.2)
    n = floor.n
    rng = np.random.default_rng(0)
    pi1 = rng.dirichlet(np.ones(5), size=n * n + 1)
    pi2 = rng.dirichlet(np.ones(5), size=n * n)
    starts = np.array([[0, 15], [3, 12], [6, 9], [1, 14], [4, 7], [13, 2]] * 4)

    def run(threads: int, seed: int = 7):
        pf = PhysicsFloor(floor, PhysicsParams(threads=threads))
        return pf.rollout_joint(pi1, pi2, starts, 6, np.random.default_rng(seed))
    return floor, run, starts


def test_joint_rollout_has_the_discrete_backends_keys_and_shapes(joint_run):
    floor, run, starts = joint_run
    out = run(1)
    ref = joint_rollout(JointFloor(floor, floor), np.full((257, 5), 0.2), np.full((256, 5), 0.2),
                        starts, 6, np.random.default_rng(0))
    assert type(out) is type(ref) and ref.poses is None and out.poses is not None
    for k in ("states", "actions1", "actions2", "collision_step"):
        assert getattr(out, k).shape == getattr(ref, k).shape
        assert getattr(out, k).dtype == getattr(ref, k).dtype
    D = len(starts)
    assert out.poses.shape == (D, 1 + 6 * 20, 2, 3)
    # poses at move ends sit on the reported cells' centres (frame 20 t ends move t)
    end_xy = out.poses[:, ::20, :, :2]
    alive = np.arange(7)[None, :] <= np.where(out.collision_step < 0, 6,
                                              out.collision_step)[:, None]
    dist = np.linalg.norm(end_xy - floor.grid.to_xy(out.states), axis=-1).max(axis=-1)
    assert (dist[alive] < 0.25 * floor.grid.cell_size).all()
    for d in range(D):  # after a collision nothing moves, and no actions are recorded
        t = out.collision_step[d]
        if t >= 0:
            assert (out.states[d, t + 1:] == out.states[d, t + 1]).all()
            assert (out.actions1[d, t + 1:] == 0).all()
            assert (out.poses[d, 20 * (t + 1):] == out.poses[d, 20 * (t + 1)]).all()
    # sinks absorb
    s = out.states
    for r in range(2):
        sunk = floor.sink[s[:, :-1, r]]
        assert (s[:, 1:, r][sunk] == s[:, :-1, r][sunk]).all()


def test_same_seed_same_run_bit_for_bit_with_any_thread_count(joint_run):
    _, run, _ = joint_run
    a, b, c = run(1), run(1), run(2)
    for k in ("states", "actions1", "actions2", "collision_step", "poses"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
        np.testing.assert_array_equal(getattr(a, k), getattr(c, k))
    d = run(1, seed=8)
    assert not np.array_equal(a.poses, d.poses)


def test_step_is_deterministic():
    def trace(seed):
        pf = PhysicsFloor(dataclasses.replace(SMALL, slip=0.3), FAST, seed=seed)
        pf.reset([0, 15])
        cells = [pf.step(a).cells for a in ([EAST, WEST], [SOUTH, NORTH], [EAST, NORTH])]
        return np.array(cells), pf.poses
    (c1, p1), (c2, p2) = trace(3), trace(3)
    np.testing.assert_array_equal(c1, c2)
    np.testing.assert_array_equal(p1, p2)


def test_single_robot_rollout():
    floor = dataclasses.replace(SMALL, slip=0.2)
    pf = PhysicsFloor(floor, FAST, n_robots=2)
    pi = np.random.default_rng(0).dirichlet(np.ones(5), size=floor.n)
    starts = np.array([0, 3, 6, 9, 12, 15, 10] * 3)
    out = pf.rollout_single(pi, starts, 5, np.random.default_rng(1))
    states, actions, poses = out.states, out.actions, out.poses
    assert states.shape == (len(starts), 6) and actions.shape == (len(starts), 5)
    assert poses.shape == (len(starts), 1 + 5 * 20, 3)
    assert not floor.shelf[states].any()
    assert (states[starts == 10] == 10).all()  # a sink start stays
    again = pf.rollout_single(pi, starts, 5, np.random.default_rng(1))
    np.testing.assert_array_equal(again.poses, poses)


# ----------------------------------------------------------------------------- bad input


# 1e7 N drives a robot through the border wall on MuJoCo 3 and 4 alike (MuJoCo 4's walls
# hold 1e5 N, MuJoCo 3.17's do not); 1e12 N stops the solver
@pytest.mark.parametrize("force", [1e7, 1e12])
@pytest.mark.usefixtures("quiet_mujoco")
def test_a_huge_force_resets_the_simulation_to_the_last_cells_and_is_counted(force):
    pf = PhysicsFloor(SMALL, FAST, seed=0)
    pf.reset([4, 15])
    r = pf.step([STAY, STAY], force=[[-force, 0.0], [0.0, 0.0]])
    assert r.cells.tolist() == [4, 15] and not r.collided
    assert pf.counts.faults == 1 and pf.counts.moves == 0
    np.testing.assert_array_equal(pf.state, pf.initial_state(np.array([4, 15])))
    np.testing.assert_array_equal(pf.poses[-1, :, :2], SMALL.grid.to_xy(np.array([4, 15])))
    assert pf.step([NORTH, WEST]).cells.tolist() == [0, 14]  # and the floor goes on
    assert pf.counts.faults == 1 and pf.counts.moves == 2


def test_a_fault_in_one_simulation_leaves_the_others_of_its_batch_alone():
    pf = PhysicsFloor(SMALL, FAST, n_robots=1)
    cells = np.array([[4], [13]])
    force = np.array([[[-1e7, 0.0]], [[0.0, 0.0]]])
    actions = np.array([[STAY], [EAST]])
    with_fault = pf.moves(pf.initial_state(cells), cells, actions, np.random.default_rng(0),
                          force=force)
    calm = pf.moves(pf.initial_state(cells), cells, actions, np.random.default_rng(0),
                    force=0 * force)
    assert with_fault["cells"].tolist() == [[4], [14]] and pf.counts.faults == 1
    np.testing.assert_array_equal(with_fault["state"][1], calm["state"][1])
    np.testing.assert_array_equal(with_fault["frames"][1], calm["frames"][1])


@pytest.mark.usefixtures("quiet_mujoco")
def test_nan_in_the_state_given_to_a_move_is_a_physics_blow_up():
    pf = PhysicsFloor(SMALL, FAST, seed=0)
    pf.reset([4, 15])
    pf.state[pf.qpos.start] = np.nan
    with pytest.raises(PhysicsBlowUp, match="NaN") as err:
        pf.step([EAST, STAY])
    assert isinstance(err.value, RuntimeError) and "\n" not in str(err.value)


@pytest.mark.parametrize("xy, z, up, cell, upset", [
    ([0.5, 0.5], None, None, 9, False),          # between cells: still the cell it is in
    ([0.25, 2.5], None, None, -1, False),        # off the floor
    ([np.nan, 0.25], None, None, -1, False),
    ([0.26, 0.24], 0.5, None, 12, True),         # lifted
    ([0.26, 0.24], None, [0.0, 1.0, 0.0], 12, True),  # tipped over
    ([0.26, 0.24], 0.21, [0.0, 0.0, 1.0], 12, False),
])
def test_the_abstraction_layer_flags_poses_no_cell_explains(xy, z, up, cell, upset):
    grid = Grid(4, 4, 0.5)
    kw = {} if z is None else {"z": np.array([z]), "z0": np.array([0.2])}
    if up is not None:
        kw["up"] = np.array([up])
    cells, bad = read_poses(grid, np.array([xy]), **kw)
    assert cells.tolist() == [cell] and bad.tolist() == [upset]


def test_a_move_is_read_as_its_nearest_slot():
    cells, actions = np.array([13, 13, 1, 9]), np.array([NORTH, NORTH, EAST, NORTH])
    slots = move_slots(SMALL, cells, actions)
    assert slots[0].tolist() == [9, 12, 14, 13]
    assert slots[2].tolist() == [2, 1, 1, 1]  # the wall and the shelf 5 block both slips
    now = np.array([8, 15, 6, 10])  # 8: diagonal, a tie (intended first); 15: two cells off
    assert nearest_slot(SMALL, cells, actions, now).tolist() == [9, 14, 2, 10]


def test_an_mjcf_that_fails_to_load_or_compile_names_the_setting(tmp_path):
    bad = tmp_path / "broken.xml"
    bad.write_text("<mujoco><worldbody><body></worldbody></mujoco>")
    wrong = tmp_path / "wrong.xml"
    wrong.write_text((MODELS / "robot.xml").read_text().replace('joint="x"/>', 'joint="nope"/>'))
    for path in (tmp_path / "missing.xml", bad, wrong):
        with pytest.raises(PhysicsModelError) as err:
            PhysicsFloor(SMALL, PhysicsParams(robot_xml=str(path)))
        assert err.value.key == "physics.robot_xml" and "\n" not in str(err.value)
        assert str(path) in str(err.value)
    with pytest.raises(PhysicsModelError, match="does not compile"):
        PhysicsFloor(SMALL, FAST, robot_xml=wrong)


def test_a_floor_beyond_the_models_reach_is_refused():
    with pytest.raises(PhysicsModelError) as err:
        PhysicsFloor(Floor(Grid(2, 50, 0.5)), FAST)
    assert err.value.key == "floor.cols" and "reaches" in str(err.value)


def test_a_cell_too_small_for_the_robot_is_refused(tmp_path):
    fat = tmp_path / "fat.xml"
    fat.write_text((MODELS / "robot.xml").read_text()
                   .replace('<geom name="bumper" class="collision" size="0.15 0.05"/>',
                            '<geom name="bumper" class="collision" size="0.3 0.05"/>'))
    with pytest.raises(PhysicsModelError, match="footprint"):
        PhysicsFloor(SMALL, PhysicsParams(robot_xml=str(fat)))


def test_rollout_joint_continues_after_every_trajectory_collided():
    """A batch whose every trajectory collided early keeps both robots put."""
    import numpy as np

    from proactive.sim.grid import EAST, WEST, Grid
    from proactive.sim.motion import Floor
    from proactive.sim.physics import PhysicsFloor

    f = Floor(Grid(1, 3), (), (), 0.0)
    pf = PhysicsFloor(f, None, seed=0)
    n = f.n
    pi1 = np.zeros((n * n + 1, 5))
    pi1[:, EAST] = 1
    pi2 = np.zeros((n * n, 5))
    pi2[:, WEST] = 1
    out = pf.rollout_joint(pi1, pi2, np.array([[0, 2]]), 4, np.random.default_rng(0))
    assert out.collision_step[0] == 0
    assert (out.states[0, 1:] == out.states[0, 1]).all()
    assert np.isfinite(out.poses).all()


def test_a_switching_policy_rolls_out_on_physics_as_on_the_discrete_floor():
    """robot1 drives East until it has taken a step next to robot2, then stays."""
    import numpy as np

    from proactive.sim.grid import EAST, STAY, Grid
    from proactive.sim.motion import Floor
    from proactive.sim.physics import PhysicsFloor
    from proactive.sim.rollout import SwitchingPolicy

    f = Floor(Grid(2, 5), (), (), 0.0)
    n = f.n
    east, stay = np.zeros((n * n + 1, 5)), np.zeros((n * n + 1, 5))
    east[:, EAST], stay[:, STAY] = 1, 1
    pi2 = np.zeros((n * n, 5))
    pi2[:, STAY] = 1
    s1, s2 = np.divmod(np.arange(n * n), n)
    trigger = np.append(np.abs(s1 - s2) == 5, False)  # robot2 right below robot1
    plan = SwitchingPolicy(east, stay, trigger)
    starts = np.array([[0, 7], [1, 9]])  # robot2 below cell 2, below cell 4
    want = [[EAST, EAST, EAST, STAY, STAY], [EAST, EAST, EAST, EAST, STAY]]
    for pf in (PhysicsFloor(f, None, seed=0), None):
        out = (pf.rollout_joint(plan, pi2, starts, 5, np.random.default_rng(0)) if pf else
               joint_rollout(JointFloor(f, f), plan, pi2, starts, 5, np.random.default_rng(0)))
        np.testing.assert_array_equal(out.actions1, want)
        np.testing.assert_array_equal(out.states[:, -1, 0], [3, 4])

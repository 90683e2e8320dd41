"""The wheeled robot on the physics floor (``physics.robot = "wheeled"``): slips come from
the floor, not from a draw.

``WheeledFloor`` composes the floor with :mod:`sim.composition` and the robot of
``models/wheeled.xml``: a free chassis on four swerve modules whose sphere wheels are the
only geoms touching the floor, so the floor's friction (``floor.friction``, and each
``[[floor.patches]]`` table's) decides the traction.  A fixed pool of ``physics.variants``
models differs in payload (an even share of 0 .. ``physics.payload`` kg on the chassis)
and tyre (every floor friction scaled by factors spread over 1 +- ``wheel_friction_spread``,
in a fixed permutation so that payload and tyre vary apart); each move draws its variant.

A grid move has the phases of :mod:`sim.controller` (departure, drive, settle).  A
controller in Python closes the loop at 50 Hz on every simulation at once: the chassis
velocity it asks for is the minimum-jerk path's plus a proportional pull onto it (capped
at 1.2 cells/s), the heading is held at 0; each module steers along its wheel's velocity
in the chassis frame (turning the short way, reversing the wheel instead of steering more
than 90 degrees) and its wheel's velocity servo drives it.  In the settle phase the target
is the centre of the nearest of the move's four slots (the intended, left and right
neighbours and the start cell: the support of Table 2.1) to the cell the robot is in, so
an overshoot or a diagonal end is driven back onto the model's support.  A slowly
varying horizontal force (an Ornstein-Uhlenbeck process, standard deviation
``physics.noise * max_force``, 0.3 s correlation time) stands for the uneven floor and
cable drag: on a dry floor the wheels
hold against it, on oil they cannot, so a move may end short, beside or past its target.
``floor.slip`` and ``physics.disturbance`` (the gantry's drawn slips) are not used.

Physics runs in ``mujoco.rollout`` in 20 ms chunks between the controller's updates; the
same generator gives the same variants, forces, cells and poses bit for bit with any
number of threads.  The end pose is read by :func:`sim.abstraction.read_poses` (the cell
under the chassis centre; one that ended off a cell centre is counted, not refused: on
oil it happens; one that still ended outside its slots is read as the nearest slot and
counted; a simulation whose robot left the floor, fell through it or tipped over, or
that failed numerically, is reset to its robots' last cells and counted:
sim.physics_rollouts.Rollouts._outcome).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import replace

import mujoco
import mujoco.rollout
import numpy as np

from proactive.sim.abstraction import PhysicsModelError, nearest_slot
from proactive.sim.composition import (
    PhysicsParams,
    _first_line,
    compose,
    home_cells,
    physics_params,
)
from proactive.sim.controller import timeline
from proactive.sim.motion import Floor
from proactive.sim.physics_rollouts import MoveCounts, Rollouts

__all__ = ["CONTROL_PERIOD", "WheeledFloor"]

CONTROL_PERIOD = 0.02
"""Seconds between the controller's updates (50 Hz)."""
_GAIN = 3.0
"""1/s: the pull of the velocity command onto the reference path."""
_MAX_SPEED = 1.2
"""Cells per second the velocity command is capped at."""
_YAW_GAIN = 4.0
"""1/s: the heading controller's gain (target heading 0)."""
_DRIFT_TIME = 0.3
"""Seconds: correlation time of the disturbance force."""
_MODULES = ("ne", "nw", "sw", "se")
_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED


def min_jerk_at(s: float, duration: float) -> tuple[float, float]:
    """A minimum-jerk path's share of the way at phase s (clipped to [0, 1]) of a path
    that takes ``duration`` seconds, and its rate in 1/s (0 outside (0, 1))."""
    s = min(max(s, 0.0), 1.0)
    rate = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration if 0 < s < 1 else 0.0
    return 10 * s**3 - 15 * s**4 + 6 * s**5, rate


class WheeledFloor(Rollouts):
    """A MuJoCo floor for ``floor`` with one or two wheeled robots that execute grid actions.

    physics: a scenario's [physics] section (None: defaults; its robot is taken to be
    ``ROBOT``); seed: the generator of ``step`` (the rollouts take theirs as an argument).
    Attributes: ``models`` (the variants' MjModels), ``model`` (the first), ``robots``
    (names), ``timeline``, ``counts`` (sim.physics_rollouts.MoveCounts since construction:
    moves that ended off a centre, outside their four slots, or failed numerically).
    """

    ROBOT = "wheeled"
    """The physics.robot this floor simulates."""

    def __init__(self, floor: Floor, physics=None, *, n_robots: int = 2,
                 goals: Sequence[int] = (), robot_xml: str | os.PathLike | None = None,
                 seed=None):
        p = physics_params(physics, floor.grid.cell_size)
        if p.robot != self.ROBOT:
            p = replace(p, robot=self.ROBOT)
        self.floor, self.grid, self.params, self.n_robots = floor, floor.grid, p, n_robots
        self._goals, self._robot_xml, self._single = tuple(goals), robot_xml, None
        self.models = []
        for v in range(p.variants):  # composed afresh: an MjSpec with attachments won't copy
            spec, self.robots = compose(floor, p, n_robots=n_robots, goals=goals,
                                        robot_xml=robot_xml)
            self.models.append(self._variant(spec, v))
        self.model = m = self.models[0]
        self.timeline = timeline(p.move_time, p.timestep)
        self.frame_every = max(1, round(1.0 / (p.frame_rate * p.timestep)))
        self.frame_rate = 1.0 / (self.frame_every * p.timestep)
        self.chunk = max(1, round(CONTROL_PERIOD / p.timestep))
        self.nstate = mujoco.mj_stateSize(m, _STATE)
        self._layout(m)
        self.nthread = p.threads or (os.cpu_count() or 1)
        self._datas = [mujoco.MjData(m) for _ in range(self.nthread)]
        self._roll = mujoco.rollout.Rollout(nthread=self.nthread if self.nthread > 1 else 0)
        self.counts = MoveCounts()
        self.rng = np.random.default_rng(seed)  # for step(); the rollouts take their own
        self.reset(np.array(home_cells(floor, n_robots)))

    # ------------------------------------------------------------------ the model

    def _variant(self, spec: mujoco.MjSpec, v: int) -> mujoco.MjModel:
        """Variant v of the pool, compiled from ``spec`` (changed in place): payload share
        v / (V - 1), tyre factor at a fixed permutation of the same grid."""
        p, V = self.params, self.params.variants
        share = v / (V - 1) if V > 1 else 0.0
        tyre = ((3 * v) % V) / (V - 1) if V > 1 else 0.5
        s = spec
        for g in s.geoms:
            if g.name == "floor" or g.name.startswith(("patch_", "tile_")):
                g.friction = [g.friction[0] * (1 + p.wheel_friction_spread * (2 * tyre - 1)),
                              g.friction[1], g.friction[2]]
            elif g.name.endswith("/chassis"):
                g.mass = g.mass + p.payload * share
        try:
            return s.compile()
        except Exception as err:
            raise PhysicsModelError("physics.robot_xml", f"the composed wheeled floor does "
                                    f"not compile: {_first_line(err)}") from None

    def _layout(self, m: mujoco.MjModel) -> None:
        """Addresses of each robot's free joint, base, modules and actuators."""
        def find(kind: str, name: str) -> int:
            i = mujoco.mj_name2id(m, getattr(mujoco.mjtObj, f"mjOBJ_{kind.upper()}"), name)
            if i < 0:
                raise PhysicsModelError("physics.robot_xml", f"the wheeled robot has no "
                                        f"{kind} {name!r}")
            return i

        root = [find("joint", f"{r}/root") for r in self.robots]
        self.qadr = np.array([m.jnt_qposadr[j] for j in root])  # x y z qw qx qy qz
        self.base = np.array([m.jnt_bodyid[j] for j in root])
        self.z0 = m.qpos0[self.qadr + 2].copy()
        self._drive_layout(m, find)
        contact = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "robots_contact")
        self.contact_adr = int(m.sensor_adr[contact]) if contact >= 0 else None
        zaxis = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{r}/zaxis")
                 for r in self.robots]
        self.zaxis_adr = np.array([m.sensor_adr[s] for s in zaxis])
        # control columns of the horizontal force on each chassis (R, 2), after the ctrls
        self.xfrc = m.nu + 6 * self.base[:, None] + np.arange(2)
        self.home = m.qpos0[self.qadr[:, None] + np.arange(2)].copy()  # (R, 2) where attached

    def _drive_layout(self, m: mujoco.MjModel, find) -> None:
        """The swerve modules' offsets (4, 2) in the chassis frame, the wheel radius, and
        the steering and drive actuators (R, 4)."""
        r0 = self.robots[0]
        self.offsets = np.array([m.body_pos[find("body", f"{r0}/module_{k}")][:2]
                                 for k in _MODULES])
        self.radius = float(m.geom_size[m.body_geomadr[find("body", f"{r0}/wheel_ne")], 0])
        self.steer = np.array([[find("actuator", f"{r}/steer_{k}") for k in _MODULES]
                               for r in self.robots])
        self.drive = np.array([[find("actuator", f"{r}/drive_{k}") for k in _MODULES]
                               for r in self.robots])

    def pose_qpos(self, qpos: np.ndarray, pose: np.ndarray) -> None:
        """Write poses (R, 3) (x, y, yaw) into ``qpos`` (a model's): the chassis upright at
        its rest height."""
        for r, adr in enumerate(self.qadr):
            x, y, yaw = pose[r]
            qpos[adr:adr + 7] = [x, y, self.z0[r], math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)]

    def initial_state(self, cells: np.ndarray) -> np.ndarray:
        """(B, nstate) every robot at rest, heading 0, at its cell's centre; cells (B, R)
        (or (R,) for one state, giving (nstate,))."""
        single = np.ndim(cells) == 1
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, self.n_robots)
        data = self._datas[0]
        out = np.empty((len(cells), self.nstate))
        xy = self.grid.to_xy(cells)  # (B, R, 2)
        for b in range(len(cells)):
            mujoco.mj_resetData(self.model, data)
            for r, adr in enumerate(self.qadr):
                data.qpos[adr:adr + 7] = [xy[b, r, 0], xy[b, r, 1], self.z0[r], 1, 0, 0, 0]
            mujoco.mj_forward(self.model, data)
            mujoco.mj_getState(self.model, data, out[b], _STATE)
        return out[0] if single else out

    # ------------------------------------------------------------------ moves

    def _pose(self, state: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """xy (B, R, 2), yaw (B, R) and height (B, R) of every chassis in ``state``."""
        q = state[:, 1:1 + self.model.nq]
        pos = q[:, self.qadr[:, None] + np.arange(3)]  # (B, R, 3)
        w, x, y, z = (q[:, self.qadr + 3 + i] for i in range(4))
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return pos[..., :2], yaw, pos[..., 2]

    def _command(self, xy, yaw, ref, vel, steer_prev):
        """Steering angles and wheel speeds (B, R, 4) for chassis at xy (B, R, 2), yaw (B, R)
        following reference position ``ref`` and velocity ``vel`` (B, R, 2)."""
        h = self.grid.cell_size
        v = vel + _GAIN * (ref - xy)
        speed = np.linalg.norm(v, axis=-1, keepdims=True)
        v = v * np.minimum(1.0, _MAX_SPEED * h / np.maximum(speed, 1e-12))
        om = -_YAW_GAIN * yaw
        c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
        ox, oy = self.offsets[:, 0], self.offsets[:, 1]
        rx, ry = c * ox - s * oy, s * ox + c * oy  # (B, R, 4) module offsets in the world
        wx = v[..., :1] - om[..., None] * ry
        wy = v[..., 1:] + om[..., None] * rx
        bx, by = c * wx + s * wy, -s * wx + c * wy  # each wheel's velocity, chassis frame
        ang = np.arctan2(by, bx)
        rate = np.hypot(bx, by) / self.radius
        turn = (ang - steer_prev + np.pi) % (2 * np.pi) - np.pi
        back = np.abs(turn) > np.pi / 2  # reverse the wheel rather than steer past 90 deg
        turn = np.where(back, turn - np.pi * np.sign(turn), turn)
        rate = np.where(back, -rate, rate)
        still = np.hypot(bx, by) < 0.02 * h  # keep the steering where it is
        ang = np.where(still, steer_prev, steer_prev + turn)
        return ang, rate

    def _begin(self, cells: np.ndarray, actions: np.ndarray, held: np.ndarray | None) -> dict:
        """What the controller keeps through one move of robots at ``cells`` (B, R)."""
        target = np.where(held if held is not None else False, cells,
                          self.floor.neighbours[cells, actions])
        return {"cells": cells, "actions": actions, "held": held,
                "start": self.grid.to_xy(cells), "goal": self.grid.to_xy(target),
                "settle": None, "steer": np.zeros(cells.shape + (4,))}

    def _settle_target(self, move: dict, xy: np.ndarray) -> np.ndarray:
        """(B, R, 2): the centre of the nearest of the move's slots, fixed when the settle
        phase begins."""
        if move["settle"] is None:
            slot = nearest_slot(self.floor, move["cells"], move["actions"],
                                self.grid.from_xy(xy))
            held = move["held"] if move["held"] is not None else False
            move["settle"] = self.grid.to_xy(np.where(held, move["cells"], slot))
        return move["settle"]

    def _control(self, ctrl: np.ndarray, k0: int, xy: np.ndarray, yaw: np.ndarray,
                 move: dict) -> None:
        """Write the steering and drive commands for the chunk starting at step k0 into
        ``ctrl`` (B, nu + ...): the minimum-jerk path, then the settle target."""
        tl, dt = self.timeline, self.params.timestep
        if k0 >= tl.depart + tl.drive:  # settle on the nearest of the move's slots
            ref, vel = self._settle_target(move, xy), np.zeros_like(xy)
        else:
            t_drive = tl.drive * dt
            shape, dshape = min_jerk_at((k0 * dt - tl.depart * dt) / t_drive, t_drive)
            ref = move["start"] + (move["goal"] - move["start"]) * shape
            vel = (move["goal"] - move["start"]) * dshape
        steer, rate = self._command(xy, yaw, ref, vel, move["steer"])
        move["steer"] = steer
        B = len(ctrl)
        ctrl[:, self.steer.ravel()] = steer.reshape(B, -1)
        ctrl[:, self.drive.ravel()] = rate.reshape(B, -1)

    def single(self) -> WheeledFloor:
        """The same floor with one robot (robot2), for single-robot rollouts."""
        if self.n_robots == 1:
            return self
        if self._single is None:
            self._single = type(self)(self.floor, self.params, n_robots=1, goals=self._goals,
                                      robot_xml=self._robot_xml)
        return self._single

    def moves(self, state: np.ndarray, cells: np.ndarray, actions: np.ndarray,
              rng: np.random.Generator, *, held: np.ndarray | None = None,
              step0: int = 0) -> dict:
        """One grid move of every robot in B simulations at once.

        state (B, nstate), cells and actions (B, R); held (B, R): robots that do not move
        (sunk); step0: physics steps before this move (the frame clock).  Returns
        ``state``, ``cells`` (B, R) after settling and ``fault`` (B,) (Rollouts._outcome),
        ``contact`` (B,) (the robots touched at some step) and ``frames`` (B, F, R, 3) the
        poses at this move's frame times.
        """
        B, R = cells.shape
        tl, K = self.timeline, self.chunk
        dt = self.params.timestep
        t0 = state[:, 0].copy()
        variant = rng.integers(0, len(self.models), B)
        models = [self.models[v] for v in variant]
        m = self.model
        f_std = self.params.noise * self.params.max_force
        decay = math.exp(-K * dt / _DRIFT_TIME)
        force = rng.normal(0.0, f_std, (B, R, 2))
        move = self._begin(cells, actions, held)
        contact = np.zeros(B, dtype=bool)
        total = tl.total
        ctrl = np.zeros((B, m.nu + 6 * m.nbody))
        frames = []
        for k0 in range(0, total, K):
            xy, yaw, _ = self._pose(state)
            self._control(ctrl, k0, xy, yaw, move)
            force = decay * force + math.sqrt(1 - decay * decay) * rng.normal(0, f_std, force.shape)
            ctrl[:, self.xfrc] = force
            n = min(K, total - k0)
            out = np.empty((B, n, self.nstate))
            sens = np.empty((B, n, m.nsensordata))
            control = np.ascontiguousarray(np.broadcast_to(ctrl[:, None], (B, n, ctrl.shape[1])))
            self._roll.rollout(models, self._datas, np.ascontiguousarray(state), control,
                               control_spec=_CONTROL, state=out, sensordata=sens)
            state = out[:, -1].copy()
            steps = step0 + k0 + 1 + np.arange(n)
            for j in np.flatnonzero(steps % self.frame_every == 0):
                fxy, fyaw, _ = self._pose(out[:, j])
                frames.append(np.concatenate([fxy, fyaw[..., None]], axis=-1))
            if self.contact_adr is not None:
                contact |= (sens[:, :, self.contact_adr] > 0).any(axis=1)
        xy, yaw, z = self._pose(state)
        up = sens[:, -1][:, self.zaxis_adr[:, None] + np.arange(3)]
        frames = np.stack(frames, axis=1) if frames else np.zeros((B, 0, R, 3))
        out = {"state": state, "contact": contact, "frames": frames}
        held = np.zeros((B, R), bool) if held is None else held
        return self._outcome(out, cells, actions, held, t0, xy, z, self.z0, up)


def physics_floor(floor: Floor, physics: PhysicsParams | None = None, **kw):
    """The physics floor of ``physics.robot``: a PhysicsFloor (gantry), a WheeledFloor or
    a DiffDriveFloor."""
    from proactive.sim.physics import PhysicsFloor

    robot = physics_params(physics, floor.grid.cell_size).robot
    if robot == "wheeled":
        return WheeledFloor(floor, physics, **kw)
    if robot == "diffdrive":
        from proactive.sim.diffdrive import DiffDriveFloor

        return DiffDriveFloor(floor, physics, **kw)
    return PhysicsFloor(floor, physics, **kw)

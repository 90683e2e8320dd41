"""The physics backend: a MuJoCo factory floor on which grid actions are driven moves.

``PhysicsFloor`` steps the floor that :mod:`sim.composition` builds (walls, shelves,
markers, one robot per robot); its batched rollouts are :mod:`sim.physics_rollouts`.

A grid action becomes a target cell (``Floor.neighbours``: a move into a wall or a shelf
targets the robot's own cell) and the controller of :mod:`sim.controller` drives the
robot there within ``move_time`` and settles it at a cell centre.  Slips come from
physics: with probability ``floor.slip`` a moving robot gets a lateral shove at
break-away, to its left or right with equal chance, sized to bring it to rest in the
perpendicular neighbour cell; walls, shelves and the other robot stop it physically, and
the controller settles the robot on the slot of its move it can stop in.  A small random
force acts on every robot all the time.  Both robots move in the same physics steps.

Outcomes are read by :mod:`sim.abstraction`: pose -> cell, always one of the move's
slots; a contact between robot1's and robot2's geoms at any physics step of a move (a
MuJoCo contact sensor) is a collision; a robot that ends a move in a hazard cell is sunk
and stays there.  A simulation that fails numerically is reset to rest on its robots'
last cells and counted (``counts``, sim.physics_rollouts.MoveCounts), never raised.

Physics runs in ``mujoco.rollout`` (C, no Python per step, one MjData per thread, the
GIL released) on batches of independent simulations: one rollout call per phase of a
move, for all trajectories at once.  Randomness comes only from the generator passed in;
the same seed gives the same cells and poses bit for bit (with any number of threads).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import mujoco
import mujoco.rollout
import numpy as np

from proactive.sim.abstraction import PhysicsBlowUp, PhysicsModelError, nearest_slot
from proactive.sim.composition import (
    MODELS,
    ROBOT1_RGB,
    ROBOT2_RGB,
    ROBOT_XML,
    WHEELED_XML,
    PhysicsParams,
    _first_line,
    compose,
    home_cells,
    load_robot,
    physics_params,
)
from proactive.sim.controller import ABORT, Timeline, min_jerk, shove_force, timeline
from proactive.sim.grid import LEFT, RIGHT, STAY, XY
from proactive.sim.motion import Floor
from proactive.sim.physics_rollouts import MoveCounts, Rollouts, StepResult

__all__ = ["LEFT", "MODELS", "RIGHT", "ROBOT1_RGB", "ROBOT2_RGB", "ROBOT_XML", "WHEELED_XML",
           "PhysicsBlowUp", "PhysicsFloor", "PhysicsModelError", "PhysicsParams", "StepResult",
           "compose", "home_cells", "load_robot", "physics_params"]

_CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED
_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
_SLICE = 512
"""Simulations per rollout call (bounds the memory of the per-step outputs)."""
_SHOVE_JITTER = 0.1
"""Relative spread (uniform, +-) of a slip shove's force."""


# ----------------------------------------------------------------------------- the floor


class PhysicsFloor(Rollouts):
    """A MuJoCo floor for ``floor`` with one or two robots that execute grid actions.

    physics: PhysicsParams, a scenario's [physics] section, or None (defaults).
    seed: seed or numpy Generator for ``step`` (rollouts take their own generator).
    goals: cells to mark as goals.  robot_xml: overrides ``physics.robot_xml``.

    Attributes: ``model`` (MjModel), ``spec`` (MjSpec), ``robots`` (names), ``timeline``,
    ``frame_rate`` (Hz of recorded poses), ``shove`` (N, the nominal slip shove),
    ``counts`` (sim.physics_rollouts.MoveCounts since construction).
    """

    def __init__(self, floor: Floor, physics=None, seed=None, *, n_robots: int = 2,
                 goals: Sequence[int] = (), robot_xml: str | os.PathLike | None = None):
        self.floor, self.grid = floor, floor.grid
        self.params = p = physics_params(physics, floor.grid.cell_size)
        self.n_robots = n_robots
        self.rng = np.random.default_rng(seed)
        self._goals, self._robot_xml = tuple(goals), robot_xml
        self.spec, self.robots = compose(floor, p, n_robots=n_robots, goals=goals,
                                         robot_xml=robot_xml)
        try:
            self.model = self.spec.compile()
        except Exception as err:
            key = "physics.robot_xml" if (robot_xml or p.robot_xml) else "models/robot.xml"
            raise PhysicsModelError(key, f"the composed floor does not compile: "
                                    f"{_first_line(err)}") from None
        m = self.model
        self.timeline: Timeline = timeline(p.move_time, p.timestep)
        self.frame_every = max(1, round(1.0 / (p.frame_rate * p.timestep)))
        self.frame_rate = 1.0 / (self.frame_every * p.timestep)
        self.nstate = mujoco.mj_stateSize(m, _FULL)
        self.ncontrol = mujoco.mj_stateSize(m, _CONTROL_SPEC)
        self._qpos0 = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_TIME)
        self._qvel0 = self._qpos0 + m.nq
        jid = {j: [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{r}/{j}")
                   for r in self.robots] for j in ("x", "y")}
        if min(min(v) for v in jid.values()) < 0:
            raise PhysicsModelError("physics.robot_xml", "the robot needs slide joints named "
                                    "x and y")
        self._qx = np.array([m.jnt_qposadr[i] for i in jid["x"]])
        self._qy = np.array([m.jnt_qposadr[i] for i in jid["y"]])
        self._qxy = np.stack([self._qx, self._qy])  # (2, R)
        self._vxy = np.array([[m.jnt_dofadr[i] for i in jid[k]] for k in ("x", "y")])
        yaw = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{r}/yaw")
                        for r in self.robots])
        self._has_yaw = yaw >= 0  # a custom robot may lack the yaw hinge
        self._jadr = {"x": self._qx, "y": self._qy, "yaw": m.jnt_qposadr[yaw[yaw >= 0]]}
        self._act = {}
        for kind in ("x", "y", "x_vel", "y_vel"):
            ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{r}/{kind}")
                   for r in self.robots]
            if min(ids) < 0:
                raise PhysicsModelError("physics.robot_xml", "the robot needs actuators named "
                                        "x, y (position) and x_vel, y_vel (velocity)")
            self._act[kind] = np.array(ids)
        bodies = np.array([m.sensor_objid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR,
                                                             f"{r}/pos")] for r in self.robots])
        self._xfrc = m.nu + 6 * bodies  # fx column of each robot's base in the control vector
        self._sens = {tag: np.array([m.sensor_adr[mujoco.mj_name2id(
            m, mujoco.mjtObj.mjOBJ_SENSOR, f"{r}/{tag}")] for r in self.robots])
            for tag in ("pos", "xaxis", "zaxis")}
        self._contact = (m.sensor_adr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR,
                                                        "robots_contact")]
                         if n_robots == 2 else None)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        self.home = np.stack([d.sensordata[a:a + 2] for a in self._sens["pos"]])  # (R, 2)
        self._rest_z = np.array([d.sensordata[a + 2] for a in self._sens["pos"]])
        mass = float(m.body_subtreemass[bodies[0]])
        self._brake = p.max_force / mass  # m/s^2: the most a drive axis can decelerate
        self.shove = p.disturbance * shove_force(mass, p.max_force, self.grid.cell_size,
                                                 self.timeline)
        self.counts = MoveCounts()
        self._dirs = XY.copy()
        nthread = p.threads if p.threads > 0 else (os.cpu_count() or 1)
        self.nthread = max(1, nthread)
        self._datas = [mujoco.MjData(m) for _ in range(self.nthread)]
        self._roll = mujoco.rollout.Rollout(nthread=self.nthread if self.nthread > 1 else 0)
        self._single: PhysicsFloor | None = None
        self.reset(np.array(home_cells(floor, n_robots)))

    # ------------------------------------------------------------------ state <-> cells

    def initial_state(self, cells: np.ndarray) -> np.ndarray:
        """Full physics states (B, nstate) with each robot at rest on its cell's centre.

        cells: (B, R) (or (R,) for one state, giving (nstate,)).
        """
        cells = np.asarray(cells, dtype=np.int64)
        single = cells.ndim == 1
        cells = np.atleast_2d(cells)
        xy = self.grid.to_xy(cells) - self.home  # displacements from the home poses
        state = np.zeros((len(cells), self.nstate))
        state[:, self.qpos] = self.model.qpos0
        state[:, self._qpos0 + self._qx] += xy[..., 0]
        state[:, self._qpos0 + self._qy] += xy[..., 1]
        return state[0] if single else state

    def pose_qpos(self, qpos: np.ndarray, pose: np.ndarray) -> None:
        """Write poses (R, 3) (x, y, yaw) into ``qpos`` (a model's, at qpos0 otherwise)."""
        qpos[self._jadr["x"]] = pose[:, 0] - self.home[:, 0]
        qpos[self._jadr["y"]] = pose[:, 1] - self.home[:, 1]
        qpos[self._jadr["yaw"]] = pose[self._has_yaw, 2]

    @property
    def qpos(self) -> slice:
        """Where qpos lies in a full physics state vector."""
        return slice(self._qpos0, self._qvel0)

    # ------------------------------------------------------------------ moves

    def draw(self, rng: np.random.Generator, actions: np.ndarray, held: np.ndarray,
             slip: float | None = None) -> dict[str, np.ndarray]:
        """Disturbances of one move for actions (B, R): a fixed number of draws per call.

        Returns side (B, R) in {-1, 0, +1} (shove to the right, none, to the left), scale
        (B, R) of the shove, and noise (B, R, 3, 2) force (N) per phase.  Held robots
        (sunk, or frozen after a collision) get no disturbance at all.
        """
        slip = self.floor.slip if slip is None else slip
        shape = actions.shape
        u, left = rng.random(shape), rng.random(shape) < 0.5
        scale = 1.0 + _SHOVE_JITTER * (2.0 * rng.random(shape) - 1.0)
        noise = rng.normal(size=shape + (3, 2)) * (self.params.noise * self.params.max_force)
        slips = (u < slip) & (actions != STAY) & ~held
        side = np.where(slips, np.where(left, 1, -1), 0)
        noise[held] = 0.0
        return {"side": side, "scale": scale, "noise": noise}

    def _rollout(self, state: np.ndarray, control: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        B, n = control.shape[:2]
        out = np.empty((B, n, self.nstate))
        sens = np.empty((B, n, self.model.nsensordata))
        self._roll.rollout(self.model, self._datas, state, control, control_spec=_CONTROL_SPEC,
                           state=out, sensordata=sens)
        return out, sens

    def _control(self, B: int, n: int, ref: np.ndarray, vel: np.ndarray | None,
                 force: np.ndarray) -> np.ndarray:
        """Controls (B, n, ncontrol): reference positions ref (B, [n,] R, 2) in world
        coordinates, reference velocities vel (B, n, R, 2) or None, forces (B, n, R, 2)."""
        c = np.zeros((B, n, self.ncontrol))
        ref = (ref if ref.ndim == 4 else ref[:, None]) - self.home
        c[..., self._act["x"]] = ref[..., 0]
        c[..., self._act["y"]] = ref[..., 1]
        if vel is not None:
            c[..., self._act["x_vel"]] = vel[..., 0]
            c[..., self._act["y_vel"]] = vel[..., 1]
        c[..., self._xfrc] = force[..., 0]
        c[..., self._xfrc + 1] = force[..., 1]
        return c

    def _xy(self, sens: np.ndarray) -> np.ndarray:
        """Positions (..., R, 2) from sensor data (..., nsensordata)."""
        a = self._sens["pos"]
        return np.stack([sens[..., a], sens[..., a + 1]], axis=-1)

    def _pose(self, sens: np.ndarray) -> np.ndarray:
        """Poses (..., R, 3) = (x, y, yaw) from sensor data (..., nsensordata)."""
        a = self._sens["xaxis"]
        yaw = np.arctan2(sens[..., a + 1], sens[..., a])
        return np.concatenate([self._xy(sens), yaw[..., None]], axis=-1)

    def moves(self, state: np.ndarray, cells: np.ndarray, actions: np.ndarray,
              rng: np.random.Generator, *, held: np.ndarray | None = None,
              side: np.ndarray | None = None, force: np.ndarray | None = None,
              step0: int = 0) -> dict[str, np.ndarray]:
        """One simultaneous grid move in each of B independent simulations.

        state: (B, nstate) full physics states; cells: (B, R) the robots' cells;
        actions: (B, R); held: (B, R) robots that stay put without disturbance (sunk);
        side: (B, R) forces the slip choice (-1 right, 0 none, +1 left) instead of drawing
        it; force: (B, R, 2) an extra force (N) for the whole move (tests).  step0: the
        global physics step count before the move (frames fall on multiples of
        ``frame_every``).  Returns ``state`` (B, nstate), ``cells`` (B, R), ``contact`` (B,)
        robot-robot contact during the move, ``aborted`` (B, R) slipped moves,
        ``frames`` (B, F, R, 3) the poses at this move's frame times and ``fault`` (B,)
        the simulations reset after a numerical failure (Rollouts._outcome).  A state
        given that is not finite raises PhysicsBlowUp.
        """
        cells = np.asarray(cells, dtype=np.int64)
        actions = np.asarray(actions, dtype=np.int64)
        B, R = cells.shape
        if not np.isfinite(state).all():
            b = int(np.argwhere(~np.isfinite(state))[0, 0])
            raise PhysicsBlowUp(f"physics blow-up: NaN or infinite state before a move "
                                f"(trajectory {b})")
        held = np.zeros((B, R), bool) if held is None else np.asarray(held, bool)
        draws = self.draw(rng, actions, held)
        if side is not None:
            draws["side"] = np.where(held, 0, np.asarray(side, dtype=np.int64))
        target = np.where(held, cells, self.floor.neighbours[cells, np.where(held, 0, actions)])
        out = {k: [] for k in ("state", "cells", "contact", "aborted", "frames", "fault")}
        for lo in range(0, B, _SLICE):
            sl = slice(lo, min(B, lo + _SLICE))
            res = self._moves(state[sl], cells[sl], target[sl], actions[sl], held[sl],
                              {k: v[sl] for k, v in draws.items()},
                              None if force is None else np.asarray(force, float)[sl], step0)
            for k in out:
                out[k].append(res[k])
        return {k: np.concatenate(v) for k, v in out.items()}

    def _reachable(self, st: np.ndarray, cells: np.ndarray, actions: np.ndarray,
                   held: np.ndarray) -> np.ndarray:
        """(B, R) the slot of each robot's move nearest to where it comes to rest if its
        drive brakes with full force from its pose and velocity in states ``st`` (B,
        nstate) (sim.abstraction.nearest_slot); held robots keep their cells."""
        q, v = st[:, self._qpos0 + self._qxy], st[:, self._qvel0 + self._vxy]  # (B, 2, R)
        xy = np.moveaxis(q + self.home.T, 1, 2)
        v = np.moveaxis(v, 1, 2)
        rest = np.nan_to_num(xy + v * np.abs(v) / (2.0 * self._brake))
        size = np.array([self.grid.cols, self.grid.rows]) * self.grid.cell_size
        now = self.grid.from_xy(np.clip(rest, 0.0, size * (1 - 1e-9)))
        return np.where(held, cells, nearest_slot(self.floor, cells, actions, now))

    def _moves(self, state, cells, target, actions, held, draws, force, step0):
        tl, h = self.timeline, self.grid.cell_size
        B, R = cells.shape
        t0 = state[:, 0].copy()
        p0, p1 = self.grid.to_xy(cells), self.grid.to_xy(target)
        extra = np.zeros((B, R, 2)) if force is None else force
        perp = np.where((draws["side"] > 0)[..., None], self._dirs[LEFT[actions]],
                        self._dirs[RIGHT[actions]])
        shove = perp * (self.shove * draws["scale"] * (draws["side"] != 0))[..., None]
        noise = draws["noise"]

        # departure: hold the start centre; slipping robots are shoved sideways
        f = np.broadcast_to((noise[:, :, 0] + extra)[:, None], (B, tl.depart, R, 2)).copy()
        f[:, :tl.push] += shove[:, None]
        st, sens_d = self._rollout(state, self._control(B, tl.depart, p0, None, f))
        dev = np.linalg.norm(self._xy(sens_d) - p0[:, None], axis=-1).max(axis=1) / h
        aborted = dev > ABORT

        # drive: the path to the target, or (aborted) to the slot where the robot can stop
        s, ds = min_jerk(tl.drive, tl.timestep)
        goal = np.where(aborted[..., None],
                        self.grid.to_xy(self._reachable(st[:, -1], cells, actions, held)), p1)
        delta = np.where(aborted[..., None], 0.0, p1 - p0)
        start = np.where(aborted[..., None], goal, p0)
        ref = start[:, None] + s[None, :, None, None] * delta[:, None]
        vel = ds[None, :, None, None] * delta[:, None]
        f = np.broadcast_to((noise[:, :, 1] + extra)[:, None], (B, tl.drive, R, 2))
        st, sens_r = self._rollout(st[:, -1], self._control(B, tl.drive, ref, vel, f))

        # settle: every robot targets the slot where it can stop
        rest = self.grid.to_xy(self._reachable(st[:, -1], cells, actions, held))
        f = np.broadcast_to((noise[:, :, 2] + extra)[:, None], (B, tl.settle, R, 2))
        st, sens_s = self._rollout(st[:, -1], self._control(B, tl.settle, rest, None, f))
        sens = np.concatenate([sens_d, sens_r, sens_s], axis=1)
        if self._contact is not None:
            contact = (sens[..., self._contact] > 0).any(axis=1)
        else:
            contact = np.zeros(B, bool)
        steps = step0 + 1 + np.arange(tl.total)
        out = {"state": st[:, -1], "contact": contact, "aborted": aborted,
               "frames": self._pose(sens[:, steps % self.frame_every == 0])}
        last = sens[:, -1]
        up = np.stack([last[:, a:a + 3] for a in self._sens["zaxis"]], axis=1)
        z = np.stack([last[:, a + 2] for a in self._sens["pos"]], axis=1)
        return self._outcome(out, cells, actions, held, t0, self._xy(last), z, self._rest_z, up)

    # ------------------------------------------------------------------ one robot team

    def step(self, actions, *, slip=None, force=None) -> StepResult:
        """One simultaneous grid move of all robots from their current poses (see
        Rollouts.step); slip (R,) forces the slip choice (-1 right, 0 none, +1 left);
        force (R, 2) adds a constant force (N) for the whole move."""
        return super().step(actions, side=None if slip is None else np.asarray(slip)[None],
                            force=None if force is None else np.asarray(force, float)[None])

    def single(self) -> PhysicsFloor:
        """The same floor with one robot (robot2), for single-robot rollouts."""
        if self.n_robots == 1:
            return self
        if self._single is None:
            self._single = PhysicsFloor(self.floor, self.params, self.rng, n_robots=1,
                                        goals=self._goals, robot_xml=self._robot_xml)
        return self._single

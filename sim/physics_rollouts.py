"""Batched rollouts on the physics floor: every trajectory of a batch moves in the same
``mujoco.rollout`` calls (sim.physics.PhysicsFloor.moves), one grid move at a time, and
the reading of a batch's end poses into cells that the floors share."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from proactive.sim.abstraction import CENTRE_TOLERANCE, nearest_slot, read_poses
from proactive.sim.grid import N_ACTIONS
from proactive.sim.joint import JointRollout
from proactive.sim.rollout import SingleRollout, policy_stepper, sample_categorical


@dataclass(frozen=True)
class StepResult:
    """One simultaneous grid move of all robots."""

    cells: np.ndarray
    """(R,) each robot's cell after the move."""
    collided: bool
    """The robots touched during the move (or had collided before: they stay frozen)."""
    sunk: np.ndarray
    """(R,) bool: the robot is in a hazard cell (a sink)."""
    nominal: np.ndarray
    """(R,) the nominal action that explains each robot's move (Floor.nominal_action)."""


@dataclass
class MoveCounts:
    """What the abstraction made of the moves a floor simulated since it was built."""

    moves: int = 0
    """Robot moves simulated (a joint move of two robots counts two)."""
    off_centre: int = 0
    """Robot moves that ended more than CENTRE_TOLERANCE cell from their cell's centre
    (moves in which the robots touched, a collision, are not counted)."""
    folded: int = 0
    """Robot moves that ended outside their slots and were read as the nearest slot (nor
    are these)."""
    faults: int = 0
    """Simulations of one move that failed numerically (NaN, a solver warning, a robot off
    the floor or tipped over) and were reset to rest on their robots' last cells."""

    def __add__(self, other: MoveCounts) -> MoveCounts:
        return MoveCounts(*(a + b for a, b in zip(dataclasses.astuple(self),
                                                   dataclasses.astuple(other), strict=True)))


class Rollouts:
    """The physics floors' rollouts: trajectories of one robot or both, the single moves of
    calibration, and one robot set stepped move by move (sim.pettingzoo_env).  Mixed into
    PhysicsFloor and WheeledFloor, whose ``moves`` they drive; these need ``floor``,
    ``grid``, ``n_robots``, ``timeline``, ``frame_every``, ``initial_state``, ``single``,
    ``counts`` (a MoveCounts) and (for ``step``) ``rng``."""

    def records(self) -> dict[str, int]:
        """MoveCounts of this floor and its single-robot floor together, as a dict."""
        total = self.counts
        if self.n_robots > 1 and self._single is not None:
            total = total + self._single.counts
        return dataclasses.asdict(total)

    def _outcome(self, out: dict, cells: np.ndarray, actions: np.ndarray, held: np.ndarray,
                 t0: np.ndarray, xy: np.ndarray, z: np.ndarray, z0: np.ndarray,
                 up: np.ndarray) -> dict:
        """Read the end of B simulated moves into cells, in place in ``out`` (its
        ``state`` (B, nstate), ``contact`` (B,), ``frames`` (B, F, R, 3)) and with
        ``cells`` (B, R) and ``fault`` (B,) (the simulation was reset) added.

        cells, actions, held: (B, R) the moves; t0: (B,) the simulation times before them;
        xy (B, R, 2), z (B, R), up (B, R, 3): the robots' end poses (z0 their rest heights).
        Each robot is read as the slot of its move nearest to the cell it ended in (held
        robots keep theirs).  A simulation whose state is not finite, whose solver stopped
        early (mujoco.rollout stops one at its first warning), whose robot left the floor,
        or whose robot was upset (tipped over, lifted) without touching the other is reset
        to rest on its robots' last cells, with no contact.
        """
        tl = self.timeline
        state, contact = out["state"], out["contact"]
        end, upset = read_poses(self.grid, xy, z=z, z0=z0, up=up)
        lag = np.abs(state[:, 0] - (t0 + tl.total * tl.timestep))
        fault = ((end < 0).any(axis=-1) | (upset.any(axis=-1) & ~contact)
                 | ~np.isfinite(state).all(axis=-1) | (lag > 0.5 * tl.timestep))
        slot = np.where(held, cells, nearest_slot(self.floor, cells, actions, end))
        ok = (~fault & ~contact)[:, None]  # robots that touched end where they did
        off = np.linalg.norm(xy - self.grid.to_xy(slot), axis=-1) / self.grid.cell_size
        c = self.counts
        c.moves += int((~fault).sum()) * cells.shape[1]
        c.folded += int(((slot != end) & ok).sum())
        c.off_centre += int(((off > CENTRE_TOLERANCE) & ok).sum())
        c.faults += int(fault.sum())
        if fault.any():
            slot[fault] = cells[fault]
            state[fault] = self.initial_state(cells[fault])
            contact[fault] = False
            out["frames"][fault] = self._still_pose(cells[fault])[:, None]
        out["cells"], out["fault"] = slot, fault
        return out

    def reset(self, cells) -> None:
        """Put every robot at rest on the centre of its cell; clears poses and collisions."""
        cells = self.check_cells(np.asarray(cells).reshape(self.n_robots))
        self.state = self.initial_state(cells)
        self._cells = cells.copy()
        self._collided = False
        self._steps = 0
        self._frames = [self._still_pose(cells)[None]]

    @property
    def cells(self) -> np.ndarray:
        """(R,) the robots' current cells."""
        return self._cells.copy()

    @property
    def poses(self) -> np.ndarray:
        """(frames, R, 3) recorded poses (x, y, yaw) since the last reset, at frame_rate."""
        return np.concatenate(self._frames)

    def step(self, actions, **options) -> StepResult:
        """One simultaneous grid move of all robots from their current poses.

        actions: (R,) action ids.  Robots in a sink stay put; after a collision both
        robots stay frozen until ``reset``.  options: the floor's own ``moves`` keywords,
        each (1, ...) or None (left out).
        """
        actions = np.asarray(actions, dtype=np.int64).reshape(self.n_robots)
        if ((actions < 0) | (actions >= N_ACTIONS)).any():
            raise ValueError(f"actions must be in 0..{N_ACTIONS - 1}, got {actions.tolist()}")
        before = self._cells
        tl = self.timeline
        if self._collided:
            nframes = ((self._steps + tl.total) // self.frame_every
                       - self._steps // self.frame_every)
            self._frames.append(np.repeat(self._frames[-1][-1:], nframes, axis=0))
            self._steps += tl.total
            return StepResult(before.copy(), True, self.floor.sink[before],
                              np.zeros(self.n_robots, np.int64))
        res = self.moves(self.state[None], before[None], actions[None], self.rng,
                         held=self.floor.sink[before][None], step0=self._steps,
                         **{k: v for k, v in options.items() if v is not None})
        self.state = res["state"][0]
        self._cells = res["cells"][0]
        self._collided = bool(res["contact"][0]) or _same_or_swap(before, self._cells)
        self._steps += tl.total
        self._frames.append(res["frames"][0])
        return StepResult(self._cells.copy(), self._collided, self.floor.sink[self._cells],
                          self.floor.nominal_action(before, self._cells))

    def check_cells(self, cells: np.ndarray) -> np.ndarray:
        """cells (..., R) as int64, or ValueError if one is off the floor, a shelf, or two
        robots share a cell."""
        cells = np.asarray(cells, dtype=np.int64)
        if cells.shape[-1:] != (self.n_robots,):
            raise ValueError(f"expected {self.n_robots} cells per row, got shape {cells.shape}")
        if ((cells < 0) | (cells >= self.floor.n)).any():
            raise ValueError(f"start cells must be on the floor (0..{self.floor.n - 1})")
        if self.floor.shelf[cells].any():
            bad = sorted(set(cells[self.floor.shelf[cells]].tolist()))
            raise ValueError(f"a start cell is a shelf: {bad}")
        if self.n_robots == 2 and (cells[..., 0] == cells[..., 1]).any():
            raise ValueError("the two robots cannot start on the same cell")
        return cells

    def _still_pose(self, cells: np.ndarray) -> np.ndarray:
        xy = self.grid.to_xy(cells)
        return np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)

    def _frame_slots(self, length: int) -> tuple[int, np.ndarray]:
        total = self.timeline.total
        nframes = 1 + (length * total) // self.frame_every
        # the move (0-based) whose steps each frame 1..nframes-1 falls in
        owner = (np.arange(1, nframes) * self.frame_every - 1) // total
        return nframes, owner

    def rollout_joint(self, pi1: np.ndarray, pi2: np.ndarray, starts: np.ndarray, length: int,
                      rng: np.random.Generator, *, poses: bool = True) -> JointRollout:
        """Roll out both robots on the physics floor, like ``sim.joint.joint_rollout``.

        pi1: (S, 5) robot1's policy over joint states s1 * n + s2 (row n*n unused), one
        per trajectory (D, S, 5), or a sim.rollout.SwitchingPolicy of them; pi2: (n*n, 5)
        robot2's policy; starts: (D, 2) cells
        (robot1, robot2).
        A collision is a move in which the robots touched (or ended in the same cell, or
        swapped); the poses are at ``frame_rate`` (None when poses=False).
        """
        if self.n_robots != 2:
            raise ValueError("rollout_joint needs a floor built with n_robots=2")
        n = self.floor.n
        starts = self.check_cells(np.asarray(starts).reshape(-1, 2))
        D = len(starts)
        states = np.empty((D, length + 1, 2), dtype=np.int64)
        acts = np.zeros((D, length, 2), dtype=np.int64)
        states[:, 0] = starts
        hit_at = np.full(D, -1)
        state = self.initial_state(starts)
        nframes, owner = self._frame_slots(length)
        out_poses = np.empty((D, nframes, 2, 3)) if poses else None
        if poses:
            out_poses[:, 0] = self._still_pose(starts)
        sink = self.floor.sink
        rows1 = policy_stepper(pi1)
        for t in range(length):
            c = states[:, t]
            s = c[:, 0] * n + c[:, 1]
            a = np.stack([sample_categorical(rows1(s), rng),
                          sample_categorical(pi2[s], rng)], 1)
            alive = hit_at < 0
            idx = np.flatnonzero(alive)
            states[:, t + 1] = c
            if len(idx) == 0:  # every trajectory has collided: all stay put
                if poses:
                    slots = np.flatnonzero(owner == t) + 1
                    out_poses[:, slots] = out_poses[:, slots[0] - 1][:, None]
                continue
            res = self.moves(state[idx], c[idx], a[idx], rng, held=sink[c[idx]],
                             step0=t * self.timeline.total)
            state[idx] = res["state"]
            hit = res["contact"] | _same_or_swap(c[idx], res["cells"])
            hit_at[idx[hit]] = t
            states[idx, t + 1] = res["cells"]
            acts[idx, t] = a[idx]
            if poses:
                slots = np.flatnonzero(owner == t) + 1
                frozen = np.flatnonzero(~alive)
                out_poses[np.ix_(idx, slots)] = res["frames"]
                if len(frozen) and len(slots):
                    out_poses[np.ix_(frozen, slots)] = out_poses[frozen, slots[0] - 1][:, None]
        return JointRollout(states, acts[..., 0], acts[..., 1], hit_at, out_poses)

    def rollout_single(self, pi: np.ndarray, starts: np.ndarray, length: int,
                       rng: np.random.Generator, *, poses: bool = True
                       ) -> SingleRollout:
        """Roll out one robot, like ``sim.rollout.rollout``, on a one-robot floor.

        pi: (n, 5); starts: (D,) cells; poses None when poses=False.
        """
        pf = self.single()
        starts = pf.check_cells(np.asarray(starts).reshape(-1, 1))[:, 0]
        D = len(starts)
        states = np.empty((D, length + 1), dtype=np.int64)
        actions = np.empty((D, length), dtype=np.int64)
        states[:, 0] = starts
        state = pf.initial_state(starts[:, None])
        nframes, owner = pf._frame_slots(length)
        out_poses = np.empty((D, nframes, 3)) if poses else None
        if poses:
            out_poses[:, 0] = pf._still_pose(starts)
        for t in range(length):
            c = states[:, t]
            a = sample_categorical(pi[c], rng)
            res = pf.moves(state, c[:, None], a[:, None], rng, held=pf.floor.sink[c][:, None],
                           step0=t * pf.timeline.total)
            state = res["state"]
            actions[:, t] = a
            states[:, t + 1] = res["cells"][:, 0]
            if poses:
                out_poses[:, np.flatnonzero(owner == t) + 1] = res["frames"][:, :, 0]
        return SingleRollout(states, actions, out_poses)

    def sample_moves(self, cells: np.ndarray, actions: np.ndarray, rng: np.random.Generator
                     ) -> tuple[np.ndarray, np.ndarray]:
        """One move from rest in each of B fresh simulations (calibration).

        cells, actions: (B, R).  Returns the end cells (B, R), -1 for the robots of a
        simulation that failed numerically (Rollouts._outcome), and contact (B,).
        """
        cells = np.asarray(cells, dtype=np.int64).reshape(-1, self.n_robots)
        res = self.moves(self.initial_state(cells), cells, actions.reshape(cells.shape), rng,
                         held=self.floor.sink[cells])
        return np.where(res["fault"][:, None], -1, res["cells"]), res["contact"]


def _same_or_swap(before: np.ndarray, after: np.ndarray) -> np.ndarray | bool:
    """Robots in the same cell, or swapped, after a move (..., 2); False for one robot."""
    if before.shape[-1] != 2:
        return np.zeros(before.shape[:-1], bool) if before.ndim > 1 else False
    same = after[..., 0] == after[..., 1]
    swap = (after[..., 0] == before[..., 1]) & (after[..., 1] == before[..., 0])
    out = same | swap
    return bool(out) if out.ndim == 0 else out

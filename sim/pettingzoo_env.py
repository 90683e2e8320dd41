"""A PettingZoo ``ParallelEnv`` over the physics floor: two robots, simultaneous moves.

``FloorParallelEnv`` wraps one physics floor of ``physics.robot`` (a
:class:`~sim.physics.PhysicsFloor`, or for the robots on wheels a
:class:`~sim.wheeled.WheeledFloor`) with two robots, the agents ``"robot1"`` and
``"robot2"``.  Every ``step`` is one simultaneous grid move of both robots in MuJoCo
(the floor's ``step``).

Spaces, the same for both agents:

- action: ``Discrete(5)``, the project's action ids (sim.grid.ACTIONS): 0 Stay, 1 North,
  2 South, 3 East, 4 West.
- observation: ``MultiDiscrete([n, n])`` (int64), the cells of both robots in a fixed
  order, ``[robot1's cell, robot2's cell]``, whichever agent observes; cells are
  row-major, 0 the north-west corner (sim.grid).  Both agents see the whole state, so
  ``state()`` returns the same vector.

Rewards, terminations and truncations:

- reward: 1 to robot1 for Stay while on its goal cell, 1 to robot2 for Stay while on its
  goal; 0 otherwise.  It is a reward of (cell before the move, action), like robot1's
  reward R(s, a) in planner.world.make_multi_world.
- termination: a collision (the robots touched during the move, or ended it on the same
  cell or swapped) terminates both robots; a robot that ends a move in a hazard cell
  (a sink) terminates.  The other robot plays on; a terminated robot stays where it is
  (it Stays in the physics) and leaves ``agents``.
- truncation: after ``max_steps`` moves every robot still live is truncated.

The dicts ``step`` returns are keyed by the agents that were live when it was called
(PettingZoo's convention); a live agent's action must be given, actions of finished
agents are ignored, and a step once every agent has finished returns empty dicts.
``infos[agent]`` holds ``cell`` (its cell), ``nominal`` (the nominal action that
explains its move, sim.motion.Floor.nominal_action; -1 if none), ``collided``, ``sunk``
and ``steps`` (moves since the reset).

Seeding: ``reset(seed=s)`` reseeds everything the episode draws (uniform start cells,
slip shoves and force noise in the physics) and the action spaces, so the same seed
and the same actions give the same episode, cells and poses bit for bit;
``reset()`` without a seed goes on with the generators as they are (first seeded by the
constructor's ``seed``).  Start cells: fixed, or (``None`` / ``"uniform"``, per robot)
drawn uniformly at each reset among the floor's free cells (neither shelves nor hazards),
distinct from the other robot's.

One simulation runs at a time, so the physics runs on one thread whatever
``physics.threads`` says.  Every move ends on a cell: a move whose simulation fails
numerically is reset to rest on the robots' cells before it (both robots Stay) and
counted in ``physics.counts`` (sim.physics_rollouts.MoveCounts); nothing is raised.

Rendering: ``render_mode="rgb_array"`` makes ``render()`` return the floor as it is now,
(height, width, 3) uint8 from above, drawn by MuJoCo's offscreen renderer as the videos
are (sim.render); it needs ``MUJOCO_GL=egl`` set before mujoco is first imported, and
the constructor says so when no offscreen context can be made.  ``render_mode=None``
(the default) renders nothing; ``poses`` gives the recorded (x, y, yaw) poses of the
episode for replays either way.

pettingzoo and gymnasium are optional: ``pip install .[pettingzoo]``.  This module
imports without them; building an environment raises ImportError saying so.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from proactive.sim.grid import N_ACTIONS, STAY
from proactive.sim.motion import Floor
from proactive.sim.physics import physics_params
from proactive.sim.wheeled import physics_floor

try:
    import gymnasium
    from pettingzoo import ParallelEnv
except ImportError as _err:  # optional dependency: the constructor says how to get it
    _MISSING: ImportError | None = _err
    ParallelEnv = object
else:
    _MISSING = None

__all__ = ["AGENTS", "FloorParallelEnv"]

AGENTS = ("robot1", "robot2")
"""The agents, in observation order."""

_HINT = ("FloorParallelEnv needs pettingzoo and gymnasium, which are optional: "
         "pip install .[pettingzoo]  (or: pip install 'pettingzoo>=1.24' 'gymnasium>=0.29')")


def _require() -> None:
    if _MISSING is not None:
        raise ImportError(f"{_HINT} ({_MISSING})") from _MISSING


def _start(value, name: str) -> int | None:
    if value is None or (isinstance(value, str) and value == "uniform"):
        return None
    if isinstance(value, str | bool) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name} must be a cell, None or 'uniform', got {value!r}")
    return int(value)


class FloorParallelEnv(ParallelEnv):
    """Two robots on a MuJoCo floor as a PettingZoo ParallelEnv (see the module doc).

    floor: the discrete floor (sim.motion.Floor; its slip is the physics slip rate);
    physics: a PhysicsParams or a scenario's [physics] section (None: defaults);
    goals: (robot1's goal, robot2's goal), default (0, n - 1); starts: None (both
    uniform) or (robot1's start, robot2's start), each a cell or None / "uniform";
    max_steps: moves before truncation; seed: seeds the generators until a
    ``reset(seed=...)``; render_mode: None or "rgb_array"; render_size: (height, width)
    of rendered frames in pixels, at most (720, 1280).
    """

    metadata = {"name": "proactive_floor_v0", "render_modes": ["rgb_array"],
                "is_parallelizable": True}

    def __init__(self, floor: Floor, physics=None, goals: Sequence[int] | None = None,
                 starts: Sequence[int | str | None] | None = None, max_steps: int = 50,
                 seed: int | None = None, render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 640)):
        _require()
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._renderer = None
        n = floor.n
        self.floor = floor
        goals = (0, n - 1) if goals is None else tuple(int(g) for g in goals)
        if len(goals) != 2:
            raise ValueError(f"goals must be (robot1's goal, robot2's goal), got {goals}")
        for name, g in zip(AGENTS, goals, strict=True):
            if not 0 <= g < n or floor.shelf[g]:
                raise ValueError(f"{name}'s goal {g} must be a cell of the floor (0..{n - 1}) "
                                 "that is not a shelf")
        self.goals = goals
        starts = (None, None) if starts is None else tuple(starts)
        if len(starts) != 2:
            raise ValueError(f"starts must be (robot1's start, robot2's start), got {starts}")
        self.starts = tuple(_start(s, f"{a}'s start")
                            for a, s in zip(AGENTS, starts, strict=True))
        self._free = np.flatnonzero(floor.free)
        if None in self.starts and len(self._free) < 2:
            raise ValueError("uniform starts need at least 2 free cells (not shelves or hazards)")
        if int(max_steps) < 1:
            raise ValueError(f"max_steps must be >= 1, got {max_steps}")
        self.max_steps = int(max_steps)
        for name, c in zip(AGENTS, self.starts, strict=True):
            if c is not None and (not 0 <= c < n or floor.shelf[c]):
                raise ValueError(f"{name}'s start {c} must be a cell of the floor "
                                 f"(0..{n - 1}) that is not a shelf")
        if None not in self.starts and self.starts[0] == self.starts[1]:
            raise ValueError("the two robots cannot start on the same cell")
        params = dataclasses.replace(physics_params(physics, floor.grid.cell_size),
                                     threads=1)
        self.physics = physics_floor(floor, params, seed=None, n_robots=2, goals=goals)
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / params.move_time}
        if render_mode == "rgb_array":
            self._open_renderer(render_size)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        obs_space = gymnasium.spaces.MultiDiscrete(np.array([n, n]), dtype=np.int64)
        self.observation_spaces = {a: obs_space for a in AGENTS}
        self.action_spaces = {a: gymnasium.spaces.Discrete(N_ACTIONS) for a in AGENTS}
        self._seed_all(seed)
        self._steps = 0
        self._cells = np.array(self.physics.cells)
        self._done = np.ones(2, bool)

    # ------------------------------------------------------------------ spaces

    def observation_space(self, agent: str):
        return self.observation_spaces[agent]

    def action_space(self, agent: str):
        return self.action_spaces[agent]

    # ------------------------------------------------------------------ episodes

    def _seed_all(self, seed: int | None) -> None:
        ss = np.random.SeedSequence(seed)
        starts, physics, *spaces = ss.spawn(2 + len(AGENTS))
        self._rng = np.random.default_rng(starts)
        self.physics.rng = np.random.default_rng(physics)
        if seed is not None:
            for a, child in zip(AGENTS, spaces, strict=True):
                self.action_spaces[a].seed(int(child.generate_state(1)[0]))

    def _draw_starts(self) -> np.ndarray:
        cells = list(self.starts)
        for i in (0, 1):
            if cells[i] is None:
                taken = cells[1 - i]
                pool = self._free if taken is None else self._free[self._free != taken]
                cells[i] = int(self._rng.choice(pool))
        return np.array(cells, dtype=np.int64)

    def _obs(self) -> np.ndarray:
        return self._cells.astype(np.int64)

    def reset(self, seed: int | None = None, options: Mapping[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: robots at rest on their start cells.  options are ignored."""
        if seed is not None:
            self._seed_all(seed)
        cells = self._draw_starts()
        self.physics.reset(cells)
        self._cells = self.physics.cells
        self._steps = 0
        self._done = np.zeros(2, bool)
        self.agents = list(AGENTS)
        obs = self._obs()
        infos = {a: {"cell": int(self._cells[i]), "nominal": STAY, "collided": False,
                     "sunk": bool(self.floor.sink[self._cells[i]]), "steps": 0}
                 for i, a in enumerate(AGENTS)}
        return {a: obs.copy() for a in AGENTS}, infos

    def step(self, actions: Mapping[str, int]):
        """One simultaneous grid move: (observations, rewards, terminations, truncations,
        infos), each keyed by the agents live before the move."""
        live = list(self.agents)
        if not live:
            return {}, {}, {}, {}, {}
        missing = [a for a in live if a not in actions]
        if missing:
            raise KeyError(f"no action for live agent(s) {missing}")
        acts = np.full(2, STAY, dtype=np.int64)
        for i, a in enumerate(AGENTS):
            if a in live:
                act = int(np.asarray(actions[a]).item())
                if not 0 <= act < N_ACTIONS:
                    raise ValueError(f"{a}'s action must be in 0..{N_ACTIONS - 1}, got {act}")
                acts[i] = act
        before = self._cells
        res = self.physics.step(acts)
        self._cells = res.cells.copy()
        self._steps += 1
        obs = self._obs()
        observations, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for i, a in enumerate(AGENTS):
            if a not in live:
                continue
            on_goal = acts[i] == STAY and before[i] == self.goals[i]
            term = bool(res.collided or res.sunk[i])
            observations[a] = obs.copy()
            rewards[a] = 1.0 if on_goal else 0.0
            terms[a] = term
            truncs[a] = not term and self._steps >= self.max_steps
            infos[a] = {"cell": int(self._cells[i]), "nominal": int(res.nominal[i]),
                        "collided": bool(res.collided), "sunk": bool(res.sunk[i]),
                        "steps": self._steps}
            if terms[a] or truncs[a]:
                self._done[i] = True
        self.agents = [a for i, a in enumerate(AGENTS) if not self._done[i]]
        return observations, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        """The global state: [robot1's cell, robot2's cell] (what each agent observes)."""
        return self._obs()

    @property
    def poses(self) -> np.ndarray:
        """(frames, 2, 3) the robots' (x, y, yaw) since the last reset, at physics.frame_rate."""
        return self.physics.poses

    def _open_renderer(self, size: tuple[int, int]) -> None:
        import mujoco

        from proactive.sim.render import floor_camera, offscreen_problem

        height, width = (int(v) for v in size)
        model = self.physics.model
        g = model.vis.global_
        if not (0 < height <= g.offheight and 0 < width <= g.offwidth):
            raise ValueError(f"render_size must be (height, width) within "
                             f"({g.offheight}, {g.offwidth}), got {tuple(size)}")
        problem = offscreen_problem()
        if problem is not None:
            raise RuntimeError(f"render_mode='rgb_array': {problem}")
        self._data = mujoco.MjData(model)
        self._renderer = mujoco.Renderer(model, height, width)
        g.offheight, g.offwidth = height, width  # the camera frames the floor at this aspect
        self._camera = floor_camera("top", model, self.floor.grid)

    def render(self) -> np.ndarray | None:
        """The floor now, (height, width, 3) uint8 (render_mode "rgb_array"); None
        without a render_mode."""
        if self._renderer is None:
            return None
        import mujoco

        model = self.physics.model
        mujoco.mj_setState(model, self._data, self.physics.state,
                           mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(model, self._data)
        self._renderer.update_scene(self._data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Release the renderer (if any)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

"""Everything the loops need, built once: floor, features, truth (from the floor model
and the sections of settings that the layer above hands in)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proactive.inference.features import (
    fixed_features,
    joint_features,
    kernel_centres,
)
from proactive.planner.backend import Backend, DiscreteBackend
from proactive.planner.robot2 import joint_robot_policy, single_robot_policy
from proactive.planner.settings import InferenceSettings, Robot1Settings, Robot2Settings
from proactive.sim.grid import STAY
from proactive.sim.joint import JointFloor
from proactive.sim.motion import Floor


@dataclass(frozen=True)
class SingleWorld:
    """A single-robot world.

    floor: the discrete floor; centres: (K,) kernel centres; F: (n, 5, K) features
    robot1 uses; pi2: (n, 5) robot2's hidden policy; scored: (n,) cells the L1 is
    summed over (not sinks, not shelves); start_cells: (n,) cells a trajectory may
    start from (not shelves; the thesis's uniform starts include hazards).
    """

    floor: Floor
    centres: np.ndarray
    F: np.ndarray
    pi2: np.ndarray
    scored: np.ndarray
    start_cells: np.ndarray
    backend: Backend | None = None
    """Where rollouts come from (planner.backend); its model is ``floor``."""

    @property
    def slots2(self) -> np.ndarray:
        """(n, 5, 5): P(robot2's outcome slot | its cell, its action)."""
        return self.floor.outcome_slots


def make_single_world(floor: Floor, robot2: Robot2Settings, inference: InferenceSettings,
                      backend: Backend | None = None) -> SingleWorld:
    """The single-robot world on ``floor``, the model that inference and planning use:
    robot2's hidden policy from its [robot2] settings, robot1's features from the
    [inference] ones (kernels, sigma); rollouts from ``backend`` (default: sampling
    ``floor``)."""
    centres = kernel_centres(floor, inference.kernels)
    F = fixed_features(floor, centres, inference.sigma)
    return SingleWorld(floor=floor, centres=centres, F=F, pi2=single_robot_policy(floor, robot2),
                       scored=floor.free, start_cells=~floor.shelf,
                       backend=DiscreteBackend(floor) if backend is None else backend)


def start_weights(world: SingleWorld, start) -> np.ndarray:
    """The start distribution (n,) for robot2.start: a fixed cell or "uniform"."""
    w = _cell_weights(world.floor, start)
    return w / w.sum()


@dataclass(frozen=True)
class MultiWorld:
    """A two-robot world (joint states s = s1 * n + s2, collision sink n * n).

    joint: the JointFloor; centres: (K,) fixed kernel centres; F: (n*n, 5, K[+1])
    features over joint states (the mobile kernel last when enabled); pi2: (n*n, 5)
    robot2's hidden policy; scored: (n*n,) joint states the L1 is summed over
    (occupiable, robot2 not in a hazard); R: (S, 5) robot1's reward (1 for Stay on
    its goal); starts: (n*n,) the joint start distribution; goal_states: (S,) bool, the
    joint states with robot1 on its goal.
    """

    joint: JointFloor
    centres: np.ndarray
    F: np.ndarray
    pi2: np.ndarray
    scored: np.ndarray
    R: np.ndarray
    starts: np.ndarray
    goal_states: np.ndarray
    backend: Backend | None = None
    """Where rollouts come from (planner.backend); its model is ``joint``."""

    @property
    def floor(self) -> Floor:
        return self.joint.floor2

    @property
    def slots2(self) -> np.ndarray:
        """(n*n, 5, 5): P(robot2's outcome slot | joint state, robot2's action)."""
        n = self.floor.n
        return self.floor.outcome_slots[np.arange(n * n) % n]


def make_multi_world(floor: Floor, robot1: Robot1Settings, robot2: Robot2Settings,
                     inference: InferenceSettings, backend: Backend | None = None
                     ) -> MultiWorld:
    """The two-robot world on ``floor``, the model that inference and planning use:
    robot1's start and goal from its [robot1] settings, robot2's start and hidden policy
    from its [robot2] ones, robot1's features from the [inference] ones (kernels, sigma,
    the mobile kernel); rollouts from ``backend`` (default: sampling ``floor``)."""
    jf = JointFloor(floor, floor)
    centres = kernel_centres(floor, inference.kernels)
    F = joint_features(floor, centres, inference.sigma,
                       inference.mobile_sigma if inference.mobile_kernel else None)
    s1, s2 = jf.split(np.arange(floor.n ** 2))
    scored = jf.occupiable & ~floor.sink[s2]
    R = np.zeros((jf.S, 5))
    R[: floor.n ** 2, STAY] = ((s1 == robot1.goal) & jf.occupiable).astype(float)
    w1 = _cell_weights(floor, robot1.start)
    w2 = _cell_weights(floor, robot2.start)
    starts = (w1[:, None] * w2[None, :]).ravel() * jf.occupiable
    return MultiWorld(joint=jf, centres=centres, F=F, pi2=joint_robot_policy(floor, robot2),
                      scored=scored, R=R, starts=starts / starts.sum(),
                      goal_states=np.append(s1 == robot1.goal, False),
                      backend=DiscreteBackend(floor) if backend is None else backend)


def _cell_weights(floor: Floor, start) -> np.ndarray:
    w = np.zeros(floor.n)
    if isinstance(start, str):
        w[~floor.shelf] = 1.0
    else:
        w[start] = 1.0
    return w

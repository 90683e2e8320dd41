"""Where trajectories come from: the discrete model or MuJoCo physics.

Both backends roll out with the same signatures; the physics one also records
poses.  With the physics backend (``loop.backend = "physics"``) the inference and the
planner use the motion model *measured* on the physics floor (sim.calibration), not
Table 2.1.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from proactive.sim.joint import JointFloor, JointRollout, joint_rollout
from proactive.sim.motion import Floor
from proactive.sim.rollout import SingleRollout, rollout


class Backend(Protocol):
    """Where a loop's trajectories come from."""

    name: str
    calibration_seconds: float | None
    """Seconds spent measuring the motion model the planners use (None: nothing to measure)."""

    def rollout_single(self, pi: np.ndarray, starts: np.ndarray, length: int,
                       rng: np.random.Generator) -> SingleRollout:
        """Robot2 alone (poses on the physics backend)."""
        ...

    def rollout_joint(self, pi1: np.ndarray, pi2: np.ndarray, starts: np.ndarray, length: int,
                      rng: np.random.Generator) -> JointRollout:
        """Both robots (poses on the physics backend)."""
        ...

    def records(self) -> dict[str, int] | None:
        """What the physics made of the moves rolled out (None: no physics)."""
        ...


@dataclass
class DiscreteBackend:
    """Samples the discrete model T of ``floor``."""

    floor: Floor
    name: str = "discrete"
    calibration_seconds: float | None = None
    """None: nothing to calibrate."""

    def rollout_single(self, pi: np.ndarray, starts: np.ndarray, length: int,
                       rng: np.random.Generator) -> SingleRollout:
        """One robot (robot2)."""
        return SingleRollout(*rollout(self.floor, pi, starts, length, rng))

    def rollout_joint(self, pi1: np.ndarray, pi2: np.ndarray, starts: np.ndarray, length: int,
                      rng: np.random.Generator) -> JointRollout:
        """Both robots (sim.joint.joint_rollout)."""
        return joint_rollout(JointFloor(self.floor, self.floor), pi1, pi2, starts, length, rng)

    def records(self) -> None:
        """Nothing simulated."""
        return None


class PhysicsBackend:
    """Both robots as MuJoCo bodies executing grid actions (sim.physics.PhysicsFloor, or
    sim.wheeled.WheeledFloor for physics.robot = "wheeled")."""

    name = "physics"

    def __init__(self, floor: Floor, physics, goals=(), calibration_seconds: float = 0.0):
        """floor: the nominal floor; physics: the [physics] settings
        (sim.settings.PhysicsParams or the scenario's section); goals: cells marked on
        the floor."""
        from proactive.sim.wheeled import physics_floor

        self.pf = physics_floor(floor, physics, n_robots=2, goals=goals)
        self.calibration_seconds = calibration_seconds
        """Seconds the motion model's calibration took (a cached one: its loading)."""

    @property
    def frame_rate(self) -> float:
        return self.pf.frame_rate

    def rollout_single(self, pi, starts, length, rng) -> SingleRollout:
        return self.pf.rollout_single(pi, starts, length, rng)

    def rollout_joint(self, pi1, pi2, starts, length, rng) -> JointRollout:
        return self.pf.rollout_joint(pi1, pi2, starts, length, rng)

    def records(self) -> dict[str, int]:
        """The floors' sim.physics_rollouts.MoveCounts: robot moves, those that ended off
        a centre or outside their slots, and simulations reset after a numerical failure."""
        return self.pf.records()


def shows(bar) -> bool:
    """Whether ``bar`` (None, a tqdm bar, or anything with update(k)) is shown: then so is
    the calibration's."""
    return bar is not None and not getattr(bar, "disable", False)


def make_backend(kind: str, nominal: Floor, physics=None, goals: tuple[int, ...] = (),
                 progress: bool = False) -> tuple[DiscreteBackend | PhysicsBackend, Floor]:
    """The backend of ``kind`` (loop.backend: "discrete" or "physics") and the floor model
    that inference and planning use: the nominal floor for "discrete", the one calibrated
    on the physics floor of ``physics`` (the [physics] settings) for "physics", its
    ``goals`` marked (progress: a bar on stderr while it calibrates)."""
    if kind == "discrete":
        return DiscreteBackend(nominal), nominal
    from proactive.sim.calibration import calibrate

    t0 = time.perf_counter()
    T, _ = calibrate(nominal, physics, progress=progress)
    seconds = time.perf_counter() - t0
    model = dataclasses.replace(nominal, model=T)
    return PhysicsBackend(nominal, physics, goals, seconds), model

"""What the planner reads, as protocols: the attributes of the scenario's sections that
robot1's planners and the loops use, named as the keys (docs/reference/keys.md).

The planner takes these settings one section at a time, never the scenario: the layer
above (proactive.runs.assemble) builds the floor, the backend and the world, and hands
each loop the sections it reads.  The scenario's sections have these attributes; so may
any other object (a test's dataclass, say).
"""

from __future__ import annotations

from typing import Protocol

from proactive.inference.fit import FitSettings


class Robot1Settings(Protocol):
    """robot1's [robot1] keys: its start and goal and its planner's settings."""

    start: int | str
    goal: int
    planner: str
    gamma: float
    horizon: int
    em_iterations: int
    em_tolerance: float


class Robot2Settings(Protocol):
    """robot2's [robot2] keys: its hidden policy (planner.robot2) and its start."""

    policy: str
    goal: int
    temperature: float
    gamma: float
    start: int | str
    stuck_cells: tuple[int, ...]
    kernels: str | tuple[int, ...]
    sigma: float
    mobile_sigma: float
    mobile_theta: tuple[float, ...]
    theta: tuple[float, ...] | None


class InferenceSettings(FitSettings, Protocol):
    """robot1's [inference] keys: the fits' (FitSettings), its features' and the known
    threshold of Eq. 4.2."""

    kernels: str | tuple[int, ...]
    sigma: float | tuple[float, ...]
    known_threshold: float


class LoopSettings(Protocol):
    """The [loop] keys the loops read."""

    batches: int
    trajectories: int
    length: int
    active: bool
    exploration: str
    first_plan: str
    hypotheses: int
    probes: int | str
    probe: str
    exploit_share: float
    voi_tolerance: float
    goal_drop: float | None
    bonus: str
    bonus_weight: float

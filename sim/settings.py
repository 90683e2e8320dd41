"""The settings the simulation reads, as plain frozen dataclasses: :class:`PhysicsParams`
(the ``[physics]`` keys) and :class:`Patch` (a ``[[floor.patches]]`` table).

Each field is a scenario key of the same name, with the same default; the scenario's
sections (proactive.config) document and validate them, and a scenario's section can be
passed wherever these are taken (the simulation reads attributes, never the scenario).
These exist so that the simulation can be used, and defaulted, without a scenario: the
PettingZoo env, the calibration and the benchmarks build them directly.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PhysicsParams:
    """The physics backend's settings: the ``[physics]`` keys (docs/reference/keys.md).

    move_time and timestep None leave them to the robot (sim.timing.with_robot_timing).
    """

    move_time: float | None = None
    timestep: float | None = None
    frame_rate: float = 20.0
    max_force: float = 100.0
    disturbance: float = 1.0
    noise: float = 0.05
    calibration_samples: int = 800
    threads: int = 0
    cache: str = "~/.cache/proactive/calibration"
    robot_xml: str = ""
    robot: str = "gantry"
    payload: float = 2.0
    wheel_friction_spread: float = 0.2
    variants: int = 8
    cone: str = "pyramidal"
    integrator: str = "implicitfast"


@dataclass(frozen=True)
class Patch:
    """Cells of the floor with their own wheel friction (oil, wet), and what they are."""

    cells: tuple[int, ...]
    friction: float
    label: str = "patch"

"""The physics robots and each one's timing, from the robot: the least time a move of a
robot on wheels takes, and the physics defaults that follow (``physics.move_time``,
``physics.timestep``).

A move of a robot on wheels follows minimum-jerk paths whose peak acceleration grows as
the move gets shorter; its least move time keeps that peak within MAX_ACCELERATION.  Its
default move time is the least one rounded up to MOVE_TIME_STEP (2.0 s for the wheeled
robot and 3.0 s for the diffdrive on 0.5 m cells); the gantry's is GANTRY_MOVE_TIME.
The default timestep is DEFAULT_TIMESTEP, or finer where a move would have fewer than
STEPS_PER_MOVE steps.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import TypeVar

ROBOTS = ("gantry", "wheeled", "diffdrive")
"""The robot models of ``physics.robot``."""
ON_WHEELS = ("wheeled", "diffdrive")
"""The robots whose wheels touch the floor (its friction decides; no drawn slips)."""
MAX_ACCELERATION = 2.0
"""m/s^2: the most a wheeled move's reference path asks of the base."""
MIN_JERK_PEAK = 10 / math.sqrt(3)
"""Peak acceleration of a minimum-jerk path of length d in time T, in units of d / T^2."""
WHEELED_MAX_TIMESTEP = 0.005
"""s: the robots on wheels' outcome rates on oil are 0.037 below a 1.25 ms step's at 5 ms
(the implicitfast integrator) and 0.056 below at 10 ms (experiments/wheeled_floor.py)."""
DRIVE_FRACTION = 0.65
"""The drive phase's share of a move (sim.controller: DRIVE_END - DEPART)."""
TURN_SHARE = 0.22
"""diffdrive: the share of a move each turn on the spot takes (to North or South, and
back to East after); sim/diffdrive.py."""
DIFF_DRIVE_SHARE = 0.42
"""diffdrive: the drive phase's share of a move, between the two turns."""
HALF_TRACK = 0.18
"""diffdrive: half the distance between its wheels, in cells (models/diffdrive.xml)."""
GANTRY_MOVE_TIME = 1.0
"""s: the gantry's default move time (it has no least one: its slides push it there)."""
MOVE_TIME_STEP = 0.5
"""s: a robot on wheels' default move time is its least one rounded up to this."""
DEFAULT_TIMESTEP = 0.005
"""s: the default physics step (at most WHEELED_MAX_TIMESTEP)."""
STEPS_PER_MOVE = 20
"""The fewest physics steps a move may take (physics.timestep <= move_time / 20)."""


def least_move_time(robot: str, cell_size: float) -> float:
    """Seconds a move of ``robot`` needs on cells of ``cell_size`` m for its minimum-jerk
    paths to stay within MAX_ACCELERATION (diffdrive: a quarter turn on the spot, where
    the wheels run on a circle of HALF_TRACK cells, in each turn phase)."""
    drive = math.sqrt(MIN_JERK_PEAK * cell_size / MAX_ACCELERATION)
    if robot != "diffdrive":
        return drive / DRIVE_FRACTION
    turn = math.sqrt(MIN_JERK_PEAK * (math.pi / 2) * HALF_TRACK * cell_size / MAX_ACCELERATION)
    return max(drive / DIFF_DRIVE_SHARE, turn / TURN_SHARE)


def default_move_time(robot: str, cell_size: float) -> float:
    """physics.move_time when absent: GANTRY_MOVE_TIME for the gantry, else the robot's
    least move time rounded up to MOVE_TIME_STEP."""
    if robot not in ON_WHEELS:
        return GANTRY_MOVE_TIME
    return MOVE_TIME_STEP * math.ceil(least_move_time(robot, cell_size) / MOVE_TIME_STEP)


def default_timestep(move_time: float) -> float:
    """physics.timestep when absent: DEFAULT_TIMESTEP, finer where a move of
    ``move_time`` would take fewer than STEPS_PER_MOVE steps."""
    return min(DEFAULT_TIMESTEP, move_time / STEPS_PER_MOVE)


P = TypeVar("P")


def with_robot_timing(physics: P, cell_size: float) -> P:
    """``physics`` (a dataclass with the [physics] keys, sim.composition.PhysicsParams or
    the scenario's section) with the timing it leaves to the robot (None) filled in, on
    cells of ``cell_size`` m; the same object when it sets every key."""
    if physics.move_time is None:
        physics = replace(physics, move_time=default_move_time(physics.robot, cell_size))
    if physics.timestep is None:
        physics = replace(physics, timestep=default_timestep(physics.move_time))
    return physics

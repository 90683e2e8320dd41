"""The grid-action controller of the physics backend: one move's timeline and references.

A grid move lasts ``move_time`` seconds and has three phases (fractions of move_time):

* **departure** ``[0, 0.2)``: the robot holds its start cell centre while traction builds
  up.  A slip is a lateral shove in the first ``0.12`` of the move (a skid at
  break-away).  The controller watches its tracking error over the whole window; if it
  exceeded ``ABORT`` cells (the robot was shoved, whether it crossed into the next cell
  or hit a wall, a shelf or the other robot), the move is *aborted*.
* **drive** ``[0.2, 0.85)``: a minimum-jerk path from the start cell centre to the target
  cell centre; an aborted robot instead targets the centre of the cell it can stop in:
  the slot of its move (the intended, left or right neighbour, or the start cell;
  sim.abstraction.nearest_slot) nearest to where it comes to rest if it brakes with its
  full force from where it is and how fast it moves.
* **settle** ``[0.85, 1]``: every robot targets the slot it can stop in, found the same
  way (so a robot stopped short by a wall, shelf or robot returns to its cell).

The controls of a phase are computed for every physics step at once (reference position
and velocity per axis, open loop inside the phase); Python runs only between phases.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

DEPART = 0.2
"""End of the departure window, as a fraction of the move time."""
PUSH = 0.12
"""End of the slip shove, as a fraction of the move time."""
DRIVE_END = 0.85
"""End of the path (start of settling), as a fraction of the move time."""
ABORT = 0.15
"""Tracking error (cells) in the departure window above which a move is aborted."""
SHOVE_REACH = 1.0
"""Lateral displacement (cells) at which a nominal slip shove leaves the robot at rest:
the centre of the perpendicular neighbour."""


@dataclass(frozen=True)
class Timeline:
    """Physics steps per phase of one move."""

    depart: int
    """Steps of the departure window."""
    push: int
    """Steps (from the start) during which a slip shove acts."""
    drive: int
    """Steps of the path."""
    settle: int
    """Steps of settling."""
    timestep: float
    """Seconds per physics step."""

    @property
    def total(self) -> int:
        return self.depart + self.drive + self.settle


def timeline(move_time: float, timestep: float) -> Timeline:
    """The step counts of one move of ``move_time`` seconds at ``timestep``."""
    steps = max(1, round(move_time / timestep))
    depart = max(1, round(DEPART * steps))
    drive_end = max(depart + 1, round(DRIVE_END * steps))
    return Timeline(depart=depart, push=max(1, round(PUSH * steps)), drive=drive_end - depart,
                    settle=max(1, steps - drive_end), timestep=timestep)


def min_jerk(nstep: int, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk progress s in [0, 1] and its rate ds/dt (1/s) at the end of each step.

    Returns two arrays (nstep,); s reaches 1 at the last step.
    """
    duration = nstep * timestep
    tau = np.arange(1, nstep + 1) / nstep
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / duration
    return s, ds


def shove_force(mass: float, max_force: float, cell_size: float, tl: Timeline) -> float:
    """Force (N) of a nominal slip shove.

    Sized on a 1-D model: the shove acts for ``tl.push`` steps against the controller's
    full force ``max_force``, after which the controller brakes with ``max_force`` until
    the robot stops; the shove is the force that brings it to rest ``SHOVE_REACH`` cells
    sideways.  Sizing it on where the robot is at a fixed time instead would leave a speed
    whose braking distance grows with its square, and carry a robot on large cells past
    its neighbour.
    """
    tp = tl.push * tl.timestep
    brake = max_force / mass
    # rest distance = accel tp^2 / 2 + (accel tp)^2 / (2 brake), solved for accel
    qa, qb = tp**2 / (2 * brake), tp**2 / 2
    accel = (-qb + math.sqrt(qb * qb + 4 * qa * SHOVE_REACH * cell_size)) / (2 * qa)
    return mass * accel + max_force

"""The grid-action controller of the physics backend: one move's timeline and references.

A grid move lasts ``move_time`` seconds and has three phases (fractions of move_time):

* **departure** ``[0, 0.2)``: the robot holds its start cell centre while traction builds
  up.  A slip is a lateral shove in the first ``0.12`` of the move (a skid at
  break-away).  The controller watches its tracking error over the whole window; if it
  exceeded ``ABORT`` cells (the robot was shoved, whether it crossed into the next cell
  or hit a wall, a shelf or the other robot), the move is *aborted*.
* **drive** ``[0.2, 0.85)``: a minimum-jerk path from the start cell centre to the target
  cell centre; an aborted robot instead targets the centre of the cell it is in.
* **settle** ``[0.85, 1]``: every robot targets the centre of the cell it is in (so a
  robot stopped short by a wall, shelf or robot returns to its cell).

The controls of a phase are computed for every physics step at once (reference position
and velocity per axis, open loop inside the phase); Python runs only between phases.
"""

from __future__ import annotations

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
SHOVE_REACH = 0.85
"""Lateral displacement (cells) a nominal slip shove gives by the end of the departure."""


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

    Sized on a 1-D model of the departure window: the shove acts for ``tl.push`` steps
    against the controller's full force ``max_force``, after which the controller brakes
    with ``max_force`` until the window ends; the shove is the force that leaves the robot
    ``SHOVE_REACH`` cells sideways at the end of the window (past the cell boundary at 0.5,
    and short of the next one at 1.5 once the controller has stopped it).
    """
    tp = tl.push * tl.timestep
    tb = max(0.0, (tl.depart - tl.push) * tl.timestep)
    brake = max_force / mass
    accel = (SHOVE_REACH * cell_size + 0.5 * brake * tb**2) / (0.5 * tp**2 + tp * tb)
    return mass * accel + max_force

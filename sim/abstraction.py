"""The abstraction layer of the physics backend: poses -> cells, and physics sanity checks.

A pose is read into the cell that contains it (``Grid.from_xy``, the one grid <-> world
convention), and a move's outcome is always one of its *slots* (Table 2.1's support: the
intended, left and right neighbours and the start cell): a robot that ends elsewhere is
read as the nearest slot.  A pose that no cell explains -- NaN, off the floor -- or a
robot lifted off the floor or tipped over without a collision to explain it is a
numerical failure: :func:`read_poses` flags it, and the floors reset that simulation
instead of reading it.  Observed outcomes become nominal actions with
``Floor.nominal_action``.
"""

from __future__ import annotations

import numpy as np

from proactive.sim.grid import LEFT, RIGHT, Grid
from proactive.sim.motion import Floor

CENTRE_TOLERANCE = 0.25
"""A settled robot farther than this many cells from its cell's centre is counted off centre."""
MAX_TILT = 0.35
"""A robot whose up axis is tilted by more than this (radians) has tipped over."""
MAX_LIFT = 0.25
"""A robot whose base moved more than this many cells up or down has left the floor."""


class PhysicsBlowUp(RuntimeError):
    """Physics that cannot go on: a state given to a move that is NaN or infinite, or
    settings under which calibration moves fail numerically.  ``str(err)`` is one line."""


def read_poses(grid: Grid, xy: np.ndarray, *, z: np.ndarray | None = None,
               z0: np.ndarray | None = None, up: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Cells (...,) of settled positions xy (..., 2), and where the robot is not upright.

    z (...,) and z0 (...,) are the base heights now and at rest, up (..., 3) the base's up
    axis in world coordinates; they are checked when given.  Returns the cells (-1 for a
    NaN or infinite position, or one off the floor) and ``upset`` (...,) bool: lifted or
    sunk more than MAX_LIFT cells, or tilted more than MAX_TILT.
    """
    xy = np.asarray(xy, dtype=float)
    finite = np.isfinite(xy).all(axis=-1)
    cells = grid.from_xy(np.where(finite[..., None], xy, -1.0))
    upset = np.zeros(cells.shape, dtype=bool)
    if z is not None and z0 is not None:
        z = np.asarray(z, dtype=float)
        upset |= ~np.isfinite(z) | (np.abs(z - z0) > MAX_LIFT * grid.cell_size)
    if up is not None:
        upz = np.asarray(up, dtype=float)[..., 2]
        upset |= ~np.isfinite(upz) | (np.arccos(np.clip(upz, -1.0, 1.0)) > MAX_TILT)
    return cells, upset


def move_slots(floor: Floor, cells: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """(..., 4) the cells a move by ``actions`` from ``cells`` may end in: the intended,
    left and right neighbours and the start cell, in that order (a blocked one is the
    start cell, as in ``Floor.neighbours``)."""
    nb = floor.neighbours
    return np.stack([nb[cells, actions], nb[cells, LEFT[actions]], nb[cells, RIGHT[actions]],
                     np.asarray(cells)], axis=-1)


def nearest_slot(floor: Floor, cells: np.ndarray, actions: np.ndarray, now: np.ndarray
                 ) -> np.ndarray:
    """(...,) the slot of each move (``move_slots``) nearest to the cell ``now`` (Manhattan
    over rows and columns; ties to the earlier of intended, left, right, start)."""
    slots = move_slots(floor, cells, actions)
    r, c = floor.grid.to_rc(np.maximum(now, 0))
    rs, cs = floor.grid.to_rc(slots)
    dist = np.abs(rs - np.asarray(r)[..., None]) + np.abs(cs - np.asarray(c)[..., None])
    return np.take_along_axis(slots, np.argmin(dist, axis=-1)[..., None], -1)[..., 0]


class PhysicsModelError(ValueError):
    """The physics model cannot be built: an MJCF that fails to load or compile, or a
    floor beyond the robot model's limits.  ``key`` names the setting at fault
    (``"physics.robot_xml"``, ``"floor.cols"``, ...); ``str(err)`` is one line
    ``"<key>: <problem>"``, so a CLI can wrap it as ScenarioError(file, key, problem)."""

    def __init__(self, key: str, problem: str):
        self.key = key
        self.problem = " ".join(str(problem).split())
        super().__init__(f"{key}: {self.problem}")

    def __reduce__(self):
        return type(self), (self.key, self.problem)

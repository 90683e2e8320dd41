"""The abstraction layer of the physics backend: poses -> cells, and physics sanity checks.

A pose is read into the cell that contains it (``Grid.from_xy``, the one grid <-> world
convention).  After a move has settled, a robot must be close to that cell's centre and
upright; anything else is a physics blow-up and raises :class:`PhysicsBlowUp`.  Observed
outcomes become nominal actions with ``Floor.nominal_action``.
"""

from __future__ import annotations

import numpy as np

from proactive.sim.grid import Grid

CENTRE_TOLERANCE = 0.25
"""A settled robot must be within this many cells of its cell's centre."""
MAX_TILT = 0.35
"""A robot whose up axis is tilted by more than this (radians) has tipped over."""
MAX_LIFT = 0.25
"""A robot whose base moved more than this many cells up or down has left the floor."""


class PhysicsBlowUp(RuntimeError):
    """The physics went wrong: NaN, a solver warning, a robot between cells, tipped
    over, or off the floor.  ``str(err)`` is one line."""


def read_cells(grid: Grid, xy: np.ndarray, *, check: np.ndarray | bool = True,
               z: np.ndarray | None = None, z0: np.ndarray | None = None,
               up: np.ndarray | None = None, what: str = "robot", centred: bool = True
               ) -> np.ndarray:
    """Cells (...,) of settled positions xy (..., 2), checked where ``check`` is true.

    z (...,) and z0 (...,) are the base heights now and at rest, up (..., 3) the base's up
    axis in world coordinates; they are checked when given.  Raises PhysicsBlowUp naming
    the first bad entry (index into the leading dimensions).  centred=False: a position
    off its cell's centre is read as that cell (a wheeled robot on oil may not settle).
    """
    xy = np.asarray(xy, dtype=float)
    check = np.broadcast_to(np.asarray(check, dtype=bool), xy.shape[:-1])
    h = grid.cell_size

    def fail(mask: np.ndarray, problem: str) -> None:
        bad = mask & check
        if bad.any():
            idx = tuple(int(i) for i in np.argwhere(bad)[0])
            where = f"{what} {idx[-1] + 1}" if xy.ndim >= 2 else what
            batch = f" (trajectory {idx[0]})" if len(idx) > 1 else ""
            raise PhysicsBlowUp(f"physics blow-up: {where}{batch} {problem}")

    finite = np.isfinite(xy).all(axis=-1)
    fail(~finite, "has a NaN or infinite position")
    cells = grid.from_xy(np.where(finite[..., None], xy, -1.0))
    fail(cells < 0, "left the floor")
    centre = grid.to_xy(np.maximum(cells, 0))
    off = np.linalg.norm(xy - centre, axis=-1) / h
    fail((off > CENTRE_TOLERANCE) & centred, f"ended between cells (more than "
         f"{CENTRE_TOLERANCE} cell from any cell centre after settling)")
    if z is not None and z0 is not None:
        fail(~np.isfinite(z) | (np.abs(np.asarray(z) - z0) > MAX_LIFT * h), "left the floor "
             "vertically")
    if up is not None:
        upz = np.clip(np.asarray(up)[..., 2], -1.0, 1.0)
        fail(~np.isfinite(upz) | (np.arccos(upz) > MAX_TILT), "tipped over")
    return cells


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

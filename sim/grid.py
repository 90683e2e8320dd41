"""Grid geometry: cell index <-> (row, col) <-> metres, in one place.

Convention (used everywhere in the project): cells are row-major, cell 0 is the
north-west corner, row 0 is the northern row.  In world coordinates x points east
and y points north, the floor spans x in [0, cols*h] and y in [0, rows*h] (h is the
cell size), so row 0 lies at the largest y.  A cell centre is

    x = (col + 0.5) * h,   y = (rows - row - 0.5) * h.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Action names in the project's order; index = action id.
ACTIONS: tuple[str, ...] = ("Stay", "North", "South", "East", "West")
STAY, NORTH, SOUTH, EAST, WEST = range(5)
N_ACTIONS = 5
#: (d_row, d_col) per action.
MOVES: np.ndarray = np.array([[0, 0], [-1, 0], [1, 0], [0, 1], [0, -1]], dtype=np.int64)
#: (x east, y north) unit world vector per action: MOVES turned into world axes.
XY: np.ndarray = np.stack([MOVES[:, 1], -MOVES[:, 0]], axis=1).astype(float)
#: The two perpendicular actions of each action (Stay has none).
PERPENDICULAR: dict[int, tuple[int, int]] = {
    NORTH: (EAST, WEST),
    SOUTH: (EAST, WEST),
    EAST: (NORTH, SOUTH),
    WEST: (NORTH, SOUTH),
}
#: The action to the left of each action (facing the move); Stay for Stay.
LEFT: np.ndarray = np.array([STAY, WEST, EAST, NORTH, SOUTH])
#: The action to the right of each action; Stay for Stay.
RIGHT: np.ndarray = np.array([STAY, EAST, WEST, SOUTH, NORTH])


@dataclass(frozen=True)
class Grid:
    """A rectangular floor of ``rows`` x ``cols`` cells of side ``cell_size`` metres."""

    rows: int
    cols: int
    cell_size: float = 1.0

    @property
    def n(self) -> int:
        """Number of cells."""
        return self.rows * self.cols

    def to_rc(self, cell) -> tuple[np.ndarray, np.ndarray]:
        """Cell index (any shape) -> (row, col) arrays of the same shape."""
        cell = np.asarray(cell)
        return cell // self.cols, cell % self.cols

    def to_cell(self, row, col) -> np.ndarray:
        """(row, col) -> cell index; no range check (use ``inside``)."""
        return np.asarray(row) * self.cols + np.asarray(col)

    def inside(self, row, col) -> np.ndarray:
        """True where (row, col) lies on the floor."""
        row, col = np.asarray(row), np.asarray(col)
        return (row >= 0) & (row < self.rows) & (col >= 0) & (col < self.cols)

    def to_xy(self, cell) -> np.ndarray:
        """Cell index (...,) -> cell centre in metres (..., 2) as (x east, y north)."""
        row, col = self.to_rc(cell)
        h = self.cell_size
        return np.stack([(col + 0.5) * h, (self.rows - row - 0.5) * h], axis=-1)

    def from_xy(self, xy) -> np.ndarray:
        """Positions (..., 2) in metres -> index of the cell containing them.

        Points off the floor give -1.
        """
        xy = np.asarray(xy, dtype=float)
        h = self.cell_size
        col = np.floor(xy[..., 0] / h).astype(np.int64)
        row = (self.rows - 1 - np.floor(xy[..., 1] / h)).astype(np.int64)
        cell = self.to_cell(row, col)
        return np.where(self.inside(row, col), cell, -1)

"""Robot1's way to its goal, from the floor alone: the fewest moves from its start(s),
and the EM horizon (``robot1.horizon``) and iteration count that cover them.

EM (planner/em.py) sees a reward only within its horizon H: from a cell d moves from the
goal, the reward of the Stay there comes d steps later, so H must be at least d + 1 or
that start plans as if there were no goal.  The default adds a margin for what lengthens
the way: each slip (probability ``floor.slip`` per move) costs about two moves (the one
that slipped and the one back), and robot2 may make robot1 wait a step or two.
"""

from __future__ import annotations

import math
from collections import deque

WAIT_MARGIN = 2
"""Steps the default horizon adds for waiting on robot2 (beyond the slips' margin)."""
MOVES_PER_SLIP = 2.0
"""Moves one slip costs: the move that went sideways and the one back."""
SEARCH_LIMIT = 100_000
"""Cells beyond which robot1's way is not searched cell by cell (a two-robot floor that
large is refused for its memory: app/runs/footprint.py)."""
LEAST_EM_ITERATIONS = 100
"""EM iterations of the default at any horizon (Table 3.2's Z)."""
ITERATIONS_PER_STEP = 2
"""EM iterations of the default per step of the horizon, once that exceeds
LEAST_EM_ITERATIONS: on open deterministic floors (gamma 0.9, tolerance 0, robot1 corner
to corner) EM came within 0.1% of VI's value by 50 iterations at 5x5 (H 10) and by 75 at
12x12 (H 25), 16x16 (H 33), 20x20 (H 41) and 24x24 (H 49), so 100 covers the default
horizons of floors up to 25x25 and the need grows slowly past them; slips slow EM at
every horizon alike (12x12, slip 0.1, H 23 to 50: 0.97 to 0.98 of VI's value after
100 iterations, 0.98 to 0.99 after 200)."""


def moves_from(rows: int, cols: int, blocked: set[int], goal: int) -> dict[int, int]:
    """The fewest moves from each cell to ``goal`` over cells not in ``blocked`` (moves
    North, South, East, West on a rows x cols floor), for the cells that reach it."""
    dist = {goal: 0}
    todo = deque([goal])
    while todo:
        c = todo.popleft()
        r, k = divmod(c, cols)
        for rr, kk in ((r - 1, k), (r + 1, k), (r, k + 1), (r, k - 1)):
            nb = rr * cols + kk
            if 0 <= rr < rows and 0 <= kk < cols and nb not in blocked and nb not in dist:
                dist[nb] = dist[c] + 1
                todo.append(nb)
    return dist


def farthest_start(floor, start: int | str, goal: int) -> tuple[int, int] | None:
    """(moves, cell): robot1's farthest start from its goal (start "uniform": every free
    cell) over free cells, shelves and obstacles (sinks) avoided; None when no start
    reaches the goal.  Floors of more than SEARCH_LIMIT cells (far too big for two robots'
    memory) are not searched: the moves are then the grid distance, shelves ignored."""
    if floor.n > SEARCH_LIMIT:
        corners = [0, floor.cols - 1, floor.n - floor.cols, floor.n - 1]
        reached = [(_grid_distance(c, goal, floor.cols), c)
                   for c in ([start] if isinstance(start, int) else corners)]
    else:
        blocked = set(floor.shelves) | set(floor.obstacles)
        dist = moves_from(floor.rows, floor.cols, blocked, goal)
        starts = [start] if isinstance(start, int) else [c for c in range(floor.n)
                                                          if c not in blocked]
        reached = [(dist[c], c) for c in starts if c in dist]
    return max(reached, key=lambda x: (x[0], -x[1])) if reached else None


def _grid_distance(a: int, b: int, cols: int) -> int:
    """Moves between cells a and b on an open floor of ``cols`` columns."""
    return abs(a // cols - b // cols) + abs(a % cols - b % cols)


def default_horizon(moves: int, slip: float) -> int:
    """EM's horizon for a start ``moves`` from the goal on a floor of ``slip``:
    moves + 1 (the Stay on the goal) + WAIT_MARGIN + ceil(MOVES_PER_SLIP * slip * moves)."""
    slips = math.ceil(round(MOVES_PER_SLIP * slip * moves, 9))
    return moves + 1 + WAIT_MARGIN + slips


def default_em_iterations(horizon: int) -> int:
    """EM's iterations for ``horizon``: max(LEAST_EM_ITERATIONS, ITERATIONS_PER_STEP * H)."""
    return max(LEAST_EM_ITERATIONS, ITERATIONS_PER_STEP * horizon)

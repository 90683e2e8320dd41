"""The discrete motion model of one robot (thesis Table 2.1) and geodesic distances.

An intended move succeeds with probability ``1 - slip`` and slips to each
perpendicular neighbour with ``slip / 2``; an outcome that would leave the floor or
enter a shelf is a Stay; Stay is certain.  Obstacle cells are sinks: a robot that
enters one stays there under every action.

The model is kept in *successor* form: every (cell, action) has at most three
outcomes, so ``succ[s, a, k]`` is an outcome cell and ``prob[s, a, k]`` its
probability (zero-probability slots repeat the cell).  ``dense()`` gives T(s'|s,a).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from proactive.sim.grid import EAST, MOVES, N_ACTIONS, NORTH, PERPENDICULAR, SOUTH, STAY, WEST, Grid

#: Outcome slots per (cell, action): the intended move and the two perpendicular slips.
SLOTS = 3


@dataclass(frozen=True)
class Floor:
    """A floor: grid, hazard (sink) cells, shelf (blocking) cells and slip probability."""

    grid: Grid
    obstacles: tuple[int, ...] = ()
    shelves: tuple[int, ...] = ()
    slip: float = 0.2
    model: np.ndarray | None = field(default=None, compare=False, repr=False, hash=False)
    """Optional measured T (n, 5, n) (e.g. a physics calibration) replacing Table 2.1.

    Its outcomes must be nominal neighbours (or Stay); sinks and shelves stay absorbing."""
    friction: float = 1.0
    """Wheel-floor friction of every cell outside the patches (the wheeled robot)."""
    patches: tuple = ()
    """sim.settings.Patch (or a scenario's [[floor.patches]] tables): cells with their own
    friction (oil, wet)."""
    slope: tuple[float, float] = (0.0, 0.0)
    """Grade (rise over run) towards East and North (physics: gravity's pull downhill)."""

    @cached_property
    def cell_friction(self) -> np.ndarray:
        """(n,) the wheel-floor friction of every cell."""
        mu = np.full(self.n, float(self.friction))
        for p in self.patches:
            mu[list(p.cells)] = p.friction
        return mu

    @property
    def n(self) -> int:
        return self.grid.n

    @cached_property
    def sink(self) -> np.ndarray:
        """(n,) bool: obstacle (sink) cells."""
        m = np.zeros(self.n, dtype=bool)
        m[list(self.obstacles)] = True
        return m

    @cached_property
    def shelf(self) -> np.ndarray:
        """(n,) bool: shelf cells (never occupied)."""
        m = np.zeros(self.n, dtype=bool)
        m[list(self.shelves)] = True
        return m

    @cached_property
    def free(self) -> np.ndarray:
        """(n,) bool: cells that are neither sinks nor shelves (where policies are scored)."""
        return ~(self.sink | self.shelf)

    @cached_property
    def neighbours(self) -> np.ndarray:
        """(n, 5) int: the cell each action's *nominal* move leads to (Stay on wall or shelf)."""
        cells = np.arange(self.n)
        row, col = self.grid.to_rc(cells)
        r2 = row[:, None] + MOVES[None, :, 0]
        c2 = col[:, None] + MOVES[None, :, 1]
        ok = self.grid.inside(r2, c2)
        target = np.where(ok, self.grid.to_cell(np.clip(r2, 0, self.grid.rows - 1),
                                                np.clip(c2, 0, self.grid.cols - 1)), cells[:, None])
        blocked = self.shelf[target]
        return np.where(blocked, cells[:, None], target)

    @cached_property
    def successors(self) -> tuple[np.ndarray, np.ndarray]:
        """(succ, prob), each (n, 5, k): outcome cells and their probabilities.

        k = 3 for Table 2.1 (intended move, two perpendicular slips); with a measured
        ``model``, k = 5: the five nominal neighbour slots.
        """
        n, nb = self.n, self.neighbours
        cells = np.arange(n)
        if self.model is not None:
            succ = np.broadcast_to(nb[:, None, :], (n, N_ACTIONS, N_ACTIONS)).copy()
            first = _first_slots(nb)[:, None, :]
            prob = np.where(first, self.model[cells[:, None, None],
                                              np.arange(N_ACTIONS)[None, :, None], succ], 0.0)
        else:
            succ = np.broadcast_to(cells[:, None, None], (n, N_ACTIONS, SLOTS)).copy()
            prob = np.zeros((n, N_ACTIONS, SLOTS))
            prob[:, STAY, 0] = 1.0
            for a in (NORTH, SOUTH, EAST, WEST):
                p1, p2 = PERPENDICULAR[a]
                succ[:, a] = np.stack([nb[:, a], nb[:, p1], nb[:, p2]], axis=1)
                prob[:, a] = [1.0 - self.slip, self.slip / 2, self.slip / 2]
        # sinks absorb; shelves are never occupied but get a self-loop to keep rows stochastic
        absorbing = self.sink | self.shelf
        succ[absorbing] = cells[absorbing, None, None]
        prob[absorbing] = 0.0
        prob[absorbing, :, 0] = 1.0
        return succ, prob

    @cached_property
    def outcome_slots(self) -> np.ndarray:
        """(n, 5 actions, 5 slots): P(the outcome is nominal neighbour slot c | cell, action).

        Slot c is the cell ``neighbours[:, c]`` leads to; where two slots share a cell
        (walls, shelves, sinks) the first one carries the probability.
        """
        succ, prob = self.successors
        nb = self.neighbours
        hit = (succ[:, :, :, None] == nb[:, None, None, :]) & _first_slots(nb)[:, None, None, :]
        return (prob[..., None] * hit).sum(axis=2)

    def dense(self) -> np.ndarray:
        """T(s'|s,a) as a dense (n, 5, n) array."""
        succ, prob = self.successors
        T = np.zeros((self.n, N_ACTIONS, self.n))
        s = np.arange(self.n)[:, None, None]
        a = np.arange(N_ACTIONS)[None, :, None]
        np.add.at(T, (np.broadcast_to(s, succ.shape), np.broadcast_to(a, succ.shape), succ), prob)
        return T

    def sparse(self) -> list[csr_matrix]:
        """T(.|., a) as one (n, n) CSR matrix per action (the same numbers as ``dense``)."""
        succ, prob = self.successors
        rows = np.broadcast_to(np.arange(self.n)[:, None], succ[:, 0].shape).ravel()
        out = []
        for a in range(N_ACTIONS):
            P = csr_matrix((prob[:, a].ravel(), (rows, succ[:, a].ravel())),
                           shape=(self.n, self.n))
            P.sum_duplicates()
            P.eliminate_zeros()
            out.append(P)
        return out

    def nominal_action(self, s: np.ndarray, s_next: np.ndarray) -> np.ndarray:
        """The action whose nominal move explains s -> s' (thesis §2.3.1's action-outcome).

        This is the most probable action for the move under T; Stay when s' = s.
        Returns -1 where no action's nominal move gives s'.
        """
        s, s_next = np.asarray(s), np.asarray(s_next)
        match = self.neighbours[s] == s_next[..., None]
        out = np.where(match.any(axis=-1), match.argmax(axis=-1), -1)
        return np.where(s == s_next, STAY, out)

    @cached_property
    def geodesic(self) -> np.ndarray:
        """(n, n) shortest-path distance in moves, around obstacles and shelves.

        Paths run through free cells only; a path may end in (or start from) an
        obstacle cell but never passes through one.  Shelf cells are unreachable
        (distance inf).  Computed on the graph where obstacles have no outgoing edges,
        symmetrised by the shorter direction.
        """
        nb = self.neighbours
        src = np.repeat(np.arange(self.n), 4)
        dst = nb[:, 1:].ravel()
        keep = (src != dst) & ~self.sink[src] & ~self.shelf[src] & ~self.shelf[dst]
        adj = csr_matrix((np.ones(keep.sum()), (src[keep], dst[keep])), shape=(self.n, self.n))
        d = shortest_path(adj, method="D", directed=True, unweighted=True)
        return np.minimum(d, d.T)


def _first_slots(nb: np.ndarray) -> np.ndarray:
    """(n, 5) True for the first of the neighbour slots that share a cell."""
    same = nb[:, :, None] == nb[:, None, :]  # (n, c, c')
    return ~np.tril(same, -1).any(axis=2)


def make_floor(cfg) -> Floor:
    """The discrete floor of ``cfg``, anything with the [floor] keys (a scenario's [floor]
    section): rows, cols, cell_size, obstacles, shelves, slip, friction, patches, slope."""
    return Floor(Grid(cfg.rows, cfg.cols, cfg.cell_size), tuple(cfg.obstacles),
                 tuple(cfg.shelves), cfg.slip, friction=cfg.friction, patches=tuple(cfg.patches),
                 slope=tuple(cfg.slope))

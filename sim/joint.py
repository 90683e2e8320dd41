"""The two-robot (joint) motion model of thesis Ch. 3, with swap collisions.

A joint state is ``s = s1 * n + s2`` (robot1's cell s1, robot2's cell s2); index
``n * n`` is the collision sink.  Both robots move at once, each under its own slip
model (sim.motion.Floor); ending in the same cell **or swapping cells** is a
collision.  Each robot's hazard cells are its own sinks.  States with s1 == s2 (or
a robot on a shelf) are never occupied; they lead to the collision sink so that
every row is a distribution.

For a policy pi2 of robot2 over joint states, ``transitions`` gives one CSR
matrix (S, S) per robot1 action with robot2's action summed out.  Each robot's
outcome is one of its five nominal neighbour slots (Stay, N, S, E, W), so a row
has at most 5 x 5 entries and the build is a handful of array expressions.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.sparse import csr_matrix

from sim.grid import N_ACTIONS
from sim.motion import Floor
from sim.rollout import sample_categorical


@dataclass(frozen=True)
class JointFloor:
    """Two robots on one floor (their slip may differ: ``floor1`` and ``floor2``
    share the grid, obstacles and shelves)."""

    floor1: Floor
    floor2: Floor

    @property
    def n(self) -> int:
        return self.floor1.n

    @property
    def S(self) -> int:
        """Number of joint states including the collision sink."""
        return self.n * self.n + 1

    @property
    def collision(self) -> int:
        return self.n * self.n

    def index(self, s1, s2) -> np.ndarray:
        return np.asarray(s1) * self.n + np.asarray(s2)

    def split(self, s) -> tuple[np.ndarray, np.ndarray]:
        s = np.asarray(s)
        return s // self.n, s % self.n

    @cached_property
    def occupiable(self) -> np.ndarray:
        """(n*n,) True for joint states two robots can be in (distinct, no shelf)."""
        s1, s2 = self.split(np.arange(self.n * self.n))
        return (s1 != s2) & ~self.floor1.shelf[s1] & ~self.floor2.shelf[s2]

    @cached_property
    def _slots(self) -> tuple[np.ndarray, np.ndarray]:
        return self.floor1.outcome_slots, self.floor2.outcome_slots

    def robot2_slots(self, pi2: np.ndarray) -> np.ndarray:
        """(n*n, 5): P(robot2's outcome slot | joint state) under pi2 (n*n, 5)."""
        _, sp2 = self._slots
        s2 = np.arange(self.n * self.n) % self.n
        return np.einsum("sa,sac->sc", pi2, sp2[s2])

    def transitions(self, pi2: np.ndarray) -> list[csr_matrix]:
        """P[a1] (S, S) CSR for each robot1 action, robot2's action under pi2 (n*n, 5)."""
        n, C = self.n, self.collision
        sp1, _ = self._slots
        nb1, nb2 = self.floor1.neighbours, self.floor2.neighbours
        s = np.arange(n * n)
        s1, s2 = self.split(s)
        q2 = self.robot2_slots(pi2)  # (n*n, 5)
        t1 = nb1[s1][:, :, None]  # (n*n, 5 slots1, 1)
        t2 = nb2[s2][:, None, :]  # (n*n, 1, 5 slots2)
        hit = (t1 == t2) | ((t1 == s2[:, None, None]) & (t2 == s1[:, None, None]))
        dest = np.where(hit, C, t1 * n + t2)
        dest = np.where(self.occupiable[:, None, None], dest, C)
        rows = np.broadcast_to(s[:, None, None], dest.shape).ravel()
        out = []
        for a1 in range(N_ACTIONS):
            p = (sp1[s1, a1][:, :, None] * q2[:, None, :]).ravel()
            keep = p > 0
            P = csr_matrix((np.append(p[keep], 1.0), (np.append(rows[keep], C),
                                                       np.append(dest.ravel()[keep], C))),
                           shape=(C + 1, C + 1))
            P.sum_duplicates()
            out.append(P)
        return out


def joint_rollout(jf: JointFloor, pi1: np.ndarray, pi2: np.ndarray, starts: np.ndarray,
                  length: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Roll out both robots at once.

    pi1: (S, 5) robot1's policy over joint states (row ``collision`` unused);
    pi2: (n*n, 5) robot2's true policy; starts: (D, 2) cells (robot1, robot2).
    Returns ``states`` (D, T+1, 2) cells, ``actions1`` (D, T), hidden ``actions2``
    (D, T) and ``collision_step`` (D,): the step at which the robots collided (they
    stay put afterwards) or -1.
    """
    succ1, prob1 = jf.floor1.successors
    succ2, prob2 = jf.floor2.successors
    D = len(starts)
    states = np.empty((D, length + 1, 2), dtype=np.int64)
    actions = np.zeros((D, length, 2), dtype=np.int64)
    states[:, 0] = starts
    hit_at = np.full(D, -1)
    for t in range(length):
        c1, c2 = states[:, t, 0], states[:, t, 1]
        s = jf.index(c1, c2)
        a1 = sample_categorical(pi1[s], rng)
        a2 = sample_categorical(pi2[s], rng)
        n1 = succ1[c1, a1, sample_categorical(prob1[c1, a1], rng)]
        n2 = succ2[c2, a2, sample_categorical(prob2[c2, a2], rng)]
        alive = hit_at < 0
        hit = alive & ((n1 == n2) | ((n1 == c2) & (n2 == c1)))
        hit_at[hit] = t
        states[:, t + 1, 0] = np.where(alive, n1, c1)
        states[:, t + 1, 1] = np.where(alive, n2, c2)
        actions[:, t, 0] = np.where(alive, a1, 0)
        actions[:, t, 1] = np.where(alive, a2, 0)
    return {"states": states, "actions1": actions[..., 0], "actions2": actions[..., 1],
            "collision_step": hit_at}

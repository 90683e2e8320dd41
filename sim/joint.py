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
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.sparse import csc_matrix, csr_matrix, diags

from proactive.sim.grid import N_ACTIONS
from proactive.sim.motion import Floor
from proactive.sim.rollout import SwitchingPolicy, policy_stepper, sample_categorical


def robot2_given_robot1(pi: np.ndarray, n: int, c1: int) -> np.ndarray:
    """Robot2's policy over its n cells while robot1 is on cell ``c1``: rows
    c1 * n .. c1 * n + n - 1 of a joint policy (n * n [+ 1], 5), copied; robot2 is never
    on robot1's cell, so that row is uniform."""
    out = np.array(pi[c1 * n:(c1 + 1) * n], dtype=float)
    out[c1] = 1.0 / N_ACTIONS
    return out


def shown_cell(start: int | str | None, n: int) -> int:
    """The cell of robot1 that plots and replays condition on: its start cell, or n - 1
    (the default start) when it starts anywhere."""
    return start if isinstance(start, int) else n - 1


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

    @cached_property
    def destinations(self) -> np.ndarray:
        """dest (n*n, 5, 5) int32: the joint state that robot1's slot c1 and robot2's slot
        c2 lead to from each joint state (the collision sink for a collision, a swap, or an
        unoccupiable state)."""
        n, C = self.n, self.collision
        nb1, nb2 = self.floor1.neighbours, self.floor2.neighbours
        s1, s2 = self.split(np.arange(n * n))
        t1 = nb1[s1][:, :, None]
        t2 = nb2[s2][:, None, :]
        hit = (t1 == t2) | ((t1 == s2[:, None, None]) & (t2 == s1[:, None, None]))
        hit |= ~self.occupiable[:, None, None]
        return np.where(hit, C, t1 * n + t2).astype(np.int32)

    @cached_property
    def kernel(self) -> JointKernel:
        """The model's structure for many robot2 policies (JointKernel)."""
        return JointKernel(self)

    def slot_model(self, pi2: np.ndarray) -> SlotModel:
        """The joint model under robot2's policy pi2 (n*n, 5), factored by robot1's
        outcome slot (SlotModel): 5 x 5 entries per joint state in all, against 5 x 25
        for the five per-action matrices of ``transitions``."""
        n, C = self.n, self.collision
        S = C + 1
        q2 = self.robot2_slots(pi2)  # (n*n, 5) over robot2's slot c2
        dest = self.destinations  # (n*n, c1, c2)
        # block c1, row s: entries dest[s, c1, :] with values q2[s, :]; collision row: C
        cols = np.empty((N_ACTIONS, S, N_ACTIONS), dtype=np.int32)
        vals = np.empty((N_ACTIONS, S, N_ACTIONS))
        cols[:, :C] = dest.transpose(1, 0, 2)
        vals[:, :C] = q2[None]
        cols[:, C] = C
        vals[:, C] = (1.0, 0.0, 0.0, 0.0, 0.0)
        del dest
        indptr = np.arange(0, N_ACTIONS * S * N_ACTIONS + 1, N_ACTIONS, dtype=np.int64)
        B = csr_matrix((vals.ravel(), cols.ravel(), indptr), shape=(N_ACTIONS * S, S))
        del cols, vals
        B.sum_duplicates()
        B.eliminate_zeros()
        return SlotModel(B=B, slots1=self.floor1.outcome_slots, n=n, occupiable=self.occupiable)

    def transitions(self, pi2: np.ndarray) -> list[csr_matrix]:
        """P[a1] (S, S) CSR for each robot1 action, robot2's action under pi2 (n*n, 5)."""
        return self.slot_model(pi2).transitions()


@runtime_checkable
class FactoredModel(Protocol):
    """A transition model that planners use without its per-action matrices: robot1's
    actions weight a few shared blocks (SlotModel).  The other transition model the
    planners take is a sequence of per-action (S, S) CSR matrices."""

    S: int
    A: int

    def expect_T(self, v: np.ndarray) -> np.ndarray:
        """(A, S): sum_s' P(s'|s, a) v(s') for every action a."""
        ...

    def weights(self, pi1: np.ndarray) -> np.ndarray:
        """(S, C): the blocks' weights under policy pi1 (S, A)."""
        ...

    def blocks(self) -> list[csr_matrix]:
        """The C blocks (S, S)."""
        ...


def entries_of(indptr: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The positions of the entries of ``rows`` (k,) in a CSR-like indptr, concatenated
    in order."""
    starts = indptr[rows]
    counts = indptr[rows + 1] - starts
    ends = np.cumsum(counts)
    return np.arange(ends[-1] if len(ends) else 0) + np.repeat(starts - ends + counts, counts)


@dataclass(frozen=True, eq=False)
class LiveBlock:
    """A SlotModel on the joint states (s1, s2) of robot1's cells that some state two
    robots can be in holds, times robot2's such cells (k = f1 x f2 states, s1-major),
    where every other state leads only to the collision sink: its blocks' rows there,
    ``B`` (5 k, k + 1) CSR, with their entries in order and column k for every state off
    the block (value 0 wherever the reward is 0 off it).  A backup computes each entry as
    SlotModel.expect_T does."""

    B: csr_matrix
    slots1: np.ndarray
    """(f1, 5, 5): SlotModel.slots1 at robot1's cells."""
    states: np.ndarray
    """(k,) the joint states."""
    f1: int
    f2: int

    def expect_T(self, v: np.ndarray) -> np.ndarray:
        """(5, k): SlotModel.expect_T's entries at ``states``, of v (k + 1,) (v[k] = 0)."""
        U = (self.B @ v).reshape(N_ACTIONS, self.f1, self.f2)
        q = np.matmul(self.slots1, U.transpose(1, 0, 2))  # (f1, 5, f2)
        return np.ascontiguousarray(q.transpose(1, 0, 2)).reshape(N_ACTIONS, -1)


@dataclass(frozen=True, eq=False)
class SlotModel:
    """Robot1's view of the joint floor under a fixed pi2, factored by robot1's
    outcome slot c (the five nominal neighbours of its cell, sim.motion.outcome_slots):

        P[a1] = sum_c diag(W[., a1, c]) B_c,    W[s, a1, c] = slots1[s1, a1, c],

    where B_c (S, S) holds P(robot2's outcome) at the joint state that robot1's slot c
    and that outcome lead to.  B is the five blocks stacked, (5 S, S) CSR, at most 5
    entries per row; the collision sink's row is in block 0 (W = 1 for c = 0 there).
    A Bellman backup or a policy's mat-vec touches each of the 25 entries of a joint
    state once, where the per-action matrices hold 5 x 25."""

    B: csr_matrix
    slots1: np.ndarray
    """(n, 5, 5) P(robot1's outcome slot c | its cell, its action)."""
    n: int
    occupiable: np.ndarray | None = None
    """(n*n,) bool: the joint states two robots can be in (the rest lead to the sink)."""

    @property
    def S(self) -> int:
        return self.n * self.n + 1

    A = N_ACTIONS

    def expect_T(self, v: np.ndarray) -> np.ndarray:
        """(5, S) action-major: sum_s' P(s'|s, a1) v(s') for every robot1 action a1."""
        n, S = self.n, self.S
        U = (self.B @ v).reshape(N_ACTIONS, S)
        out = np.empty((N_ACTIONS, S))
        # out[a, s1, s2] = sum_c slots1[s1, a, c] U[c, s1, s2]: one small product per s1
        q = np.matmul(self.slots1, U[:, : n * n].reshape(N_ACTIONS, n, n).transpose(1, 0, 2))
        out[:, : n * n].reshape(N_ACTIONS, n, n)[...] = q.transpose(1, 0, 2)
        out[:, n * n] = U[0, n * n]
        return out

    def expect(self, v: np.ndarray) -> np.ndarray:
        """(S, 5): sum_s' P(s'|s, a1) v(s') for every robot1 action a1."""
        return np.ascontiguousarray(self.expect_T(v).T)

    def block_states(self) -> np.ndarray | None:
        """(k,) the joint states (s1, s2), s1-major, of robot1's cells that some state
        two robots can be in holds times robot2's such cells, where every other state
        leads only to the collision sink (None where that is not known)."""
        if self.occupiable is None:
            return None
        n = self.n
        s1, s2 = np.divmod(np.flatnonzero(self.occupiable), n)
        states = (np.unique(s1)[:, None] * n + np.unique(s2)[None, :]).ravel()
        inside = np.zeros(self.S, dtype=bool)
        inside[states] = True
        off = self.B.indices[entries_of(self.B.indptr, np.flatnonzero(~np.tile(inside, N_ACTIONS)))]
        return None if np.any(off != n * n) else states

    def live_block(self) -> LiveBlock | None:
        """The model on the joint states of a cell robot1 can be in and one robot2 can
        (LiveBlock), where every other state leads only to the collision sink (None
        where that is not known)."""
        states = self.block_states()
        if states is None:
            return None
        n, S = self.n, self.S
        cells1, cells2 = np.unique(states // n), np.unique(states % n)
        k, B = len(states), self.B
        at = np.full(S, k, dtype=B.indices.dtype)  # k: every state off the block (value 0)
        at[states] = np.arange(k)
        rows = (np.arange(N_ACTIONS)[:, None] * S + states[None, :]).ravel()
        sub = B[rows]
        sub = csr_matrix((sub.data, at[sub.indices], sub.indptr), shape=(len(rows), k + 1))
        return LiveBlock(sub, np.ascontiguousarray(self.slots1[cells1]), states,
                         len(cells1), len(cells2))

    def weights(self, pi1: np.ndarray) -> np.ndarray:
        """(S, 5): W_pi[s, c] = sum_a1 pi1(a1|s) W[s, a1, c] for robot1's policy pi1 (S, 5)."""
        n = self.n
        w = np.zeros((self.S, N_ACTIONS))
        p = np.asarray(pi1, dtype=float)[: n * n].reshape(n, n, N_ACTIONS)
        np.matmul(p, self.slots1, out=w[: n * n].reshape(n, n, N_ACTIONS))
        w[n * n, 0] = 1.0
        return w

    def blocks(self) -> list[csr_matrix]:
        """The five B_c (S, S)."""
        S = self.S
        return [self.B[c * S:(c + 1) * S] for c in range(N_ACTIONS)]

    def transitions(self) -> list[csr_matrix]:
        """The per-action matrices P[a1] (S, S) CSR."""
        S = self.S
        blocks = self.blocks()
        out = []
        for a in range(N_ACTIONS):
            pi = np.zeros((S, N_ACTIONS))
            pi[:, a] = 1.0
            w = self.weights(pi)
            P = diags(w[:, 0]) @ blocks[0]
            for c in range(1, N_ACTIONS):
                P = P + diags(w[:, c]) @ blocks[c]
            P = csr_matrix(P)
            P.sum_duplicates()
            P.eliminate_zeros()
            out.append(P)
        return out


@dataclass
class JointRollout:
    """Trajectories of both robots."""

    states: np.ndarray
    """(D, T+1, 2) cells (robot1, robot2)."""
    actions1: np.ndarray
    """(D, T) robot1's actions (0 after a collision)."""
    actions2: np.ndarray
    """(D, T) robot2's hidden actions (0 after a collision)."""
    collision_step: np.ndarray
    """(D,) the step at which the robots collided (they stay put afterwards), or -1."""
    poses: np.ndarray | None = None
    """(D, frames, 2, 3) x, y, yaw at the physics backend's frame rate; None elsewhere."""


def joint_rollout(jf: JointFloor, pi1: np.ndarray | SwitchingPolicy, pi2: np.ndarray,
                  starts: np.ndarray, length: int, rng: np.random.Generator) -> JointRollout:
    """Roll out both robots at once.

    pi1: (S, 5) robot1's policy over joint states (row ``collision`` unused), one
    policy per trajectory (D, S, 5), or a SwitchingPolicy of them;
    pi2: (n*n, 5) robot2's true policy; starts: (D, 2) cells (robot1, robot2).
    Returns a JointRollout (no poses).
    """
    succ1, prob1 = jf.floor1.successors
    succ2, prob2 = jf.floor2.successors
    D = len(starts)
    states = np.empty((D, length + 1, 2), dtype=np.int64)
    actions = np.zeros((D, length, 2), dtype=np.int64)
    states[:, 0] = starts
    hit_at = np.full(D, -1)
    rows1 = policy_stepper(pi1)
    for t in range(length):
        c1, c2 = states[:, t, 0], states[:, t, 1]
        s = jf.index(c1, c2)
        a1 = sample_categorical(rows1(s), rng)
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
    return JointRollout(states, actions[..., 0], actions[..., 1], hit_at)


class JointKernel:
    """The joint model's structure without robot2's policy, for evaluating many policies
    of robot2 (posterior hypotheses) quickly.  A hypothesis is given by q2 (n*n, 5),
    robot2's outcome-slot probabilities at each joint state (JointFloor.robot2_slots).

    P_pi1[s, dest[s, c1, c2]] += W[s, c1] q2[s, c2] with W = robot1's slot weights under
    pi1; the union sparsity pattern of the 25 (c1, c2) entries per row is fixed by the
    floor, so a transition matrix is one bincount into it, with no CSR build.
    """

    def __init__(self, jf: JointFloor):
        n = jf.n
        self.n, self.S, self.C = n, n * n + 1, n * n
        self.dest = jf.destinations  # (n*n, 5, 5)
        self._occupiable = jf.occupiable
        self.slots1 = jf.floor1.outcome_slots  # (n, 5, 5)

    @cached_property
    def _pattern(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """P's union pattern (CSR): each (c1, c2) entry's slot in it (and the sink's,
        last), its indices and indptr, and its entries' keys row * S + column."""
        n, S, C = self.n, self.S, self.C
        rows = np.repeat(np.arange(n * n, dtype=np.int64), N_ACTIONS * N_ACTIONS)
        key = rows * S + self.dest.reshape(-1)
        key = np.append(key, C * S + C)  # the collision sink stays
        uniq, inv = np.unique(key, return_inverse=True)
        indptr = np.searchsorted(uniq // S, np.arange(S + 1)).astype(np.int64)
        return inv, (uniq % S).astype(np.int32), indptr, uniq

    @cached_property
    def _system_pattern(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """I - gamma P's pattern in CSC order, P's entries and the whole diagonal: the
        positions of P's entries and of the diagonal in it, its colptr and rows."""
        S, uniq = self.S, self._pattern[3]
        d = np.arange(S, dtype=np.int64) * (S + 1)
        both = np.union1d(uniq, d)
        col_major = np.sort((both % S) * S + both // S)
        return (np.searchsorted(col_major, (uniq % S) * S + uniq // S),
                np.searchsorted(col_major, d),
                np.searchsorted(col_major // S, np.arange(S + 1)).astype(np.int32),
                (col_major % S).astype(np.int32))

    def weights(self, pi1: np.ndarray) -> np.ndarray:
        """(n*n, 5): robot1's slot probabilities W[s, c1] under pi1 (S, 5)."""
        n = self.n
        p = np.asarray(pi1, dtype=float)[: n * n].reshape(n, n, N_ACTIONS)
        return np.matmul(p, self.slots1).reshape(n * n, N_ACTIONS)

    def matrix(self, q2: np.ndarray, pi1: np.ndarray) -> csr_matrix:
        """P_pi1 (S, S) CSR under robot2's slot probabilities q2 (n*n, 5); its index
        arrays are the kernel's (copy it before changing its pattern)."""
        inv, indices, indptr, _ = self._pattern
        w = (self.weights(pi1)[:, :, None] * q2[:, None, :]).reshape(-1)
        data = np.bincount(inv, weights=np.append(w, 1.0), minlength=len(indices))
        return csr_matrix((data, indices, indptr), shape=(self.S, self.S))

    def system(self, q2: np.ndarray, pi1: np.ndarray, gamma: float) -> csc_matrix:
        """I - gamma P_pi1 (S, S) as CSC without explicit zeros: the same arrays, bit for
        bit, as ``identity(S, format="csc") - gamma * matrix(q2, pi1).tocsc()``, at a third
        of the cost."""
        inv, indices = self._pattern[:2]
        sys_p, sys_d, colptr, sys_rows = self._system_pattern
        w = np.empty(len(inv))
        w[-1] = 1.0  # the collision sink
        np.einsum("sa,sb->sab", self.weights(pi1), q2, out=w[:-1].reshape(-1, N_ACTIONS,
                                                                          N_ACTIONS))
        p = np.bincount(inv, weights=w, minlength=len(indices))
        data = np.zeros(len(sys_rows))
        data[sys_p] = -gamma * p  # 0 - gamma p, exactly
        data[sys_d] += 1.0  # 1 - gamma p, exactly
        M = csc_matrix((data, sys_rows.copy(), colptr.copy()), shape=(self.S, self.S))
        M.eliminate_zeros()  # the outcomes of robot1 actions pi1 never takes
        return M

    def expect(self, q2: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(S, 5): sum_s' P(s'|s, a1) v(s') for every robot1 action a1.  A state two
        robots cannot be in leads to the collision sink whatever they do: v(sink)."""
        out = np.full((self.S, N_ACTIONS), v[self.C])
        out[self.live] = self.expect_live(q2, v)
        return out

    def expect_live(self, q2: np.ndarray, v: np.ndarray,
                    blocks: csr_matrix | None = None) -> np.ndarray:
        """(L, 5): ``expect``'s rows at the live states; ``blocks``: robot2_blocks(q2), for
        many backups under one q2 (one sparse product instead of a gather)."""
        dest, slots = self._live_moves
        if blocks is None:
            u = np.einsum("skc,sc->sk", v[dest], q2[self.live])  # (L, c1)
        else:
            u = (blocks @ v).reshape(len(self.live), N_ACTIONS)
        return np.matmul(slots, u[:, :, None])[:, :, 0]

    def robot2_blocks(self, q2: np.ndarray) -> csr_matrix:
        """(5 L, S) CSR: row (s, c1) holds q2[s, c2] at the joint state robot1's slot c1
        and robot2's slot c2 lead to from live state s."""
        L = len(self.live)
        data = np.repeat(q2[self.live], N_ACTIONS, axis=0).reshape(-1)
        indices = self._live_moves[0].reshape(-1)
        indptr = np.arange(0, len(indices) + 1, N_ACTIONS, dtype=indices.dtype)
        return csr_matrix((data, indices, indptr), shape=(N_ACTIONS * L, self.S))

    @cached_property
    def dead(self) -> np.ndarray:
        """(S,) bool: the states off ``live`` (the collision sink among them)."""
        dead = np.ones(self.S, dtype=bool)
        dead[self.live] = False
        return dead

    @cached_property
    def _live_moves(self) -> tuple[np.ndarray, np.ndarray]:
        """The live states' destinations (L, 5, 5) and robot1's slot probabilities
        (L, 5, 5)."""
        return self.dest[self.live], self.slots1[self.live // self.n]

    @cached_property
    def live(self) -> np.ndarray:
        """(L,) the joint states two robots can be in (JointFloor.occupiable): a value
        with no reward off them and none in the sink is 0 on every other state."""
        return np.flatnonzero(self._occupiable)

    @cached_property
    def _live_columns(self) -> np.ndarray:
        """(L, 5, 5) int32: each live state's destinations as live indices (-1: the
        collision sink or a state two robots cannot be in, whose value is 0)."""
        at = np.full(self.S, -1, dtype=np.int32)
        at[self.live] = np.arange(len(self.live), dtype=np.int32)
        return at[self._live_moves[0]]

    def live_system(self, q2: np.ndarray, pi1: np.ndarray, gamma: float) -> csr_matrix:
        """I - gamma P_pi1 (L, L) CSR on the live states: where the reward is 0 off them,
        (live_system) V[live] = r[live] is the whole of (I - gamma P_pi1) V = r, V being 0
        elsewhere.  A row holds robot2's five slots for each slot of robot1's that pi1
        reaches, then the diagonal's 1, entries to one state unmerged (a product sums
        them all the same)."""
        L = len(self.live)
        return self.live_rows(q2, self.weights(pi1)[self.live], np.arange(L), gamma)

    def live_rows(self, q2: np.ndarray, W: np.ndarray, rows: np.ndarray,
                  gamma: float) -> csr_matrix:
        """live_system's rows ``rows`` (k,) (live indices), (k, L) CSR, the same entries
        in the same order, from robot1's slot weights W (k, 5) there."""
        L = len(self.live)
        s, c = np.nonzero(W)
        cols = self._live_columns[rows[s], c]  # (m, 5)
        keep = cols >= 0
        counts = np.bincount(np.repeat(s, N_ACTIONS)[keep.ravel()], minlength=len(rows)) + 1
        indptr = np.zeros(len(rows) + 1, dtype=np.int64)
        np.cumsum(counts, out=indptr[1:])
        diagonal = indptr[1:] - 1
        off = np.ones(indptr[-1], dtype=bool)
        off[diagonal] = False
        indices = np.empty(indptr[-1], dtype=np.int32)
        data = np.empty(indptr[-1])
        indices[off] = cols[keep]
        data[off] = ((-gamma * W[s, c])[:, None] * q2[self.live[rows[s]]])[keep]
        indices[diagonal] = rows
        data[diagonal] = 1.0
        return csr_matrix((data, indices, indptr), shape=(len(rows), L))

    def weights_at(self, pi1: np.ndarray, states: np.ndarray) -> np.ndarray:
        """(k, 5): ``weights``' rows at the joint states ``states`` (k,): the same numbers
        where pi1 is deterministic there, else one product a row."""
        p = pi1[states]
        a = p.argmax(axis=1)
        if np.all(p[np.arange(len(p)), a] == 1.0):  # 1 x and 0 x the rest: exact
            return self.slots1[states // self.n, a]
        return np.matmul(p[:, None, :], self.slots1[states // self.n])[:, 0]

    def backup_rows(self, q2: np.ndarray, v: np.ndarray, rows: np.ndarray | None,
                    blocks: csr_matrix) -> np.ndarray:
        """(k, 5): expect_live(q2, v, blocks)'s rows ``rows`` (k,) (None: all), computed
        alike."""
        if rows is None:
            return self.expect_live(q2, v, blocks)
        B = N_ACTIONS * N_ACTIONS
        sub = csr_matrix((blocks.data.reshape(-1, B)[rows].ravel(),
                          blocks.indices.reshape(-1, B)[rows].ravel(),
                          np.arange(0, B * len(rows) + 1, N_ACTIONS, dtype=blocks.indptr.dtype)),
                         shape=(N_ACTIONS * len(rows), blocks.shape[1]))
        u = (sub @ v).reshape(len(rows), N_ACTIONS)
        return np.matmul(self._live_moves[1][rows], u[:, :, None])[:, :, 0]

    @cached_property
    def live_predecessors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Who leads into each live state under any move: (indptr (L+1,), states (E,)
        int32, slots (E,) int8): entries indptr[j]:indptr[j+1] are the (live state i,
        robot1 slot c1) from which a robot2 slot leads to live state j, once a slot."""
        L = len(self.live)
        flat = self._live_columns.reshape(-1)
        at = np.flatnonzero(flat >= 0)
        j = flat[at]
        order = np.argsort(j, kind="stable")
        at = at[order]
        B = N_ACTIONS * N_ACTIONS
        indptr = np.zeros(L + 1, dtype=np.int64)
        np.cumsum(np.bincount(j, minlength=L), out=indptr[1:])
        return (indptr, (at // B).astype(np.int32),
                ((at % B) // N_ACTIONS).astype(np.int8))

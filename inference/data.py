"""Observed transitions of robot2, compressed for the likelihoods.

Robot1 sees only robot2's cells.  Every observed step s -> s' is summarised by the
features at s, the probability of s' under each hidden action, and the nominal
action label the thesis's ``outcome`` likelihood uses.  Identical steps are merged
with a count, so a 50,000-step data set becomes a few hundred rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from proactive.sim.motion import Floor


@dataclass(frozen=True)
class Transitions:
    """Unique observed steps p = 1..P.

    state: (P,) index of the state at which robot2 acted (row of the feature array);
    F: (P, 5, K) features at that state; T: (P, 5) probability of the observed
    outcome under each hidden action; label: (P,) nominal action (thesis §2.3.1);
    count: (P,) how often the step was seen; n_trajectories: |D|.
    """

    state: np.ndarray
    F: np.ndarray
    T: np.ndarray
    label: np.ndarray
    count: np.ndarray
    n_trajectories: int

    @property
    def n_steps(self) -> int:
        return int(self.count.sum())

    def outcome_constant(self) -> float:
        """sum log T(s'|s, o): the theta-free term of Eq. 2.9 (used by Eq. 4.4)."""
        t = self.T[np.arange(len(self.label)), self.label]
        return float((self.count * np.log(t)).sum())


def _compress(floor: Floor, F: np.ndarray, state: np.ndarray, c: np.ndarray, c2: np.ndarray,
              where: np.ndarray, n_trajectories: int) -> Transitions:
    """Merge identical steps (state, c -> c2) of robot2 into counted rows.

    state, c, c2: (D, T) arrays (feature row, robot2's cell before and after);
    where: (D, T) bool, the steps to use.  Raises ValueError naming the first step
    that no action can produce.
    """
    S = F.shape[0]
    key = (state * floor.n + c2)[where]
    pairs, count = np.unique(key, return_counts=True)
    ps, ps2 = pairs // floor.n, pairs % floor.n
    pc = (np.zeros(S, dtype=np.int64))
    pc[state[where]] = c[where]  # robot2's cell at each feature row
    pc = pc[ps]
    succ, prob = floor.successors
    T = (prob[pc] * (succ[pc] == ps2[:, None, None])).sum(axis=-1)  # (P, 5)
    impossible = T.sum(axis=1) == 0
    if impossible.any():
        bad = pairs[impossible][0]
        d, t = np.argwhere(where & (state * floor.n + c2 == bad))[0]
        raise ValueError(f"trajectory {d} step {t}: robot2's cell {c[d, t]} -> {c2[d, t]} "
                         "is not a possible move")
    label = floor.nominal_action(pc, ps2)
    return Transitions(ps, F[ps], T, label, count.astype(float), n_trajectories)


def single_transitions(floor: Floor, F: np.ndarray, states: np.ndarray) -> Transitions:
    """Transitions of one robot from trajectories ``states`` (D, T+1) of cells."""
    states = np.asarray(states, dtype=np.int64)
    c, c2 = states[:, :-1], states[:, 1:]
    return _compress(floor, F, c, c, c2, np.ones(c.shape, dtype=bool), states.shape[0])


def joint_transitions(floor2: Floor, F: np.ndarray, states: np.ndarray,
                      collision_step: np.ndarray | None = None) -> Transitions:
    """Robot2's transitions from joint trajectories ``states`` (D, T+1, 2) of cells
    (robot1, robot2); F (n*n, 5, K) over joint states.  Steps after a collision
    (``collision_step`` (D,), -1 for none) are dropped; robot2's move in the
    colliding step itself was observed and is kept."""
    states = np.asarray(states, dtype=np.int64)
    n = floor2.n
    s1, s2 = states[:, :-1, 0], states[:, :-1, 1]
    T = s1.shape[1]
    where = np.ones(s1.shape, dtype=bool)
    if collision_step is not None:
        cs = np.where(np.asarray(collision_step) < 0, T, collision_step)
        where = np.arange(T)[None, :] <= cs[:, None]
    return _compress(floor2, F, s1 * n + s2, s2, states[:, 1:, 1], where, states.shape[0])

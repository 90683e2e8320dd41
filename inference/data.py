"""Observed transitions of robot2, compressed for the likelihoods.

Robot1 sees only robot2's cells.  Every observed step s -> s' is summarised by the
features at s, the probability of s' under each hidden action, and the nominal
action label the thesis's ``outcome`` likelihood uses.  Identical steps are merged
with a count, so a 50,000-step data set becomes a few hundred rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.motion import Floor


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


def single_transitions(floor: Floor, F: np.ndarray, states: np.ndarray) -> Transitions:
    """Transitions of one robot from trajectories ``states`` (D, T+1) of cells.

    Raises ValueError naming the first step that no action can produce.
    """
    states = np.asarray(states, dtype=np.int64)
    s, s2 = states[:, :-1].ravel(), states[:, 1:].ravel()
    pairs, count = np.unique(s * floor.n + s2, return_counts=True)
    ps, ps2 = pairs // floor.n, pairs % floor.n
    succ, prob = floor.successors
    T = (prob[ps] * (succ[ps] == ps2[:, None, None])).sum(axis=-1)  # (P, 5)
    impossible = T.sum(axis=1) == 0
    if impossible.any():
        bad = pairs[impossible][0]
        d, t = np.argwhere((s * floor.n + s2).reshape(states.shape[0], -1) == bad)[0]
        raise ValueError(f"trajectory {d} step {t}: cell {bad // floor.n} -> {bad % floor.n} "
                         "is not a possible move")
    label = floor.nominal_action(ps, ps2)
    return Transitions(ps, F[ps], T, label, count.astype(float), states.shape[0])

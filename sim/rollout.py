"""The discrete backend: sample trajectories of one robot from a policy and T."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from proactive.sim.motion import Floor


def sample_categorical(p: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One draw per row of p (..., k) -> indices (...,), by inverse CDF."""
    c = np.cumsum(p, axis=-1)
    u = rng.random(p.shape[:-1] + (1,)) * c[..., -1:]
    return np.minimum((u >= c).sum(axis=-1), p.shape[-1] - 1)


def policy_rows(pi: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The action distributions (D, 5) at states s (D,) of one policy pi (S, 5) shared by
    all trajectories, or of one policy per trajectory pi (D, S, 5)."""
    pi = np.asarray(pi)
    return pi[s] if pi.ndim == 2 else pi[np.arange(len(s)), s]


@dataclass(frozen=True)
class SwitchingPolicy:
    """A policy with one bit of memory: follow ``first`` until a step has been taken from
    a state where ``trigger`` holds, then ``after`` for the rest of the trajectory (a
    probe that looks once and goes back to the task).

    first, after: (S, 5), or one per trajectory (D, S, 5); trigger: (S,) bool.
    """

    first: np.ndarray
    after: np.ndarray
    trigger: np.ndarray


def policy_stepper(pi: np.ndarray | SwitchingPolicy) -> Callable[[np.ndarray], np.ndarray]:
    """rows(s): the action distributions (D, 5) at the current states s (D,) of all D
    trajectories, called once per step of a rollout; a SwitchingPolicy's rows follow
    each trajectory's own switch."""
    if not isinstance(pi, SwitchingPolicy):
        pi = np.asarray(pi)
        return lambda s: policy_rows(pi, s)
    done = None  # (D,) which trajectories have switched

    def rows(s: np.ndarray) -> np.ndarray:
        nonlocal done
        if done is None:
            done = np.zeros(len(s), dtype=bool)
        out = np.where(done[:, None], policy_rows(pi.after, s), policy_rows(pi.first, s))
        done = done | pi.trigger[s]
        return out
    return rows


@dataclass
class SingleRollout:
    """Trajectories of robot2 alone."""

    states: np.ndarray
    """(D, T+1) cells."""
    actions: np.ndarray | None
    """(D, T) robot2's hidden actions (never shown to the estimator); None for given data."""
    poses: np.ndarray | None = None
    """(D, frames, 3) x, y, yaw at the physics backend's frame rate; None elsewhere."""


def rollout(floor: Floor, pi: np.ndarray, starts: np.ndarray, length: int,
            rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Roll out ``len(starts)`` trajectories of ``length`` steps.

    pi: (n, 5) policy; starts: (D,) cells.  Returns states (D, length+1) and the
    hidden actions (D, length) that were taken.
    """
    succ, prob = floor.successors
    D = len(starts)
    states = np.empty((D, length + 1), dtype=np.int64)
    actions = np.empty((D, length), dtype=np.int64)
    states[:, 0] = starts
    for t in range(length):
        s = states[:, t]
        a = sample_categorical(pi[s], rng)
        k = sample_categorical(prob[s, a], rng)
        actions[:, t] = a
        states[:, t + 1] = succ[s, a, k]
    return states, actions


def sample_starts(dist: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` start cells drawn from a distribution over cells (n,): the draws of
    sample_categorical on ``count`` copies of ``dist``, without its (count, n) arrays."""
    c = np.cumsum(dist)
    u = rng.random(count) * c[-1]
    return np.minimum(np.searchsorted(c, u, side="right"), len(dist) - 1)

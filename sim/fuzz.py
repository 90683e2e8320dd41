"""Random-action episodes on a physics floor, and what the abstraction made of each move.

``fuzz`` rolls out two robots with ``rollout_joint`` (the loop's own path) under random
joint-state policies in three modes: ``uniform`` (every action alike), ``walls`` (moves
into a wall or shelf, or along one so that a slip shoves into it) and ``each other``
(each robot heads for the other, so they push into each other).  Each mode mixes in
uniform actions with probability ``UNIFORM_SHARE``.  ``fuzz_floors`` are the floors it
runs on: slips 0, 0.2 and 0.4, shelves with a hazard, one-cell corridors, friction
patches, a slope, and cells of 1 m.

Every simulated move is checked against the abstraction's contract: each robot ends on
a slot of its move (sim.abstraction.move_slots), a sunk robot stays in its sink, and a
numerical failure was reset and counted, never raised.  The tests (tests/sim/test_fuzz.py)
and bench/fuzz.py read the returned :class:`FuzzReport`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from proactive.sim.abstraction import PhysicsBlowUp, move_slots
from proactive.sim.calibration import categorise
from proactive.sim.grid import EAST, LEFT, N_ACTIONS, NORTH, RIGHT, SOUTH, STAY, WEST, Grid
from proactive.sim.motion import Floor
from proactive.sim.settings import Patch

__all__ = ["MODES", "UNIFORM_SHARE", "FuzzReport", "fuzz", "fuzz_floors", "mode_policies"]

MODES = ("uniform", "walls", "each other")
"""The random policies episodes follow (see the module doc)."""
UNIFORM_SHARE = 0.25
"""Probability of a uniformly random action in the walls and each-other modes."""


@dataclass
class FuzzReport:
    """What the random episodes did; robot moves count each robot of a joint move."""

    joint_moves: int = 0
    """Joint moves simulated (a trajectory stops at its collision)."""
    raised: int = 0
    """Joint moves lost to an exception from the physics (a rollout call's whole batch)."""
    faults: int = 0
    """Simulated joint moves that failed numerically and were reset (MoveCounts.faults)."""
    off_centre: int = 0
    """Robot moves that ended more than CENTRE_TOLERANCE cell from their cell's centre."""
    folded: int = 0
    """Robot moves that ended outside their slots and were read as the nearest slot."""
    off_slot: int = 0
    """Robot moves read as a cell that is not a slot of the move (the contract: 0)."""
    collisions: int = 0
    """Trajectories that ended in a collision."""
    outcomes: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(4, dtype=np.int64))
    """(4,) robot moves (not Stay, not sunk, not colliding) by outcome: intended, left,
    right, stay."""

    @property
    def aborts(self) -> int:
        """Joint moves that no cell could explain: raised or reset."""
        return self.raised + self.faults

    def __add__(self, other: FuzzReport) -> FuzzReport:
        return FuzzReport(*(a + b for a, b in zip(dataclasses.astuple(self),
                                                   dataclasses.astuple(other), strict=True)))


def fuzz_floors() -> dict[str, Floor]:
    """The floors the fuzzing runs on, by name (0.5 m cells unless the name says 1 m)."""
    g4, g5 = Grid(4, 4, 0.5), Grid(5, 5, 0.5)
    oil = (Patch(cells=(5, 6), friction=0.05, label="oil"),
           Patch(cells=(9, 14), friction=0.3, label="wet"))
    return {
        "open, slip 0": Floor(g4, slip=0.0),
        "open, slip 0.2": Floor(g4, slip=0.2),
        "open, slip 0.4": Floor(g4, slip=0.4),
        # 0 1 2 3 4 / 5 [6] 7 [8] 9 / 10 11 (12) 13 14 / 15 [16] 17 [18] 19 / 20 .. 24
        "shelves, hazard": Floor(g5, obstacles=(12,), shelves=(6, 8, 16, 18), slip=0.2),
        # rows 1 and 3 are shelves but for one cell each: corridors one cell wide
        "corridors": Floor(g5, shelves=(5, 6, 7, 8, 16, 17, 18, 19), slip=0.4),
        "patches": Floor(g4, slip=0.2, patches=oil),
        "slope": Floor(g4, slip=0.2, slope=(0.15, -0.1)),
        "open 1 m, slip 0.2": Floor(Grid(4, 4, 1.0), slip=0.2),
    }


def _toward(floor: Floor, frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """(..., 5) weights of the moves from cells ``frm`` that close the distance to ``to``."""
    r1, c1 = floor.grid.to_rc(frm)
    r2, c2 = floor.grid.to_rc(to)
    w = np.zeros(np.shape(frm) + (N_ACTIONS,))
    w[..., NORTH], w[..., SOUTH] = r2 < r1, r2 > r1
    w[..., EAST], w[..., WEST] = c2 > c1, c2 < c1
    return w


def _wall_moves(floor: Floor) -> np.ndarray:
    """(n, 5) weights per cell of the moves into a wall or shelf or along one (a slip
    then shoves into it); a cell with none heads for the nearest border."""
    nb, cells = floor.neighbours, np.arange(floor.n)
    moves = np.arange(1, N_ACTIONS)
    blocked = nb[:, moves] == cells[:, None]
    beside = (nb[:, LEFT[moves]] == cells[:, None]) | (nb[:, RIGHT[moves]] == cells[:, None])
    w = np.zeros((floor.n, N_ACTIONS))
    w[:, moves] = blocked | beside
    r, c = floor.grid.to_rc(cells)
    gaps = np.stack([r, floor.grid.rows - 1 - r, floor.grid.cols - 1 - c, c], axis=1)
    none = w.sum(axis=1) == 0
    w[none, 1:] = gaps[none] == gaps[none].min(axis=1, keepdims=True)
    return w


def mode_policies(floor: Floor, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """Robot1's (n*n + 1, 5) and robot2's (n*n, 5) policies over joint states for a mode."""
    n = floor.n
    s1, s2 = np.divmod(np.arange(n * n), n)
    if mode == "uniform":
        w1 = w2 = np.ones((n * n, N_ACTIONS))
    elif mode == "walls":
        w1, w2 = _wall_moves(floor)[s1], _wall_moves(floor)[s2]
    elif mode == "each other":
        w1, w2 = _toward(floor, s1, s2), _toward(floor, s2, s1)
        w1[w1.sum(axis=1) == 0, STAY] = 1.0  # the same cell: a collision state anyway
        w2[w2.sum(axis=1) == 0, STAY] = 1.0
    else:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")

    def mix(w: np.ndarray) -> np.ndarray:
        return (1 - UNIFORM_SHARE) * w / w.sum(axis=1, keepdims=True) + UNIFORM_SHARE / N_ACTIONS

    pi1 = np.vstack([mix(w1), np.full((1, N_ACTIONS), 1.0 / N_ACTIONS)])
    return pi1, mix(w2)


def _starts(floor: Floor, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 2) distinct start cells that are not shelves, uniform."""
    free = np.flatnonzero(~floor.shelf)
    first = rng.integers(0, len(free), count)
    second = (first + rng.integers(1, len(free), count)) % len(free)
    return np.stack([free[first], free[second]], axis=1)


def _check(floor: Floor, states: np.ndarray, a1: np.ndarray, a2: np.ndarray,
           alive: np.ndarray, hit: np.ndarray, report: FuzzReport) -> None:
    """Add the simulated moves' outcomes of a rollout to ``report``; alive (D, T) marks
    the moves that were simulated, hit (D,) the step of each trajectory's collision."""
    before, after = states[:, :-1][alive], states[:, 1:][alive]  # (m, 2)
    acts = np.stack([a1, a2], axis=-1)[alive]
    collided = (np.arange(alive.shape[1])[None, :] == hit[:, None])[alive]
    sunk = floor.sink[before]
    ok = (move_slots(floor, before, acts) == after[..., None]).any(axis=-1)
    report.off_slot += int((~ok & ~sunk).sum() + (sunk & (after != before)).sum())
    moving = ~sunk & (acts != STAY) & ~collided[:, None]
    cat = categorise(floor, before[moving], acts[moving], after[moving])
    report.outcomes += np.bincount(cat, minlength=5)[:4]


def fuzz(pf, joint_moves: int, rng: np.random.Generator, *, length: int = 12,
         trajectories: int = 24, modes: tuple[str, ...] = MODES) -> FuzzReport:
    """Random episodes on the two-robot physics floor ``pf`` until at least
    ``joint_moves`` joint moves are simulated, the modes taking turns batch by batch."""
    floor = pf.floor
    report = FuzzReport()
    policies = [mode_policies(floor, m) for m in modes]
    counts0 = dataclasses.asdict(pf.counts)
    k = 0
    while report.joint_moves + report.raised < joint_moves:
        pi1, pi2 = policies[k % len(policies)]
        k += 1
        starts = _starts(floor, trajectories, rng)
        try:
            out = pf.rollout_joint(pi1, pi2, starts, length, rng, poses=False)
        except PhysicsBlowUp:
            report.raised += trajectories * length
            continue
        hit = out.collision_step
        alive = np.arange(length)[None, :] <= np.where(hit < 0, length, hit)[:, None]
        report.joint_moves += int(alive.sum())
        report.collisions += int((hit >= 0).sum())
        _check(floor, out.states, out.actions1, out.actions2, alive, hit, report)
    diff = {k: v - counts0[k] for k, v in dataclasses.asdict(pf.counts).items()}
    report.faults, report.off_centre, report.folded = (diff["faults"], diff["off_centre"],
                                                       diff["folded"])
    return report

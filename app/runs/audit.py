"""The defaults audit: floors written with only floor, robot2 and robot1 keys, open or
shelved, on which robot1's default plan must do what the oracle does.

``audit_floor`` builds the scenario a user would write for an N x N floor: robot2 heads
for the north-east corner and stays, robot1 goes from its default start (the south-east
corner) to the north-west one (2 (N - 1) moves on an open floor); ``shelved`` adds racks
of shelves in every other column but the outer ones, with cross-aisles at the top and
bottom.  ``audit`` plans on it with the defaults and against the
oracle (value iteration against robot2's true policy) and reports both.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np


def audit_floor(N: int, shelved: bool = False, slip: float | None = None) -> dict:
    """The scenario document (a dict, as a TOML file parses) of the audit's N x N floor."""
    floor: dict = {"rows": N, "cols": N}
    if shelved and N >= 5:
        floor["shelves"] = [r * N + c for c in range(2, N - 2, 2) for r in range(1, N - 1)]
    if slip is not None:
        floor["slip"] = slip
    return {"floor": floor, "robot2": {"goal": N - 1, "start": N - 1},
            "robot1": {"goal": 0}}


@dataclass(frozen=True)
class Audit:
    """One floor's audit: its joint states, the default plan's value and goal reach within
    ``steps`` on the true model, the oracle's, and the seconds the plan took."""

    states: int
    value: float
    oracle_value: float
    goal_reach: float
    oracle_goal_reach: float
    steps: int
    seconds: float

    @property
    def value_gap(self) -> float:
        """1 - value / oracle value (0: as good as the oracle)."""
        return 1.0 - self.value / self.oracle_value


def audit(doc: dict) -> Audit:
    """Plan on the scenario ``doc`` with its defaults against robot2's true policy and
    compare with the oracle, within twice robot1's fewest moves to its goal."""
    from proactive.config import scenario_from_dict
    from proactive.planner.evaluation import task_oracle
    from proactive.planner.multi import plan
    from proactive.runs.assemble import multi_world

    sc = scenario_from_dict(doc, "<audit>")
    world = multi_world(sc)
    oracle = task_oracle(world, sc.robot1)
    t0 = time.perf_counter()
    pi1, _, _ = plan(world, world.pi2, sc.robot1)
    seconds = time.perf_counter() - t0
    d = world.floor.geodesic[sc.robot1.start, sc.robot1.goal]
    steps = int(2 * d) if np.isfinite(d) else sc.loop.length
    return Audit(world.joint.S, oracle.value_of(pi1), oracle.value, oracle.goal_reach(pi1, steps),
                 oracle.goal_reach(oracle.pi, steps), steps, seconds)

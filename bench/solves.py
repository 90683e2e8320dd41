"""Policy-evaluation benchmark: voi's exact solves of (I - gamma P_pi) V = R_pi by sparse LU
(natural order) against BiCGSTAB, on each scenario's joint floor, in this run.

    python bench/solves.py [scenario ...] [--repeats 20]

The system is the oracle's plan against robot2's true policy (JointKernel.system); the
table gives the least time of ``repeats`` solves by each, their ratio, the BiCGSTAB
solution's largest difference from the LU's, and which one voi uses there
(planner.hypotheses.LU_MAX_STATES).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.sparse.linalg import splu

import proactive
from proactive.planner import hypotheses
from proactive.planner.evaluation import task_oracle
from proactive.runs.assemble import multi_world

SCENARIOS = ["ch4-multi", "corridor-bay", "corridor-bay-slip", "aisle-bay", "narrow-crossing",
             "blocked-corridor", "chaser", "fire-doors", "warehouse"]


def least(solve, M, b: np.ndarray, repeats: int) -> tuple[float, np.ndarray]:
    """The least time of ``repeats`` calls solve(M, b), and the solution."""
    best, x = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        x = solve(M, b)
        best = min(best, time.perf_counter() - t0)
    return best, x


def lu(M, b: np.ndarray) -> np.ndarray:
    return splu(M, permc_spec="NATURAL").solve(b)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=SCENARIOS)
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args(argv)
    print("| scenario | joint states | slip | LU ms | BiCGSTAB ms | BiCGSTAB / LU | "
          "largest difference | voi uses |")
    print("|---|---|---|---|---|---|---|---|")
    for name in args.scenarios:
        sc = proactive.load_scenario(name)
        world = multi_world(sc)
        oracle = task_oracle(world, sc.robot1)
        jk = world.joint.kernel
        M = jk.system(world.joint.robot2_slots(world.pi2), oracle.pi, sc.robot1.gamma)
        b = (oracle.pi * world.R).sum(axis=1)
        t_lu, x_lu = least(lu, M, b, args.repeats)
        saved = hypotheses.LU_MAX_STATES
        hypotheses.LU_MAX_STATES = 0  # the iterative path, whatever the size
        try:
            t_it, x_it = least(hypotheses.solve_system, M, b, args.repeats)
        finally:
            hypotheses.LU_MAX_STATES = saved
        uses = "LU" if jk.S <= saved else "BiCGSTAB"
        print(f"| {name} | {jk.S} | {sc.floor.slip} | {1e3 * t_lu:.2f} | {1e3 * t_it:.2f} | "
              f"{t_it / t_lu:.2f}x | {np.abs(x_it - x_lu).max():.1e} | {uses} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

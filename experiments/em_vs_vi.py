"""ch3-plan: EM's plan approaches VI's as Z and H grow (thesis §3.3, Figs 3.4–3.5).

Prints, for robot1's plan against the true robot2, the value of the EM policy (exact
policy evaluation under the task reward) averaged over the uniform joint starts and
at the thesis's joint state (robot1 13, robot2 12), against VI's, with run times.

    python experiments/em_vs_vi.py [--scenario scenarios/ch3-plan.toml]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from proactive.config import load_scenario  # noqa: E402
from proactive.planner.em import em_plan  # noqa: E402
from proactive.planner.vi import sparse_value_iteration  # noqa: E402
from proactive.runs.assemble import multi_world  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "ch3-plan.toml"))
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario)
    w = multi_world(sc)
    P = w.joint.transitions(w.pi2)
    start = np.append(w.starts, 0.0)
    s = int(w.joint.index(13, 12))
    t0 = time.perf_counter()
    V, _, pi_vi, sweeps = sparse_value_iteration(P, w.R, sc.robot1.gamma)
    t_vi = time.perf_counter() - t0
    print("| planner | Z | H | value, mean over starts | value at (13, 12) | "
          "agrees with VI's action (share of states) | seconds |")
    print("|---|---|---|---|---|---|---|")
    print(f"| VI | — | — | {start @ V:.4f} | {V[s]:.4f} | 1.000 | {t_vi:.3f} ({sweeps} sweeps) |")
    occ = np.append(w.joint.occupiable, False)
    for Z, H, tol in ((10, 5, 0), (30, 10, 0), (100, 15, 0), (100, 15, 1e-3), (300, 40, 0)):
        t0 = time.perf_counter()
        res = em_plan(P, w.R, sc.robot1.gamma, horizon=H, iterations=Z, start=start,
                      tolerance=tol)
        dt = time.perf_counter() - t0
        agree = (res.pi.argmax(axis=1) == pi_vi.argmax(axis=1))[occ].mean()
        z = f"{res.iterations} of {Z} (tolerance {tol:g})" if tol else f"{Z}"
        print(f"| EM | {z} | {H} | {start @ res.V:.4f} | {res.V[s]:.4f} | {agree:.3f} | "
              f"{dt:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

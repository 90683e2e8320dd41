"""What limits the bonus on ch4-multi: where the residual error of robot2's policy sits.

For passive and active (variance bonus) runs of ch4-multi (VI planner), prints how
many of robot2's cells it ever visits in the 30 batches, and what share of the final
L1 error lies on robot2 cells it never visited and on joint states never observed.

    python experiments/limits.py [--trials 10]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from proactive.config import load_scenario  # noqa: E402
from proactive.runs.assemble import run_scenario  # noqa: E402
from proactive.runs.sweep import arm_scenario, trial_seeds  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    args = ap.parse_args(argv)
    base = load_scenario(ROOT / "scenarios" / "ch4-multi.toml",
                         ['robot1.planner="vi"', 'loop.bonus="variance"'])
    n = base.floor.n
    print("| arm | trials | robot2 cells visited (of 25) | error share on never-visited robot2 "
          "cells | error share on never-observed joint states |")
    print("|---|---|---|---|---|")
    for arm in ("passive", "active"):
        cells, share_cell, share_joint = [], [], []
        for seed in trial_seeds(base.seed, args.trials):
            out = run_scenario(arm_scenario(base, seed, arm), algorithm="multi")
            w = out.world
            err = (np.abs(w.pi2 - out.pi_hat).sum(axis=1) * w.scored).reshape(n, n)
            seen2 = np.zeros(n, bool)
            seen2[np.unique(out.states[:, :-1, 1])] = True
            seen = np.zeros((n, n), bool)
            seen[out.states[:, :-1, 0], out.states[:, :-1, 1]] = True
            cells.append(seen2.sum())
            share_cell.append(err[:, ~seen2].sum() / err.sum())
            share_joint.append(err[~seen].sum() / err.sum())
        print(f"| {arm} | {args.trials} | {np.mean(cells):.1f} | {np.mean(share_cell):.2f} | "
              f"{np.mean(share_joint):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Oracle-vs-passive value gap of two-robot scenarios: how far below the oracle (VI
against robot2's true policy) the passive arm's executed plans are, averaged over its
batches and a few seeds.

    python experiments/gaps.py [SCENARIO ...] [--seeds 3]
"""

from __future__ import annotations

import argparse

import numpy as np

import proactive
from proactive.runs.assemble import run_scenario
from proactive.runs.sweep import trial_seeds

DEFAULT = ["warehouse", "narrow-crossing", "chaser", "blocked-corridor", "corridor-bay",
           "corridor-bay-slip", "aisle-bay", "fire-doors", "corridor-parked",
           "corridor-parked-slip", "ch4-multi", "ch4-stuck"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenarios", nargs="*", default=DEFAULT)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    print("| scenario | oracle value | passive value (mean over batches) | gap |")
    print("|---|---|---|---|")
    for name in args.scenarios:
        values, oracle = [], None
        for seed in trial_seeds(0, args.seeds):
            sc = proactive.load_scenario(name, seed=seed, overrides={"loop.active": False})
            out = run_scenario(sc, algorithm="multi")
            values.append([b["value"] for b in out.batches])
            oracle = out.batches[0]["oracle_value"]
        v = float(np.mean(values))
        print(f"| {name} | {oracle:.3f} | {v:.3f} | {1 - v / oracle:.1%} |", flush=True)


if __name__ == "__main__":
    main()

"""The regret and goal targets of issue 11 side by side, per arm of each sweep folder.

    python experiments/tradeoff.py runs/experiments/regret-goalfloor-corridor-bay-slip ...

For each arm: cumulative regret over the batches (mean ± 95% band), × passive and the
excess over passive as a % of the summed oracle value (trial by trial against the passive
arm of the same folder), the regret at batch 5 as a % of the oracle value, the trials whose
cumulative regret is above 20, batch 1's mean probes and mean exact goal probability, the
lowest exact goal probability of any (trial, batch) and how many pairs are below 0.6.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np


def band(x: np.ndarray) -> float:
    return 1.96 * float(np.std(x, ddof=1)) / np.sqrt(len(x)) if len(x) > 1 else 0.0


def rows(doc: dict) -> list[str]:
    by_arm: dict[str, dict[int, dict]] = {}
    for e in doc["entries"]:
        by_arm.setdefault(e["arm"], {})[e["seed"]] = e["summary"]
    passive = by_arm.get("passive")
    out = []
    for arm, runs in by_arm.items():
        seeds = sorted(runs)
        s = [runs[k] for k in seeds]
        cum = np.array([r["cumulative_regret"] for r in s])
        oracle = np.mean([sum(b["oracle_value"] for b in r["batches"]) for r in s])
        b5 = np.array([r["batches"][4]["regret"] / r["batches"][4]["oracle_value"] for r in s])
        gp = np.array([[b["goal_probability"] for b in r["batches"]] for r in s])
        probes = np.array([r["batches"][0]["probes"] or 0 for r in s])
        line = f"{arm}: cumulative {cum.mean():.3f} ± {band(cum):.3f}"
        if passive and all(k in passive for k in seeds):
            p = np.array([passive[k]["cumulative_regret"] for k in seeds])
            excess = 100 * (cum - p) / oracle
            line += (f", x passive {cum.mean() / p.mean():.3f}, excess "
                     f"{excess.mean():+.2f}% ± {band(excess):.2f}")
        line += (f", batch 5 {100 * b5.mean():.2f}% ± {100 * band(b5):.2f}, above 20: "
                 f"{int((cum > 20).sum())}, batch 1: {probes.mean():.2f} probes, goal "
                 f"{gp[:, 0].mean():.2f}; lowest {gp.min():.3f}, below 0.6: "
                 f"{int((gp < 0.6).sum())}")
        out.append(line)
    return out


def main(argv: list[str]) -> int:
    for folder in argv:
        doc = json.loads((Path(folder) / "sweep.json").read_text())
        print(Path(folder).name)
        for line in rows(doc):
            print("  " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

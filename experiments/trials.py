"""How much of a difference between two designs on generated floors is the run's seed.

    python experiments/trials.py FILE [FILE ...] [--set K=V ...] [--versus K=V ...]
        [--trial '' --trial seed=1 --trial seed=2] [--groups experiments/dev-subset.json]

Each ``--trial`` is an override appended last to the keys of experiments/generated.py's
files ('' for the floor's own seed; ``--set seed=1`` for another trial of the same floors;
both arms of a trial share it).  For each trial: floor_stats' numbers of the design
(``--set``), and their spread over the trials; then, floor by floor, each arm's summed
regret (% of the summed oracle value) averaged over the trials, and with ``--versus``
(a second design's overrides, trials appended the same way) the paired difference of each
arm's trial mean, design minus versus, with a bootstrap 95% band over floors: over every
floor, and over each group of ``--groups`` ({"name": [seeds]}, as the development subset's
floors trapped and not when screened).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from floor_stats import bootstrap, pairs, summarize

SHOWN = ("trapped", "median", "pooled", "excess_mean%", "excess_worst_decile%",
         "goal_drop>0.1")


def key_sets(sets: list[str], trial: str) -> str:
    return " ".join(x for x in [*sets, trial] if x)


def regrets(doc: dict, sets: list[str], trials: list[str]) -> dict[int, np.ndarray]:
    """{floor seed: (arm: passive, voi) summed regret % of the summed oracle value, the
    mean over the trials} for the floors every trial has."""
    return per_floor(doc, sets, trials, lambda r: 100 * np.sum(r["regret"]) / (
        r["oracle"] * len(r["regret"])))


def least_goals(doc: dict, sets: list[str], trials: list[str]) -> dict[int, np.ndarray]:
    """{floor seed: (arm: passive, voi) least batch goal probability, the mean over the
    trials} for the floors every trial has."""
    return per_floor(doc, sets, trials, lambda r: min(r["goal"]))


def per_floor(doc: dict, sets: list[str], trials: list[str], of) -> dict[int, np.ndarray]:
    per: dict[int, list] = {}
    for t in trials:
        for d in pairs(doc, "voi", key_sets(sets, t)):
            per.setdefault(d["seed"], []).append([of(d["p"]), of(d["a"])])
    return {s: np.mean(v, axis=0) for s, v in per.items() if len(v) == len(trials)}


def value(res: dict, k: str) -> float:
    v = res.get(k, float("nan"))
    return float(v[0] if isinstance(v, tuple) else v)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--versus", action="append", default=None)
    ap.add_argument("--trial", action="append", default=None)
    ap.add_argument("--groups", default=None)
    a = ap.parse_args(argv)
    doc: dict = {}
    for f in a.files:
        doc.update(json.loads(open(f).read()))
    trials = a.trial or [""]
    rows = {t: summarize(pairs(doc, "voi", key_sets(a.set, t))) for t in trials}
    print("trial       " + " ".join(f"{k:>20s}" for k in SHOWN))
    for t, res in rows.items():
        print(f"{t or '(own)':11s} " + " ".join(f"{value(res, k):20.2f}" for k in SHOWN))
    spread = [np.ptp([value(r, k) for r in rows.values()]) for k in SHOWN]
    print("spread      " + " ".join(f"{s:20.2f}" for s in spread))
    mine = regrets(doc, a.set, trials)
    print(f"{len(mine)} floors, trial means: passive {np.mean([v[0] for v in mine.values()]):.2f}%"
          f", voi {np.mean([v[1] for v in mine.values()]):.2f}% of the summed oracle value")
    if a.versus is None:
        return
    other = regrets(doc, a.versus, trials)
    both = sorted(set(mine) & set(other))
    groups = {"every floor": both}
    if a.groups:
        groups |= {g: [s for s in v if s in both]
                   for g, v in json.loads(open(a.groups).read()).items()}
    paired(groups, mine, other, "%", "points")
    print("least batch goal probability:")
    paired(groups, least_goals(doc, a.set, trials), least_goals(doc, a.versus, trials), "", "")


def paired(groups: dict[str, list[int]], mine: dict, other: dict, unit: str, diff: str
           ) -> None:
    """Each group's and arm's mean of mine and other, and their paired difference with a
    bootstrap 95% band over the group's floors."""
    for name, seeds in groups.items():
        for i, arm in enumerate(("passive", "voi")):
            d = np.array([mine[s][i] - other[s][i] for s in seeds])
            lo, hi = bootstrap(d, np.mean)
            print(f"{name:12s} {arm:8s} {np.mean([mine[s][i] for s in seeds]):6.2f}{unit} "
                  f"against {np.mean([other[s][i] for s in seeds]):6.2f}{unit}, paired over "
                  f"{len(seeds)} floors {d.mean():+.2f} [{lo:+.2f}, {hi:+.2f}] {diff}".rstrip())

if __name__ == "__main__":
    main()

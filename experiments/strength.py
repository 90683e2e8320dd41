"""Robot1's regret against how strongly robot2 reacts to it, on the generated test floors:
the default design and version 0.2.0's (experiments/old_default.py), one point a floor.

    python experiments/strength.py runs/generated/test.json runs/generated/old.json \\
        --out docs/img/regret-strength.png

y: the active arm's summed regret over the 30 batches as a % of the summed oracle value;
x: the true reaction strength in logits (floors where robot2 ignores robot1 at the left);
lines: the mean in bins of strength.  Flat is what a prior that allows any strength
gives; a rise with strength is a trap the prior does not let robot1 look into.  Prints
each arm's regret, the mean over floors with bootstrap bands, over all floors and over
those with a reaction of 10 logits or more.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def points(doc: dict, arm: str = "voi") -> tuple[np.ndarray, np.ndarray]:
    x, y = [], []
    for k, r in doc.items():
        seed, a, _ = k.split("|", 2)
        if a != arm:
            continue
        x.append(r["strength"])
        y.append(100 * sum(r["regret"]) / (r["oracle"] * len(r["regret"])))
    return np.array(x), np.array(y)


def regret_table(doc: dict) -> None:
    """Each arm's summed regret as a % of the summed oracle value, the mean over floors
    with its bootstrap band, over all floors and over those reacting with 10 logits or
    more."""
    from floor_stats import bootstrap

    for arm in ("voi", "passive"):
        x, y = points(doc, arm)
        for label, sel in (("all floors", np.ones(len(x), bool)), (">= 10 logits", x >= 10)):
            lo, hi = bootstrap(y[sel], np.mean)
            print(f"  {arm:8s} {label:13s} {sel.sum():4d} floors  {y[sel].mean():.2f}% "
                  f"[{lo:.2f}, {hi:.2f}]")


def main(argv=None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ap = argparse.ArgumentParser()
    ap.add_argument("new")
    ap.add_argument("old")
    ap.add_argument("--out", default="docs/img/regret-strength.png")
    a = ap.parse_args(argv)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    edges = np.array([0.0, 0.5, 1.5, 4.0, 10.0, 21.0])
    for path, label, colour in ((a.old, "0.2.0: one Gaussian, width 1", "tab:red"),
                                (a.new, "the scale mixture (default)", "tab:blue")):
        doc = json.loads(open(path).read())
        print(path)
        regret_table(doc)
        x, y = points(doc)
        xs = np.where(x == 0, 0.25, x)
        ax.scatter(xs, y, s=8, alpha=0.35, color=colour)
        mid, med = [], []
        for lo, hi in zip(edges[:-1], edges[1:], strict=True):
            sel = (x >= lo) & (x < hi) if lo > 0 else x == 0
            if sel.sum() >= 3:
                mid.append(np.sqrt(max(lo, 0.25) * hi) if lo > 0 else 0.25)
                med.append(np.mean(y[sel]))
        ax.plot(mid, med, "-o", color=colour, label=label)
    ax.set_xscale("log")
    ax.set_xlabel("robot2's reaction strength, logits (0 at the left)")
    ax.set_ylabel("active regret, % of oracle")
    ax.set_ylim(bottom=0)
    ax.legend(frameon=False)
    ax.set_title("generated test floors, one trial a floor")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"plot: {a.out}")


if __name__ == "__main__":
    main()

"""Robot1's regret against how strongly robot2 reacts to it, on the generated test floors:
the default design and version 0.2.0's (experiments/old_default.py), one point a floor.

    python experiments/strength.py NEW OLD [--new-set KEY=VALUE ...] [--old-set ...]
        [--old-label TEXT] [--out docs/img/regret-strength.png]

    python experiments/strength.py runs/generated/test2.json runs/generated/test2.json \\
        --old-set 'inference.shared_widths=[]' --old-set 'loop.first_plan="predictive"' \\
        --old-label "independent components, predictive first plan"

NEW and OLD are experiments/generated.py files; the --*-set options pick the runs of those
settings (none: the defaults' runs).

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


def points(doc: dict, arm: str = "voi", settings: list[str] = ()
           ) -> tuple[np.ndarray, np.ndarray]:
    """(strength (F,), summed regret as a % of the summed oracle value (F,)) of the arm's
    runs with ``settings``."""
    x, y = [], []
    for k, r in doc.items():
        seed, a, rest = k.split("|", 2)
        if a != arm or rest != " ".join(settings):
            continue
        x.append(r["strength"])
        y.append(100 * sum(r["regret"]) / (r["oracle"] * len(r["regret"])))
    return np.array(x), np.array(y)


def regret_table(doc: dict, settings: list[str] = ()) -> None:
    """Each arm's summed regret as a % of the summed oracle value, the mean over floors
    with its bootstrap band, over all floors and over those reacting with 10 logits or
    more."""
    from floor_stats import bootstrap

    for arm in ("voi", "passive"):
        x, y = points(doc, arm, settings)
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
    ap.add_argument("--new-set", action="append", default=[])
    ap.add_argument("--old-set", action="append", default=[])
    ap.add_argument("--old-label", default="0.2.0: one Gaussian, width 1")
    ap.add_argument("--out", default="docs/img/regret-strength.png")
    a = ap.parse_args(argv)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    edges = np.array([0.0, 0.5, 1.5, 4.0, 10.0, 21.0])
    for path, sets, label, colour in ((a.old, a.old_set, a.old_label, "tab:red"),
                                      (a.new, a.new_set, "the defaults", "tab:blue")):
        doc = json.loads(open(path).read())
        print(path, *sets)
        regret_table(doc, sets)
        x, y = points(doc, "voi", sets)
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

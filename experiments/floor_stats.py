"""The active loop's numbers on generated floors, from experiments/generated.py's file.

    python experiments/floor_stats.py runs/gen-dev.json [--active voi] [--set ...] [--seeds A:B]
        [--markdown LABEL]

A floor is trapped where passive's summed regret exceeds 5% of the summed oracle value.
On trapped floors: active's summed regret as a multiple of passive's (median, pooled,
share <= 0.15x) and the batch of escape (the first batch from which every batch's regret
is within 1% of the oracle value); elsewhere the excess regret, active's minus passive's,
as a % of the summed oracle value (mean, and the mean of the worst decile); on every
floor, how far the least batch goal probability falls below passive's.  Bands are
bootstrap 95% intervals over floors (2,000 resamples, seed 0).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

TRAPPED = 0.05
ESCAPE = 0.01


def bootstrap(x: np.ndarray, stat, reps: int = 2000, seed: int = 0) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(x), (reps, len(x)))
    vals = np.array([stat(x[i]) for i in idx])
    return float(np.percentile(vals, 2.5)), float(np.percentile(vals, 97.5))


def pairs(doc: dict, active: str, sets: str, passive_sets: str | None = None) -> list[dict]:
    ps = sets if passive_sets is None else passive_sets
    out = []
    for k, r in doc.items():
        seed, arm, s = k.split("|", 2)
        if arm != active or s != sets:
            continue
        p = doc.get(f"{seed}|passive|{ps}")
        if p is not None:
            out.append({"seed": int(seed), "a": r, "p": p})
    return sorted(out, key=lambda d: d["seed"])


def escape_batch(regret: np.ndarray, oracle: float) -> int | None:
    ok = regret <= ESCAPE * oracle
    bad = np.flatnonzero(~ok)
    if len(bad) == 0:
        return 1
    return None if bad[-1] == len(ok) - 1 else int(bad[-1]) + 2


def stuck(trapped_rows: list) -> dict:
    """The trapped floors where passive stays trapped to the end (more than 5% of the oracle
    value lost in each of the last five batches): how many, active's last five batches'
    regret (median, % of the oracle value), its summed regret over passive's (median, and
    the share at or under 0.15x); and over every trapped floor batch 1's share of passive's
    summed regret (median, pooled and the share of floors at or under 0.15: what a design
    that shares batch 1 with passive and loses nothing after it would score); where passive
    learns late, the batches active explores among the first five (mean) and batch 1's share
    there."""
    last = [t for t in trapped_rows
            if np.all(np.array(t[0]["p"]["regret"][-5:]) > TRAPPED * t[0]["p"]["oracle"])]
    first = [t[0]["p"]["regret"][0] / t[2] for t in trapped_rows]
    late = [t for t in trapped_rows if not any(t is u for u in last)]
    out = {"stuck": len(last), "batch1_share_median": float(np.median(first)),
           "batch1_share_pooled": float(sum(t[0]["p"]["regret"][0] for t in trapped_rows)
                                        / sum(t[2] for t in trapped_rows)),
           "batch1_share<=0.15": float(np.mean(np.array(first) <= 0.15))}
    if late:  # passive learns late: does active explore early there?
        out["late_explored_first5_mean"] = float(np.mean(
            [sum(t[0]["a"]["explored"][:5]) for t in late]))
        out["late_batch1_share_median"] = float(np.median(
            [t[0]["p"]["regret"][0] / t[2] for t in late]))
    if last:
        r = np.array([t[1] / t[2] for t in last])
        out["stuck_last5_median%"] = float(np.median(
            [100 * np.mean(t[0]["a"]["regret"][-5:]) / t[0]["a"]["oracle"] for t in last]))
        out["stuck_median"] = float(np.median(r))
        out["stuck_share<=0.15"] = float(np.mean(r <= 0.15))
    return out


def summarize(rows: list[dict]) -> dict:
    ratio, trapped_rows, excess, goal_drop = [], [], [], []
    for d in rows:
        a, p = d["a"], d["p"]
        ra, rp = np.sum(a["regret"]), np.sum(p["regret"])
        total = p["oracle"] * len(p["regret"])
        goal_drop.append(min(p["goal"]) - min(a["goal"]))
        if rp > TRAPPED * total:
            ratio.append(ra / rp)
            trapped_rows.append((d, ra, rp, escape_batch(np.array(a["regret"]), a["oracle"])))
        else:
            excess.append(100 * (ra - rp) / total)
    ratio, excess, goal_drop = np.array(ratio), np.array(excess), np.array(goal_drop)
    res = {"floors": len(rows), "trapped": len(ratio)}
    if len(ratio):
        res["median"] = (float(np.median(ratio)), bootstrap(ratio, np.median))
        res["share<=0.15"] = (float(np.mean(ratio <= 0.15)),
                              bootstrap(ratio, lambda x: np.mean(x <= 0.15)))
        tr = np.array([[t[1], t[2]] for t in trapped_rows])
        res["pooled"] = (float(tr[:, 0].sum() / tr[:, 1].sum()),
                         bootstrap(np.arange(len(tr)),
                                   lambda i: tr[i, 0].sum() / tr[i, 1].sum()))
        esc = [t[3] for t in trapped_rows]
        res["escape_median"] = float(np.median([e if e else 31 for e in esc]))
        res["never_escape"] = int(sum(e is None for e in esc))
        res.update(stuck(trapped_rows))
    if len(excess):
        worst = lambda x: np.mean(np.sort(x)[-max(1, len(x) // 10):])  # noqa: E731
        res["excess_mean%"] = (float(excess.mean()), bootstrap(excess, np.mean))
        res["excess_worst_decile%"] = (float(worst(excess)), bootstrap(excess, worst))
    res["goal_drop_max"] = float(goal_drop.max()) if len(goal_drop) else 0.0
    res["goal_drop>0.1"] = int((goal_drop > 0.1).sum())
    return res


def per_floor(rows: list[dict]) -> None:
    for d in rows:
        a, p = d["a"], d["p"]
        ra, rp = np.sum(a["regret"]), np.sum(p["regret"])
        total = p["oracle"] * len(p["regret"])
        tag = "TRAP" if rp > TRAPPED * total else "    "
        print(f"{d['seed']:6d} {tag} {a['family']:10s} {a['reaction']:10s} {a['strength']:6.2f} "
              f"n={a['n']:3d} passive {100 * rp / total:6.2f}% active {100 * ra / total:6.2f}% "
              f"explored {sum(a['explored']):2d} goal {min(p['goal']):.2f}/{min(a['goal']):.2f} "
              f"{a['seconds']:.1f}s")


def markdown_row(label: str, res: dict) -> str:
    """One row of the results page's table from summarize's numbers."""
    def band(key: str, scale: float = 1.0, digits: int = 2) -> str:
        if key not in res:
            return "--"
        v, (lo, hi) = res[key]
        return f"{scale * v:.{digits}f} [{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"
    return (f"| {label} | {res['floors']} | {res['trapped']} | {band('median')} | "
            f"{band('share<=0.15', 100, 0)}% | {band('pooled')} | "
            f"{res.get('escape_median', '--')} | {band('excess_mean%')} | "
            f"{band('excess_worst_decile%')} | {res['goal_drop>0.1']} |")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--active", default="voi")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--passive-set", action="append", default=None)
    ap.add_argument("--floors", action="store_true", help="one line per floor")
    ap.add_argument("--seeds", default=None, help="only floors with seeds in A:B")
    ap.add_argument("--markdown", default=None, metavar="LABEL",
                    help="print the results page's table row, labelled LABEL")
    a = ap.parse_args(argv)
    doc = json.loads(open(a.file).read())
    if a.seeds:
        lo, hi = (int(x) for x in a.seeds.split(":"))
        doc = {k: v for k, v in doc.items() if lo <= int(k.split("|", 1)[0]) < hi}
    rows = pairs(doc, a.active, " ".join(a.set),
                 None if a.passive_set is None else " ".join(a.passive_set))
    if a.floors:
        per_floor(rows)
    res = summarize(rows)
    if a.markdown:
        print(markdown_row(a.markdown, res))
        return
    for k, v in res.items():
        print(f"{k:22s} {v}")


if __name__ == "__main__":
    main()


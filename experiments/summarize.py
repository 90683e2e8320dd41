"""Print the results pages' sweep tables (docs/results/) from the sweep folders that
experiments/run_all.sh wrote.

    python experiments/summarize.py [--root runs/experiments] [--copy-plots experiments/plots]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _ci(x: np.ndarray) -> tuple[float, float]:
    m = float(np.mean(x))
    h = 1.96 * float(np.std(x, ddof=1)) / np.sqrt(len(x)) if len(x) > 1 else 0.0
    return m, h


def _fmt(x) -> str:
    m, h = _ci(np.asarray(x, dtype=float))
    return f"{m:.3f} ± {h:.3f}"


def arm_rows(doc: dict) -> dict[str, dict]:
    """Per arm: arrays (trials, batches) of the per-batch metrics."""
    out: dict[str, dict] = {}
    for e in doc["entries"]:
        b = e["summary"]["batches"]
        d = out.setdefault(e["arm"], {k: [] for k in ("l1", "ef", "oef", "goal", "coll")})
        per = None
        if len(b) > 1 and b[0]["goal_reached"] is not None:
            per = b[0]["trajectories"]
        d["l1"].append([x["l1"] for x in b])
        d["ef"].append([x["error_fraction"] for x in b])
        d["oef"].append([x["outcome_error_fraction"] for x in b])
        if per:
            d["goal"].append([x["goal_reached"] / per for x in b])
            d["coll"].append([x["collisions"] / per for x in b])
    return {arm: {k: np.array(v) for k, v in d.items()} for arm, d in out.items()}


def first_batch_at_or_below(curve: np.ndarray, level: float) -> int | None:
    hit = np.flatnonzero(curve <= level + 1e-12)
    return int(hit[0]) + 1 if len(hit) else None


def summarize(name: str, doc: dict) -> str:
    rows = arm_rows(doc)
    lines = []
    ref = rows["passive"]["ef"].mean(axis=0)[-1]
    for arm in ("passive", "active"):
        r = rows[arm]
        B = r["ef"].shape[1]
        mid = min(B, 15) - 1
        reach = first_batch_at_or_below(r["ef"].mean(axis=0), ref)
        goal = (_fmt(r["goal"][:, -(B // 3):].mean(axis=1)) if r["goal"].size else "—")
        coll = _fmt(r["coll"].mean(axis=1)) if r["coll"].size else "—"
        lines.append(f"| {name} | {arm} | {len(r['ef'])} | {_fmt(r['l1'][:, -1])} | "
                     f"{_fmt(r['ef'][:, mid])} | {_fmt(r['ef'][:, -1])} | "
                     f"{_fmt(r['oef'][:, -1])} | {reach if reach else 'never'} | {goal} | {coll} |")
    return "\n".join(lines)


def regret_table(name: str, doc: dict) -> str:
    """One row per arm of a regret sweep (experiments/run_all.sh regret)."""
    by_arm: dict[str, list[dict]] = {}
    for e in doc["entries"]:
        by_arm.setdefault(e["arm"], []).append(e["summary"])
    passive = {e["seed"]: e["summary"] for e in doc["entries"] if e["arm"] == "passive"}
    seeds = {id(e["summary"]): e["seed"] for e in doc["entries"]}
    lines = []
    p_cum = np.mean([s["cumulative_regret"] for s in passive.values()]) if passive else None
    for arm in doc.get("arms", list(by_arm)):
        rows = by_arm[arm]
        cum = np.array([s["cumulative_regret"] for s in rows])
        oracle = np.mean([sum(b["oracle_value"] for b in s["batches"]) for s in rows])
        excess = np.array([s["cumulative_regret"] - passive[seeds[id(s)]]["cumulative_regret"]
                           for s in rows]) if passive else None
        per = rows[0]["batches"][0]["trajectories"]
        goals = np.array([[b["goal_reached"] / per for b in s["batches"]] for s in rows])
        b5 = np.array([s["batches"][4]["regret"] / s["batches"][4]["oracle_value"]
                       for s in rows])
        ef = np.array([s["final_error_fraction"] for s in rows])
        de = np.array([s["final_decision_error"] for s in rows])
        plan_ms = np.mean([1000 * s["timings"]["planning"] / len(s["batches"]) for s in rows])
        ratio = f"{cum.mean() / p_cum:.2f}" if p_cum else "—"
        exact = _goal_probabilities(rows)
        low = "—" if exact is None else f"{exact.min():.2f} ({(exact < 0.6).mean():.3f})"
        exc = f"{100 * excess.mean() / oracle:+.2f}%" if excess is not None else "—"
        explored = sum(bool(b.get("explored")) for s in rows for b in s["batches"])
        lines.append(f"| {name} | {arm} | {_fmt(cum)} | {ratio} | {exc} | "
                     f"{100 * b5.mean():.1f}% | {goals.mean(axis=0).min():.2f} | "
                     f"{(goals < 0.6).mean():.3f} | {low} | {_fmt(ef)} | {_fmt(de)} | "
                     f"{plan_ms:.0f} | {explored}/{goals.size} |")
    return "\n".join(lines)


def _goal_probabilities(rows: list[dict]) -> np.ndarray | None:
    """(trials, batches) exact expected goal reach of each batch's plans, or None where a
    run predates ``goal_probability``."""
    if any(b.get("goal_probability") is None for s in rows for b in s["batches"]):
        return None
    return np.array([[b["goal_probability"] for b in s["batches"]] for s in rows])


REGRET_HEADER = (
    "| scenario | arm | cumulative regret (30 batches) | × passive | excess regret, % of the "
    "summed oracle value | regret at batch 5, % of oracle | lowest per-batch mean goal "
    "reach | share of (trial, batch) below 60% goals | lowest exact goal probability of "
    "any (trial, batch) (share below 0.6) | final error fraction | final decision error | "
    "planning ms / batch | batches explored |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|")

KEEP = {"error_fraction", "goals", "l1", "policy", "regret", "cumulative_regret",
        "decision_error"}

HEADER = ("| sweep | arm | trials | final L1 | error fraction @ batch 15 (or last) | final error "
          "fraction | final outcome error fraction | first batch ≤ passive's final | "
          "goal reach, last third of batches | collisions per trajectory |\n"
          "|---|---|---|---|---|---|---|---|---|---|")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", default=str(ROOT / "runs" / "experiments"))
    ap.add_argument("--copy-plots", default=None, help="copy each sweep's plots here")
    args = ap.parse_args(argv)
    root = Path(args.root)
    print(HEADER)
    regret = []
    for f in sorted(root.glob("*/sweep.json")):
        doc = json.loads(f.read_text())
        if f.parent.name.startswith("regret-"):
            regret.append(regret_table(f.parent.name[len("regret-"):], doc))
        else:
            print(summarize(f.parent.name, doc))
        if args.copy_plots:
            dst = Path(args.copy_plots) / f.parent.name
            dst.mkdir(parents=True, exist_ok=True)
            for png in (f.parent / "plots").glob("*.png"):
                if png.stem not in KEEP:
                    continue
                shutil.copy(png, dst / png.name)
    if regret:
        print()
        print(REGRET_HEADER)
        print("\n".join(regret))
    for f in sorted(root.glob("*/summary.json")):
        s = json.loads(f.read_text())
        if "batches" not in s:  # a plan
            print(f"\n{f.parent.name}: {s['planner']} plan, {s['iterations']} iterations, "
                  f"value at start {s['value_at_start']:.4f}")
            continue
        b = s["batches"][-1]
        print(f"\n{f.parent.name}: L1 {s['final_l1']:.3f}, error fraction "
              f"{s['final_error_fraction']:.4f}, outcome error fraction "
              f"{b['outcome_error_fraction']:.4f}, iterations {s['iterations']}, "
              f"inference {s['timings']['inference']:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

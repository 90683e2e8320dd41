"""Print the tables of EXPERIMENTS.md from the sweep folders experiments/run_all.sh wrote.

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


KEEP = {"error_fraction", "goals", "l1", "policy"}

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
    for f in sorted(root.glob("*/sweep.json")):
        doc = json.loads(f.read_text())
        print(summarize(f.parent.name, doc))
        if args.copy_plots:
            dst = Path(args.copy_plots) / f.parent.name
            dst.mkdir(parents=True, exist_ok=True)
            for png in (f.parent / "plots").glob("*.png"):
                if png.stem not in KEEP:
                    continue
                shutil.copy(png, dst / png.name)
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

#!/usr/bin/env bash
# ch2 inference on physics data against discrete data: 5 seeds x 2000 trajectories each.
# Prints L1 per seed and the mean and standard deviation per backend.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=runs/physics-vs-discrete
for seed in 0 1 2 3 4; do
  for b in discrete physics; do
    .venv/bin/proactive run scenarios/ch2.toml --out "$OUT/$b-$seed" --force --quiet --seed "$seed" \
      --set loop.trajectories=2000 --set "loop.backend=\"$b\""
  done
done
.venv/bin/python - "$OUT" <<'PY'
import json, sys
import numpy as np
out = sys.argv[1]
print("| backend | L1 per seed | mean ± sd | outcome error fraction (mean) |")
print("|---|---|---|---|")
for b in ("discrete", "physics"):
    s = [json.load(open(f"{out}/{b}-{k}/summary.json")) for k in range(5)]
    l1 = np.array([x["final_l1"] for x in s])
    oe = np.mean([x["batches"][0]["outcome_error_fraction"] for x in s])
    print(f"| {b} | {', '.join(f'{v:.3f}' for v in l1)} | {l1.mean():.3f} ± {l1.std(ddof=1):.3f} | {oe:.4f} |")
PY

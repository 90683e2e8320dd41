#!/usr/bin/env bash
# The generated floors' numbers (docs/results/active.md): the defaults on the test seeds
# 100,240-100,479, the independent design (no shared-strength components, the predictive
# first plan) on the same floors, and the inference temperature x mobile_sigma grid on the
# first 120 of them. About 90 minutes on 2 cores.
# The first test seeds, 100,000-100,239 (the page's second table), were run at the git tag
# independent-design, by its generated_all.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
TEST=100240:100480
OUT=runs/generated/test2.json
$PY experiments/generated.py --seeds $TEST --out $OUT
$PY experiments/generated.py --seeds $TEST --out $OUT --set 'inference.shared_widths=[]' \
  --set 'loop.first_plan="predictive"'
for t in 0.1 0.5; do for s in 1.0 2.0; do
  $PY experiments/generated.py --seeds 100240:100360 --out runs/generated/grid2.json \
    --set inference.temperature=$t --set inference.mobile_sigma=$s
done; done

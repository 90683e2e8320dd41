#!/usr/bin/env bash
# The generated floors' numbers (docs/results/active.md): the test split with the defaults,
# version 0.2.0 (a Gaussian prior of the reaction) on the same floors (another checkout, OLD),
# the first batch by the Bayes act (loop.first_plan = "bayes"; and with loop.goal_drop = 0.1),
# and the inference temperature x mobile_sigma grid on the test split.
# Usage: experiments/generated_all.sh [OLD]   (OLD: a checkout of version 0.2.0, git tag
# v0.2.0, with its own .venv; skipped when not given)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
TEST=100000:100240
$PY experiments/generated.py --seeds $TEST --out runs/generated/test.json
if [ -n "${1:-}" ]; then
  $PY experiments/old_default.py --seeds $TEST --folder runs/generated/floors-old
  (cd "$1" && .venv/bin/python "$OLDPWD/experiments/old_default.py" \
     --run "$OLDPWD/runs/generated/floors-old" --out "$OLDPWD/runs/generated/old.json")
fi
$PY experiments/generated.py --seeds $TEST --out runs/generated/first-plan.json \
  --set 'loop.first_plan="bayes"'
$PY experiments/generated.py --seeds $TEST --out runs/generated/goal-drop.json \
  --set 'loop.first_plan="bayes"' --set loop.goal_drop=0.1
for t in 0.1 0.5; do for s in 1.0 2.0; do
  $PY experiments/generated.py --seeds $TEST --out runs/generated/grid.json \
    --set inference.temperature=$t --set inference.mobile_sigma=$s
done; done

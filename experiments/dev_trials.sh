#!/usr/bin/env bash
# The development subset's three trials (docs/results/active.md, "How much is the seed"):
# the defaults and loop.first_plan = "bayes", each with the floors' own seeds and with
# seed = 1 and 2 for both arms, then their spread and paired difference (experiments/trials.py).
# About 13 minutes a design on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
OUT=runs/generated/dev.json
for design in "" 'loop.first_plan="bayes"'; do
  for t in "" seed=1 seed=2; do
    $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT \
      ${design:+--set "$design"} ${t:+--set $t}
  done
done
TRIALS=(--trial '' --trial seed=1 --trial seed=2)
$PY experiments/trials.py $OUT "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set 'loop.first_plan="bayes"' --versus '' "${TRIALS[@]}" \
  --groups experiments/dev-subset.json

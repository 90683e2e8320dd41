#!/usr/bin/env bash
# The first batch by the Bayes act as the default or not (docs/results/active.md): decided on
# 120 development floors that no design had run on (seeds 1000-1119), one trial, both arms,
# by a rule fixed before they ran: make loop.first_plan = "bayes" the default only if voi's
# summed regret is lower with its paired 95% band below 0, and voi's least batch goal
# probability is on average no more than 0.02 lower.  About 20 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
OUT=runs/generated/fresh-dev.json
BAYES='loop.first_plan="bayes"'
$PY experiments/generated.py --seeds 1000:1120 --out $OUT
$PY experiments/generated.py --seeds 1000:1120 --out $OUT --set "$BAYES"
$PY experiments/floor_stats.py $OUT
$PY experiments/floor_stats.py $OUT --set "$BAYES"
$PY experiments/trials.py $OUT --set "$BAYES" --versus ''

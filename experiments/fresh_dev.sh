#!/usr/bin/env bash
# A design against the defaults on 120 development floors that no design was tuned on (seeds
# 1000-1119), one trial, both arms, by a rule fixed before they first ran: a variant becomes
# the default only if voi's summed regret is lower with its paired 95% band below 0, and voi's
# least batch goal probability is on average no more than 0.02 lower.
#
#   experiments/fresh_dev.sh                       # loop.first_plan = "bayes" (about 20 minutes)
#   experiments/fresh_dev.sh PATCH NAME VAR=VALUE  # a patch of experiments/patches/, switched
#                                                  # on by VAR (applied for the run only)
#   experiments/fresh_dev.sh experiments/patches/shared-strength.patch shared99 \
#     PROACTIVE_SHARED=3,10,30 PROACTIVE_SHARED_RHO=0.99
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
OUT=runs/generated/fresh-dev.json
$PY experiments/generated.py --seeds 1000:1120 --out $OUT
if [ $# -eq 0 ]; then
  VARIANT='loop.first_plan="bayes"'
  $PY experiments/generated.py --seeds 1000:1120 --out $OUT --set "$VARIANT"
else
  PATCH=$1 VARIANT=$2
  shift 2
  git apply "$PATCH"
  trap 'git apply -R "$PATCH"' EXIT
  env "$@" $PY experiments/generated.py --seeds 1000:1120 --out $OUT --tag "$VARIANT"
fi
$PY experiments/floor_stats.py $OUT
$PY experiments/floor_stats.py $OUT --set "$VARIANT"
$PY experiments/trials.py $OUT --set "$VARIANT" --versus ''

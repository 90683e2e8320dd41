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
#
# A switch whose name has a dot is a scenario override for both arms (as patch_trials.sh).
# SEEDS=A:B and OUT=FILE choose another set of floors (the second fresh set: 1120:1240,
# runs/generated/fresh-dev2.json).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
SEEDS=${SEEDS:-1000:1120}
OUT=${OUT:-runs/generated/fresh-dev.json}
$PY experiments/generated.py --seeds "$SEEDS" --out "$OUT"
if [ $# -eq 0 ]; then
  NAMED=(--set 'loop.first_plan="bayes"')
  $PY experiments/generated.py --seeds "$SEEDS" --out "$OUT" "${NAMED[@]}"
else
  PATCH=$1 NAMED=(--set "$2") SWITCHES=() SETS=()
  shift 2
  for s in "$@"; do
    if [[ ${s%%=*} == *.* ]]; then SETS+=(--set "$s"); NAMED+=(--set "$s"); else SWITCHES+=("$s"); fi
  done
  git apply "$PATCH"
  trap 'git apply -R "$PATCH"' EXIT
  env "${SWITCHES[@]}" $PY experiments/generated.py --seeds "$SEEDS" --out "$OUT" \
    --tag "${NAMED[1]}" "${SETS[@]}"
fi
$PY experiments/floor_stats.py "$OUT"
$PY experiments/floor_stats.py "$OUT" "${NAMED[@]}"
$PY experiments/trials.py "$OUT" "${NAMED[@]}" --versus ''

#!/usr/bin/env bash
# A design against the defaults on 120 development floors that no design was tuned on, one
# trial, both arms, by a rule fixed before they first ran: a variant becomes the default only
# if voi's summed regret is lower with its paired 95% band below 0, and voi's least batch
# goal probability is on average no more than 0.02 lower.
#
#   experiments/fresh_dev.sh KEY=VALUE ...              # scenario overrides, both arms
#   experiments/fresh_dev.sh PATCH NAME [SWITCH ...]    # a patch of experiments/patches/,
#                                                       # applied for the run only
#   experiments/fresh_dev.sh inference.shared_widths=[] 'loop.first_plan="predictive"' \
#     loop.goal_drop=1                                  # no shared strength, no Bayes act, no goal drop
#
# A patch's switches are environment variables, or scenario overrides where the name has a
# dot (as patch_trials.sh). SEEDS=A:B and OUT=FILE choose the floors: 1000:1120
# (runs/generated/fresh-dev.json) by default; the second, third and fourth fresh sets were
# 1120:1240, 1240:1360 and 1360:1480.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
SEEDS=${SEEDS:-1000:1120}
OUT=${OUT:-runs/generated/fresh-dev.json}
if [ $# -eq 0 ]; then
  sed -n '2,16s/^# \{0,1\}//p' "$0" >&2
  exit 2
fi
$PY experiments/generated.py --seeds "$SEEDS" --out "$OUT"
if [[ $1 == *.patch ]]; then
  PATCH=$1 NAMED=(--set "$2") SWITCHES=() SETS=()
  shift 2
  for s in "$@"; do
    if [[ ${s%%=*} == *.* ]]; then SETS+=(--set "$s"); NAMED+=(--set "$s"); else SWITCHES+=("$s"); fi
  done
  git apply "$PATCH"
  trap 'git apply -R "$PATCH"' EXIT
  env "${SWITCHES[@]}" $PY experiments/generated.py --seeds "$SEEDS" --out "$OUT" \
    --tag "${NAMED[1]}" "${SETS[@]}"
else
  NAMED=()
  for s in "$@"; do NAMED+=(--set "$s"); done
  $PY experiments/generated.py --seeds "$SEEDS" --out "$OUT" "${NAMED[@]}"
fi
$PY experiments/floor_stats.py "$OUT"
$PY experiments/floor_stats.py "$OUT" "${NAMED[@]}"
$PY experiments/trials.py "$OUT" "${NAMED[@]}" --versus ''

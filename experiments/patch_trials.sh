#!/usr/bin/env bash
# A variant of the code itself on the development subset: patches of experiments/patches/
# (comma-separated), switched on by environment variables, run for both arms over three
# trials (the floors' own seeds, then seed = 1 and 2) and paired with the defaults' same
# three trials
# (experiments/trials.py; the defaults run first where runs/generated/dev.json lacks them).
# The patches are applied for the runs only and taken back after, also when they fail.
#
#   experiments/patch_trials.sh PATCH[,PATCH...] NAME VAR=VALUE [VAR=VALUE ...]
#
# A switch whose name has a dot (loop.hypotheses=12) is a scenario override, given to both
# arms as generated.py's --set, ahead of the trial's seed; the others are environment
# variables.
#   experiments/patch_trials.sh experiments/patches/voi-multi-batch.patch multi-batch PROACTIVE_KGSTAR=1,2,4
#   experiments/patch_trials.sh experiments/patches/voi-bayes-exploit.patch bayes-exploit PROACTIVE_BAYES_EXPLOIT=1
#   experiments/patch_trials.sh experiments/patches/voi-bayes-exploit.patch bayes-first PROACTIVE_BAYES_EXPLOIT=first
#
# About 15 minutes a variant on 2 cores (and 13 a trial for the defaults when missing).
# The results page's rows were made with the independent components and the predictive
# first plan as the defaults (git tag independent-design; on main the overrides
# inference.shared_widths = [] and loop.first_plan = "predictive").
set -euo pipefail
cd "$(dirname "$0")/.."
IFS=, read -ra PATCHES <<< "$1"
NAME=$2
shift 2
SWITCHES=() SETS=() NAMED=(--set "$NAME")
for s in "$@"; do
  if [[ ${s%%=*} == *.* ]]; then SETS+=(--set "$s"); NAMED+=(--set "$s"); else SWITCHES+=("$s"); fi
done
PY=.venv/bin/python
OUT=runs/generated/dev.json
TRIALS=("" seed=1 seed=2)
for t in "${TRIALS[@]}"; do
  $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT ${t:+--set "$t"}
done
git apply "${PATCHES[@]}"
trap 'git apply -R "${PATCHES[@]}"' EXIT
for t in "${TRIALS[@]}"; do
  env "${SWITCHES[@]}" $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT \
    --tag "$NAME" "${SETS[@]}" ${t:+--set "$t"}
done
$PY experiments/trials.py $OUT "${NAMED[@]}" --versus '' --trial '' --trial seed=1 \
  --trial seed=2 --groups experiments/dev-subset.json

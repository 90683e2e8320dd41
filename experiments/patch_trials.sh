#!/usr/bin/env bash
# A variant of the code itself on the development subset: a patch of experiments/patches/,
# switched on by an environment variable, run for both arms over three trials (the floors'
# own seeds, then seed = 1 and 2) and paired with the defaults' same three trials
# (experiments/trials.py; the defaults run first where runs/generated/dev.json lacks them).
# The patch is applied for the runs only and taken back after, also when they fail.
#
#   experiments/patch_trials.sh PATCH NAME VAR=VALUE
#   experiments/patch_trials.sh experiments/patches/voi-multi-batch.patch multi-batch PROACTIVE_KGSTAR=1,2,4
#   experiments/patch_trials.sh experiments/patches/voi-bayes-exploit.patch bayes-exploit PROACTIVE_BAYES_EXPLOIT=1
#   experiments/patch_trials.sh experiments/patches/voi-bayes-exploit.patch bayes-first PROACTIVE_BAYES_EXPLOIT=first
#   experiments/patch_trials.sh experiments/patches/reach-components.patch reach PROACTIVE_REACH=nested
#
# About 15 minutes a variant on 2 cores (and 13 a trial for the defaults when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
PATCH=$1 NAME=$2 SWITCH=$3
PY=.venv/bin/python
OUT=runs/generated/dev.json
TRIALS=("" seed=1 seed=2)
for t in "${TRIALS[@]}"; do
  $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT ${t:+--set "$t"}
done
git apply "$PATCH"
trap 'git apply -R "$PATCH"' EXIT
for t in "${TRIALS[@]}"; do
  env "$SWITCH" $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT \
    --tag "$NAME" ${t:+--set "$t"}
done
$PY experiments/trials.py $OUT --set "$NAME" --versus '' --trial '' --trial seed=1 \
  --trial seed=2 --groups experiments/dev-subset.json

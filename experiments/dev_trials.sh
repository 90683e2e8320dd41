#!/usr/bin/env bash
# The development subset's three trials (docs/results/active.md, "How much is the seed",
# the first batch by the Bayes act, posterior sampling, lower and higher gates and looks):
# the defaults, loop.first_plan = "bayes", that with loop.goal_drop = 0.1,
# loop.exploration = "thompson", loop.voi_tolerance = 0.02 and 0.3, and
# loop.probe = "look", each with the floors' own seeds and with seed = 1 and 2 for both
# arms, then their spread and paired differences (experiments/trials.py).  About 13
# minutes a design and trial set on 2 cores.
# The results page's rows were made with the independent components and the predictive
# first plan as the defaults (git tag independent-design; on main the overrides
# inference.shared_widths = [] and loop.first_plan = "predictive").
set -euo pipefail
cd "$(dirname "$0")/.."
PY=.venv/bin/python
OUT=runs/generated/dev.json
BAYES='loop.first_plan="bayes"'
run() {  # run OVERRIDE...: both arms, three trials
  for t in "" seed=1 seed=2; do
    args=()
    for o in "$@" $t; do args+=(--set "$o"); done
    $PY experiments/generated.py --seeds experiments/dev-subset.json --out $OUT "${args[@]}"
  done
}
run
run "$BAYES"
run "$BAYES" loop.goal_drop=0.1
run 'loop.exploration="thompson"'
run loop.voi_tolerance=0.02
run loop.voi_tolerance=0.3
run 'loop.probe="look"'
TRIALS=(--trial '' --trial seed=1 --trial seed=2 --groups experiments/dev-subset.json)
$PY experiments/trials.py $OUT "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set "$BAYES" --versus '' "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set "$BAYES" --set loop.goal_drop=0.1 --versus "$BAYES" "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set 'loop.exploration="thompson"' --versus '' "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set loop.voi_tolerance=0.02 --versus '' "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set loop.voi_tolerance=0.3 --versus '' "${TRIALS[@]}"
$PY experiments/trials.py $OUT --set 'loop.probe="look"' --versus '' "${TRIALS[@]}"

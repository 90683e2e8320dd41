#!/usr/bin/env bash
# Every experiment behind the results pages (docs/results/), resumable (a rerun reuses
# finished trials).
# Usage: experiments/run_all.sh [group ...]   groups: ch2 single multi pgpe future ch3 limits weights large regret
# Sweeps go to runs/experiments/<name>/ (sweep.json + plots/); then
#   .venv/bin/python experiments/summarize.py  prints their tables.
set -euo pipefail
cd "$(dirname "$0")/.."
P=.venv/bin/proactive
OUT=runs/experiments
W=${WORKERS:-2}
# The sweeps run with the Laplace fit also started from theta = 0 (inference.prior_start, the
# default), set explicitly so that the sweep folders keep their fingerprints.
sweep() { local name=$1; shift; $P sweep "$@" --set inference.prior_start=true --out "$OUT/$name" --workers "$W" --quiet; echo "done $name"; }
groups=${*:-ch2 single multi pgpe future ch3 limits weights large regret}
for g in $groups; do case $g in
ch2)
  .venv/bin/python bench/inference.py --scenario scenarios/ch2.toml > "$OUT/../bench-ch2.md"
  .venv/bin/python bench/inference.py --scenario scenarios/ch2-k7.toml > "$OUT/../bench-ch2-k7.md" ;;
single)
  sweep ch4-single scenarios/ch4-single.toml --trials 50
  sweep ch4-long scenarios/ch4-long.toml --trials 50
  sweep ch4-update scenarios/ch4-update.toml --trials 100 ;;
multi)
  sweep ch4-multi-em-thesis scenarios/ch4-multi.toml --trials 50
  sweep ch4-multi-vi-thesis scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"'
  sweep ch4-multi-em-variance scenarios/ch4-multi.toml --trials 50 --set 'loop.bonus="variance"'
  sweep ch4-multi-vi-variance scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="variance"'
  sweep ch4-multi-vi-info scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="info"' ;;
pgpe)
  # the thesis's own method end to end: PGPE + outcome likelihood (its nu), EM planner
  sweep ch4-multi-pgpe-thesis scenarios/ch4-multi.toml --trials 10 --set inference.estimator='"pgpe"' --set inference.likelihood='"outcome"'
  sweep ch4-single-pgpe scenarios/ch4-single.toml --trials 10 --set inference.estimator='"pgpe"' --set inference.likelihood='"outcome"'
  sweep ch4-long-pgpe scenarios/ch4-long.toml --trials 10 --set inference.estimator='"pgpe"' --set inference.likelihood='"outcome"' ;;
future)
  sweep ch4-attracted-thesis scenarios/ch4-attracted.toml --trials 50
  sweep ch4-attracted-variance scenarios/ch4-attracted.toml --trials 50 --set 'loop.bonus="variance"'
  sweep ch4-stuck-thesis scenarios/ch4-stuck.toml --trials 50
  sweep ch4-stuck-variance scenarios/ch4-stuck.toml --trials 50 --set 'loop.bonus="variance"' ;;
ch3)
  $P run scenarios/ch3.toml --out "$OUT/ch3-laplace" --force --quiet
  $P run scenarios/ch3.toml --out "$OUT/ch3-pgpe" --force --quiet --set inference.estimator='"pgpe"' --set inference.likelihood='"outcome"'
  $P plan scenarios/ch3-plan.toml --out "$OUT/ch3-plan-em" --force
  $P plan scenarios/ch3-plan.toml --out "$OUT/ch3-plan-vi" --force --set 'robot1.planner="vi"' ;;
limits)
  # what a richer data stream would buy: robot2 and robot1 start anywhere (not ch4-multi's
  # fixed corners), and trajectories twice as long
  sweep ch4-multi-vi-uniform-starts scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="variance"' --set 'robot2.start="uniform"' --set 'robot1.start="uniform"'
  sweep ch4-multi-vi-length20 scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="variance"' --set loop.length=20
  .venv/bin/python experiments/limits.py --trials 10 > "$OUT/../limits.md"
  .venv/bin/python experiments/em_vs_vi.py > "$OUT/../em_vs_vi.md" ;;
weights)
  # the variance bonus at larger weights: faster early learning against robot1's goals
  for w in 30 100 300 1000; do
    sweep ch4-multi-vi-variance-w$w scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="variance"' --set loop.bonus_weight=$w
  done
  $P sweep scenarios/ch4-multi.toml --trials 50 --set 'robot1.planner="vi"' --set 'loop.bonus="variance"' --set inference.prior_start=false --out "$OUT/ch4-multi-vi-variance-no-prior-start" --workers "$W" --quiet ;;
large)
  # App. A.2's 32x32 single-robot world, and two robots on a 32x32 floor
  $P run scenarios/a2-large.toml --out "$OUT/a2-large" --force --quiet
  $P run scenarios/a2-large.toml --out "$OUT/a2-large-nu10" --force --quiet --set inference.nu0=10
  $P run scenarios/a2-large.toml --out "$OUT/a2-large-pgpe" --force --quiet --set inference.estimator='"pgpe"' --set inference.likelihood='"outcome"'
  $P plan scenarios/large-32.toml --out "$OUT/large-32-plan" --force
  $P run scenarios/large-32.toml --out "$OUT/large-32" --force --quiet ;;
regret)
  # task regret of every exploration design on the same seeds: the trap floors, the floors
  # where exploring is a loss, and the thesis's ch4-multi and ch4-stuck; the slippery pair
  # on a second root seed; then ch4-multi's ceiling and the oracle-passive gaps
  A=passive,bonus-thesis,bonus-info,bonus-variance,thompson,voi
  for s in corridor-bay corridor-bay-slip aisle-bay fire-doors corridor-parked corridor-parked-slip ch4-multi ch4-stuck; do
    sweep regret-$s scenarios/$s.toml --trials 50 --arms $A
  done
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep regret-seed1-$s scenarios/$s.toml --trials 50 --arms passive,voi --set seed=1
  done
  .venv/bin/python experiments/ceiling.py --trials 50 --workers "$W" > "$OUT/../ceiling.md"
  .venv/bin/python experiments/gaps.py > "$OUT/../gaps.md" ;;
*) echo "unknown group $g" >&2; exit 2 ;;
esac; done

#!/usr/bin/env bash
# Every experiment behind EXPERIMENTS.md, resumable (a rerun reuses finished trials).
# Usage: experiments/run_all.sh [group ...]   groups: ch2 single multi pgpe future ch3 limits weights large regret
# Sweeps go to runs/experiments/<name>/ (sweep.json + plots/); then
#   .venv/bin/python experiments/summarize.py  prints the tables of EXPERIMENTS.md.
set -euo pipefail
cd "$(dirname "$0")/.."
P=.venv/bin/proactive
OUT=runs/experiments
W=${WORKERS:-2}
# The sweeps run with the Laplace fit also started from theta = 0 (inference.prior_start, the
# default again since the second session of 2026-12-13; the flag keeps older runs reusable).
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
  # voi's defaults before the sixteenth session (Laplace hypotheses, no goal floor, no
  # forced looks), pinned so that every sweep of this group up to the fifteenth session's
  # keeps its numbers; a sweep's own --set comes after them and wins
  V15="--set loop.voi_posterior=laplace --set loop.goal_floor=0 --set loop.voi_looks=0"
  sweep15() { local name=$1 scen=$2; shift 2; sweep "$name" "$scen" $V15 "$@"; }
  # task regret of every exploration design (issue 11): the factory traps, the case where
  # exploring is a loss, and the thesis's ch4-multi and ch4-stuck; then ch4-multi's ceiling
  A=passive,bonus-thesis,bonus-info,bonus-variance,thompson,voi
  for s in corridor-bay corridor-bay-slip aisle-bay fire-doors corridor-parked corridor-parked-slip ch4-multi ch4-stuck; do
    sweep15 regret-$s scenarios/$s.toml --trials 50 --arms $A
  done
  .venv/bin/python experiments/ceiling.py --trials 50 --workers "$W" > "$OUT/../ceiling.md"
  .venv/bin/python experiments/gaps.py > "$OUT/../gaps.md"
  .venv/bin/python experiments/oracle_goals.py > "$OUT/../oracle_goals.md"
  .venv/bin/python experiments/voi_posterior.py $V15 > "$OUT/../voi_posterior.md"
  # the settings before the glance default (one probe on its plan, no cap; two probes on
  # corridor-bay-slip's floor), pinned so that these sweeps keep their numbers; every sweep
  # below ran with the lookahead's 4 simulations, the default before the seventh session
  S4="--set loop.voi_simulations=4"
  PLAN="--set loop.probe=plan --set loop.exploit_share=0"
  old() { [ "${1%-slip}" != "$1" ] && echo "--set loop.probes=2" || echo "--set loop.probes=1"; }
  for s in corridor-parked corridor-bay aisle-bay corridor-bay-slip; do
    sweep15 regret-look-$s scenarios/$s.toml $S4 --trials 50 --arms voi $(old $s) --set loop.exploit_share=0 --set 'loop.probe="look"'
  done
  probes() {  # scenario, then the loop.probes values (auto quoted), e.g. probes ch 0 '"auto"'
    local sc=$1; shift
    for p in "$@"; do sweep "regret-probes-${p//\"/}-$sc" "scenarios/${sc%-seed1}.toml" $S4 --trials 50 \
      --arms voi $PLAN --set "loop.probes=$p" $([ "${sc%-seed1}" != "$sc" ] && echo --set seed=1); done
  }
  for s in corridor-parked corridor-bay aisle-bay; do probes $s 0 2 '"auto"'; done
  probes corridor-bay-slip 0 3 '"auto"'
  probes corridor-bay-slip-seed1 0 '"auto"'
  probes fire-doors 0
  probes corridor-parked-slip 0 1 2 '"auto"'
  LOOK="--set loop.probes=auto --set loop.probe=look --set loop.exploit_share=0"
  for s in corridor-parked corridor-parked-slip corridor-bay-slip corridor-bay aisle-bay; do
    sweep15 regret-auto-look-$s scenarios/$s.toml $S4 --trials 50 --arms voi $LOOK
  done
  for r in 0.5 0.2; do for s in corridor-parked-slip corridor-bay-slip; do
    sweep15 regret-react$r-$s scenarios/$s.toml $S4 --trials 50 --arms voi $LOOK --set inference.mobile_react=$r
  done; done
  sweep15 regret-warmup-corridor-bay scenarios/corridor-bay.toml $S4 --trials 50 --arms voi $PLAN --set loop.probes=1 --set loop.warmup=1
  sweep15 regret-warmup-corridor-parked scenarios/corridor-parked.toml $S4 --trials 50 --arms voi $PLAN --set loop.probes=1 --set loop.warmup=1
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep15 regret-warmup-auto-look-$s scenarios/$s.toml $S4 --trials 50 --arms voi --set loop.warmup=1 $LOOK
  done
  sweep15 regret-probes-auto-fire-doors scenarios/fire-doors.toml $S4 --trials 20 --arms voi $PLAN --set loop.probes=auto
  sweep15 regret-auto-look-fire-doors scenarios/fire-doors.toml $S4 --trials 20 --arms voi $LOOK
  sweep15 regret-corridor-bay-slip-k16 scenarios/corridor-bay-slip.toml $S4 --trials 50 --arms voi $PLAN --set loop.probes=2 --set loop.hypotheses=16
  # glances (the default since the sixth session): without the cap on the dry floors, with
  # it and with one or two glances on the slippery pair (whose files lift the cap), and the
  # slippery pair on fresh seeds
  for s in corridor-bay aisle-bay corridor-parked; do
    sweep15 regret-glance-nocap-$s scenarios/$s.toml $S4 --trials 50 --arms voi --set loop.exploit_share=0
  done
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep15 regret-glance-cap-$s scenarios/$s.toml $S4 --trials 50 --arms voi --set loop.exploit_share=0.6
    for p in 1 2; do sweep regret-glance-$p-$s scenarios/$s.toml $S4 --trials 50 --arms voi --set loop.probes=$p; done
    sweep15 regret-seed1-$s scenarios/$s.toml $S4 --trials 50 --arms passive,voi --set seed=1
  done
  # the seventh session: 4 simulations on every floor (the main loop above runs 6, the
  # default), and 4, 6 and 8 on the slippery pair on fresh seeds too (7: the eighth)
  for s in corridor-bay corridor-bay-slip aisle-bay fire-doors corridor-parked corridor-parked-slip ch4-multi ch4-stuck; do
    sweep15 regret-sim4-$s scenarios/$s.toml --trials 50 --arms voi --set loop.voi_simulations=4
  done
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep15 regret-sim8-$s scenarios/$s.toml --trials 50 --arms voi --set loop.voi_simulations=8
    sweep15 regret-sim7-$s scenarios/$s.toml --trials 50 --arms voi --set loop.voi_simulations=7
    sweep15 regret-k16-$s scenarios/$s.toml --trials 50 --arms voi --set loop.hypotheses=16
    for n in 4 6 7 8; do
      sweep15 regret-sim$n-seed1-$s scenarios/$s.toml --trials 50 --arms voi --set loop.voi_simulations=$n --set seed=1
    done
  done
  # the eighth session: a wider mobile prior with the default design
  for s in corridor-bay-slip corridor-parked-slip corridor-bay aisle-bay; do
    sweep15 regret-mobile10-$s scenarios/$s.toml --trials 50 --arms passive,voi --set inference.mobile_nu0=10
  done
  # the ninth session: the slippery pair on root seeds 1-5 as well (300 trials with the
  # main loop's seed 0) and with the cap restored, what the trapped trials saw, and the
  # posterior check with proposals at the prior's widths
  CAP="--trials 50 --arms voi --set loop.exploit_share=0.6"
  for s in corridor-bay-slip corridor-parked-slip; do
    for r in 1 2 3 4 5; do
      sweep15 regret-seed$r-default-$s scenarios/$s.toml --trials 50 --arms passive,voi --set seed=$r
    done
    sweep15 regret-sim6-cap-$s scenarios/$s.toml $CAP
    sweep15 regret-sim6-cap-seed1-$s scenarios/$s.toml $CAP --set seed=1
  done
  for r in 0 1; do
    .venv/bin/python experiments/looks.py $V15 scenarios/corridor-bay-slip.toml --set seed=$r > "$OUT/../looks-seed$r.md"
  done
  .venv/bin/python experiments/voi_posterior.py $V15 --seeds 3043591966 3521360814 3917595041 4183152444 \
    --at 1 2 4 --wide > "$OUT/../voi_posterior_wide.md"
  # the tenth session: probes one at a time, each followed by a refit and a new plan
  for s in corridor-bay-slip corridor-parked-slip corridor-bay aisle-bay; do
    for r in 0 1; do
      sweep15 regret-replan-seed$r-$s scenarios/$s.toml --trials 50 --arms voi --set loop.replan=probe --set seed=$r
    done
  done
  for s in corridor-bay aisle-bay; do
    sweep15 regret-seed1-default-$s scenarios/$s.toml --trials 50 --arms voi --set seed=1
  done
  for s in corridor-parked fire-doors ch4-multi ch4-stuck; do
    sweep15 regret-replan-$s scenarios/$s.toml --trials 50 --arms voi --set loop.replan=probe
  done
  for r in 0 1; do
    sweep15 regret-replan-mobile10-seed$r-corridor-parked-slip scenarios/corridor-parked-slip.toml \
      --trials 50 --arms voi --set loop.replan=probe --set inference.mobile_nu0=10 --set seed=$r
  done
  sweep15 regret-replan-mobile10-corridor-bay-slip scenarios/corridor-bay-slip.toml --trials 50 \
    --arms voi --set loop.replan=probe --set inference.mobile_nu0=10
  # the eleventh session: a prior mean for robot2's reaction, and a robot2 that does not
  # drive into robot1 (inference.collision_penalty; 10 soft, 100 never)
  for s in corridor-bay-slip corridor-parked-slip; do
    .venv/bin/python experiments/looks.py $V15 scenarios/$s.toml > "$OUT/../looks-$s.md"
    .venv/bin/python experiments/looks.py $V15 scenarios/$s.toml --set seed=1 > "$OUT/../looks-seed1-$s.md"
    for m in -1 -2; do
      sweep15 regret-mobilemu$m-$s scenarios/$s.toml --trials 50 --arms voi --set inference.mobile_mu0=$m
    done
    sweep15 regret-replan-mobilemu-2-$s scenarios/$s.toml --trials 50 --arms voi \
      --set inference.mobile_mu0=-2 --set loop.replan=probe
    for r in 0 1 2 3 4 5; do
      sweep15 regret-collision100-seed$r-$s scenarios/$s.toml --trials 50 --arms voi \
        --set inference.collision_penalty=100 --set seed=$r
    done
    for r in 0 1; do
      sweep15 regret-collision10-seed$r-$s scenarios/$s.toml --trials 50 --arms voi \
        --set inference.collision_penalty=10 --set seed=$r
    done
  done
  for s in corridor-bay aisle-bay corridor-parked fire-doors; do
    sweep15 regret-collision10-$s scenarios/$s.toml --trials 50 --arms passive,voi \
      --set inference.collision_penalty=10
  done
  for s in corridor-bay aisle-bay corridor-parked; do
    sweep15 regret-collision100-$s scenarios/$s.toml --trials 50 --arms voi \
      --set inference.collision_penalty=100
  done
  # the twelfth session: every file's default with its exact goal probability, and the
  # slippery pair's trade-off between the regret and the goal targets
  .venv/bin/python experiments/oracle_goals.py > "$OUT/../oracle-goals.md"
  for s in corridor-bay aisle-bay fire-doors corridor-bay-slip corridor-parked \
           corridor-parked-slip ch4-multi ch4-stuck; do
    sweep15 regret-goals-$s scenarios/$s.toml --trials 50 --arms passive,voi
  done
  for s in corridor-bay aisle-bay corridor-bay-slip corridor-parked corridor-parked-slip; do
    sweep15 regret-goals-seed1-$s scenarios/$s.toml --trials 50 --arms voi --set seed=1
  done
  for s in corridor-bay-slip corridor-parked-slip; do
    for x in 0.6 0.8; do
      sweep15 regret-share$x-$s scenarios/$s.toml --trials 50 --arms passive,voi \
        --set loop.replan=batch --set loop.exploit_share=$x
    done
    sweep15 regret-batch-$s scenarios/$s.toml --trials 50 --arms passive,voi --set loop.replan=batch
  done
  .venv/bin/python experiments/looks.py $V15 scenarios/corridor-bay-slip.toml \
    > "$OUT/../looks-replan-corridor-bay-slip.md"
  .venv/bin/python experiments/voi_posterior.py $V15 --scenario scenarios/corridor-bay-slip.toml \
    --seeds 3685993406 4183152444 3907629306 --at 1 2 --wide > "$OUT/../voi-posterior-replan.md"
  # the thirteenth session (the fixed lookahead; the pair's files now replan = "probe"):
  # the sweeps above give every table row after the fix, these the trapped looks and one
  # decision of voi's
  .venv/bin/python experiments/looks.py $V15 scenarios/corridor-bay-slip.toml \
    --set loop.exploit_share=0.8 --set loop.replan=batch > "$OUT/../looks-share0.8-corridor-bay-slip.md"
  .venv/bin/python experiments/voi_choice.py $V15 scenarios/corridor-bay-slip.toml --trial 2 --after 1 \
    --set loop.exploit_share=0.8 --set loop.replan=batch > "$OUT/../voi-choice-trial2.md"
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep15 regret-probe-seed1-$s scenarios/$s.toml --trials 50 --arms passive,voi --set seed=1
  done
  # the fourteenth session: a floor under the batch's goals on the pair (root seeds 0 and
  # 1), and the dry floors' default on root seed 1 after the thirteenth session's fix
  for s in corridor-bay-slip corridor-parked-slip; do
    for r in 0 1; do
      sweep15 regret-goalfloor-seed$r-$s scenarios/$s.toml --trials 50 --arms passive,voi \
        --set loop.goal_floor=0.6 --set seed=$r
    done
    sweep15 regret-goalfloor-tol0.02-$s scenarios/$s.toml --trials 50 --arms passive,voi \
      --set loop.goal_floor=0.6 --set loop.voi_tolerance=0.02
  done
  for s in corridor-bay aisle-bay corridor-parked fire-doors; do
    sweep15 regret-fixed-seed1-$s scenarios/$s.toml --trials 50 --arms passive,voi --set seed=1
  done
  .venv/bin/python experiments/tradeoff.py "$OUT"/regret-goalfloor-* "$OUT"/regret-fixed-seed1-* \
    > "$OUT/../tradeoff-fourteenth.md"
  # the fifteenth session: voi's hypotheses from the exact posterior and from a widened
  # Laplace one, with and without the floor, and what each picture says decision by decision
  for s in corridor-bay-slip corridor-parked-slip; do
    for f in 0.5 0.58; do
      sweep15 regret-goalfloor$f-$s scenarios/$s.toml --trials 50 --arms passive,voi \
        --set loop.goal_floor=$f
    done
    sweep15 regret-exact-$s scenarios/$s.toml --trials 50 --arms passive,voi \
      --set loop.voi_posterior=exact
    for r in 0 1; do
      sweep15 regret-exact-goalfloor-seed$r-$s scenarios/$s.toml --trials 50 --arms passive,voi \
        --set loop.voi_posterior=exact --set loop.goal_floor=0.6 --set seed=$r
    done
    for w in 1.5 2; do
      sweep15 regret-widen$w-goalfloor-$s scenarios/$s.toml --trials 50 --arms passive,voi \
        --set loop.voi_widen=$w --set loop.goal_floor=0.6
    done
  done
  for s in corridor-bay aisle-bay corridor-parked; do
    sweep15 regret-exact-goalfloor-$s scenarios/$s.toml --trials 50 --arms passive,voi \
      --set loop.voi_posterior=exact --set loop.goal_floor=0.6
  done
  .venv/bin/python experiments/tradeoff.py "$OUT"/regret-goalfloor0.5* "$OUT"/regret-goalfloor0.58* \
    "$OUT"/regret-exact-* "$OUT"/regret-widen* > "$OUT/../tradeoff-fifteenth.md"
  for t in corridor-bay-slip:6 corridor-parked-slip:1; do
    .venv/bin/python experiments/evpi_check.py $V15 scenarios/${t%:*}.toml --trial ${t#*:} \
      --batches 2 --set loop.goal_floor=0.6 > "$OUT/../evpi-check-${t%:*}-${t#*:}.md"
    .venv/bin/python experiments/width_check.py $V15 scenarios/${t%:*}.toml --trial ${t#*:} \
      --set loop.goal_floor=0.6 > "$OUT/../width-check-${t%:*}-${t#*:}.md"
  done
  # the sixteenth session: the defaults (exact hypotheses, goal floor 0.6, three forced
  # looks) on every scenario of the table, the slippery pair on root seeds 0 and 1
  for s in corridor-bay-slip corridor-parked-slip; do
    sweep regret-looks-seed1-$s scenarios/$s.toml --trials 50 --arms passive,voi --set seed=1
  done
  for s in corridor-bay corridor-bay-slip aisle-bay fire-doors corridor-parked \
           corridor-parked-slip ch4-multi ch4-stuck; do
    sweep regret-looks-$s scenarios/$s.toml --trials 50 --arms passive,voi
  done
  .venv/bin/python experiments/tradeoff.py "$OUT"/regret-looks-* > "$OUT/../tradeoff-sixteenth.md" ;;
*) echo "unknown group $g" >&2; exit 2 ;;
esac; done

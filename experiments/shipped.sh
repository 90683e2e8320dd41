#!/usr/bin/env bash
# The shipped two-robot scenarios with the defaults (no key of robot1's prior is set in any
# of them): passive against value of information on the same seeds (docs/results/traps.md),
# and ch4-multi with the thesis's Gaussian prior (its file) and with the scale mixture.
# Usage: experiments/shipped.sh [TRIALS]   (default 20); then
#   python experiments/summarize.py --root runs/shipped
set -euo pipefail
cd "$(dirname "$0")/.."
P=.venv/bin/proactive
T=${1:-20}
OUT=runs/shipped
for s in corridor-bay corridor-parked aisle-bay fire-doors corridor-bay-slip corridor-parked-slip; do
  $P sweep $s --trials "$T" --arms passive,voi --out $OUT/regret-$s --workers 2 --quiet
done
$P sweep ch4-multi --trials "$T" --arms passive,voi --out $OUT/regret-ch4-multi --workers 2 --quiet
$P sweep ch4-multi --trials "$T" --arms passive,voi --out $OUT/regret-ch4-multi-mixture --workers 2 \
  --quiet --set 'inference.reaction_prior="mixture"'

#!/usr/bin/env bash
# Train the shipped models: two lanes (one per algorithm) on the 2-core machine, each run `make train`.
# Usage: tools/train_models.sh "STAGE:SEED:CAP ..."   e.g. tools/train_models.sh "3:0:1500 2:0:1500 4:0:2000"
# Then pick and ship each with tools/ship_models.py (see the README, "Trained models").
set -u
cd "$(dirname "$0")/.."
runs=${1:-"3:0:1500 2:0:1500 4:0:2000 3:1:800 3:2:800"}
PLATEAU=${PLATEAU:-200}
lane() {
  algo=$1
  for r in $runs; do
    IFS=: read -r stage seed cap <<<"$r"
    dir=training/stage_${stage}_${algo}_s${seed}
    mkdir -p "$dir"
    echo "$(date +%T) start stage $stage $algo seed $seed (cap $cap)"
    make --no-print-directory train STAGE=$stage ALGO=$algo SEED=$seed EPISODES=$cap \
      TRAIN_ARGS="--save-dir $dir --save-every 25 --plateau $PLATEAU --quiet" > "$dir.log" 2>&1
    echo "$(date +%T) end stage $stage $algo seed $seed: $(tail -n 1 "$dir.log")"
  done
}
lane d2qn & lane d3qn & wait

#!/usr/bin/env bash
# Trains the shipped checkpoints in pretrained/ (rl-zoo3 layout): MAT with the default preset on the
# paper scenario, M = 3 and M = 4, seeds 0, 1, 2, at the paper's budget of 3000 episodes.
# Two runs at a time, one torch thread each (a 2-core machine). TensorBoard logs are not shipped.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
EPISODES=${EPISODES:-3000}
for seed in 0 1 2; do
  for m in 3 4; do
    "$BIN/sb3-mat" train --num-uavs "$m" --episodes "$EPISODES" --seed "$seed" --folder pretrained \
      --eval-every 25 --eval-episodes 5 --threads 1 --no-progress &
  done
  wait
done
rm -rf pretrained/mat/*/tb

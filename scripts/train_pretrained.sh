#!/usr/bin/env bash
# Trains the shipped checkpoints in pretrained/ (rl-zoo3 layout): MAT on the paper scenario, M = 3 with
# the `energy` preset and M = 4 with the default `waypoint` (waypoint actors imitating ROLLOUT; `energy`'s
# teacher weights the UE energy more), seeds 0, 1, 2: 400 episodes of ROLLOUT demonstrations and DAgger
# (over the 4 env copies), then 300 RL episodes. Two runs at a time, one torch thread each (a 2-core
# machine). Then the final and best models are re-saved without optimizer states and the TensorBoard
# logs are left out, to keep the repository small.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
EPISODES=${EPISODES:-300}
declare -A PRESET=([3]=energy [4]=waypoint)
for seed in 0 1 2; do
  for m in 3 4; do
    "$BIN/sb3-mat" train --num-uavs "$m" --episodes "$EPISODES" --seed "$seed" --preset "${PRESET[$m]}" \
      --folder pretrained --eval-every 25 --eval-episodes 2 --threads 1 --no-progress &
  done
  wait
done
rm -rf pretrained/mat/*/tb
"$BIN/python" scripts/slim_checkpoints.py pretrained/mat

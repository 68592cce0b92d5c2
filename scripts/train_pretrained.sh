#!/usr/bin/env bash
# Trains the shipped checkpoints (rl-zoo3 layout), seeds 0, 1, 2, two runs at a time with one torch thread
# each (a 2-core machine):
#   sb3_mat/pretrained/rl/mat/UavMec-M{3,4}-v0_{1,2,3}: reinforcement learning alone (the `rl-episode-energy-avg`
#     preset for M = 3, 3000 episodes; `rl-episode-e3` for M = 4, 2000 episodes);
#   sb3_mat/pretrained/mat/UavMec-M{3,4}-v0_{1,2,3}: waypoint actors imitating ROLLOUT (`energy` for M = 3, the default
#     `waypoint` for M = 4): 400 episodes of demonstrations and DAgger over the 4 env copies, then 300 RL episodes;
#   sb3_mat/pretrained/any/mat/UavMec-M{3,4}-random-v0_{1,2,3}: the `demo-any` preset on random layouts: GREEDY's
#     demonstrations planned for every layout (480 episodes with DAgger), then 400 RL episodes (best_model: the clone);
#   sb3_mat/pretrained/anym/mat/UavMec-M3-random-v0_{1,2,3}: the `rl-any-episode-n8` preset on random layouts, RL
#     alone, 4000 episodes over its 8 env copies (it flies any M and N).
# Then each run keeps one model, its best_model.zip, saved policy-only (the actors alone), its training curve is
# rounded to 4 decimals, and the TensorBoard logs are left out, to keep the repository small (docs/experiments.md says how a retrain avoids growing the
# history: replace the files in one commit, never commit intermediate checkpoints).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
RL_EPISODES=${RL_EPISODES:-2000}
DEMO_EPISODES=${DEMO_EPISODES:-300}
ANY_EPISODES=${ANY_EPISODES:-400}
ANYM_EPISODES=${ANYM_EPISODES:-4000}
declare -A PRESET=([3]=energy [4]=waypoint)
declare -A RL_PRESET=([3]=rl-episode-energy-avg [4]=rl-episode-e3)
declare -A RL_BUDGET=([3]=${RL_EPISODES_M3:-3000} [4]=$RL_EPISODES)
for seed in 0 1 2; do
  for m in 3 4; do
    "$BIN/sb3-mat" train --num-uavs "$m" --episodes "${RL_BUDGET[$m]}" --seed "$seed" --preset "${RL_PRESET[$m]}" \
      --folder sb3_mat/pretrained/rl --eval-every 25 --eval-episodes 5 --threads 1 --no-progress &
  done
  wait
  for m in 3 4; do
    "$BIN/sb3-mat" train --num-uavs "$m" --episodes "$DEMO_EPISODES" --seed "$seed" --preset "${PRESET[$m]}" \
      --folder sb3_mat/pretrained --eval-every 25 --eval-episodes 2 --threads 1 --no-progress &
  done
  wait
  for m in 3 4; do  # validated once, at the start of RL: best_model.zip is the policy cloned from GREEDY
    "$BIN/sb3-mat" train --env "UavMec-M$m-random-v0" --episodes "$ANY_EPISODES" --seed "$seed" --preset demo-any \
      --folder sb3_mat/pretrained/any --eval-every 100000 --eval-episodes 5 --checkpoint-every 0 --threads 1 --no-progress &
  done
  wait
  "$BIN/sb3-mat" train --env UavMec-M3-random-v0 --episodes "$ANYM_EPISODES" --seed "$seed" --preset rl-any-episode-n8 \
    --folder sb3_mat/pretrained/anym --eval-every 25 --eval-episodes 5 --threads 1 --no-progress
done
rm -rf sb3_mat/pretrained/anym/mat/*/tb sb3_mat/pretrained/mat/*/tb sb3_mat/pretrained/rl/mat/*/tb sb3_mat/pretrained/any/mat/*/tb
for folder in sb3_mat/pretrained/mat sb3_mat/pretrained/rl/mat sb3_mat/pretrained/any/mat sb3_mat/pretrained/anym/mat; do
  "$BIN/python" scripts/slim_checkpoints.py "$folder" --policy-only --keep best --round-monitor 4
done

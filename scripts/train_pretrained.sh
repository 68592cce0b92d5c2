#!/usr/bin/env bash
# Retrains the shipped RL checkpoints (rl-zoo3 layout), seeds 0, 1, 2 as runs _1, _2, _3, two runs at a time with one
# torch thread each (a 2-core machine), each into its own scratch folder, then slims them and moves them into
# sb3_mat/pretrained:
#   rl/mat/UavMec-M{3,4}-v0_{1,2,3}: the `mat` preset, RL alone, 1500 episodes over its 4 env copies;
#   anym/mat/UavMec-M3-random-v0_{1,2,3}: the `mat-any` preset on random layouts, 1500 episodes (it flies any M and N).
# Each run keeps one model, its best_model.zip, saved policy-only (the actors alone); its training curve is rounded to
# 4 decimals and the TensorBoard logs are left out, to keep the repository small. A retrain replaces the files in one
# commit (sb3_mat/pretrained/README.md): intermediate checkpoints are never committed. The `mat/` and `any/` runs
# (from demonstrations) were trained by presets of the research log (sb3_mat/pretrained/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-.venv/bin}
EPISODES=${EPISODES:-1500}
SCRATCH=$(mktemp -d)
JOBS=()  # kind env extra-arguments...
for seed in 0 1 2; do
  JOBS+=("rl UavMec-M3-v0 $seed --num-uavs 3" "rl UavMec-M4-v0 $seed --num-uavs 4")
done
for seed in 0 1 2; do
  JOBS+=("anym UavMec-M3-random-v0 $seed --env UavMec-M3-random-v0 --preset mat-any")
done
run() {  # kind env seed args...: one run into $SCRATCH/<kind>-<env>-<seed>
  local kind=$1 env=$2 seed=$3
  shift 3
  "$BIN/sb3-mat" train "$@" --episodes "$EPISODES" --seed "$seed" --folder "$SCRATCH/$kind-$env-$seed" --threads 1 \
    --no-progress
}
for ((i = 0; i < ${#JOBS[@]}; i += 2)); do
  # shellcheck disable=SC2086
  run ${JOBS[i]} &
  if ((i + 1 < ${#JOBS[@]})); then
    # shellcheck disable=SC2086
    run ${JOBS[i + 1]} &
  fi
  wait
done
for kind in rl anym; do
  rm -rf "sb3_mat/pretrained/$kind/mat"
  mkdir -p "sb3_mat/pretrained/$kind/mat"
done
for job in "${JOBS[@]}"; do
  read -r kind env seed _ <<<"$job"
  src="$SCRATCH/$kind-$env-$seed/mat/${env}_1"
  rm -rf "$src/tb" "$src/checkpoints"
  sed -i "s#  - $SCRATCH/$kind-$env-$seed\$#  - sb3_mat/pretrained/$kind#" "$src/$env/args.yml"  # where it is shipped
  mv "$src" "sb3_mat/pretrained/$kind/mat/${env}_$((seed + 1))"
done
for kind in rl anym; do
  "$BIN/python" scripts/slim_checkpoints.py "sb3_mat/pretrained/$kind/mat" --policy-only --keep best --round-monitor 4
done

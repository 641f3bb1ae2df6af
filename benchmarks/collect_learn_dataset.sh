#!/bin/sh
# Regenerate the shipped learning dataset (rstar_exec/learn/data/dataset-small/):
# expert and perturbed-expert episodes on PyBullet over the three training obstacles.
#   sh benchmarks/collect_learn_dataset.sh [OUT]
# The collection is resumable, so it runs in pieces of at most 280 s under the shared CPU
# lock (other people get the CPU between pieces); each piece continues the last one.
set -u
OUT=${1:-rstar_exec/learn/data/dataset-small}
while :; do
  flock /tmp/rstar-cpu.lock timeout 280 rstar learn collect --out "$OUT" \
    --scenarios train-pallet,train-pallet-stairs,train-shoal \
    --seeds 1 --perturbed 2 --p 0.3 --max-decisions 16 --quiet
  rc=$?
  [ "$rc" -eq 124 ] || exit "$rc"   # 124: the piece ran out of time; run the next one
done

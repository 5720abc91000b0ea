#!/usr/bin/env bash
# Issue 8, part 4: PPO iterations until the mean episode length reaches 500 steps on the thesis
# configuration, with and without the static-optimisation warm start (`tfa train --init static-opt`),
# seeds 1-3. Each run stops at the first iteration whose `charts/episodic_length` (metrics.csv column 6)
# reaches the target, or after MAX iterations. Writes <out>/summary.csv and one run folder per case.
#
# Usage: tools/warm_start_experiment.sh [out_dir=runs/warm_start] [max_iterations=300]
# Environment: TARGET (default 500), TFA (default target/release/tfa; build it first with
# `cargo build --release -p tfa`), SEEDS (default "1 2 3").
set -euo pipefail
OUT=${1:-runs/warm_start}
MAX=${2:-300}
TARGET=${TARGET:-500}
TFA=${TFA:-target/release/tfa}
SEEDS=${SEEDS:-1 2 3}
mkdir -p "$OUT"

reached() { # metrics.csv -> true if some iteration's mean episode length >= TARGET
  [ -f "$1" ] && awk -F, -v t="$TARGET" 'NR > 1 && $6 >= t { found = 1 } END { exit !found }' "$1"
}

for seed in $SEEDS; do
  for init in random static-opt; do
    dir="$OUT/${init}_s$seed"
    if reached "$dir/metrics.csv"; then continue; fi
    args=(train --seed "$seed" --iterations "$MAX" --checkpoint-every 10 --out "$dir")
    if [ "$init" = static-opt ]; then args+=(--init static-opt); fi
    if [ -f "$dir/checkpoint.bin" ]; then args=(train --resume "$dir" --iterations "$MAX"); fi
    "$TFA" "${args[@]}" >>"$dir.log" 2>&1 &
    pid=$!
    while kill -0 "$pid" 2>/dev/null; do
      sleep 5
      if reached "$dir/metrics.csv"; then
        kill "$pid" 2>/dev/null || true
        break
      fi
    done
    wait "$pid" 2>/dev/null || true
  done
done

echo "init,seed,first_iteration_reaching_$TARGET,iterations_run,length_at_last_iteration" >"$OUT/summary.csv"
for seed in $SEEDS; do
  for init in random static-opt; do
    m="$OUT/${init}_s$seed/metrics.csv"
    [ -f "$m" ] || continue
    awk -F, -v t="$TARGET" -v init="$init" -v seed="$seed" '
      NR > 1 { n = $1; last = $6; if (first == "" && $6 >= t) first = $1 }
      END { if (first == "") first = "not reached"; printf "%s,%s,%s,%s,%.1f\n", init, seed, first, n, last }' \
      "$m" >>"$OUT/summary.csv"
  done
done
cat "$OUT/summary.csv"

#!/usr/bin/env bash
# Reproduces README's closed-loop numbers: `binpick run` on piles of 9 and 20 objects, seeds
# 101-105 (not used for training), with the discriminator MODEL and with the baseline; per
# run and in total: picks held / picks, objects left.
# Usage: scripts/evaluate-picking.sh MODEL [OUT_DIR]   (default: build/picking-eval)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/build/binpick"
model="${1:?usage: evaluate-picking.sh MODEL [OUT_DIR]}"
out="${2:-$root/build/picking-eval}"
[[ -x "$bin" ]] || { echo "evaluate-picking: build first (bash scripts/setup.sh)" >&2; exit 1; }
[[ -f "$model" ]] || { echo "evaluate-picking: $model: model not found (binpick train)" >&2; exit 1; }
mkdir -p "$out"

for policy in model baseline; do
  args=(--model "$model"); [[ $policy == baseline ]] && args=(--no-model)
  for count in 9 20; do
    for seed in 101 102 103 104 105; do
      log="$out/${policy}_${count}_$seed.log"
      "$bin" run --cell "$root/data/cells/default.yaml" --segmenter region_growing --count $count --seed $seed \
        "${args[@]}" --out "$out/${policy}_${count}_$seed.json" >"$log" 2>&1 || { cat "$log" >&2; exit 1; }
      # "...: H/P picks held (success rate R), L of N objects left (STOP); per step: ..."
      sed -nE "s|^[a-z]+: ([0-9]+)/([0-9]+) picks held.*, ([0-9]+) of [0-9]+ objects left \(([^)]*)\).*|$policy $count $seed \1 \2 \3 \4|p" "$log"
    done
  done
done | awk '{ printf "%-8s %2d objects seed %d: %2d/%2d held, %2d left (%s %s)\n", $1, $2, $3, $4, $5, $6, $7, $8
              held[$1] += $4; picks[$1] += $5; left[$1] += $6 }
        END { for (p in held) printf "%-8s total: %d/%d held = %.3f, %d objects left\n", p, held[p], picks[p], held[p] / picks[p], left[p] }'
